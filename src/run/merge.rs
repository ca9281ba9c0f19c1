//! `sdsweep merge`: shard outputs joined into one file, every shard checked
//! against its manifest before a byte is written.

use super::{RunError, Shard};
use crate::output::manifest::Manifest;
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
    let mut parts: Vec<(Shard, &PathBuf, Manifest)> = Vec::new();
    for path in shards {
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
        parts.push((shard, path, m));
    }
    let first = &parts[0].2;
    let count = parts[0].0.count;
    for (shard, path, m) in &parts {
        if m.sweep != first.sweep || m.command != first.command || shard.count != count {
            return Err(RunError::Input(format!(
                "merge: {} belongs to another sweep than {}; allowed: shards of one sweep",
                path.display(),
                parts[0].1.display()
            )));
        }
    }
    let Some(sweep) = first.sweep.clone() else {
        return Err(RunError::Input(format!(
            "merge: {}: its manifest names no sweep; allowed: shards of a bifurcation or regime run",
            parts[0].1.display()
        )));
    };
    let mut seen: Vec<Option<usize>> = vec![None; count as usize];
    for (i, (shard, path, _)) in parts.iter().enumerate() {
        if let Some(prev) = seen[shard.index as usize].replace(i) {
            return Err(RunError::Input(format!(
                "merge: shard {}/{count} given twice ({} and {})",
                shard.index,
                parts[prev].1.display(),
                path.display()
            )));
        }
    }
    if let Some(missing) = seen.iter().position(Option::is_none) {
        return Err(RunError::Input(format!(
            "merge: shard {missing}/{count} is missing; allowed: all of 0..{count} exactly once"
        )));
    }
    let order: Vec<usize> = seen.iter().flatten().copied().collect();
    // Every shard's bytes, checked against the size its manifest recorded.
    let mut bodies: Vec<Vec<u8>> = Vec::with_capacity(order.len());
    for &i in &order {
        let (_, path, m) = &parts[i];
        let body = std::fs::read(path).map_err(|e| RunError::io(path.display(), e))?;
        if let Some(want) = m.bytes_of(path)
            && want != body.len() as u64
        {
            return Err(RunError::Input(format!(
                "merge: {} has {} bytes, its manifest recorded {want}: truncated or changed since it was written; allowed: shards as their run wrote them",
                path.display(),
                body.len()
            )));
        }
        bodies.push(body);
    }
    let files: Vec<&PathBuf> = order.iter().map(|&i| parts[i].1).collect();
    // A density grid (named so by its manifest) is a sum over the shards,
    // not a table whose rows join.
    let density = |(_, path, m): &(Shard, &PathBuf, Manifest)| {
        m.density
            .as_ref()
            .filter(|d| d.file.file_name() == path.file_name())
            .cloned()
    };
    let grids: Vec<_> = parts.iter().map(density).collect();
    let shape =
        |g: &crate::output::manifest::DensityOutput| (g.width, g.height, g.param_range, g.x_range);
    let set = crate::output::OutputSet::begin();
    let mut density_output = None;
    if let Some(first_grid) = &grids[0] {
        if let Some(i) = grids
            .iter()
            .position(|g| g.as_ref().map(shape) != Some(shape(first_grid)))
        {
            return Err(RunError::Input(format!(
                "merge: {} is not a density grid of {}'s shape and ranges; allowed: the density grids of one sweep's shards",
                parts[i].1.display(),
                parts[0].1.display()
            )));
        }
        merge_density(out, &files, &bodies, first_grid)?;
        density_output = Some(crate::output::manifest::DensityOutput {
            file: out.to_path_buf(),
            ..first_grid.clone()
        });
    } else if let Some(i) = grids.iter().position(Option::is_some) {
        return Err(RunError::Input(format!(
            "merge: {} is a density grid and {} is not; allowed: files of one kind",
            parts[i].1.display(),
            parts[0].1.display()
        )));
    } else {
        let npy = |p: &Path| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"));
        if let Some(p) = files.iter().find(|p| npy(p) != npy(out)) {
            return Err(RunError::Input(format!(
                "merge: {} and --out {} are not of one format; allowed: .csv shards into a .csv, .npy shards into a .npy",
                p.display(),
                out.display()
            )));
        }
        let rows = RowCheck {
            lanes_total: sweep.lanes(),
            lane_column: sweep.axes.len(),
            samples: sweep.schedule.samples as usize,
        };
        if npy(out) {
            merge_npy(out, &parts, &order, &bodies, &rows)?;
        } else {
            merge_csv(out, &parts, &order, &bodies, &rows)?;
        }
    }
    let bytes = std::fs::metadata(crate::output::OutputSet::readable(out)).map_or(0, |m| m.len());
    let manifest = Manifest {
        args: std::env::args().skip(1).collect(),
        tool: crate::output::manifest::tool_version(),
        command: first.command.clone(),
        wall_time_s: parts.iter().map(|(_, _, m)| m.wall_time_s).sum(),
        lane_steps_per_s: 0.0,
        outputs: vec![out.to_path_buf()],
        shard: None,
        density: density_output,
        output_bytes: vec![bytes],
        merged_from: files.iter().map(|p| p.to_path_buf()).collect(),
        lanes: None,
        ..first.clone()
    };
    manifest.write_beside(out).map_err(RunError::runtime)?;
    set.commit().map_err(RunError::runtime)?;
    Ok(())
}

/// What the rows of a shard must be: the sweep's lane count, the column of
/// the lane index (after one column per axis), samples per lane.
struct RowCheck {
    lanes_total: usize,
    lane_column: usize,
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

/// Joins CSV shards: one header, whole rows of its width, lanes checked.
fn merge_csv(
    out: &Path,
    parts: &[(Shard, &PathBuf, Manifest)],
    order: &[usize],
    bodies: &[Vec<u8>],
    rows: &RowCheck,
) -> Result<(), RunError> {
    let mut header: Option<(&str, &Path)> = None;
    let mut texts = Vec::with_capacity(bodies.len());
    for (&i, body) in order.iter().zip(bodies) {
        let (shard, path, _) = &parts[i];
        let not_csv = || {
            RunError::Input(format!(
                "merge: {} is not a sdsweep CSV (not UTF-8 or no header)",
                path.display()
            ))
        };
        let text = std::str::from_utf8(body).map_err(|_| not_csv())?;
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
        let width = head.split(',').count();
        if let Some((n, line)) = rest
            .lines()
            .enumerate()
            .find(|(_, l)| l.split(',').count() != width)
        {
            return Err(RunError::Input(format!(
                "merge: {}: row {} has {} fields, the header {width} ('{line}'); allowed: whole rows",
                path.display(),
                n + 1,
                line.split(',').count()
            )));
        }
        let samples_kind = head.split(',').any(|c| c == "k");
        rows.lanes(
            path,
            shard,
            samples_kind,
            rest.lines()
                .map(|l| l.split(',').nth(rows.lane_column)?.parse().ok()),
        )?;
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

/// The float64 rows of a .npy file written by sdsweep, and its column count.
fn read_npy<'a>(path: &Path, b: &'a [u8]) -> Result<(usize, &'a [u8]), RunError> {
    let bad = || {
        RunError::Input(format!(
            "merge: {} is not a float64 .npy matrix",
            path.display()
        ))
    };
    if b.len() < 10 || &b[..6] != b"\x93NUMPY" {
        return Err(bad());
    }
    let hlen = usize::from(u16::from_le_bytes([b[8], b[9]]));
    let header = b
        .get(10..10 + hlen)
        .and_then(|h| std::str::from_utf8(h).ok())
        .ok_or_else(bad)?;
    if !header.contains("'descr': '<f8'") {
        return Err(bad());
    }
    let cols = header
        .split("'shape': (")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .and_then(|s| s.split(',').nth(1))
        .and_then(|c| c.trim().parse().ok())
        .ok_or_else(bad)?;
    let data = &b[10 + hlen..];
    if cols == 0 || !data.len().is_multiple_of(8 * cols) {
        return Err(RunError::Input(format!(
            "merge: {}: {} data bytes are not whole rows of {cols} float64; allowed: whole shards",
            path.display(),
            data.len()
        )));
    }
    Ok((cols, data))
}

/// Adds the density grids of shards (each H x W counts as float64).
fn merge_density(
    out: &Path,
    shards: &[&PathBuf],
    bodies: &[Vec<u8>],
    grid: &crate::output::manifest::DensityOutput,
) -> Result<(), RunError> {
    let mut sum = vec![0.0f64; grid.width * grid.height];
    for (path, body) in shards.iter().zip(bodies) {
        let (cols, data) = read_npy(path, body)?;
        if cols != grid.width || data.len() != 8 * sum.len() {
            return Err(RunError::Input(format!(
                "merge: {} is not a {}x{} density grid; allowed: the density grids of one sweep's shards",
                path.display(),
                grid.width,
                grid.height
            )));
        }
        for (s, c) in sum.iter_mut().zip(data.chunks_exact(8)) {
            *s += f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        }
    }
    crate::output::npy::write_matrix(out, grid.height, grid.width, &sum).map_err(RunError::runtime)
}

/// Joins .npy shards: the same columns, rows in shard order, lanes checked.
fn merge_npy(
    out: &Path,
    parts: &[(Shard, &PathBuf, Manifest)],
    order: &[usize],
    bodies: &[Vec<u8>],
    rows: &RowCheck,
) -> Result<(), RunError> {
    let f64_at = |c: &[u8]| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
    let mut tables = Vec::with_capacity(bodies.len());
    for (&i, body) in order.iter().zip(bodies) {
        let (shard, path, _) = &parts[i];
        let (cols, data) = read_npy(path, body)?;
        if let Some((want, _)) = tables.first()
            && cols != *want
        {
            return Err(RunError::Input(format!(
                "merge: {} has {cols} columns, the first shard {want}; allowed: files of one kind",
                path.display()
            )));
        }
        // After the axes, a samples table has lane, k, x, y, mode (5
        // columns); a summary has 6 or more.
        let samples_kind = cols == rows.lane_column + 5;
        rows.lanes(
            path,
            shard,
            samples_kind,
            data.chunks_exact(8 * cols)
                .map(|r| Some(f64_at(&r[8 * rows.lane_column..]))),
        )?;
        tables.push((cols, data));
    }
    let cols = tables.first().map_or(0, |t| t.0);
    let mut w = crate::output::npy::NpyWriter::create(out, cols).map_err(RunError::runtime)?;
    let mut row = Vec::with_capacity(cols);
    for (_, data) in tables {
        for r in data.chunks_exact(8 * cols) {
            row.clear();
            row.extend(r.chunks_exact(8).map(f64_at));
            w.row(&row).map_err(RunError::runtime)?;
        }
    }
    w.commit().map_err(RunError::runtime)
}
