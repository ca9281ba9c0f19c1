//! The CPU reference integrator against the paper's closed forms and numbers.

use sdsweep::analysis;
use sdsweep::classify::{LaneSummary, PeriodTolerance};
use sdsweep::integrate::{LaneState, Schedule, Status, Stepper, Transition, run_lane};
use sdsweep::model::{self, Mode, Params};

/// Runs `periods` periods and returns every stick segment [x at Stuck, x at
/// BrokeAway] completed in the last `last` periods.
fn stick_segments(
    p: &Params,
    sched: &Schedule,
    start: (f64, f64),
    periods: u64,
    last: u64,
) -> Vec<(f64, f64)> {
    let stepper = Stepper::new(p, sched);
    let mut s = LaneState::start(p, start.0, start.1);
    let mut segments = Vec::new();
    let mut stuck_at: Option<f64> = None;
    while s.period < periods && s.status == Status::Ok {
        let recording = s.period + last >= periods;
        stepper.step(&mut s, |_, st, tr| match tr {
            Transition::Stuck { .. } => stuck_at = Some(st.x),
            Transition::BrokeAway { .. } => {
                if let (Some(a), true) = (stuck_at.take(), recording) {
                    segments.push((a, st.x));
                }
            }
            _ => {}
        });
    }
    assert_eq!(s.status, Status::Ok);
    segments
}

fn summary(f: f64) -> LaneSummary {
    let p = Params::fig12(f);
    let sched = Schedule::new(500, 500, 200);
    let r = run_lane(&p, &sched, LaneState::start(&p, 0.12, 0.01), false);
    r.summary(sched.samples, &PeriodTolerance::default())
}

#[test]
fn fig12_f0_06_is_stick_slip_period_1_below_the_belt() {
    let s = summary(0.06);
    assert_eq!(s.period, 1);
    assert!(s.stick_fraction > 0.05, "{s:?}");
    assert_eq!(s.above_fraction, 0.0, "slip only below the belt speed");
    assert_eq!(s.stick_episodes, 1.0);
}

#[test]
fn fig12_f0_35_is_pure_slip_period_2() {
    let s = summary(0.35);
    assert_eq!(s.period, 2);
    assert_eq!(s.stick_fraction, 0.0);
    assert!(s.above_fraction > 0.1, "{s:?}");
}

#[test]
fn fig12_f0_372_is_stick_slip_period_4() {
    let s = summary(0.372);
    assert_eq!(s.period, 4);
    assert!(s.stick_fraction > 0.01, "{s:?}");
}

#[test]
fn fig12_f0_42_and_0_7_are_stick_slip_chaos() {
    for f in [0.42, 0.7] {
        let s = summary(f);
        assert_eq!(s.period, 0, "f = {f}: {s:?}");
        assert!(s.stick_fraction > 0.0, "f = {f}: {s:?}");
    }
}

#[test]
fn fig12_f1_3_is_pure_slip_period_1() {
    let s = summary(1.3);
    assert_eq!(s.period, 1);
    assert_eq!(s.stick_fraction, 0.0);
}

#[test]
fn pure_slip_conserves_the_hamiltonian_to_1e_9_over_100_periods() {
    let p = Params::unforced(0.9);
    let e = analysis::energies(&p).unwrap();
    let (x, y) = (e.x2 + 0.3, 0.1);
    assert!(e.contains_pure_slip(&p, x, y));
    let sched = Schedule::new(1000, 0, 100);
    let r = run_lane(&p, &sched, LaneState::start(&p, x, y), true);
    let h0 = analysis::hamiltonian(&p, x, y);
    let traj = r.trajectory.unwrap();
    assert!(traj.len() > 100_000);
    let drift = traj
        .iter()
        .map(|pt| (analysis::hamiltonian(&p, pt.x, pt.y) - h0).abs())
        .fold(0.0, f64::max);
    assert!(drift < 1e-9, "H drifted by {drift:e}");
    assert!(traj.iter().all(|pt| pt.mode == Mode::SlipMinus));
}

#[test]
fn starts_outside_chi_s_end_on_the_closed_form_stick_slip_orbit() {
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        let e = analysis::energies(&p).unwrap();
        let start = (e.x2 + 1.2, -0.5);
        assert!(!e.contains_pure_slip(&p, start.0, start.1));
        let sched = Schedule::new(1000, 0, 0);
        let segs = stick_segments(&p, &sched, start, 60, 10);
        assert!(!segs.is_empty(), "v0 = {v0}: no stick segment");
        for (a, b) in segs {
            assert!(
                (a - e.x_r1).abs() < 1e-8,
                "v0 = {v0}: stick starts at {a}, x_r1 = {}",
                e.x_r1
            );
            assert!(
                (b - e.x_r2).abs() < 1e-8,
                "v0 = {v0}: stick ends at {b}, x_r2 = {}",
                e.x_r2
            );
        }
    }
}

#[test]
fn at_v0_0_2_the_left_well_stick_slip_orbit_is_reached_too() {
    let p = Params::unforced(0.2);
    let orbits = analysis::stick_slip_orbits(&p).unwrap();
    let left = orbits
        .iter()
        .find(|o| o.well == analysis::Well::Left)
        .expect("Gamma'_s exists at v0 = 0.2");
    // A start just outside the left orbit, below the belt, in the left well.
    let start = (left.x_slip_min - 0.05, 0.0);
    let sched = Schedule::new(1000, 0, 0);
    let segs = stick_segments(&p, &sched, start, 60, 10);
    assert!(!segs.is_empty());
    for (a, b) in segs {
        assert!(
            (a - left.x_start).abs() < 1e-8,
            "{a} vs x_l1 {}",
            left.x_start
        );
        assert!((b - left.x_end).abs() < 1e-8, "{b} vs x_l2 {}", left.x_end);
    }
}

#[test]
fn starts_inside_chi_s_never_stick() {
    for v0 in [0.9, 0.5, 0.2] {
        let p = Params::unforced(v0);
        let e = analysis::energies(&p).unwrap();
        for (x, y) in [(e.x2, 0.5 * v0), (e.x2 + 0.1, 0.0), (e.x1, 0.05)] {
            if !e.contains_pure_slip(&p, x, y) {
                continue;
            }
            let sched = Schedule::new(500, 0, 50);
            let r = run_lane(&p, &sched, LaneState::start(&p, x, y), false);
            assert_eq!(r.stats.stick_time, 0.0, "v0 = {v0}, start ({x}, {y})");
            assert_eq!(r.stats.stick_episodes, 0);
        }
    }
}

fn end_state(p: &Params, steps: u32, periods: u32, start: (f64, f64)) -> (f64, f64) {
    let r = run_lane(
        p,
        &Schedule::new(steps, periods, 0),
        LaneState::start(p, start.0, start.1),
        false,
    );
    (r.final_state.x, r.final_state.y)
}

/// log2 of the error ratio of successive halvings of dt, against a run at
/// 64 times the finest step.
fn orders(p: &Params, periods: u32, start: (f64, f64), steps: &[u32]) -> Vec<f64> {
    let fine = end_state(p, 64 * steps[steps.len() - 1], periods, start);
    let errs: Vec<f64> = steps
        .iter()
        .map(|&n| {
            let e = end_state(p, n, periods, start);
            (e.0 - fine.0).hypot(e.1 - fine.1)
        })
        .collect();
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

#[test]
fn rk4_converges_at_order_4_on_a_smooth_stretch() {
    let p = Params::unforced(0.9);
    let o = orders(&p, 10, (1.0, 0.0), &[50, 100, 200]);
    eprintln!("smooth orders {o:?}");
    assert!(o.iter().all(|&o| o >= 3.7), "{o:?}");
}

#[test]
fn convergence_across_stick_slip_transitions_is_at_least_order_3() {
    for f in [0.06, 0.372] {
        let p = Params::fig12(f);
        let o = orders(&p, 5, (0.12, 0.01), &[100, 200, 400]);
        eprintln!("stick-slip f = {f} orders {o:?}");
        assert!(o.iter().all(|&o| o >= 3.0), "f = {f}: {o:?}");
    }
}

#[test]
fn stuck_lanes_move_with_the_belt_exactly() {
    let p = Params::fig12(0.06);
    let r = run_lane(
        &p,
        &Schedule::new(500, 20, 20),
        LaneState::start(&p, 0.12, 0.01),
        true,
    );
    let traj = r.trajectory.unwrap();
    let stuck: Vec<_> = traj.iter().filter(|pt| pt.mode == Mode::Stick).collect();
    assert!(stuck.len() > 100);
    assert!(
        stuck.iter().all(|pt| pt.y == p.v0),
        "x' == v0 bit for bit while stuck"
    );
    // dx/dt = v0 between consecutive stuck points.
    for w in traj.windows(2) {
        if w[0].mode == Mode::Stick && w[1].t > w[0].t {
            let v = (w[1].x - w[0].x) / (w[1].t - w[0].t);
            assert!((v - p.v0).abs() < 1e-9, "{v}");
        }
    }
}

#[test]
fn break_away_happens_where_static_friction_is_exhausted() {
    let p = Params::fig12(0.06);
    let sched = Schedule::new(500, 0, 0);
    let stepper = Stepper::new(&p, &sched);
    let mut s = LaneState::start(&p, 0.12, 0.01);
    let mut margins = Vec::new();
    let period = sched.period(&p);
    let dt = sched.dt(&p);
    while s.period < 20 {
        let t0 = s.period as f64 * period + f64::from(s.step) * dt;
        stepper.step(&mut s, |off, st, tr| {
            if let Transition::BrokeAway { .. } = tr {
                margins.push(model::break_away_margin(
                    &p,
                    st.x,
                    model::forcing(&p, t0 + off),
                ));
            }
        });
    }
    assert!(margins.len() >= 15);
    assert!(margins.iter().all(|m| m.abs() < 1e-12), "{margins:?}");
}

#[test]
fn losing_contact_is_a_status_not_numbers() {
    // A high anchor and a light mass: the spring lifts it off the belt.
    let p = Params {
        alpha: 3.0,
        g1: 2.5,
        ..Params::fig12(0.5)
    };
    assert!(model::normal_force(&p, 0.0) > 0.0);
    let r = run_lane(
        &p,
        &Schedule::new(200, 10, 10),
        LaneState::start(&p, 0.0, 6.0),
        false,
    );
    assert_eq!(r.status(), Status::LostContact, "{:?}", r.final_state);
    assert!(model::normal_force(&p, r.final_state.x) <= 0.0);
}

#[test]
fn samples_fall_on_period_boundaries() {
    let p = Params::fig12(0.35);
    let sched = Schedule::new(333, 3, 7);
    let r = run_lane(&p, &sched, LaneState::start(&p, 0.12, 0.01), false);
    let ks: Vec<u64> = r.samples.iter().map(|s| s.k).collect();
    assert_eq!(ks, (4..=10).collect::<Vec<_>>());
}

#[test]
fn schedule_named_fields_give_the_positional_schedule() {
    let named = Schedule {
        steps_per_period: 250,
        transient: 300,
        samples: 64,
        ..Schedule::default()
    };
    assert_eq!(named, Schedule::new(250, 300, 64));
    assert_eq!(named.user_period, None);
}

#[test]
fn schedule_default_is_the_bifurcation_default_and_runs_fig12() {
    let d = Schedule::default();
    assert_eq!(d, Schedule::new(500, 200, 100));
    let p = Params::fig12(0.35);
    assert_eq!(d.validate(&p), Ok(()));
    let dt = 2.0 * std::f64::consts::PI / 1.08 / 500.0;
    assert!((d.dt(&p) - dt).abs() <= 1e-15 * dt, "{} vs {dt}", d.dt(&p));
}
