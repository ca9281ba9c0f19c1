//! Basins, continuation and Lyapunov exponents on the CPU reference engine
//! (the GPU versions are in tests/gpu_maps.rs), against closed forms and the
//! paper's cases.

use sdsweep::analysis;
use sdsweep::classify::PeriodTolerance;
use sdsweep::classify::labels::AttractorKind;
use sdsweep::integrate::{LaneOptions, LaneState, Schedule, Stepper};
use sdsweep::model::{Param, Params};
use sdsweep::sweep::maps::{Continuation, Direction};
use sdsweep::sweep::{CpuEngine, Precision};

mod common;
use common::{grid, unforced_basin_agreement};

#[test]
fn unforced_basins_agree_with_the_closed_form_chi_s_on_99_percent_of_cells() {
    for v0 in [0.9, 0.5, 0.2] {
        let (share, map) = unforced_basin_agreement(
            &CpuEngine,
            Precision::F64,
            v0,
            200,
            Schedule::new(200, 10, 10),
        );
        eprintln!(
            "v0 = {v0}: {:.4} of cells agree with chi_s, {} labels",
            share,
            map.labelling.attractors.len()
        );
        assert!(share >= 0.99, "v0 = {v0}: {share}");
    }
}

#[test]
fn at_v0_0_2_both_stick_slip_orbits_are_labels_with_closed_form_segments() {
    let p = Params::unforced(0.2);
    let (_, map) = unforced_basin_agreement(
        &CpuEngine,
        Precision::F64,
        0.2,
        60,
        Schedule::new(200, 10, 10),
    );
    let orbits = analysis::stick_slip_orbits(&p).unwrap();
    assert_eq!(orbits.len(), 2);
    for o in &orbits {
        let found = map
            .labelling
            .attractors
            .iter()
            .filter(|a| a.kind == AttractorKind::StickSlipOrbit)
            .find(|a| {
                let (s, t) = a.stick_segment.unwrap();
                (s - o.x_start).abs() < 1e-6 && (t - o.x_end).abs() < 1e-6
            });
        assert!(
            found.is_some(),
            "no label with stick segment [{}, {}]: {:?}",
            o.x_start,
            o.x_end,
            map.labelling.attractors
        );
    }
}

#[test]
fn continuation_finds_a_period_8_branch_and_hysteresis_near_f_0_3734() {
    let values = grid(0.36, 0.38, 201, true);
    let periods = |direction| {
        let c = Continuation {
            base: Params::fig12(0.0),
            start: (0.12, 0.01),
            param: Param::F,
            values: values.clone(),
            runs: 20,
            direction,
            schedule: Schedule::new(500, 100, 64),
            lyapunov: false,
        };
        let mut out = vec![0u32; values.len()];
        c.run(&CpuEngine, Precision::F64, |i, r| {
            out[i] = r.summary(64, &PeriodTolerance::default()).period;
            Ok::<(), sdsweep::sweep::EngineError>(())
        })
        .unwrap();
        out
    };
    let up = periods(Direction::Up);
    let down = periods(Direction::Down);
    let p8: Vec<f64> = (0..values.len())
        .filter(|&i| up[i] == 8 || down[i] == 8)
        .map(|i| values[i])
        .collect();
    eprintln!("period 8 at f = {p8:?}");
    assert!(
        !p8.is_empty(),
        "no period-8 branch: up {up:?} down {down:?}"
    );
    let differ = (0..values.len()).filter(|&i| up[i] != down[i]).count();
    assert!(
        differ > 0,
        "up and down sweeps agree everywhere: no hysteresis"
    );
}

fn lyapunov(p: &Params, sched: &Schedule) -> f64 {
    Stepper::new(p, sched)
        .run(
            LaneState::start(p, 0.12, 0.01),
            LaneOptions {
                trajectory: false,
                lyapunov: true,
                sequence: false,
            },
        )
        .lyapunov
        .unwrap()
}

#[test]
fn lyapunov_is_negative_on_periodic_and_positive_on_chaotic_fig12_cases() {
    let sched = Schedule::new(500, 300, 300);
    for f in [0.06, 0.35, 0.372, 1.3] {
        let l = lyapunov(&Params::fig12(f), &sched);
        eprintln!("f = {f}: lambda = {l}");
        assert!(l < -0.005, "f = {f}: {l}");
    }
    for f in [0.42, 0.7] {
        let l = lyapunov(&Params::fig12(f), &sched);
        eprintln!("f = {f}: lambda = {l}");
        assert!(l > 0.02, "f = {f}: {l}");
    }
}

#[test]
fn lyapunov_of_a_damped_linear_oscillator_is_minus_c_over_2() {
    // A far anchor makes the spring linear; no friction.
    let p = Params {
        alpha: 1e4,
        g1: 2e4,
        mu_s: 0.0,
        mu_k: 0.0,
        c: 0.048,
        f: 0.3,
        ..Params::fig12(0.0)
    };
    let l = lyapunov(&p, &Schedule::new(500, 50, 200));
    assert!((l + p.c / 2.0).abs() < 1e-3, "{l} vs {}", -p.c / 2.0);
}
