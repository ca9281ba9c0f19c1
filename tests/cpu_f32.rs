//! The CPU engine's f32 lanes against the f64 reference, lane by lane: the
//! same algorithm in f32 arithmetic must find the same attractors (the
//! assertions mirror tests/gpu.rs, where f32 GPU lanes face the same
//! reference), keep stick exact in f32, and report the same statuses.

use sdsweep::classify::{PeriodTolerance, period};
use sdsweep::integrate::{LaneOptions, LaneResult, LaneState, Schedule, Status, Stepper};
use sdsweep::model::{Mode, Params};
use sdsweep::output::manifest::Manifest;
use sdsweep::sweep::{Axis, AxisValues, CpuEngine, LaneEngine, Precision, SweepSpec};

mod common;
use common::{
    FIG12_PERIODIC, FIG12_START, assert_stick_exact, fig12_sweep, lost_contact_spec,
    orbit_distance, start_by_f_spec,
};

/// The sweep's lanes on the CPU in f32 and in f64 (the reference).
fn run_both(spec: &SweepSpec) -> (Vec<LaneResult>, Vec<LaneResult>) {
    let run = |precision| {
        CpuEngine
            .run(spec, 0..spec.lanes(), precision)
            .expect("cpu run")
    };
    (run(Precision::F32), run(Precision::F64))
}

#[test]
fn fig12_periodic_cases_in_f32_match_the_f64_reference() {
    let fs: Vec<f64> = FIG12_PERIODIC.iter().map(|c| c.0).collect();
    let spec = SweepSpec {
        lyapunov: true,
        ..fig12_sweep(&fs, Schedule::new(500, 400, 200))
    };
    let (single, reference) = run_both(&spec);
    for (lane, &(f, expected)) in FIG12_PERIODIC.iter().enumerate() {
        let (g, c) = (&single[lane], &reference[lane]);
        assert_eq!(c.status(), Status::Ok);
        assert_eq!(g.status(), Status::Ok, "f = {f} (f32)");
        assert_eq!(g.samples.len(), 200);
        assert_eq!(
            g.samples.iter().map(|s| s.k).collect::<Vec<_>>(),
            c.samples.iter().map(|s| s.k).collect::<Vec<_>>()
        );
        let pc = period(&c.samples, &PeriodTolerance::default());
        let pg = period(&g.samples, &PeriodTolerance::for_precision(true));
        assert_eq!(pc, expected, "f64 reference at f = {f}");
        assert_eq!(pg, pc, "period at f = {f} (f32)");
        let d = orbit_distance(g, c, pc);
        let (sg, sc) = (g.stats.stick_fraction(), c.stats.stick_fraction());
        let (ag, ac) = (g.stats.above_fraction(), c.stats.above_fraction());
        let (lg, lc) = (g.lyapunov.unwrap(), c.lyapunov.unwrap());
        eprintln!(
            "  f = {f}: period {pg}, orbit distance {d:.3e}, stick {sg:.6} vs {sc:.6}, above {ag:.6} vs {ac:.6}, episodes {} vs {}, lyapunov {lg:.5} vs {lc:.5}",
            g.stats.stick_episodes, c.stats.stick_episodes
        );
        assert!(d <= 1e-4, "f = {f} (f32): Poincaré points {d:e} apart");
        assert!(
            (sg - sc).abs() <= 1e-3,
            "f = {f}: stick fraction {sg} vs {sc}"
        );
        assert!(
            (ag - ac).abs() <= 1e-3,
            "f = {f}: above fraction {ag} vs {ac}"
        );
        match (g.last_stick, c.last_stick) {
            (Some(a), Some(b)) => assert!(
                (a.0 - b.0).abs().max((a.1 - b.1).abs()) <= 1e-3,
                "f = {f}: last stick segment {a:?} vs {b:?}"
            ),
            (a, b) => assert_eq!(
                a.is_some(),
                b.is_some(),
                "f = {f}: last stick segment {a:?} vs {b:?}"
            ),
        }
        // dt is rounded to f32 once per lane: the window differs by an ulp.
        assert!((g.stats.sampled_time - c.stats.sampled_time).abs() <= 1e-6 * c.stats.sampled_time);
        // A periodic attractor is stable: both exponents negative, and the
        // f32 tangent (with its saltations) tracks the f64 one.
        assert!(lc < 0.0 && lg < 0.0, "f = {f}: lyapunov {lg} vs {lc}");
        assert!(
            (lg - lc).abs() <= 1e-2 * lc.abs().max(1e-2),
            "f = {f}: lyapunov {lg} vs {lc}"
        );
    }
}

#[test]
fn fig12_chaotic_cases_are_period_0_in_f32_and_f64() {
    let starts: Vec<f64> = (0..8).map(|i| FIG12_START.0 + 1e-3 * i as f64).collect();
    let fs = [0.42, 0.7];
    let spec = start_by_f_spec(&starts, &fs, Schedule::new(500, 300, 100), false);
    let (single, reference) = run_both(&spec);
    for (lane, (g, c)) in single.iter().zip(&reference).enumerate() {
        let f = spec.lane(lane).0.f;
        assert_eq!(
            (g.status(), c.status()),
            (Status::Ok, Status::Ok),
            "lane {lane}"
        );
        assert_eq!(
            period(&c.samples, &PeriodTolerance::default()),
            0,
            "f64 lane {lane} f = {f}"
        );
        assert_eq!(
            period(&g.samples, &PeriodTolerance::for_precision(true)),
            0,
            "f32 lane {lane} f = {f}"
        );
        assert!(
            g.stats.stick_fraction() > 0.0 && c.stats.stick_fraction() > 0.0,
            "f = {f} is stick-slip chaos"
        );
    }
}

#[test]
fn stick_is_exact_in_f32_lanes() {
    // Unforced (w = 0) and sampled every unit of time: the samples fall at
    // every phase of the self-excited stick-slip cycle, many of them stuck.
    let spec = SweepSpec {
        base: Params {
            f: 0.0,
            w: 0.0,
            ..Params::fig12(0.0)
        },
        start: FIG12_START,
        axes: vec![AxisValues {
            axis: Axis::X0,
            values: (0..32).map(|i| 0.1 * i as f64 - 1.5).collect(),
        }],
        starts: None,
        tangents: None,
        lyapunov: false,
        schedule: Schedule {
            user_period: Some(1.0),
            ..Schedule::new(64, 20, 40)
        },
    };
    spec.validate().expect("a runnable unforced sweep");
    let res = CpuEngine
        .run(&spec, 0..spec.lanes(), Precision::F32)
        .expect("cpu run");
    let v0 = f64::from(0.2f32);
    assert_stick_exact(&res, v0, "f32");
}

#[test]
fn every_event_of_an_f32_stepper_keeps_stick_exact() {
    // Step by step, not only at the samples: every state the stepper
    // reports while stuck has x' = v0 in f32, bit for bit.
    let p = Params::fig12(0.06);
    let sched = Schedule::new(200, 0, 20);
    let stepper = Stepper::<f32>::with_lane_float(&p, &sched);
    let mut s = LaneState::start(&p, FIG12_START.0, FIG12_START.1).cast::<f32>();
    let (mut stuck_steps, mut events) = (0, 0);
    for _ in 0..sched.total_steps() {
        stepper.step(&mut s, |_, st, _| {
            events += 1;
            if st.mode == Mode::Stick {
                assert_eq!(st.y.to_bits(), 0.2f32.to_bits());
            }
        });
        assert_eq!(s.status, Status::Ok);
        if s.mode == Mode::Stick {
            stuck_steps += 1;
            assert_eq!(s.y.to_bits(), 0.2f32.to_bits());
        }
    }
    assert!(stuck_steps > 0 && events > 0, "{stuck_steps} {events}");
    // The stepper's own run gives the same final state as the engine's.
    let r = stepper.run(
        LaneState::start(&p, FIG12_START.0, FIG12_START.1),
        LaneOptions::default(),
    );
    assert_eq!(r.final_state, s.cast::<f64>());
}

#[test]
fn lost_contact_is_a_lane_status_in_f32() {
    let spec = lost_contact_spec();
    let ys = spec.axes[0].values.clone();
    let (single, reference) = run_both(&spec);
    let lost = reference
        .iter()
        .filter(|c| c.status() == Status::LostContact)
        .count();
    assert!(
        lost > 0 && lost < ys.len(),
        "the case must mix ok and lost-contact lanes: {:?}",
        reference.iter().map(|c| c.status()).collect::<Vec<_>>()
    );
    for (lane, (g, c)) in single.iter().zip(&reference).enumerate() {
        assert_eq!(g.status(), c.status(), "lane {lane} (y0 = {})", ys[lane]);
        if c.status() != Status::Ok {
            assert_eq!(
                (g.final_state.period, g.final_state.step),
                (c.final_state.period, c.final_state.step),
                "lane {lane}: where it stopped"
            );
            assert_eq!(g.samples.len(), c.samples.len());
        }
    }
}

#[test]
fn bifurcation_on_the_cpu_in_f32_writes_its_csvs_and_says_f32() {
    let d = common::scratch("cpu-f32", "bifurcation");
    let (samples, summary) = (d.join("samples.csv"), d.join("summary.csv"));
    let out = common::run_binary(
        &[
            "bifurcation",
            "--vary",
            "f",
            "--values",
            "0.06,0.35,1.3",
            "--transient",
            "100",
            "--samples",
            "16",
            "--backend",
            "cpu",
            "--precision",
            "f32",
            "--out",
            samples.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("precision f32 (asked)"),
        "stderr names the precision and why: {err}"
    );
    for path in [&samples, &summary] {
        let m = Manifest::read(&Manifest::path_for(path)).unwrap();
        assert_eq!(m.backend, "cpu");
        assert_eq!(m.precision, "f32");
        assert_eq!(m.precision_reason.as_deref(), Some("asked"));
        assert_eq!(
            m.engine_stats,
            Some(Default::default()),
            "the CPU path counts nothing"
        );
    }
    let text = std::fs::read_to_string(&samples).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("f,lane,k,x,y,mode"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3 * 16);
    // The lanes ran in f32: every sampled x and x' is an f32 value.
    for r in &rows {
        for v in [r[3], r[4]] {
            let v: f64 = v.parse().unwrap();
            assert_eq!(f64::from(v as f32), v, "{r:?}");
        }
    }
    let text = std::fs::read_to_string(&summary).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "period").unwrap();
    let periods: Vec<&str> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap())
        .collect();
    assert_eq!(periods, ["1", "2", "1"], "{text}");
}
