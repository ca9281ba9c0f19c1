//! A chunk's density grid as a run directory keeps it: a line naming the
//! grid's shape and ranges, then the CSV table `cell,count,stuck` of its
//! non-empty bins, written as typed rows and read back by column name.

use crate::output::rows::{ColumnType, Columns, CsvRows, Format, RowEncoder};
use crate::sweep::density::DensityGrid;
use std::path::Path;

/// The line that names a grid's shape and ranges; a chunk's grid must
/// repeat it to be added.
fn shape_line(grid: &DensityGrid) -> String {
    format!(
        "density {}x{} param {}:{} x {}:{}",
        grid.nx, grid.ny, grid.param_range.0, grid.param_range.1, grid.x_range.0, grid.x_range.1
    )
}

/// The columns of a grid's cell table: a bin, its count, and how many of
/// those samples were stuck.
fn cell_columns() -> Columns {
    Columns::new()
        .with("cell", ColumnType::Count)
        .with("count", ColumnType::Count)
        .with("stuck", ColumnType::Count)
}

/// `grid` as a chunk file's text.
pub(super) fn write(grid: &DensityGrid) -> Vec<u8> {
    let columns = cell_columns();
    let mut text = shape_line(grid).into_bytes();
    text.push(b'\n');
    text.extend(columns.csv_header());
    let mut cells = RowEncoder::new(columns, Format::Csv);
    for (cell, (&c, &s)) in grid.counts.iter().zip(&grid.stuck).enumerate() {
        if c > 0 {
            cells.count(cell as u64);
            cells.count(u64::from(c));
            cells.count(u64::from(s));
            cells.end_row();
        }
    }
    text.extend(cells.take());
    text
}

/// Adds to `grid` a grid [`write`] wrote, its cells found by column
/// name; refuses one of another shape or range, or a malformed row.
pub(super) fn add(grid: &mut DensityGrid, text: &[u8]) -> Result<(), String> {
    let (shape, cells) = match text.iter().position(|&b| b == b'\n') {
        Some(n) => (&text[..n], &text[n + 1..]),
        None => (text, &[][..]),
    };
    let mine = shape_line(grid);
    if shape != mine.as_bytes() {
        return Err(format!(
            "density grid `{}`, expected `{mine}`",
            String::from_utf8_lossy(shape)
        ));
    }
    let table = CsvRows::from_reader(cells, Path::new("the density grid"))
        .map_err(|e| format!("density grid without its cell table ({e})"))?;
    let column = |name| {
        table
            .column(name)
            .map_err(|e| format!("density grid without its cell table ({e})"))
    };
    let (cell, count, stuck) = (column("cell")?, column("count")?, column("stuck")?);
    let width = table.names().len();
    for row in table.rows() {
        let row = row.map_err(|e| format!("density grid: {e}"))?;
        let count_in = |col: usize| row.get(col).and_then(|v| v.parse::<u32>().ok());
        let cell = row.get(cell).and_then(|v| v.parse::<usize>().ok());
        match (row.len(), cell, count_in(count), count_in(stuck)) {
            (n, Some(cell), Some(c), Some(s))
                if n == width && cell < grid.counts.len() && s <= c =>
            {
                grid.counts[cell] += c;
                grid.stuck[cell] += s;
            }
            _ => return Err(format!("density grid line `{}`", row.line())),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> DensityGrid {
        let mut g = DensityGrid::new(4, 3, (0.0, 1.0), (-1.0, 1.0));
        g.add(0.1, 0.5, true);
        g.add(0.1, 0.5, false);
        g.add(0.9, -0.9, false);
        g
    }

    #[test]
    fn a_grid_reads_back_from_its_text_as_itself() {
        let g = grid();
        let text = write(&g);
        assert_eq!(
            String::from_utf8(text.clone()).unwrap(),
            "density 4x3 param 0:1 x -1:1\ncell,count,stuck\n3,1,0\n8,2,1\n"
        );
        let mut sum = g.empty_like();
        add(&mut sum, &text).unwrap();
        add(&mut sum, &text).unwrap();
        assert_eq!(sum.counts[8], 4);
        assert_eq!(sum.stuck[8], 2);
        assert_eq!(sum.total(), 2 * g.total());
    }

    #[test]
    fn another_shape_a_missing_column_or_a_bad_row_is_refused() {
        let g = grid();
        let other = DensityGrid::new(5, 3, (0.0, 1.0), (-1.0, 1.0));
        let e = add(&mut other.clone(), &write(&g)).unwrap_err();
        assert!(e.contains("expected `density 5x3"), "{e}");
        let no_header = b"density 4x3 param 0:1 x -1:1\n3,1,0\n";
        let e = add(&mut g.empty_like(), no_header).unwrap_err();
        assert!(e.contains("column 'cell' missing"), "{e}");
        for bad in ["12,1,0", "3,1,2", "3,x,0", "3,1,0,7"] {
            let text = format!("density 4x3 param 0:1 x -1:1\ncell,count,stuck\n{bad}\n");
            let e = add(&mut g.empty_like(), text.as_bytes()).unwrap_err();
            assert_eq!(e, format!("density grid line `{bad}`"));
        }
    }
}
