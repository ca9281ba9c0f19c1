//! Row sinks of a sweep: each lane's sample and summary rows rendered in
//! round-trip precision into buffers, flushed per chunk into a CSV file or
//! the same rows as .npy float64, committed when the whole sweep succeeded.

use super::RunError;
use crate::classify::{LaneSummary, PeriodTolerance};
use crate::integrate::{LaneResult, Status};
use crate::output::npy::NpyWriter;
use crate::output::{AtomicFile, OutputError, push_f64};
use crate::sweep::density::DensityGrid;
use crate::sweep::maps::Direction;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `buf` to `file` and empties it.
fn write_str(file: &mut AtomicFile, buf: &mut String, path: &Path) -> Result<(), RunError> {
    file.writer().write_all(buf.as_bytes()).map_err(|source| {
        RunError::runtime(OutputError::Io {
            path: path.to_path_buf(),
            source,
        })
    })?;
    buf.clear();
    Ok(())
}

/// Where rows go: CSV text as rendered, or the same rows as .npy float64.
enum Sink {
    Csv(AtomicFile),
    Npy(NpyWriter),
}

impl Sink {
    fn open(path: &Path, header: &str) -> Result<Sink, RunError> {
        let cols = header.trim_end().split(',').count();
        if is_npy(path) {
            Ok(Sink::Npy(
                NpyWriter::create(path, cols).map_err(RunError::runtime)?,
            ))
        } else {
            let mut file = AtomicFile::create(path).map_err(RunError::runtime)?;
            let mut h = header.to_string();
            write_str(&mut file, &mut h, path)?;
            Ok(Sink::Csv(file))
        }
    }

    /// Writes CSV rows (no header); for .npy each field becomes a number:
    /// mode, status and direction by their codes, an empty field NaN.
    fn write(&mut self, text: &str, path: &Path) -> Result<(), RunError> {
        match self {
            Sink::Csv(file) => {
                let mut t = text.to_string();
                write_str(file, &mut t, path)
            }
            Sink::Npy(w) => {
                let mut row = Vec::new();
                for line in text.lines() {
                    row.clear();
                    row.extend(line.split(',').map(npy_value));
                    w.row(&row).map_err(RunError::runtime)?;
                }
                Ok(())
            }
        }
    }

    fn commit(self) -> Result<(), RunError> {
        match self {
            Sink::Csv(f) => f.commit().map_err(RunError::runtime),
            Sink::Npy(w) => w.commit().map_err(RunError::runtime),
        }
    }
}

/// Whether `path` names a .npy file (rows go there as float64).
pub fn is_npy(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("npy"))
}

/// A CSV field as the number .npy stores.
fn npy_value(field: &str) -> f64 {
    match field {
        "slip+" | "ok" | "up" => 0.0,
        "slip-" | "lost_contact" | "down" => 1.0,
        "stick" | "diverged" => 2.0,
        "" => f64::NAN,
        v => v.parse().unwrap_or(f64::NAN),
    }
}

/// Sample and summary rows of a sweep: rendered per lane into buffers,
/// flushed per chunk into files that appear only when the whole sweep
/// succeeded (or into a run directory's chunk files).
pub struct SweepWriter {
    samples: Option<(Sink, PathBuf, String)>,
    summary: Option<(Sink, PathBuf, String)>,
    tol: PeriodTolerance,
    sampled_periods: u32,
    continuation: bool,
    lyapunov: bool,
    not_ok: usize,
    /// The density grid (`--density`), filled by the engine
    /// ([`crate::sweep::LaneEngine::run_density`]) or, for continuation runs, lane by lane.
    pub density: Option<DensityGrid>,
}

impl SweepWriter {
    /// Opens the sample and summary files asked for (CSV, or .npy by the
    /// extension), their headers naming `coords` first; rows are classified
    /// with `tol` over `sampled_periods`, with a direction column for
    /// continuation runs and a Lyapunov column when asked.
    pub fn new(
        samples: Option<&PathBuf>,
        summary: Option<&PathBuf>,
        coords: &[&str],
        tol: PeriodTolerance,
        sampled_periods: u32,
        continuation: bool,
        lyapunov: bool,
    ) -> Result<Self, RunError> {
        // The header goes straight into the file; buffers hold rows only, so
        // a chunk's text is the same whether it is computed or resumed.
        let open = |path: Option<&PathBuf>, header: String| -> Result<_, RunError> {
            path.map(|p| Ok((Sink::open(p, &header)?, p.clone(), String::new())))
                .transpose()
        };
        let dir = if continuation { ",direction" } else { "" };
        let c = coords.join(",");
        let lyap = if lyapunov { ",lyapunov" } else { "" };
        Ok(SweepWriter {
            samples: open(samples, format!("{c},lane,k,x,y,mode{dir}\n"))?,
            summary: open(
                summary,
                format!(
                    "{c},lane,period,stick_fraction,above_fraction,stick_episodes,status{dir}{lyap}\n"
                ),
            )?,
            tol,
            sampled_periods,
            continuation,
            lyapunov,
            not_ok: 0,
            density: None,
        })
    }

    /// The file kinds this writer has, as chunk files name them.
    pub fn kinds(&self) -> Vec<String> {
        [
            ("samples", self.samples.is_some()),
            ("summary", self.summary.is_some()),
        ]
        .iter()
        .filter(|(_, on)| *on)
        .map(|(k, _)| k.to_string())
        .collect()
    }

    /// Appends one lane's rows.
    pub fn lane(
        &mut self,
        coords: &[f64],
        lane: usize,
        r: &LaneResult,
        direction: Option<Direction>,
    ) {
        let status = r.status();
        let sum = LaneSummary::new(
            &r.samples,
            &r.stats,
            status,
            self.sampled_periods,
            &self.tol,
        );
        let mut prefix = String::new();
        for &c in coords {
            push_f64(&mut prefix, c);
            prefix.push(',');
        }
        prefix.push_str(&lane.to_string());
        let dir = direction
            .map(|d| format!(",{}", d.name()))
            .unwrap_or_default();
        if status != Status::Ok {
            self.not_ok += 1;
        }
        if let Some((_, _, buf)) = self.samples.as_mut()
            && status == Status::Ok
        {
            for s in &r.samples {
                buf.push_str(&prefix);
                buf.push_str(&format!(",{},", s.k));
                push_f64(buf, s.x);
                buf.push(',');
                push_f64(buf, s.y);
                buf.push(',');
                buf.push_str(s.mode.name());
                buf.push_str(&dir);
                buf.push('\n');
            }
        }
        if let Some((_, _, buf)) = self.summary.as_mut() {
            buf.push_str(&prefix);
            buf.push(',');
            if status == Status::Ok {
                buf.push_str(&format!("{},", sum.period));
                push_f64(buf, sum.stick_fraction);
                buf.push(',');
                push_f64(buf, sum.above_fraction);
                buf.push(',');
                push_f64(buf, sum.stick_episodes);
                buf.push(',');
            } else {
                // A lane outside the model's domain has no numbers, only a status.
                buf.push_str(",,,,");
            }
            buf.push_str(status.name());
            if self.continuation {
                buf.push_str(&dir);
            }
            if self.lyapunov {
                buf.push(',');
                if let Some(l) = r.lyapunov.filter(|_| status == Status::Ok) {
                    push_f64(buf, l);
                }
            }
            buf.push('\n');
        }
    }

    /// The buffered rows, one text per kind, emptied.
    pub fn take(&mut self) -> Vec<String> {
        [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
            .map(|(_, _, buf)| std::mem::take(buf))
            .collect()
    }

    /// Appends finished rows (one text per kind) to the files.
    pub fn append(&mut self, texts: &[String]) -> Result<(), RunError> {
        let files = [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten();
        for ((sink, path, _), text) in files.zip(texts) {
            sink.write(text, path)?;
        }
        Ok(())
    }

    /// Writes the buffered rows out.
    pub fn flush(&mut self) -> Result<(), RunError> {
        for (sink, path, buf) in [self.samples.as_mut(), self.summary.as_mut()]
            .into_iter()
            .flatten()
        {
            sink.write(buf, path)?;
            buf.clear();
        }
        Ok(())
    }

    /// Flushes and renames every file into place; the number of lanes that
    /// left the model's domain (their rows carry only a status).
    pub fn commit(mut self) -> Result<usize, RunError> {
        self.flush()?;
        for (sink, _, _) in [self.samples, self.summary].into_iter().flatten() {
            sink.commit()?;
        }
        Ok(self.not_ok)
    }

    /// Whether sample rows are written.
    pub fn has_samples(&self) -> bool {
        self.samples.is_some()
    }

    /// Whether summary rows are written.
    pub fn has_summary(&self) -> bool {
        self.summary.is_some()
    }
}
