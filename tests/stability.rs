//! Floquet multipliers and Newton refinement (SPEC section 9) on the CPU
//! reference: against finite differences of the Poincaré map, and the
//! closed forms (a stick phase's zero multiplier, Liouville's det for a
//! pure-slip orbit that never touches x' = v0, the damped linear
//! oscillator).

mod common;

use common::FIG12_START;
use sdsweep::classify::{PeriodTolerance, period};
use sdsweep::integrate::{LaneState, Schedule};
use sdsweep::model::{Mode, Params};
use sdsweep::stability::bifurcations::{
    BifurcationPoint, Kind, Mechanism, Options, Problem, locate,
};
use sdsweep::stability::{Floquet, NewtonOptions, Seed, eigenvalues, floquet};
use sdsweep::sweep::maps::Direction;
use sdsweep::sweep::{CpuEngine, LaneEngine, Precision};

const STEPS: u32 = 500;

/// The seed a settled Fig. 12 lane gives at `f`: its last sample and period.
fn seed(p: Params, start: (f64, f64), transient: u32) -> Seed {
    let sched = Schedule::new(STEPS, transient, 64);
    let r = sdsweep::integrate::run_lane(&p, &sched, LaneState::start(&p, start.0, start.1), false);
    let period = period(&r.samples, &PeriodTolerance::default());
    let last = r.samples.last().expect("samples");
    Seed {
        params: p,
        point: (last.x, last.y),
        mode: last.mode,
        period,
    }
}

fn refine(seeds: &[Seed], precision: Precision) -> Vec<Option<Floquet>> {
    let engine: &(dyn LaneEngine + Send + Sync) = &CpuEngine;
    floquet(
        engine,
        precision,
        &Schedule::new(STEPS, 0, 1),
        seeds,
        &NewtonOptions::for_precision(precision),
    )
    .expect("runs")
}

/// P^p(z) on the reference, from phase 0.
fn image(params: &Params, z: (f64, f64), p: u32) -> (f64, f64) {
    let sched = Schedule::new(STEPS, 0, p);
    let r = sdsweep::integrate::run_lane(params, &sched, LaneState::start(params, z.0, z.1), false);
    let s = r.samples.last().expect("p samples");
    (s.x, s.y)
}

/// The central-difference Jacobian of P^p at z, step h.
fn fd_jacobian(params: &Params, z: (f64, f64), p: u32, h: f64) -> [[f64; 2]; 2] {
    let col = |dx: f64, dy: f64| {
        let a = image(params, (z.0 + dx, z.1 + dy), p);
        let b = image(params, (z.0 - dx, z.1 - dy), p);
        [(a.0 - b.0) / (2.0 * h), (a.1 - b.1) / (2.0 * h)]
    };
    let (c0, c1) = (col(h, 0.0), col(0.0, h));
    [[c0[0], c1[0]], [c0[1], c1[1]]]
}

fn max_diff(a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]) -> f64 {
    (0..4)
        .map(|k| (a[k / 2][k % 2] - b[k / 2][k % 2]).abs())
        .fold(0.0, f64::max)
}

/// The seed moved off its orbit, so that Newton has work to do (along x
/// only on the stick surface, where the start rule keeps x' = v0).
fn nudged(s: Seed) -> Seed {
    let dy = if s.mode == Mode::Stick { 0.0 } else { -1e-4 };
    Seed {
        point: (s.point.0 + 1e-4, s.point.1 + dy),
        ..s
    }
}

fn one(s: Seed) -> Floquet {
    refine(&[s], Precision::F64)
        .remove(0)
        .expect("an orbit inside the domain")
}

/// The pure-slip case below the belt: v0 = 1 (faster than the mass ever
/// moves), f = 0.3.
fn below_the_belt() -> Params {
    Params {
        v0: 1.0,
        ..Params::fig12(0.3)
    }
}

#[test]
fn multipliers_equal_a_finite_difference_jacobian_on_seven_orbits() {
    use Mode::*;
    // (what the orbit is, its parameters, its period, what its sequence
    // must show)
    type Shape = fn(&[Mode]) -> bool;
    let sticks: Shape = |m| m.contains(&Stick);
    let crosses: Shape = |m| sdsweep::stability::bifurcations::crosses(m) && !m.contains(&Stick);
    let below: Shape = |m| m.iter().all(|&x| x == SlipMinus);
    let cases: [(&str, Params, u32, Shape); 7] = [
        ("stick-slip period 1", Params::fig12(0.06), 1, sticks),
        (
            "stick-slip period 1 sampled while stuck (f = 0.1, w = 0.75)",
            Params {
                w: 0.75,
                ..Params::fig12(0.1)
            },
            1,
            sticks,
        ),
        (
            "pure slip crossing x' = v0, period 1",
            Params::fig12(1.3),
            1,
            crosses,
        ),
        (
            "pure slip below the belt, period 1",
            below_the_belt(),
            1,
            below,
        ),
        (
            "pure slip crossing, period 1 (f = 0.2)",
            Params::fig12(0.2),
            1,
            crosses,
        ),
        ("pure slip period 2", Params::fig12(0.35), 2, crosses),
        ("stick-slip period 4", Params::fig12(0.372), 4, sticks),
    ];
    for (what, p, period, shape) in cases {
        let s = seed(p, FIG12_START, 300);
        assert_eq!(s.period, period, "{what}: the sampled orbit's period");
        let q = one(nudged(s));
        if what.contains("while stuck") {
            assert_eq!(q.mode, Mode::Stick, "{what}: refined on the stick surface");
        }
        assert!(q.converged && q.residual <= 1e-10, "{what}: Newton: {q:?}");
        assert!(q.passes >= 2, "{what}: the nudged seed took Newton steps");
        let cyc = sdsweep::stability::bifurcations::cyclic_sequence(&q.sequence.modes);
        assert!(shape(&cyc), "{what}: sequence {}", q.sequence);
        let mut fd = fd_jacobian(&p, q.point, q.period, 1e-6);
        if q.mode == Mode::Stick {
            // On the stick surface a change of x' sticks again at once: the
            // image moves by O(h^2) either side, so the central difference
            // of the x' column is O(h) and vanishes with h (the derivative
            // M holds, 0), where a nonzero derivative would stay.
            let finer = fd_jacobian(&p, q.point, q.period, 1e-7);
            for i in 0..2 {
                let (coarse, fine) = (fd[i][1].abs(), finer[i][1].abs());
                assert!(
                    fine <= 0.2 * coarse + 1e-9,
                    "{what}: FD x' column {coarse} -> {fine}"
                );
                assert_eq!(q.monodromy[i][1], 0.0, "{what}: M's x' column");
                fd[i][1] = 0.0;
            }
        }
        let err = max_diff(&fd, &q.monodromy);
        eprintln!(
            "{what}: |M - FD| = {err:.1e}, multipliers {:?}",
            q.multipliers
        );
        // Observed up to 2e-9 (the event location's and RK4's error terms).
        assert!(err <= 2e-8, "{what}: M {:?} against FD {fd:?}", q.monodromy);
    }
}

#[test]
fn a_stick_phase_gives_a_zero_multiplier() {
    for f in [0.06, 0.12, 0.372] {
        let s = seed(Params::fig12(f), FIG12_START, 300);
        let q = one(s);
        assert!(
            q.sequence.modes.contains(&Mode::Stick),
            "f = {f}: {}",
            q.sequence
        );
        // Observed below 2e-15: the product of the two tangents' images
        // after the stick killed both x' parts.
        assert!(
            q.multipliers[0].modulus() <= 1e-13,
            "f = {f}: {:?}",
            q.multipliers
        );
        assert!(q.det().abs() <= 1e-13, "f = {f}: det {}", q.det());
        // The finite-difference Jacobian (no tangents) agrees: rank one.
        let fd = fd_jacobian(&s.params, q.point, q.period, 1e-6);
        assert!(eigenvalues(&fd)[0].modulus() <= 1e-8, "f = {f}: FD {fd:?}");
        assert!(
            q.mult_max() > 0.05,
            "f = {f}: the other multiplier is not 0"
        );
    }
}

#[test]
fn a_pure_slip_orbit_that_never_touches_the_belt_speed_has_liouvilles_det() {
    let p = below_the_belt();
    let s = seed(p, FIG12_START, 300);
    let q = one(s);
    assert_eq!(q.sequence.modes, vec![Mode::SlipMinus], "never reaches v0");
    let t = 2.0 * std::f64::consts::PI / p.w;
    let liouville = (-p.c * f64::from(q.period) * t).exp();
    let rel = (q.det() / liouville - 1.0).abs();
    eprintln!(
        "det {} against exp(-c p T) = {liouville}: {rel:.1e}",
        q.det()
    );
    assert!(rel <= 1e-9, "det {} against {liouville}", q.det());
}

#[test]
fn the_damped_linear_oscillator_at_an_equilibrium_has_its_closed_form_multipliers() {
    // Unforced, in slip- (x' = 0 < v0): x'' = -c x' - x (1 - 1/r) + mu_k fn(x).
    // At its equilibrium x_e the linearisation is x'' + c x' + k x = 0 with
    // k = 1 - alpha^2 / r^3 + mu_k alpha x / r^3, whose period-T map has
    // multipliers exp((-c/2 +- i sqrt(k - c^2/4)) T).
    let p = Params::fig12(0.0);
    let g = |x: f64| {
        let r = x.hypot(p.alpha);
        x * (1.0 - 1.0 / r) - p.mu_k * (p.g1 - p.alpha * (1.0 - 1.0 / r))
    };
    let (mut a, mut b) = (0.5, 2.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (g(a) < 0.0) == (g(m) < 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    let xe = 0.5 * (a + b);
    let r = xe.hypot(p.alpha);
    let k = 1.0 - p.alpha.powi(2) / r.powi(3) + p.mu_k * p.alpha * xe / r.powi(3);
    let t = 2.0 * std::f64::consts::PI / p.w;
    let omega = (k - 0.25 * p.c * p.c).sqrt();
    let modulus = (-0.5 * p.c * t).exp();
    let (re, im) = (modulus * (omega * t).cos(), modulus * (omega * t).sin());
    let q = one(Seed {
        params: p,
        point: (xe + 1e-3, 0.0),
        mode: Mode::SlipMinus,
        period: 1,
    });
    assert!(q.converged, "{q:?}");
    assert!(
        (q.point.0 - xe).abs() <= 1e-10 && q.point.1.abs() <= 1e-10,
        "{:?} against {xe}",
        q.point
    );
    let m = q.multipliers[1];
    let err = (m.re - re).abs().max((m.im.abs() - im.abs()).abs());
    eprintln!(
        "multipliers {:?} against {re} +- {im} i: {err:.1e}",
        q.multipliers
    );
    assert!(err <= 1e-9, "{:?} against {re} +- {im} i", q.multipliers);
    assert_eq!(
        q.multipliers[0].im, -q.multipliers[1].im,
        "a conjugate pair"
    );
}

#[test]
fn newton_follows_the_period_one_orbit_past_its_period_doubling() {
    // Stable at f = 0.34, the period-1 orbit is followed to f = 0.345,
    // past its period doubling (near 0.3423), where no start settles on it.
    let s = seed(Params::fig12(0.34), FIG12_START, 300);
    assert_eq!(s.period, 1);
    let p = Params::fig12(0.345);
    let q = one(Seed { params: p, ..s });
    assert!(q.converged && q.residual <= 1e-10, "{q:?}");
    assert!(
        q.multipliers[1].im == 0.0 && q.multipliers[1].re < -1.0,
        "{:?}",
        q.multipliers
    );
    let fd = fd_jacobian(&p, q.point, 1, 1e-6);
    assert!(
        max_diff(&fd, &q.monodromy) <= 2e-8,
        "{fd:?} against {:?}",
        q.monodromy
    );
    // Unstable indeed: a run from 1e-9 off the refined point leaves it
    // (every 2 periods the deviation grows by m^2 along the multiplier's
    // direction), where at f = 0.34 it shrinks.
    let growth = |p: &Params, z: (f64, f64)| {
        let sched = Schedule::new(STEPS, 0, 400);
        let r =
            sdsweep::integrate::run_lane(p, &sched, LaneState::start(p, z.0 + 1e-9, z.1), false);
        let last = r.samples.last().expect("samples");
        (last.x - z.0).abs().max((last.y - z.1).abs()) / 1e-9
    };
    let m400 = q.mult_max().powi(400);
    let g = growth(&p, q.point);
    eprintln!("growth over 400 periods {g:.1} (|m|^400 = {m400:.1})");
    assert!(
        g > 10.0 && g < 2.0 * m400,
        "growth {g} against |m|^400 = {m400}"
    );
    let stable = one(s);
    assert!(growth(&Params::fig12(0.34), stable.point) < 1e-3);
}

/// One located point on stderr (a failure shows them all).
fn show(p: &BifurcationPoint) {
    eprintln!(
        "{:.9} {} {} {}->{} {:?} {:?}",
        p.value,
        p.kind.name(),
        p.mechanism.name(),
        p.period_before,
        p.period_after,
        p.mult_before,
        p.mult_after
    );
}

fn paper_problem(a: f64, b: f64, n: usize, steps: u32) -> Problem {
    Problem {
        base: Params::fig12(0.0),
        start: FIG12_START,
        param: sdsweep::model::Param::F,
        values: common::grid(a, b, n, true),
        schedule: Schedule::new(steps, 300, 64),
    }
}

fn find(points: &[BifurcationPoint], kind: Kind, near: f64, within: f64) -> &BifurcationPoint {
    points
        .iter()
        .find(|p| p.kind == kind && (p.value - near).abs() <= within)
        .unwrap_or_else(|| panic!("no {kind:?} within {within} of {near}: {points:#?}"))
}

fn engine() -> &'static (dyn LaneEngine + Send + Sync) {
    &CpuEngine
}

/// Settled from the paper's start at f: the lane's summary.
fn settled(f: f64) -> sdsweep::classify::LaneSummary {
    let p = Params::fig12(f);
    let sched = Schedule::new(STEPS, 300, 64);
    let r = sdsweep::integrate::run_lane(
        &p,
        &sched,
        LaneState::start(&p, FIG12_START.0, FIG12_START.1),
        false,
    );
    sdsweep::sweep::host_summary(&r, 64, &PeriodTolerance::default())
}

#[test]
fn bifurcations_along_the_branch_from_the_paper_start() {
    let problem = paper_problem(0.05, 0.40, 351, STEPS);
    let opts = Options::for_precision(Precision::F64);
    let found = locate(engine(), Precision::F64, &problem, &opts).expect("runs");
    for p in &found.points {
        show(p);
        assert!(p.bracket <= 1e-7 * p.value.abs() * 1.0001, "{p:?}");
    }
    // The crossing onset near f = 0.12: where the attractor from the start
    // starts crossing x' = v0, f_c = 0.120040 as the onset search found it.
    let c = find(&found.points, Kind::CrossingOnset, 0.12004, 1e-6);
    assert_eq!(c.mechanism, Mechanism::BasinSwitch);
    assert!(
        settled(c.value - 1e-7).above_fraction == 0.0,
        "below: never above the belt"
    );
    assert!(
        settled(c.value + 1e-7).above_fraction > 0.0,
        "above: crosses"
    );
    // Both orbits persist across it (so it is a basin switch): the
    // non-crossing orbit followed by Newton still exists just above.
    let below = seed(Params::fig12(c.value - 1e-6), FIG12_START, 300);
    let q = one(Seed {
        params: Params::fig12(c.value + 1e-5),
        ..below
    });
    assert!(
        q.converged
            && !sdsweep::stability::bifurcations::crosses(
                &sdsweep::stability::bifurcations::cyclic_sequence(&q.sequence.modes)
            )
    );

    // The stick segment of the period-1 orbit vanishes (a sliding
    // bifurcation of the branch): its stick time goes to zero there.
    let e = find(&found.points, Kind::StickEnd, 0.1595, 1e-3);
    assert_eq!(
        (e.mechanism, e.period_before, e.period_after),
        (Mechanism::Branch, 1, 1)
    );
    let stick_time = |f: f64| {
        let s = seed(Params::fig12(f), FIG12_START, 300);
        let q = one(s);
        let p = Params::fig12(f);
        let r = sdsweep::integrate::run_lane(
            &p,
            &Schedule::new(STEPS, 0, 1),
            LaneState::start(&p, q.point.0, q.point.1),
            false,
        );
        r.stats.stick_time
    };
    let (before, after) = (stick_time(e.value - 1e-6), stick_time(e.value + 1e-6));
    assert!(
        before > 0.0 && before < 1e-3,
        "a short stick segment just before: {before}"
    );
    assert_eq!(after, 0.0, "none just after");

    // The first period doubling: the period-1 orbit's multiplier through -1,
    // seen on both sides, here and in the finite-difference Jacobian.
    let d = found
        .points
        .iter()
        .find(|p| p.kind == Kind::PeriodDoubling)
        .expect("a period doubling");
    assert_eq!((d.period_before, d.period_after), (1, 2));
    assert!((d.value - 0.3423).abs() < 1e-3, "{d:?}");
    let (mb, ma) = (d.mult_before.expect("before"), d.mult_after.expect("after"));
    assert!(
        mb > -1.0 && mb < -0.999 && ma < -1.0 && ma > -1.001,
        "{mb} {ma}"
    );
    let s = seed(Params::fig12(0.34), FIG12_START, 300);
    for (f, side) in [(d.value - 1e-5, 1.0), (d.value + 1e-5, -1.0)] {
        let q = one(Seed {
            params: Params::fig12(f),
            ..s
        });
        let fd = fd_jacobian(&Params::fig12(f), q.point, 1, 1e-6);
        let m = eigenvalues(&fd)[1];
        assert!(
            m.im == 0.0 && side * (m.re + 1.0) > 0.0,
            "f = {f}: FD multiplier {m:?}"
        );
    }
}

#[test]
fn the_period_four_window_walked_up_shows_where_its_branches_end() {
    let problem = paper_problem(0.36, 0.38, 201, STEPS);
    let mut opts = Options::for_precision(Precision::F64);
    opts.continuation = Some(Direction::Up);
    opts.runs = 20;
    let found = locate(engine(), Precision::F64, &problem, &opts).expect("runs");
    for p in &found.points {
        show(p);
    }
    // The period-2 orbit ends in a fold (the walk goes on to period 4),
    // and the period-8 orbit the walks reach ends in folds at both of its
    // stretches, each with its multiplier near +1.
    for (near, period) in [(0.36383, 2), (0.36580, 8), (0.37335, 8)] {
        let p = find(&found.points, Kind::SaddleNode, near, 2e-5);
        assert_eq!(p.period_before, period, "{p:?}");
        let m = p.mult_before.expect("the branch exists below");
        assert!(m > 0.97 && m < 1.0, "{p:?}");
        assert_eq!(p.mult_after, None, "no orbit of the period above");
    }
}

#[test]
fn located_points_do_not_move_with_the_steps_per_period() {
    let opts = Options::for_precision(Precision::F64);
    let at = |steps| {
        locate(
            engine(),
            Precision::F64,
            &paper_problem(0.10, 0.35, 251, steps),
            &opts,
        )
        .expect("runs")
        .points
    };
    let (a, b) = (at(500), at(1000));
    let kinds = |v: &[BifurcationPoint]| v.iter().map(|p| p.kind).collect::<Vec<_>>();
    assert_eq!(kinds(&a), kinds(&b), "{a:#?} {b:#?}");
    for (p, q) in a.iter().zip(&b) {
        eprintln!(
            "{} {:.10} {:.10} {:.1e}",
            p.kind.name(),
            p.value,
            q.value,
            (p.value - q.value).abs()
        );
        assert!((p.value - q.value).abs() <= 1e-6, "{p:?} {q:?}");
    }
}
