//! Basin maps through the chunk loop: chunks, `--run-dir` and `--resume`
//! as every sweep has them. A basin's labels are final only once every
//! lane is seen, so a chunk keeps what the labeller needs of each lane (its
//! samples, stick statistics, status and last stick segment, in round-trip
//! precision); the labeller reads the chunks in lane order at the end, the
//! same whether they were computed now or by a killed run.

use super::{ChunksDone, Job, LaneSink, RunError, run_chunks};
use crate::classify::labels::{Labeller, LaneObservation};
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, LaneStats, Sample, Status};
use crate::model::Mode;
use crate::output::{AtomicFile, push_f64};
use crate::stability::Floquet;
use crate::sweep::maps::{BasinMap, BasinSpec, saddle_x};
use std::io::Write;
use std::path::Path;

/// The run-directory file kind of a basin chunk.
const KIND: &str = "observations";

/// Runs `spec`'s lanes as `job` says (in chunks, perhaps through a run
/// directory, a resume) through [`run_chunks`] and labels them. `None`: a
/// `--resume` of a basin that finished already.
pub fn run_basin(spec: &BasinSpec, job: Job) -> Result<Option<(BasinMap, ChunksDone)>, RunError> {
    let sel = job.sel;
    let sweep = spec.sweep();
    let lanes = sweep.lanes();
    let mut sink = ObservedSink::new(BasinSink {
        labeller: Labeller::new(spec.match_tol),
        summaries: Vec::with_capacity(lanes),
        tol: sel.tolerance(spec.p_max),
        sampled_periods: spec.schedule.samples,
        autonomous: spec.params.f == 0.0,
        saddle: saddle_x(&spec.params),
    });
    let done = run_chunks("basin", &sweep, 0..lanes, &mut sink, job)?;
    Ok(done.map(|done| {
        let map = BasinMap {
            x: spec.x.clone(),
            y: spec.y.clone(),
            labelling: sink.inner.labeller.finish(),
            summaries: sink.inner.summaries,
        };
        (map, done)
    }))
}

/// The labeller fed from chunk text.
struct BasinSink {
    labeller: Labeller,
    summaries: Vec<LaneSummary>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    autonomous: bool,
    saddle: Option<f64>,
}

impl Observes for BasinSink {
    const WHAT: &'static str = "basin";

    fn observe(&mut self, o: Observed) -> Result<(), RunError> {
        let summary = LaneSummary::new(
            &o.samples,
            &o.stats,
            o.status,
            self.sampled_periods,
            &self.tol,
        );
        self.labeller.push(&LaneObservation {
            summary,
            samples: &o.samples,
            last_stick: o.last_stick,
            autonomous: self.autonomous,
            saddle_x: self.saddle,
        });
        self.summaries.push(summary);
        Ok(())
    }
}

/// What takes the lanes of a chunk one [`Observed`] at a time, in lane
/// order (a basin's labeller, an atlas's).
pub(super) trait Observes {
    /// What the chunks are of, for errors (`basin`).
    const WHAT: &'static str;

    /// Takes the next lane.
    fn observe(&mut self, o: Observed) -> Result<(), RunError>;
}

/// A [`LaneSink`] that renders each lane as an [`Observed`] row and hands
/// the rows, computed now or read back from a run directory, to `inner`.
pub(super) struct ObservedSink<T> {
    /// Rows rendered since the last take or flush.
    text: String,
    /// Where the lanes go.
    pub(super) inner: T,
}

impl<T: Observes> ObservedSink<T> {
    pub(super) fn new(inner: T) -> Self {
        ObservedSink {
            text: String::new(),
            inner,
        }
    }

    /// Hands the lanes of `text` on, in order.
    fn push(&mut self, text: &str) -> Result<(), RunError> {
        for line in text.lines() {
            let o = Observed::parse(line).ok_or_else(|| {
                RunError::Input(format!(
                    "a{} {} chunk holds an unreadable row ({}); allowed: chunks this version wrote",
                    if T::WHAT.starts_with('a') { "n" } else { "" },
                    T::WHAT,
                    line.chars().take(60).collect::<String>()
                ))
            })?;
            self.inner.observe(o)?;
        }
        Ok(())
    }
}

impl<T: Observes> LaneSink for ObservedSink<T> {
    fn kinds(&self) -> Vec<String> {
        vec![KIND.to_string()]
    }

    fn keeps_samples(&self) -> bool {
        true
    }

    fn lane(&mut self, _coords: &[f64], _lane: usize, r: &LaneResult, _: Option<&Floquet>) {
        Observed::render(r, &mut self.text);
    }

    fn take(&mut self) -> Vec<Vec<u8>> {
        vec![std::mem::take(&mut self.text).into_bytes()]
    }

    fn append(&mut self, rows: &[Vec<u8>]) -> Result<(), RunError> {
        rows.iter().try_for_each(|t| {
            let text = std::str::from_utf8(t).map_err(|e| {
                RunError::Refused(format!("a {} chunk is not text: {e}", T::WHAT).into())
            })?;
            self.push(text)
        })
    }

    fn flush(&mut self) -> Result<(), RunError> {
        let text = std::mem::take(&mut self.text);
        self.push(&text)
    }
}

/// What the labeller needs of one lane, as a chunk row keeps it:
/// `status,stick_time,above_time,sampled_time,stick_episodes,last_stick,samples`
/// (status as its code, last_stick `in out` or empty, samples `k x y
/// mode;...`, numbers in round-trip precision).
pub(super) struct Observed {
    pub(super) status: Status,
    pub(super) stats: LaneStats,
    pub(super) last_stick: Option<(f64, f64)>,
    pub(super) samples: Vec<Sample>,
}

impl Observed {
    pub(super) fn render(r: &LaneResult, text: &mut String) {
        let s = &r.stats;
        text.push_str(&format!("{},", r.status() as u32));
        for v in [s.stick_time, s.above_time, s.sampled_time] {
            push_f64(text, v);
            text.push(',');
        }
        text.push_str(&format!("{},", s.stick_episodes));
        if let Some((a, b)) = r.last_stick {
            push_f64(text, a);
            text.push(' ');
            push_f64(text, b);
        }
        text.push(',');
        for (i, p) in r.samples.iter().enumerate() {
            if i > 0 {
                text.push(';');
            }
            text.push_str(&format!("{} ", p.k));
            push_f64(text, p.x);
            text.push(' ');
            push_f64(text, p.y);
            text.push_str(&format!(" {}", p.mode.as_u32()));
        }
        text.push('\n');
    }

    pub(super) fn parse(line: &str) -> Option<Observed> {
        let f: Vec<&str> = line.split(',').collect();
        let [status, stick, above, sampled, episodes, last, samples] = f[..] else {
            return None;
        };
        let last_stick = match last.split_once(' ') {
            Some((a, b)) => Some((a.parse().ok()?, b.parse().ok()?)),
            None if last.is_empty() => None,
            None => return None,
        };
        let samples = samples
            .split(';')
            .filter(|p| !p.is_empty())
            .map(|p| {
                let mut v = p.split(' ');
                let s = Sample {
                    k: v.next()?.parse().ok()?,
                    x: v.next()?.parse().ok()?,
                    y: v.next()?.parse().ok()?,
                    mode: Mode::from_u32(v.next()?.parse().ok()?)?,
                };
                v.next().is_none().then_some(s)
            })
            .collect::<Option<Vec<_>>>()?;
        Some(Observed {
            status: Status::from_u32(status.parse().ok()?)?,
            stats: LaneStats {
                stick_time: stick.parse().ok()?,
                above_time: above.parse().ok()?,
                sampled_time: sampled.parse().ok()?,
                stick_episodes: episodes.parse().ok()?,
            },
            last_stick,
            samples,
        })
    }
}

/// Writes `map` as the basin CSV, `x0,y0,label,period,stick_fraction,status`
/// one row per cell (x0 fastest), in blocks (not rendered whole); a cell
/// outside the model's domain has no period or stick fraction.
pub fn write_basin_csv(path: &Path, map: &BasinMap) -> Result<(), RunError> {
    let mut file = AtomicFile::create(path).map_err(RunError::runtime)?;
    let mut write = |text: &mut String| {
        let written = file.writer().write_all(text.as_bytes());
        text.clear();
        written.map_err(|e| RunError::io(format_args!("writing {}", path.display()), e))
    };
    let mut text = String::from("x0,y0,label,period,stick_fraction,status\n");
    let nx = map.x.len().max(1);
    let cells = map.labelling.labels.iter().zip(&map.summaries);
    for (lane, (label, s)) in cells.enumerate() {
        push_f64(&mut text, map.x[lane % nx]);
        text.push(',');
        push_f64(&mut text, map.y[lane / nx]);
        text.push_str(&format!(",{label},"));
        if s.status == Status::Ok {
            text.push_str(&format!("{},", s.period));
            push_f64(&mut text, s.stick_fraction);
        } else {
            text.push(',');
        }
        text.push(',');
        text.push_str(s.status.name());
        text.push('\n');
        if text.len() > 1 << 16 {
            write(&mut text)?;
        }
    }
    write(&mut text)?;
    file.commit().map_err(RunError::runtime)
}

/// Writes a basin map's metrics as `metrics.csv` (one row; empty cells
/// where a metric does not apply).
pub fn write_basin_metrics(path: &Path, m: &crate::atlas::ValueMetrics) -> Result<(), RunError> {
    use crate::output::rows::{Format, RowEncoder};
    let columns = super::metrics_columns(None);
    let mut out = columns.csv_header();
    let mut rows = RowEncoder::new(columns, Format::Csv);
    super::metrics_cells(&mut rows, Some(m));
    rows.end_row();
    out.extend(rows.take());
    AtomicFile::write_all(path, &out).map_err(RunError::runtime)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::LaneState;

    #[test]
    fn a_lane_read_back_from_its_row_is_the_lane_the_labeller_saw() {
        let p = crate::model::Params::fig12(0.06);
        let sched = crate::integrate::Schedule::new(100, 20, 12);
        let r = crate::integrate::run_lane(&p, &sched, LaneState::start(&p, 0.12, 0.01), false);
        assert!(r.last_stick.is_some() && !r.samples.is_empty());
        let mut text = String::new();
        Observed::render(&r, &mut text);
        let o = Observed::parse(text.trim_end()).expect("its own row parses");
        assert_eq!(o.samples, r.samples);
        assert_eq!(o.stats, r.stats);
        assert_eq!(o.last_stick, r.last_stick);
        assert_eq!(o.status, r.status());
        assert!(Observed::parse("0,1,2").is_none());
    }
}
