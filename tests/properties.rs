//! Property tests of the reference integrator's invariants over random
//! parameters and starts (proptest; the GPU-vs-CPU property is in
//! tests/gpu.rs).

use proptest::prelude::*;
use sdsweep::analysis;
use sdsweep::integrate::{LaneOptions, LaneState, Schedule, Status, Stepper};
use sdsweep::model::{Mode, Params};

fn forced_params() -> impl Strategy<Value = Params> {
    (
        0.25f64..0.6,
        1.5f64..3.0,
        0.06f64..0.2,
        0.0f64..1.0,
        0.05f64..0.6,
        0.0f64..0.1,
        0.0f64..1.5,
        0.5f64..2.0,
    )
        .prop_map(|(alpha, g1, mu_s, ratio, v0, c, f, w)| Params {
            alpha,
            g1,
            mu_s,
            mu_k: mu_s * ratio,
            v0,
            c,
            f,
            w,
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn stuck_lanes_have_velocity_v0_bit_for_bit(p in forced_params(), x0 in -1.5f64..1.5, y0 in -1.0f64..1.0) {
        let sched = Schedule::new(64, 0, 30);
        let r = Stepper::new(&p, &sched).run(LaneState::start(&p, x0, y0), LaneOptions { trajectory: true, ..LaneOptions::default() });
        for pt in r.trajectory.unwrap() {
            if pt.mode == Mode::Stick {
                prop_assert_eq!(pt.y, p.v0);
            }
        }
        for s in &r.samples {
            if s.mode == Mode::Stick {
                prop_assert_eq!(s.y, p.v0);
            }
        }
    }

    #[test]
    fn samples_fall_at_exact_multiples_of_the_period(p in forced_params(), n in 16u32..200, transient in 0u32..5, samples in 1u32..12) {
        let sched = Schedule::new(n, transient, samples);
        let stepper = Stepper::new(&p, &sched);
        let r = stepper.run(LaneState::start(&p, 0.12, 0.01), LaneOptions { trajectory: true, ..LaneOptions::default() });
        prop_assume!(r.status() == Status::Ok);
        let ks: Vec<u64> = r.samples.iter().map(|s| s.k).collect();
        let want: Vec<u64> = (u64::from(transient) + 1..=u64::from(transient + samples)).collect();
        prop_assert_eq!(ks, want);
        // Every sample is the trajectory's state at t = k T exactly.
        let period = sched.period(&p);
        let traj = r.trajectory.unwrap();
        for s in &r.samples {
            let t = s.k as f64 * period;
            let at = traj.iter().rev().find(|pt| pt.t <= t + 1e-9 * t.max(1.0)).unwrap();
            prop_assert_eq!((at.x, at.y), (s.x, s.y));
        }
    }

    #[test]
    fn pure_slip_conserves_the_hamiltonian(v0 in 0.2f64..1.0, frac in 0.05f64..0.6, y0 in -0.1f64..0.1) {
        let p = Params::unforced(v0);
        let e = analysis::energies(&p).unwrap();
        // A start inside the right well, below the belt.
        let x0 = e.x2 + frac * (e.x_r2 - e.x2) * 0.5;
        prop_assume!(e.contains_pure_slip(&p, x0, y0));
        let sched = Schedule::new(400, 0, 20);
        let r = Stepper::new(&p, &sched).run(LaneState::start(&p, x0, y0), LaneOptions { trajectory: true, ..LaneOptions::default() });
        let h0 = analysis::hamiltonian(&p, x0, y0);
        for pt in r.trajectory.unwrap() {
            prop_assert_eq!(pt.mode, Mode::SlipMinus);
            prop_assert!((analysis::hamiltonian(&p, pt.x, pt.y) - h0).abs() < 1e-9);
        }
    }
}
