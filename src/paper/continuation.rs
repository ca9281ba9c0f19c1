//! The continuation near f = 0.3734: values walked up and down from the previous final state.

use super::*;

/// Periods each walk's final state is settled again for on the f64 reference.
const RESETTLE: u32 = 2000;

/// One value of a continuation walk or plain scan.
#[derive(Clone, Copy)]
pub(super) struct Walked {
    pub(super) summary: LaneSummary,
    pub(super) last: LaneState,
}

/// A walk as drawn: up in blue rings, down in orange dots (a dot inside a
/// ring where the walks agree, apart where they differ: the hysteresis).
fn walk_series(w: &Walk) -> plot::BifSeries<'_> {
    let (colour, marker, way) = match w.direction {
        Direction::Up => (Rgb(31, 119, 180), plot::SeriesMarker::Ring, "f increasing"),
        Direction::Down => (Rgb(230, 100, 0), plot::SeriesMarker::Dot, "f decreasing"),
    };
    plot::BifSeries {
        label: format!("walked {} ({way})", w.direction.name()),
        colour,
        marker,
        points: &w.points,
    }
}

/// One continuation direction: its values' results, samples and CSV.
pub(super) struct Walk {
    pub(super) direction: Direction,
    pub(super) out: Vec<Option<Walked>>,
    pub(super) points: Vec<BifPoint>,
    pub(super) csv: Csv,
}

/// Both walks and the plain scan over the same values of f.
struct Runs {
    values: Vec<f64>,
    up: Walk,
    down: Walk,
    /// Every value from the paper's start.
    scan: Vec<Option<LaneSummary>>,
    /// The samples of both walks, `direction,f,lane,k,x,y,mode`.
    all: Csv,
}

/// What the long re-settling of the walks' final states found and drew.
struct Resettled {
    files: Vec<String>,
    text: String,
    /// The periods the walks settle on at the paper's f, with the walk.
    at_paper: Vec<String>,
}

pub(super) fn ranges_of(values: &[f64], hit: impl Fn(usize) -> bool) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < values.len() {
        if !hit(i) {
            i += 1;
            continue;
        }
        let a = i;
        while i < values.len() && hit(i) {
            i += 1;
        }
        out.push(if i - 1 == a {
            format!("{:.4}", values[a])
        } else {
            format!("[{:.4}, {:.4}]", values[a], values[i - 1])
        });
    }
    if out.is_empty() {
        "nowhere".into()
    } else {
        out.join(", ")
    }
}

pub(super) fn continuation(fx: &mut Figures, sel: &Selected) -> Result<(), PaperError> {
    fx.progress(&format!(
        "fig17_continuation: {CONT_VALUES} values of f in [0.36, 0.38], {CONT_RUNS} runs, up and down, and a plain scan"
    ));
    let runs = Runs::compute(sel)?;
    let mut files = runs.write_files(fx)?;
    let mut found = runs.walk_report(&fx.engine);
    let resettled = runs.resettle(fx)?;
    files.extend(resettled.files);
    found.push_str(&resettled.text);
    found.push_str(&runs.in_short(&resettled.at_paper));
    fx.entry(
        "Fig. 17 continuation",
        "the period-8 branch near f = 0.3734",
        files,
        "Fig. 12 case, f in [0.36, 0.38], continuation up and down",
        "A stick-slip period-8 orbit at f = 0.3734, reached by period doubling from the period-4 orbit of f = 0.372.",
        found,
    );
    Ok(())
}

/// The schedule at each value of the continuation and the plain scan.
fn cont_schedule() -> Schedule {
    Schedule::new(CONT_STEPS, CONT_TRANSIENT, PERIOD_SAMPLES)
}

/// Walks `values` in `direction` on the engine, each value from the previous
/// value's final state; adds the samples to `all`, prefixed by the direction.
fn run_walk(
    sel: &Selected,
    values: &[f64],
    direction: Direction,
    all: &mut Csv,
) -> Result<Walk, PaperError> {
    let c = Continuation {
        base: Params::fig12(0.0),
        start: START,
        param: Param::F,
        values: values.to_vec(),
        runs: CONT_RUNS,
        direction,
        schedule: cont_schedule(),
        lyapunov: false,
    };
    let tol = sweep_tolerance(sel);
    let mut walk = Walk {
        direction,
        out: vec![None; values.len()],
        points: Vec::new(),
        csv: Csv::new("f,lane,k,x,y,mode"),
    };
    // The runs reach the values interleaved; the rows go out in f's order.
    let mut samples: Vec<Vec<Sample>> = vec![Vec::new(); values.len()];
    c.run(&*sel.engine, sel.precision, |i, r: &LaneResult| {
        walk.out[i] = Some(Walked {
            summary: r.summary(PERIOD_SAMPLES, &tol),
            last: r.final_state,
        });
        if r.status() == Status::Ok {
            samples[i] = r.samples.clone();
        }
        Ok::<(), PaperError>(())
    })?;
    for (i, lane) in samples.iter().enumerate() {
        for q in lane {
            walk.csv.sample(values[i], i, q);
            all.text(direction.name()).sample(values[i], i, q);
            walk.points.push(bif_point(values[i], q));
        }
    }
    Ok(walk)
}

/// Every value of `values` on the engine from the paper's start.
fn plain_scan(sel: &Selected, values: &[f64]) -> Result<Vec<Option<LaneSummary>>, PaperError> {
    let spec = SweepSpec::one_param(
        Params::fig12(0.0),
        START,
        Param::F,
        values.to_vec(),
        cont_schedule(),
    );
    let tol = sweep_tolerance(sel);
    let mut scan = vec![None; values.len()];
    for_each_lane(
        &*sel.engine,
        &spec,
        sel.precision,
        CONT_VALUES,
        |_| {},
        |i, r: &LaneResult| {
            scan[i] = Some(r.summary(PERIOD_SAMPLES, &tol));
            Ok::<(), PaperError>(())
        },
    )?;
    Ok(scan)
}

/// The period of a walked value; `u32::MAX` where the walk has none.
fn period_of(v: &Option<Walked>) -> u32 {
    v.map_or(u32::MAX, |w| w.summary.period)
}

/// A summary for the index: period and stick fraction, `-` for none.
fn describe(s: Option<LaneSummary>) -> String {
    s.map_or("-".into(), |s| {
        format!("{} (stick {:.5})", period_name(s.period), s.stick_fraction)
    })
}

impl Runs {
    /// Both walks, then the plain scan.
    fn compute(sel: &Selected) -> Result<Self, PaperError> {
        let values = linspace(CONT_RANGE.0, CONT_RANGE.1, CONT_VALUES);
        let mut all = Csv::new("direction,f,lane,k,x,y,mode");
        let up = run_walk(sel, &values, Direction::Up, &mut all)?;
        let down = run_walk(sel, &values, Direction::Down, &mut all)?;
        let scan = plain_scan(sel, &values)?;
        Ok(Runs {
            values,
            up,
            down,
            scan,
            all,
        })
    }

    fn walks(&self) -> [&Walk; 2] {
        [&self.up, &self.down]
    }

    /// Distance of value `i` from the paper's f = 0.3734.
    fn distance_from_paper(&self, i: usize) -> f64 {
        (self.values[i] - 0.3734).abs()
    }

    /// The value nearest the paper's f.
    fn i_paper(&self) -> usize {
        (0..CONT_VALUES)
            .min_by(|&a, &b| {
                self.distance_from_paper(a)
                    .total_cmp(&self.distance_from_paper(b))
            })
            .unwrap_or(0)
    }

    /// Whether value `i` lies in the window the index tabulates.
    fn in_window(&self, i: usize) -> bool {
        (self.values[i] - 0.3731).abs() < 6e-4
    }

    /// Whether the up walk, the down walk or the plain scan found period 8 at `i`.
    fn any_period_8(&self, i: usize) -> bool {
        period_of(&self.up.out[i]) == 8
            || period_of(&self.down.out[i]) == 8
            || self.scan[i].is_some_and(|s| s.period == 8)
    }

    /// Value `i` of the up walk, the down walk and the plain scan, described.
    fn describe_at(&self, i: usize) -> [String; 3] {
        [
            describe(self.up.out[i].map(|w| w.summary)),
            describe(self.down.out[i].map(|w| w.summary)),
            describe(self.scan[i]),
        ]
    }

    /// Every summary, `f,lane,period,...,direction`: the walks, then the scan.
    fn summary_csv(&self) -> Csv {
        let mut csv =
            Csv::new("f,lane,period,stick_fraction,above_fraction,stick_episodes,status,direction");
        for walk in self.walks() {
            for (i, w) in walk.out.iter().enumerate() {
                if let Some(w) = w {
                    write_summary(
                        &mut csv,
                        self.values[i],
                        i,
                        &w.summary,
                        walk.direction.name(),
                    );
                }
            }
        }
        for (i, s) in self.scan.iter().enumerate() {
            if let Some(s) = s {
                write_summary(&mut csv, self.values[i], i, s, "scan");
            }
        }
        csv
    }

    /// The CSVs and bifurcation diagrams of both walks together and apart,
    /// and the summary CSV; returns the files.
    fn write_files(&self, fx: &Figures) -> Result<Vec<String>, PaperError> {
        let mut files = Vec::new();
        let title = "Fig. 17 continuation: x(kT) vs f, walked up and down (both)";
        let both: Vec<plot::BifSeries> = self.walks().iter().map(|w| walk_series(w)).collect();
        files.push(fx.csv("fig17_continuation", &self.all)?);
        files.push(fx.png("fig17_continuation", |path, o| {
            plot::bifurcation_series(path, o, title, "f", &both, Some(CONT_RANGE))
        })?);
        for walk in self.walks() {
            let stem = format!("fig17_continuation_{}", walk.direction.name());
            let title = format!(
                "Fig. 17 continuation, walked {}: x(kT) vs f",
                walk.direction.name()
            );
            files.push(fx.csv(&stem, &walk.csv)?);
            files.push(fx.png(&stem, |path, o| {
                plot::bifurcation_series(
                    path,
                    o,
                    &title,
                    "f",
                    &[walk_series(walk)],
                    Some(CONT_RANGE),
                )
            })?);
        }
        files.push(fx.csv("fig17_continuation_summary", &self.summary_csv())?);
        Ok(files)
    }

    /// Where the walks and the scan find period 8 and disagree, and the
    /// table of the values near the paper's f.
    fn walk_report(&self, engine: &str) -> String {
        let (up, down) = (&self.up.out, &self.down.out);
        let values = &self.values;
        let i_paper = self.i_paper();
        let [up_paper, down_paper, scan_paper] = self.describe_at(i_paper);
        let mut found = format!(
            "{CONT_RUNS} runs of about {} values each walk f in [0.36, 0.38] ({CONT_VALUES} values, step 1e-4), each value \
             started from the previous value's final state, {CONT_TRANSIENT} transient + {PERIOD_SAMPLES} sampled periods at \
             {CONT_STEPS} steps per period, on {}; a plain scan starts every value from (0.12, 0.01).\n\n\
             - Period 8 walking up: {}\n- Period 8 walking down: {}\n- Period 8 in the plain scan: {}\n\
             - Up and down differ in period at: {}\n- Up and down differ in stick fraction (> 1e-3, same period) at: {}\n\
             - At f = {:.4}: up {}, down {}, plain scan {}.\n",
            CONT_VALUES / CONT_RUNS,
            engine,
            ranges_of(values, |i| period_of(&up[i]) == 8),
            ranges_of(values, |i| period_of(&down[i]) == 8),
            ranges_of(values, |i| self.scan[i].is_some_and(|s| s.period == 8)),
            ranges_of(values, |i| period_of(&up[i]) != period_of(&down[i])),
            ranges_of(values, |i| match (up[i], down[i]) {
                (Some(u), Some(d)) =>
                    u.summary.period == d.summary.period
                        && (u.summary.stick_fraction - d.summary.stick_fraction).abs() > 1e-3,
                _ => false,
            }),
            values[i_paper],
            up_paper,
            down_paper,
            scan_paper,
        );
        let _ = writeln!(found, "\n| f | up | down | plain scan |\n|---|---|---|---|");
        for i in (0..CONT_VALUES).filter(|&i| self.in_window(i)) {
            let [u, d, s] = self.describe_at(i);
            let _ = writeln!(found, "| {:.4} | {u} | {d} | {s} |", values[i]);
        }
        found
    }

    /// The period-8 branch nearest the paper's f: each walk's final state at
    /// f = 0.3734 first, then the nearest values where a walk found period 8.
    fn candidates(&self) -> Vec<(usize, Direction, LaneState)> {
        let i_paper = self.i_paper();
        let mut candidates: Vec<(usize, Direction, LaneState)> = Vec::new();
        for walk in self.walks() {
            if let Some(w) = walk.out[i_paper] {
                candidates.push((i_paper, walk.direction, w.last));
            }
        }
        let (up, down) = (&self.up.out, &self.down.out);
        let mut p8: Vec<(usize, Direction, LaneState)> = (0..CONT_VALUES)
            .flat_map(|i| [(i, Direction::Up, up[i]), (i, Direction::Down, down[i])])
            .filter_map(|(i, d, w)| w.filter(|w| w.summary.period == 8).map(|w| (i, d, w.last)))
            .collect();
        p8.sort_by(|a, b| {
            self.distance_from_paper(a.0)
                .total_cmp(&self.distance_from_paper(b.0))
        });
        candidates.extend(p8.into_iter().take(2));
        candidates
    }

    /// Settles each candidate again for long on the f64 reference and draws
    /// the first that stays period 8.
    fn resettle(&self, fx: &Figures) -> Result<Resettled, PaperError> {
        let i_paper = self.i_paper();
        let mut out = Resettled {
            files: Vec::new(),
            text: String::new(),
            at_paper: Vec::new(),
        };
        let mut drawn = false;
        for (i, direction, from) in self.candidates() {
            let p = Params::fig12(self.values[i]);
            let s = settle_from(&p, from, ORBIT_STEPS, RESETTLE);
            if i == i_paper {
                out.at_paper.push(format!(
                    "{} ({})",
                    period_name(s.summary.period),
                    direction.name()
                ));
            }
            let _ = write!(
                out.text,
                "\nFrom the {} walk's final state at f = {:.4}, {RESETTLE} more periods on the f64 reference ({ORBIT_STEPS} steps per \
                 period) give period {}, stick fraction {:.5}, above fraction {:.5}, {:.3} stick episodes per period, Lyapunov exponent {}.",
                direction.name(),
                self.values[i],
                period_name(s.summary.period),
                s.summary.stick_fraction,
                s.summary.above_fraction,
                s.summary.stick_episodes,
                lyapunov_text(s.lyapunov)
            );
            if s.summary.period == 8 && !drawn {
                drawn = true;
                out.files.extend(self.draw_period_8(fx, &p, &s)?);
                let _ = write!(out.text, " This period-8 orbit is drawn in `fig17_p8_a/b`");
                match self.scan[i] {
                    Some(scan) if scan.period != 8 => {
                        let _ = write!(
                            out.text,
                            "; the plain scan from the paper's start reaches {} there, stick fraction {:.5}: two coexisting \
                             attractors, and which one the paper's start reaches depends on digits.",
                            period_name(scan.period),
                            scan.stick_fraction
                        );
                    }
                    Some(_) => out.text.push_str(
                        "; the plain scan from the paper's start reaches period 8 there too.",
                    ),
                    None => out.text.push('.'),
                }
            }
        }
        if !drawn {
            out.text
                .push_str("\nNo period-8 orbit survived the long re-settling, so none is drawn.");
        }
        Ok(out)
    }

    /// `fig17_p8_a/b`: the re-settled period-8 orbit.
    fn draw_period_8(
        &self,
        fx: &Figures,
        p: &Params,
        s: &Settled,
    ) -> Result<Vec<String>, PaperError> {
        let view = OrbitView {
            stem_a: "fig17_p8_a",
            stem_b: "fig17_p8_b",
            id: "Fig. 17, period-8 branch",
            shown: 8,
            space_periods: 8,
        };
        orbit_figures(fx, &view, p, s)
    }

    /// The mean stick fraction of every walked or scanned value in the
    /// tabulated window that settled on period `p`; NaN where none did.
    fn window_stick(&self, p: u32) -> f64 {
        let walked = self
            .walks()
            .into_iter()
            .flat_map(|w| w.out.iter().enumerate())
            .filter_map(|(i, w)| w.map(|w| (i, w.summary)));
        let scanned = self
            .scan
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|s| (i, s)));
        let (n, sum) = walked
            .chain(scanned)
            .filter(|(i, s)| self.in_window(*i) && s.period == p)
            .fold((0usize, 0.0), |(n, sum), (_, s)| {
                (n + 1, sum + s.stick_fraction)
            });
        if n == 0 { f64::NAN } else { sum / n as f64 }
    }

    /// The closing paragraph: where the period-8 branch lies, every number
    /// in it read from the walks.
    fn in_short(&self, at_paper: &[String]) -> String {
        let p8_near = ranges_of(&self.values, |i| self.in_window(i) && self.any_period_8(i));
        let i_paper = self.i_paper();
        let nearest = (0..CONT_VALUES)
            .filter(|&i| self.in_window(i) && self.any_period_8(i))
            .map(|i| self.distance_from_paper(i))
            .min_by(f64::total_cmp);
        let edge = match nearest {
            None => "No walk or scan finds period 8 near the paper's f = 0.3734.".to_string(),
            Some(d) if d < 0.5e-4 => format!(
                "The paper's period 8 at 0.3734 is on this branch (a walk or the scan finds period 8 at f = {:.4}).",
                self.values[i_paper]
            ),
            Some(d) => format!(
                "The paper's period 8 at 0.3734 lies {d:.1e} in f beyond the nearest value where a walk or the scan finds \
                 period 8, at the edge of this branch, where its digits decide which attractor the start reaches."
            ),
        };
        format!(
            "\n\nIn short: near the paper's f the period-8 branch (mean stick fraction {:.3}, against {:.3} for the period-4 \
             orbits of the same window) is found at f = {p8_near} by the walks or the plain scan; at f = {:.4} itself both walks' \
             final states, settled {RESETTLE} more periods, end on {}. {edge}",
            self.window_stick(8),
            self.window_stick(4),
            self.values[i_paper],
            at_paper.join(" and ")
        )
    }
}

pub(super) fn write_summary(csv: &mut Csv, f: f64, lane: usize, s: &LaneSummary, direction: &str) {
    csv.num(f)
        .int(lane)
        .int(s.period)
        .num(s.stick_fraction)
        .num(s.above_fraction)
        .num(s.stick_episodes)
        .text(s.status.name())
        .text(direction)
        .end();
}
