//! Fig. 12-20 and the crossing onset: the bifurcation sweep, settled forced orbits, the onset bisection.

use super::*;

/// Runs of consecutive lanes with the same period, at least `min` long.
pub(super) fn period_runs(
    values: &[f64],
    periods: &[u32],
    min: usize,
) -> Vec<(f64, f64, u32, usize)> {
    let mut out = Vec::new();
    let mut a = 0;
    for i in 1..=periods.len() {
        if i == periods.len() || periods[i] != periods[a] {
            if i - a >= min {
                out.push((values[a], values[i - 1], periods[a], i - a));
            }
            a = i;
        }
    }
    out
}

pub(super) fn period_name(p: u32) -> String {
    if p == 0 {
        "none up to 64 (chaotic or long)".into()
    } else {
        format!("P{p}")
    }
}

pub(super) fn fig12(fx: &mut Figures, sel: &Selected) -> Result<(), PaperError> {
    fx.progress(&format!(
        "fig12: bifurcation diagram, {FIG12_LANES} lanes x ({FIG12_TRANSIENT} + {FIG12_SAMPLES}) periods at {FIG12_STEPS} steps"
    ));
    let values = linspace(FIG12_RANGE.0, FIG12_RANGE.1, FIG12_LANES);
    let sched = Schedule::new(FIG12_STEPS, FIG12_TRANSIENT, FIG12_SAMPLES);
    let spec = SweepSpec::one_param(Params::fig12(0.0), START, Param::F, values.clone(), sched);
    spec.validate().map_err(PaperError::runtime)?;
    let tol = sweep_tolerance(sel);
    let mut csv = Csv::new("f,lane,k,x,y,mode");
    let mut points = Vec::with_capacity(FIG12_LANES * FIG12_SAMPLES as usize);
    let mut periods = vec![0u32; FIG12_LANES];
    let mut bad = 0usize;
    let t0 = Instant::now();
    for_each_lane(
        &*sel.engine,
        &spec,
        sel.precision,
        350,
        |_| {},
        |lane, r: &LaneResult| {
            let f = values[lane];
            periods[lane] = r.summary(FIG12_SAMPLES, &tol).period;
            if r.status() != Status::Ok {
                bad += 1;
                return Ok::<(), PaperError>(());
            }
            for q in &r.samples {
                csv.sample(f, lane, q);
                points.push(bif_point(f, q));
            }
            Ok(())
        },
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let title = "Fig. 12: x(kT) vs f, alpha 0.4, v0 0.2, g1 2, w 1.08, c 0.048, start (0.12, 0.01)";
    let csv_name = fx.csv("fig12", &csv)?;
    let png_name = fx.png("fig12", |path, o| {
        plot::bifurcation(path, o, title, "f", &points, Some(FIG12_RANGE))
    })?;
    let mut found = format!(
        "{FIG12_LANES} lanes, {FIG12_TRANSIENT} transient + {FIG12_SAMPLES} sampled periods at {FIG12_STEPS} steps per period, \
         {:.2} s on {} ({:.2e} lane-steps/s); {bad} lane(s) not ok. Windows of one period at least 5 lanes (0.005 in f) wide:\n\n\
         | f from | f to | period | lanes |\n|---|---|---|---|\n",
        secs,
        fx.engine,
        spec.lane_steps() as f64 / secs.max(1e-9)
    );
    for (a, b, p, n) in period_runs(&values, &periods, 5) {
        let _ = writeln!(found, "| {a:.4} | {b:.4} | {} | {n} |", period_name(p));
    }
    fx.entry(
        "Fig. 12",
        "bifurcation diagram x vs f",
        vec![png_name, csv_name],
        "alpha 0.4, v0 0.2, g1 2, w 1.08, c 0.048, mu_s 0.1, mu_k 0.05, f in [0, 1.4], start (0.12, 0.01)",
        "Periodic windows of period one, two, four and so on, and a path to chaos by period doubling.",
        found,
    );
    Ok(())
}

// ---------------------------------------------------------------- Fig. 13-20

/// A settled orbit of the Fig. 12 case from the paper's start.
pub(super) struct Settled {
    pub(super) summary: LaneSummary,
    pub(super) lyapunov: Option<f64>,
    pub(super) result: LaneResult,
}

/// The orbit of the Fig. 12 case at `f` from the paper's start, settled
/// for [`SETTLE`] periods at `steps` steps per period.
pub(super) fn settle(f: f64, steps: u32) -> Settled {
    let p = Params::fig12(f);
    settle_from(&p, LaneState::start(&p, START.0, START.1), steps, SETTLE)
}

/// The orbit of `p` from `from` after `transient` periods at `steps` steps
/// per period: [`PERIOD_SAMPLES`] sampled periods, with the Lyapunov exponent.
pub(super) fn settle_from(p: &Params, from: LaneState, steps: u32, transient: u32) -> Settled {
    let sched = Schedule::new(steps, transient, PERIOD_SAMPLES);
    let r = Stepper::new(p, &sched).run(
        from,
        LaneOptions {
            trajectory: false,
            lyapunov: true,
            sequence: false,
        },
    );
    Settled {
        summary: r.summary(PERIOD_SAMPLES, &PeriodTolerance::default()),
        lyapunov: r.lyapunov,
        result: r,
    }
}

/// `periods` periods of dense trajectory from `from`.
pub(super) fn dense(p: &Params, from: LaneState, periods: u32) -> Vec<TrajectoryPoint> {
    let sched = Schedule::new(ORBIT_STEPS, 0, periods);
    Stepper::new(p, &sched)
        .run(
            from,
            LaneOptions {
                trajectory: true,
                lyapunov: false,
                sequence: false,
            },
        )
        .trajectory
        .unwrap_or_default()
}

/// A trajectory as a phase-portrait curve, stick points flagged. Points
/// closer than `eps` (in x and in x') to the last one drawn are left out of
/// the drawing, not of the CSV: retracing a loop many times in sub-pixel
/// segments renders as a frayed line. Mode changes are kept.
pub(super) fn portrait_curve(tr: &[TrajectoryPoint], eps: (f64, f64)) -> Curve {
    let mut kept: Vec<&TrajectoryPoint> = Vec::with_capacity(tr.len());
    for (i, q) in tr.iter().enumerate() {
        let keep = kept.last().is_none_or(|last| {
            i + 1 == tr.len()
                || last.mode != q.mode
                || (q.x - last.x).abs() > eps.0
                || (q.y - last.y).abs() > eps.1
        });
        if keep {
            kept.push(q);
        }
    }
    Curve::new(kept.iter().map(|q| (q.x, q.y)).collect())
        .with_stuck(kept.iter().map(|q| q.mode == Mode::Stick).collect())
}

/// The number of points up to the first return near the start, after the
/// trajectory has gone round (all of them if it never returns).
pub(super) fn first_return(tr: &[TrajectoryPoint]) -> usize {
    let Some(start) = tr.first() else { return 0 };
    let d = |q: &TrajectoryPoint| (q.x - start.x).hypot(q.y - start.y);
    let far = tr.iter().map(d).fold(0.0, f64::max);
    let Some(away) = tr.iter().position(|q| d(q) > 0.5 * far) else {
        return tr.len();
    };
    tr[away..]
        .iter()
        .position(|q| d(q) < 0.01 * far)
        .map_or(tr.len(), |i| (away + i + 2).min(tr.len()))
}

/// `eps` for [`portrait_curve`]: 1/1000 of the trajectory's extent.
pub(super) fn pixel_eps(tr: &[TrajectoryPoint]) -> (f64, f64) {
    let span = |f: fn(&TrajectoryPoint) -> f64| {
        let (lo, hi) = tr
            .iter()
            .map(f)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        (hi - lo).max(1e-9) / 1000.0
    };
    (span(|q| q.x), span(|q| q.y))
}

pub(super) fn trajectory_csv(tr: &[TrajectoryPoint], t0: f64) -> Csv {
    let mut csv = Csv::new("t,x,y,mode");
    for q in tr {
        csv.num(q.t - t0)
            .num(q.x)
            .num(q.y)
            .text(q.mode.name())
            .end();
    }
    csv
}

/// What [`orbit_figures`] draws of a settled orbit, and under which names.
pub(super) struct OrbitView<'a> {
    /// Stem of the phase portrait (a).
    pub(super) stem_a: &'a str,
    /// Stem of the state-space view (b, or c for chaos).
    pub(super) stem_b: &'a str,
    /// The figure's name in the titles ("Fig. 13").
    pub(super) id: &'a str,
    /// Periods of dense trajectory drawn in the phase portrait.
    pub(super) shown: u32,
    /// Periods of it drawn in the state-space view.
    pub(super) space_periods: u32,
}

/// Phase portrait (a) and state-space view (b or c) of a settled orbit;
/// returns the files.
pub(super) fn orbit_figures(
    fx: &Figures,
    view: &OrbitView,
    p: &Params,
    s: &Settled,
) -> Result<Vec<String>, PaperError> {
    let tr = dense(p, s.result.final_state, view.shown);
    let t0 = tr.first().map_or(0.0, |q| q.t);
    let curve = portrait_curve(&tr, pixel_eps(&tr))
        .with_colour(Rgb::BLUE)
        .with_label(format!("settled orbit, {} period(s)", view.shown));
    let marks = cycle_marks(s);
    let title_a = format!(
        "{}: f = {}, period {}, stick {:.3}",
        view.id,
        p.f,
        period_name(s.summary.period),
        s.summary.stick_fraction
    );
    let mut files = vec![fx.csv(view.stem_a, &trajectory_csv(&tr, t0))?];
    files.push(fx.png(view.stem_a, |path, o| {
        plot::phase_portrait(path, o, &title_a, &[curve], &marks, Some(p.v0))
    })?);
    files.extend(space_figure(fx, view, p, &tr, t0)?);
    Ok(files)
}

/// Red dots at the Poincaré samples of the orbit's last cycle (none for chaos).
fn cycle_marks(s: &Settled) -> Vec<Mark> {
    if s.summary.period == 0 {
        return Vec::new();
    }
    s.result.samples[s.result.samples.len() - s.summary.period as usize..]
        .iter()
        .map(|q| Mark {
            x: q.x,
            y: q.y,
            label: None,
            colour: Rgb::RED,
            legend: Some("x(kT): the cycle's Poincaré points".into()),
        })
        .collect()
}

/// The state-space view: the first `view.space_periods` periods of the dense
/// trajectory `tr` (time from `t0`) in (x, x', t); returns the files.
fn space_figure(
    fx: &Figures,
    view: &OrbitView,
    p: &Params,
    tr: &[TrajectoryPoint],
    t0: f64,
) -> Result<Vec<String>, PaperError> {
    let space_periods = view.space_periods;
    let cut = tr
        .iter()
        .position(|q| q.t - t0 > f64::from(space_periods) * std::f64::consts::TAU / p.w)
        .unwrap_or(tr.len());
    let part = &tr[..cut];
    let pts: Vec<StatePoint> = part
        .iter()
        .map(|q| StatePoint {
            t: q.t - t0,
            x: q.x,
            y: q.y,
            stuck: q.mode == Mode::Stick,
        })
        .collect();
    let title_b = format!(
        "{} (x, x', t): f = {}, {space_periods} period(s)",
        view.id, p.f
    );
    let files = vec![
        fx.csv(view.stem_b, &trajectory_csv(part, t0))?,
        fx.png(view.stem_b, |path, o| {
            plot::state_space(path, o, &title_b, &pts, Some(p.v0))
        })?,
    ];
    Ok(files)
}

/// One settled orbit of Fig. 13-20 and what the paper says of it.
struct OrbitCase {
    /// The figure's number.
    n: u32,
    /// The forcing amplitude.
    f: f64,
    /// What the paper claims of the orbit: period (0 for chaos), stick,
    /// crossing x' = v0.
    claim: OrbitClaim,
    /// What the paper's panel (a) shows.
    paper: &'static str,
}

/// Fig. 13-20: the Fig. 12 case at eight forcing amplitudes.
const ORBIT_CASES: [OrbitCase; 8] = [
    OrbitCase {
        n: 13,
        f: 0.06,
        claim: OrbitClaim {
            period: 1,
            sticks: true,
            crosses: Some(false),
        },
        paper: "a stick-slip period-1 motion whose slip part stays below the stick line (x' < v0)",
    },
    OrbitCase {
        n: 14,
        f: 0.12,
        claim: OrbitClaim {
            period: 1,
            sticks: true,
            crosses: Some(true),
        },
        paper: "a stick-slip period-1 motion whose slip part crosses the switching surface (a stick phase, a slip phase above x' = v0 and one below)",
    },
    OrbitCase {
        n: 15,
        f: 0.35,
        claim: OrbitClaim {
            period: 2,
            sticks: false,
            crosses: None,
        },
        paper: "a pure-slip period-2 motion",
    },
    OrbitCase {
        n: 16,
        f: 0.372,
        claim: OrbitClaim {
            period: 4,
            sticks: true,
            crosses: None,
        },
        paper: "a stick-slip period-4 motion",
    },
    OrbitCase {
        n: 17,
        f: 0.3734,
        claim: OrbitClaim {
            period: 8,
            sticks: true,
            crosses: None,
        },
        paper: "a stick-slip period-8 motion (period doubling from Fig. 16)",
    },
    OrbitCase {
        n: 18,
        f: 0.42,
        claim: OrbitClaim {
            period: 0,
            sticks: true,
            crosses: None,
        },
        paper: "stick-slip chaos; (b) the chaotic attractor, (c) part of the orbit in (x, x', t)",
    },
    OrbitCase {
        n: 19,
        f: 0.7,
        claim: OrbitClaim {
            period: 0,
            sticks: true,
            crosses: None,
        },
        paper: "stick-slip chaos with less stick; (b) the chaotic attractor, (c) the orbit in (x, x', t), the sliding region a curved ribbon",
    },
    OrbitCase {
        n: 20,
        f: 1.3,
        claim: OrbitClaim {
            period: 1,
            sticks: false,
            crosses: None,
        },
        paper: "a pure-slip period-1 motion of large amplitude, no stick",
    },
];

pub(super) fn fig13_20(fx: &mut Figures) -> Result<(), PaperError> {
    let mut summary_table = String::from(
        "| Fig. | f | paper | period | stick fraction | above fraction | stick episodes / period | Lyapunov | against the paper |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for case in &ORBIT_CASES {
        let s = orbit_case(fx, case)?;
        write_orbit_row(&mut summary_table, case, &s);
    }
    fx.entry(
        "Fig. 13-20",
        "the orbits side by side",
        Vec::new(),
        "Fig. 12 case, start (0.12, 0.01), 500 transient periods, 128 sampled, 500 steps per period, f64 reference",
        "f = 0.06 stick-slip P1 below the belt; 0.12 stick-slip P1 crossing x' = v0; 0.35 pure-slip P2; 0.372 stick-slip P4; \
         0.3734 stick-slip P8; 0.42 and 0.7 stick-slip chaos; 1.3 pure-slip P1.",
        summary_table,
    );
    Ok(())
}

/// Fig. n: settles the orbit, draws it, adds its entry; returns the orbit.
fn orbit_case(fx: &mut Figures, case: &OrbitCase) -> Result<Settled, PaperError> {
    let (n, f) = (case.n, case.f);
    fx.progress(&format!("fig{n}: settled orbit at f = {f}"));
    let p = Params::fig12(f);
    let s = settle(f, ORBIT_STEPS);
    let chaotic = s.summary.period == 0;
    let (shown, space) = if chaotic {
        (30, 8)
    } else {
        (s.summary.period.max(2), s.summary.period.max(2))
    };
    let id = format!("Fig. {n}");
    let stem_a = format!("fig{n}a");
    let stem_b = format!("fig{n}{}", if chaotic { 'c' } else { 'b' });
    let view = OrbitView {
        stem_a: &stem_a,
        stem_b: &stem_b,
        id: &id,
        shown,
        space_periods: space,
    };
    let mut files = orbit_figures(fx, &view, &p, &s)?;
    if chaotic {
        files.extend(poincare_section(fx, case, &p, &s)?);
    }
    let params = format!(
        "Fig. 12 case at f = {f}, start (0.12, 0.01); shown: {shown} period(s) after the {SETTLE}-period transient; red dots: the Poincaré samples of one cycle"
    );
    fx.entry(
        &id,
        &format!("settled orbit at f = {f}"),
        files,
        &params,
        &format!("Fig. {n}a shows {}.", case.paper),
        orbit_found(case, &s),
    );
    Ok(s)
}

/// Fig. nb of a chaotic orbit: the attractor as a Poincaré section of 4000
/// periods from the settled state; returns the files.
fn poincare_section(
    fx: &Figures,
    case: &OrbitCase,
    p: &Params,
    s: &Settled,
) -> Result<Vec<String>, PaperError> {
    let sched = Schedule::new(ORBIT_STEPS, 0, 4000);
    let r = Stepper::new(p, &sched).run(s.result.final_state, LaneOptions::default());
    let mut csv = Csv::new("k,x,y,mode");
    let mut slip = Vec::new();
    let mut stuck = Vec::new();
    for q in &r.samples {
        csv.int(q.k).num(q.x).num(q.y).text(q.mode.name()).end();
        let to = if q.mode == Mode::Stick {
            &mut stuck
        } else {
            &mut slip
        };
        to.push((q.x, q.y));
        to.push((f64::NAN, f64::NAN));
    }
    let mut curves = vec![
        Curve::new(slip)
            .with_colour(Rgb::BLACK)
            .with_label("x(kT), x'(kT)"),
    ];
    if !stuck.is_empty() {
        curves.push(
            Curve::new(stuck)
                .with_colour(Rgb::STICK_GREEN)
                .with_label("stuck at kT"),
        );
    }
    let (n, f) = (case.n, case.f);
    let stem = format!("fig{n}b");
    let title = format!(
        "Fig. {n}b: Poincaré section (chaotic attractor), f = {f}, {} samples",
        r.samples.len()
    );
    Ok(vec![
        fx.csv(&stem, &csv)?,
        fx.png(&stem, |path, o| {
            plot::phase_portrait(path, o, &title, &curves, &[], Some(p.v0))
        })?,
    ])
}

/// Our numbers of a settled orbit, as the verdict reads them.
fn measured(s: &Settled) -> OrbitMeasured {
    OrbitMeasured {
        period: s.summary.period,
        stick_fraction: s.summary.stick_fraction,
        above_fraction: s.summary.above_fraction,
        lyapunov: s.lyapunov,
    }
}

/// What the index says we found for one orbit of Fig. 13-20: the numbers,
/// and the verdict they give against the paper's claim.
fn orbit_found(case: &OrbitCase, s: &Settled) -> String {
    let verdict = orbit_verdict(&case.claim, &measured(s));
    let stick_word = if s.summary.stick_fraction > 0.0 {
        "stick-slip"
    } else {
        "pure slip"
    };
    format!(
        "{stick_word}, period {} (classify::period on {PERIOD_SAMPLES} samples after {SETTLE} periods, {ORBIT_STEPS} steps per period), \
         stick fraction {:.5}, above-belt fraction {:.5}, {:.3} stick episodes per period, largest Lyapunov exponent {}; {verdict}{}.",
        period_name(s.summary.period),
        s.summary.stick_fraction,
        s.summary.above_fraction,
        s.summary.stick_episodes,
        lyapunov_text(s.lyapunov),
        if verdict.agrees() {
            ""
        } else {
            " (see the borderline sections below)"
        }
    )
}

/// One row of the Fig. 13-20 table.
fn write_orbit_row(table: &mut String, case: &OrbitCase, s: &Settled) {
    let paper = if case.claim.period == 0 {
        "chaos".into()
    } else {
        format!("P{}", case.claim.period)
    };
    let _ = writeln!(
        table,
        "| {} | {} | {paper} | {} | {:.5} | {:.5} | {:.3} | {} | {} |",
        case.n,
        case.f,
        period_name(s.summary.period),
        s.summary.stick_fraction,
        s.summary.above_fraction,
        s.summary.stick_episodes,
        lyapunov_text(s.lyapunov),
        orbit_verdict(&case.claim, &measured(s)).cell()
    );
}

// ---------------------------------------------------------------- f = 0.12

/// The smallest f in [lo, hi] at which the settled orbit spends time above
/// the belt: a scan in steps of `step`, then bisection to `tol`.
pub(super) fn onset(
    lo: f64,
    hi: f64,
    step: f64,
    tol: f64,
    steps: u32,
) -> Option<(f64, f64, usize)> {
    let above = |f: f64| settle(f, steps).summary.above_fraction > 0.0;
    let n = ((hi - lo) / step).round() as usize;
    let mut evals = 1;
    if above(lo) {
        return None;
    }
    let mut a = lo;
    for k in 1..=n {
        let b = lo + step * k as f64;
        evals += 1;
        if above(b) {
            let mut b = b;
            while b - a > tol {
                let m = 0.5 * (a + b);
                evals += 1;
                if above(m) {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some((a, b, evals));
        }
        a = b;
    }
    None
}

pub(super) fn crossing_onset(fx: &mut Figures) -> Result<(), PaperError> {
    fx.progress("f = 0.12: locating the onset of crossing x' = v0 (bisection on the reference)");
    let coarse = onset(0.10, 0.14, 0.001, 1e-6, ORBIT_STEPS);
    let Some((a, b, evals)) = coarse else {
        fx.entry(
            "Fig. 14 onset",
            "where the P1 orbit starts to cross x' = v0",
            Vec::new(),
            "Fig. 12 case, f in [0.10, 0.14]",
            "At f = 0.12 the slip part of the period-1 orbit crosses x' = v0.",
            "No onset of crossing found in [0.10, 0.14].".into(),
        );
        return Ok(());
    };
    let fine = onset(a - 2e-4, b + 2e-4, 1e-4, 1e-6, 2 * ORBIT_STEPS);
    let f_c = 0.5 * (a + b);
    let below = settle(a, ORBIT_STEPS);
    let above = settle(b, ORBIT_STEPS);
    let at_paper = settle(0.12, ORBIT_STEPS);
    // A figure just past the onset, so the crossing shows.
    let f_show = ((f_c + 0.005) * 1e4).round() / 1e4;
    let p = Params::fig12(f_show);
    let s = settle(f_show, ORBIT_STEPS);
    let view = OrbitView {
        stem_a: "fig14_crossing_a",
        stem_b: "fig14_crossing_b",
        id: "Fig. 14 past the onset",
        shown: s.summary.period.max(2),
        space_periods: s.summary.period.max(2),
    };
    let files = orbit_figures(fx, &view, &p, &s)?;
    let mut found = format!(
        "Bracketed by a scan of f up from 0.10 (step 0.001, to the first value whose orbit crosses) and bisection \
         on the f64 reference ({evals} settled runs in all, \
         {ORBIT_STEPS} steps per period, {SETTLE} + {PERIOD_SAMPLES} periods each): **f_c = {f_c:.7}** \
         (above_fraction = 0 at f = {a:.7}: period {}, stick {:.5}; above_fraction = {:.3e} at f = {b:.7}: period {}, stick {:.5}).",
        below.summary.period,
        below.summary.stick_fraction,
        above.summary.above_fraction,
        above.summary.period,
        above.summary.stick_fraction
    );
    if let Some((a2, b2, _)) = fine {
        let moved = (0.5 * (a2 + b2) - f_c).abs();
        // Ten bisection tolerances: what halving the step may move a
        // located onset by without the onset being the step's doing.
        let _ = write!(
            found,
            " With {} steps per period: f_c = {:.7} (difference {moved:.1e}), {}.",
            2 * ORBIT_STEPS,
            0.5 * (a2 + b2),
            if moved < 1e-5 {
                "so the onset is not a discretisation artefact"
            } else {
                "so the step moves the onset: part of it is discretisation"
            }
        );
    }
    if above.summary.stick_fraction < below.summary.stick_fraction - 0.01 {
        let _ = write!(
            found,
            " The change is abrupt, not a slow growth: across f_c the stick fraction drops from {:.4} to {:.4} and the above-belt \
             fraction jumps from 0 to {:.4}, {}.",
            below.summary.stick_fraction,
            above.summary.stick_fraction,
            above.summary.above_fraction,
            if below.summary.period == above.summary.period {
                format!("the orbit staying {}", period_name(below.summary.period))
            } else {
                format!(
                    "the period changing from {} to {}",
                    period_name(below.summary.period),
                    period_name(above.summary.period)
                )
            }
        );
    }
    let _ = write!(
        found,
        "\n\nAt the paper's f = 0.12: period {}, stick fraction {:.5}, above fraction {:.5}: f = 0.12 lies **{}** the onset \
         (f_c - 0.12 = {:.2e}), so from the paper's start our orbit at 0.12 {} cross x' = v0. `fig14_crossing_a/b` show the orbit at \
         f = {f_show} just past the onset: period {}, above fraction {:.5}, stick fraction {:.5}.",
        at_paper.summary.period,
        at_paper.summary.stick_fraction,
        at_paper.summary.above_fraction,
        if 0.12 < f_c { "below" } else { "above" },
        f_c - 0.12,
        if at_paper.summary.above_fraction > 0.0 {
            "does"
        } else {
            "does not"
        },
        s.summary.period,
        s.summary.above_fraction,
        s.summary.stick_fraction
    );
    let fig14 = ORBIT_CASES.iter().find(|c| c.n == 14).map(|c| c.claim);
    if let Some(claim) = fig14 {
        let _ = write!(
            found,
            " At f = 0.12 our orbit {}.",
            orbit_verdict(&claim, &measured(&at_paper))
        );
    }
    fx.entry(
        "Fig. 14 onset",
        "where the P1 orbit starts to cross x' = v0",
        files,
        "Fig. 12 case, start (0.12, 0.01), f in [0.10, 0.14]",
        "At f = 0.12 the stick-slip period-1 orbit crosses the switching surface: a stick phase, a slip phase above x' = v0 and one below.",
        found,
    );
    Ok(())
}
