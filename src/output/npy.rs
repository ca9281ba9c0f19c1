//! `.npy` files (NumPy's format 1.0): a little-endian float64 array that
//! `numpy.load` reads directly. Rows stream in; the shape in the header is
//! patched when the file is finished, so the row count need not be known.

use super::{AtomicFile, OutputError};
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Header bytes, fixed so the shape can be rewritten in place (a multiple of
/// 64 as NumPy recommends).
const HEADER_LEN: usize = 128;

fn header(rows: u64, cols: usize) -> Vec<u8> {
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({rows}, {cols}), }}");
    let mut h = b"\x93NUMPY\x01\x00".to_vec();
    let body_len = HEADER_LEN - h.len() - 2;
    h.extend_from_slice(&(body_len as u16).to_le_bytes());
    let mut body = dict.into_bytes();
    body.resize(body_len - 1, b' ');
    body.push(b'\n');
    h.extend_from_slice(&body);
    h
}

/// A float64 matrix of `cols` columns written row by row.
pub struct NpyWriter {
    file: AtomicFile,
    path: PathBuf,
    cols: usize,
    rows: u64,
}

impl NpyWriter {
    /// Starts `path` with `cols` columns.
    pub fn create(path: &Path, cols: usize) -> Result<Self, OutputError> {
        let mut file = AtomicFile::create(path)?;
        let io = |source| OutputError::Io {
            path: path.to_path_buf(),
            source,
        };
        file.writer().write_all(&header(0, cols)).map_err(io)?;
        Ok(NpyWriter {
            file,
            path: path.to_path_buf(),
            cols,
            rows: 0,
        })
    }

    /// Appends one row (must have `cols` values).
    pub fn row(&mut self, values: &[f64]) -> Result<(), OutputError> {
        debug_assert_eq!(values.len(), self.cols);
        let w = self.file.writer();
        for v in values {
            w.write_all(&v.to_le_bytes())
                .map_err(|source| OutputError::Io {
                    path: self.path.clone(),
                    source,
                })?;
        }
        self.rows += 1;
        Ok(())
    }

    /// Writes the final shape into the header and renames the file into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let io = |source| OutputError::Io {
            path: self.path.clone(),
            source,
        };
        let w = self.file.writer();
        w.flush().map_err(io)?;
        let f = w.get_mut();
        f.seek(SeekFrom::Start(0)).map_err(io)?;
        f.write_all(&header(self.rows, self.cols)).map_err(io)?;
        f.seek(SeekFrom::End(0)).map_err(io)?;
        self.file.commit()
    }
}

/// Writes a whole `rows x cols` float64 matrix (row-major).
pub fn write_matrix(
    path: &Path,
    rows: usize,
    cols: usize,
    data: &[f64],
) -> Result<(), OutputError> {
    let mut w = NpyWriter::create(path, cols)?;
    for r in data.chunks(cols).take(rows) {
        w.row(r)?;
    }
    w.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_128_bytes_and_names_the_shape() {
        let h = header(12345, 6);
        assert_eq!(h.len(), HEADER_LEN);
        let text = String::from_utf8_lossy(&h[10..]);
        assert!(text.contains("'shape': (12345, 6)"), "{text}");
        assert!(text.ends_with('\n'));
    }
}
