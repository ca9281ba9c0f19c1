//! `sdsweep merge`: shard outputs joined into one file, every shard checked
//! against its manifest before a byte is written.

use super::rows::{sample_columns, summary_columns};
use super::{RunError, Shard};
use crate::output::manifest::{DensityOutput, Manifest};
use crate::output::npy::{NpyMatrix, NpyWriter, read_matrix};
use crate::output::rows::{CsvRows, Format};
use crate::sweep::SweepSpec;
use std::path::{Path, PathBuf};

/// `sdsweep merge --out FILE SHARD...`: the shards' rows, header once, in
/// shard order, with a manifest of its own. Everything is checked before a
/// byte is written (exit 2, no output): each shard's manifest (one sweep, no
/// shard missing or given twice), its size as the manifest recorded it (a
/// truncated or appended shard), one header for all (not a summary and a
/// samples file together), whole rows of the header's width, and lanes that
/// are exactly the shard's range (each once in a summary, `samples` rows
/// each in a samples file); and the output is none of the inputs.
pub fn merge(out: &Path, shards: &[PathBuf]) -> Result<(), RunError> {
    check_paths(out, shards)?;
    let mut parts = read_manifests(shards)?;
    let (sweep, order) = check_one_sweep(&parts)?;
    read_bodies(&mut parts, &order)?;
    let first = &parts[0].manifest;
    let ordered: Vec<&ShardFile> = order.iter().map(|&i| &parts[i]).collect();
    let set = crate::output::OutputSet::begin();
    let density = merge_files(out, &parts, &ordered, &sweep)?;
    let bytes = std::fs::metadata(crate::output::OutputSet::readable(out)).map_or(0, |m| m.len());
    let manifest = Manifest {
        args: std::env::args().skip(1).collect(),
        tool: crate::output::manifest::tool_version(),
        command: first.command.clone(),
        wall_time_s: parts.iter().map(|p| p.manifest.wall_time_s).sum(),
        lane_steps_per_s: 0.0,
        outputs: vec![out.to_path_buf()],
        shard: None,
        density,
        output_bytes: vec![bytes],
        merged_from: ordered.iter().map(|p| p.path.to_path_buf()).collect(),
        lanes: None,
        ..first.clone()
    };
    manifest.write_beside(out).map_err(RunError::runtime)?;
    set.commit().map_err(RunError::runtime)?;
    Ok(())
}

/// One shard file: its place in the sweep, its manifest, its bytes.
struct ShardFile<'a> {
    shard: Shard,
    path: &'a Path,
    manifest: Manifest,
    body: Vec<u8>,
}

/// Checks, before anything is read, that the output can be written and is
/// none of the shards or their manifests; removes dead runs' temporaries
/// of it.
fn check_paths(out: &Path, shards: &[PathBuf]) -> Result<(), RunError> {
    crate::output::check_output_path("--out", out, &[], "a file path").map_err(RunError::input)?;
    if shards.is_empty() {
        return Err(RunError::Input(
            "merge: no shard files given; allowed: one file per shard".into(),
        ));
    }
    let out_manifest = Manifest::path_for(out);
    for path in shards {
        let input = Manifest::path_for(path);
        for (o, i) in [(out, path), (out, &input), (out_manifest.as_path(), path)] {
            if crate::output::same_file(o, i) {
                return Err(RunError::Input(format!(
                    "merge: --out {} is also the input {}; allowed: an output that is none of the shards or their manifests",
                    o.display(),
                    i.display()
                )));
            }
        }
    }
    crate::output::check_distinct(&crate::output::with_manifests(&[("--out", out)]))
        .map_err(RunError::input)?;
    crate::output::remove_stale_temporaries(&[out, &out_manifest]);
    Ok(())
}

/// Each shard with the manifest beside it (which must name a shard), in
/// the order given; their bytes are read later.
fn read_manifests(shards: &[PathBuf]) -> Result<Vec<ShardFile<'_>>, RunError> {
    shards
        .iter()
        .map(|path| {
            let m = Manifest::read(&Manifest::path_for(path)).map_err(|e| {
                RunError::Input(format!(
                    "merge: {}: no shard manifest beside it ({e})",
                    path.display()
                ))
            })?;
            let shard = m.shard.ok_or_else(|| {
                RunError::Input(format!(
                    "merge: {} is not a shard (its manifest has no --shard)",
                    path.display()
                ))
            })?;
            Ok(ShardFile {
                shard,
                path,
                manifest: m,
                body: Vec::new(),
            })
        })
        .collect()
}

/// The sweep the shards are of (all of one, as their manifests say) and
/// their order: each shard of `0..count` once.
fn check_one_sweep(parts: &[ShardFile]) -> Result<(SweepSpec, Vec<usize>), RunError> {
    let first = &parts[0].manifest;
    let count = parts[0].shard.count;
    for p in parts {
        let m = &p.manifest;
        if m.sweep != first.sweep
            || m.atlas != first.atlas
            || m.command != first.command
            || p.shard.count != count
        {
            return Err(RunError::Input(format!(
                "merge: {} belongs to another sweep than {}; allowed: shards of one sweep",
                p.path.display(),
                parts[0].path.display()
            )));
        }
    }
    let Some(sweep) = first.sweep.clone() else {
        return Err(RunError::Input(format!(
            "merge: {}: its manifest names no sweep; allowed: shards of a bifurcation or regime run",
            parts[0].path.display()
        )));
    };
    let mut seen: Vec<Option<usize>> = vec![None; count as usize];
    for (i, p) in parts.iter().enumerate() {
        if let Some(prev) = seen[p.shard.index as usize].replace(i) {
            return Err(RunError::Input(format!(
                "merge: shard {}/{count} given twice ({} and {})",
                p.shard.index,
                parts[prev].path.display(),
                p.path.display()
            )));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(RunError::Input(format!(
            "merge: shard {missing}/{count} is missing; allowed: all of 0..{count} exactly once"
        )));
    }
    Ok((sweep, seen.into_iter().flatten().collect()))
}

/// Reads every shard's bytes (in shard order), checked against the size
/// its manifest recorded.
fn read_bodies(parts: &mut [ShardFile], order: &[usize]) -> Result<(), RunError> {
    for &i in order {
        let p = &mut parts[i];
        let body = std::fs::read(p.path).map_err(|e| RunError::io(p.path.display(), e))?;
        if let Some(want) = p.manifest.bytes_of(p.path)
            && want != body.len() as u64
        {
            return Err(RunError::Input(format!(
                "merge: {} has {} bytes, its manifest recorded {want}: truncated or changed since it was written; allowed: shards as their run wrote them",
                p.path.display(),
                body.len()
            )));
        }
        p.body = body;
    }
    Ok(())
}

/// Writes the merged file: density grids summed (the density output the
/// manifest records comes back), or tables joined, CSV or .npy as `out`
/// asks. `parts` are in the order given, `ordered` in shard order.
fn merge_files(
    out: &Path,
    parts: &[ShardFile],
    ordered: &[&ShardFile],
    sweep: &SweepSpec,
) -> Result<Option<DensityOutput>, RunError> {
    // An atlas's shards are values: matched again, or their metrics joined.
    if let Some(spec) = &parts[0].manifest.atlas {
        let shards: Vec<super::atlas::AtlasShard> = ordered
            .iter()
            .map(|p| super::atlas::AtlasShard {
                path: p.path,
                shard: p.shard,
                body: &p.body,
            })
            .collect();
        super::atlas::merge_atlas(out, &shards, spec)?;
        return Ok(None);
    }
    // A density grid (named so by its manifest) is a sum over the shards,
    // not a table whose rows join.
    let density = |p: &ShardFile| {
        p.manifest
            .density
            .as_ref()
            .filter(|d| d.file.file_name() == p.path.file_name())
            .cloned()
    };
    let grids: Vec<_> = parts.iter().map(density).collect();
    let shape = |g: &DensityOutput| (g.width, g.height, g.param_range, g.x_range);
    if let Some(first_grid) = &grids[0] {
        if let Some(i) = grids
            .iter()
            .position(|g| g.as_ref().map(shape) != Some(shape(first_grid)))
        {
            return Err(RunError::Input(format!(
                "merge: {} is not a density grid of {}'s shape and ranges; allowed: the density grids of one sweep's shards",
                parts[i].path.display(),
                parts[0].path.display()
            )));
        }
        merge_density(out, ordered, first_grid)?;
        return Ok(Some(DensityOutput {
            file: out.to_path_buf(),
            ..first_grid.clone()
        }));
    }
    if let Some(i) = grids.iter().position(Option::is_some) {
        return Err(RunError::Input(format!(
            "merge: {} is a density grid and {} is not; allowed: files of one kind",
            parts[i].path.display(),
            parts[0].path.display()
        )));
    }
    let format = Format::of(out);
    if let Some(p) = ordered.iter().find(|p| Format::of(p.path) != format) {
        return Err(RunError::Input(format!(
            "merge: {} and --out {} are not of one format; allowed: .csv shards into a .csv, .npy shards into a .npy",
            p.path.display(),
            out.display()
        )));
    }
    let rows = RowCheck {
        lanes_total: sweep.lanes(),
        samples: sweep.schedule.samples as usize,
    };
    match format {
        Format::Npy => merge_npy(out, ordered, sweep, &rows)?,
        Format::Csv => merge_csv(out, ordered, &rows)?,
    }
    Ok(None)
}

/// What the rows of a shard must be: the sweep's lane count and samples
/// per lane.
struct RowCheck {
    lanes_total: usize,
    samples: usize,
}

impl RowCheck {
    /// Checks a shard's lane column (in row order) against its range: a
    /// summary has each lane once, in order; a samples file `samples` rows of
    /// each lane it has (a lane that left the model's domain has none).
    fn lanes(
        &self,
        path: &Path,
        shard: &Shard,
        samples_kind: bool,
        lanes: impl Iterator<Item = Option<f64>>,
    ) -> Result<(), RunError> {
        let range = shard.lanes(self.lanes_total);
        let bad = |what: String| {
            RunError::Input(format!(
                "merge: {}: {what}; allowed: the rows its run wrote for lanes {}..{} (shard {}/{})",
                path.display(),
                range.start,
                range.end,
                shard.index,
                shard.count
            ))
        };
        let mut next = range.start; // summary: the lane expected next
        let mut current: Option<(usize, usize)> = None; // samples: (lane, rows)
        let close = |c: Option<(usize, usize)>| match c {
            Some((lane, n)) if n != self.samples => Err(bad(format!(
                "lane {lane} has {n} sample rows, the sweep {}",
                self.samples
            ))),
            _ => Ok(()),
        };
        for (row, lane) in lanes.enumerate() {
            let lane = lane
                .filter(|l| l.fract() == 0.0 && *l >= 0.0)
                .map(|l| l as usize)
                .ok_or_else(|| bad(format!("row {} has no lane index", row + 1)))?;
            if !range.contains(&lane) {
                return Err(bad(format!(
                    "row {} is of lane {lane}, outside the shard",
                    row + 1
                )));
            }
            if samples_kind {
                match current {
                    Some((l, n)) if l == lane => current = Some((l, n + 1)),
                    Some((l, _)) if lane < l => {
                        return Err(bad(format!("lane {lane} comes after lane {l}")));
                    }
                    c => {
                        close(c)?;
                        current = Some((lane, 1));
                    }
                }
            } else {
                if lane != next {
                    return Err(bad(if lane < next {
                        format!("lane {lane} is given twice")
                    } else {
                        format!("lane {next} is missing")
                    }));
                }
                next += 1;
            }
        }
        close(current)?;
        if !samples_kind && next != range.end {
            return Err(bad(format!("lanes {next}..{} are missing", range.end)));
        }
        Ok(())
    }
}

/// Joins CSV shards: one header, whole rows of its width, lanes checked;
/// the rows go out as their shards hold them, byte for byte.
fn merge_csv(out: &Path, files: &[&ShardFile], rows: &RowCheck) -> Result<(), RunError> {
    let mut header: Option<(&str, &Path)> = None;
    let mut texts = Vec::with_capacity(files.len());
    for f in files {
        let path = f.path;
        let not_csv = || {
            RunError::Input(format!(
                "merge: {} is not a sdsweep CSV (not UTF-8 or no header)",
                path.display()
            ))
        };
        let text = std::str::from_utf8(&f.body).map_err(|_| not_csv())?;
        let (head, rest) = text.split_once('\n').ok_or_else(not_csv)?;
        match header {
            None => header = Some((head, path)),
            Some((h, p)) if h != head => {
                return Err(RunError::Input(format!(
                    "merge: {} has the header '{head}', {} '{h}': files of another kind (a summary and a samples file?); allowed: files of one kind",
                    path.display(),
                    p.display()
                )));
            }
            Some(_) => {}
        }
        if !rest.is_empty() && !rest.ends_with('\n') {
            return Err(RunError::Input(format!(
                "merge: {}: its last line is cut short (no line end); allowed: whole shards",
                path.display()
            )));
        }
        check_csv_rows(f, text, rows)?;
        texts.push(rest);
    }
    let mut file = crate::output::AtomicFile::create(out).map_err(RunError::runtime)?;
    let io = |source| {
        RunError::runtime(crate::output::OutputError::Io {
            path: out.to_path_buf(),
            source,
        })
    };
    use std::io::Write as _;
    let w = file.writer();
    w.write_all(header.map_or("", |h| h.0).as_bytes())
        .and_then(|()| w.write_all(b"\n"))
        .map_err(io)?;
    for t in texts {
        w.write_all(t.as_bytes()).map_err(io)?;
    }
    file.commit().map_err(RunError::runtime)
}

/// Checks a CSV shard's rows, read through its header: each of the
/// header's width (no blank lines), and its `lane` column the shard's
/// lanes (a samples file is the one with a `k` column).
fn check_csv_rows(f: &ShardFile, text: &str, rows: &RowCheck) -> Result<(), RunError> {
    let path = f.path;
    if let Some(n) = text.lines().skip(1).position(str::is_empty) {
        return Err(RunError::Input(format!(
            "merge: {}: row {} is empty; allowed: whole rows",
            path.display(),
            n + 1
        )));
    }
    let table = CsvRows::from_reader(text.as_bytes(), path).map_err(RunError::input)?;
    let lane = table.column("lane").map_err(|e| {
        RunError::Input(format!(
            "merge: {e}; allowed: sdsweep's sample or summary files"
        ))
    })?;
    let samples_kind = table.find("k").is_some();
    let width = table.names().len();
    let mut lanes = Vec::new();
    for (n, row) in table.rows().enumerate() {
        let row = row.map_err(RunError::input)?;
        if row.len() != width {
            return Err(RunError::Input(format!(
                "merge: {}: row {} has {} fields, the header {width} ('{}'); allowed: whole rows",
                path.display(),
                n + 1,
                row.len(),
                row.line()
            )));
        }
        lanes.push(row.number(lane));
    }
    rows.lanes(path, &f.shard, samples_kind, lanes.into_iter())
}

/// A shard's .npy float64 matrix, or why it is none.
fn npy_of<'a>(f: &'a ShardFile) -> Result<NpyMatrix<'a>, RunError> {
    read_matrix(&f.body).map_err(|e| {
        RunError::Input(format!(
            "merge: {}: {e}; allowed: the .npy files sdsweep writes",
            f.path.display()
        ))
    })
}

/// Adds the density grids of shards (each H x W counts as float64).
fn merge_density(out: &Path, files: &[&ShardFile], grid: &DensityOutput) -> Result<(), RunError> {
    let mut sum = vec![0.0f64; grid.width * grid.height];
    for f in files {
        let m = npy_of(f)?;
        if (m.rows, m.cols) != (grid.height, grid.width) {
            return Err(RunError::Input(format!(
                "merge: {} is not a {}x{} density grid; allowed: the density grids of one sweep's shards",
                f.path.display(),
                grid.width,
                grid.height
            )));
        }
        for (s, v) in sum.iter_mut().zip(m.values()) {
            *s += v;
        }
    }
    crate::output::npy::write_matrix(out, grid.height, grid.width, &sum).map_err(RunError::runtime)
}

/// Joins .npy shards: the same columns, rows in shard order, lanes checked.
/// A .npy file has no header: its width says whether it holds the sweep's
/// samples or its summary ([`sample_columns`], [`summary_columns`]), and
/// those columns where its lanes are. The rows go out byte for byte.
fn merge_npy(
    out: &Path,
    files: &[&ShardFile],
    sweep: &SweepSpec,
    rows: &RowCheck,
) -> Result<(), RunError> {
    let axes: Vec<&str> = sweep.axes.iter().map(|a| a.axis.name()).collect();
    // Shards are refused for continuation runs: no direction column.
    let samples = sample_columns(&axes, false);
    let summary = summary_columns(&axes, false, sweep.lyapunov);
    let mut tables: Vec<NpyMatrix> = Vec::with_capacity(files.len());
    for f in files {
        let m = npy_of(f)?;
        if let Some(first) = tables.first()
            && m.cols != first.cols
        {
            return Err(RunError::Input(format!(
                "merge: {} has {} columns, the first shard {}; allowed: files of one kind",
                f.path.display(),
                m.cols,
                first.cols
            )));
        }
        let columns = [&samples, &summary].into_iter().find(|c| c.len() == m.cols);
        let Some(lane) = columns.and_then(|c| c.index("lane")) else {
            return Err(RunError::Input(format!(
                "merge: {} has {} columns, this sweep's samples {} and its summary {}; allowed: the sweep's sample or summary files",
                f.path.display(),
                m.cols,
                samples.len(),
                summary.len()
            )));
        };
        let lanes = m.row_bytes().map(|r| {
            let v = &r[8 * lane..8 * lane + 8];
            Some(f64::from_le_bytes(v.try_into().expect("8 bytes")))
        });
        rows.lanes(f.path, &f.shard, m.cols == samples.len(), lanes)?;
        tables.push(m);
    }
    let cols = tables.first().map_or(0, |t| t.cols);
    let mut w = NpyWriter::create(out, cols).map_err(RunError::runtime)?;
    for m in tables {
        w.rows(m.data).map_err(RunError::runtime)?;
    }
    w.commit().map_err(RunError::runtime)
}
