//! `.npy` files (NumPy's format 1.0): a little-endian float64 array that
//! `numpy.load` reads directly. Rows stream in; the shape in the header is
//! patched when the file is finished, so the row count need not be known.
//! Read back through `npyz`, NumPy's header grammar (versions 1 to 3, the
//! header a Python dict literal) parsed in full.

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

    /// Appends whole rows already encoded as little-endian float64
    /// ([`crate::output::rows::RowEncoder`] with [`crate::output::rows::Format::Npy`]).
    pub fn rows(&mut self, bytes: &[u8]) -> Result<(), OutputError> {
        let io = |source| OutputError::Io {
            path: self.path.clone(),
            source,
        };
        let row_bytes = 8 * self.cols;
        if row_bytes == 0 || !bytes.len().is_multiple_of(row_bytes) {
            return Err(io(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!(
                    "{} bytes are not whole rows of {} float64",
                    bytes.len(),
                    self.cols
                ),
            )));
        }
        self.file.writer().write_all(bytes).map_err(io)?;
        self.rows += (bytes.len() / row_bytes) as u64;
        Ok(())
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

/// Why bytes are not a .npy float64 matrix as sdsweep writes them.
#[derive(Debug, thiserror::Error)]
pub enum NpyReadError {
    /// No .npy header, or one that does not parse.
    #[error("not a .npy file ({0})")]
    Header(String),
    /// The data is in column-major order.
    #[error(
        "fortran_order is True; allowed: C order (fortran_order False, what NumPy writes by default)"
    )]
    FortranOrder,
    /// Another element type than little-endian float64.
    #[error("dtype {0}; allowed: '<f8' (little-endian float64)")]
    DType(String),
    /// Not two dimensions.
    #[error("shape {0:?}; allowed: a matrix (rows, columns)")]
    Shape(Vec<u64>),
    /// More or fewer data bytes than the shape holds.
    #[error(
        "{bytes} data bytes, the shape ({rows}, {cols}) holds {want}: not whole rows of its float64"
    )]
    Size {
        /// Data bytes after the header.
        bytes: usize,
        /// Rows of the shape.
        rows: u64,
        /// Columns of the shape.
        cols: u64,
        /// Bytes the shape holds.
        want: u128,
    },
}

/// A float64 matrix read from .npy bytes, its data borrowed.
#[derive(Debug, Clone, Copy)]
pub struct NpyMatrix<'a> {
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// `rows x cols` little-endian float64, row-major.
    pub data: &'a [u8],
}

impl NpyMatrix<'_> {
    /// The values, row after row.
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("chunks of 8 bytes")))
    }

    /// The bytes of each row, in order.
    pub fn row_bytes(&self) -> impl Iterator<Item = &[u8]> + '_ {
        self.data.chunks_exact(8 * self.cols.max(1))
    }
}

/// Reads the bytes of a .npy file as a float64 matrix: a header of any
/// version NumPy writes (1.0, 2.0 and 3.0), dtype `'<f8'`, C order, a
/// two-dimensional shape, and exactly the data bytes that shape holds.
pub fn read_matrix(bytes: &[u8]) -> Result<NpyMatrix<'_>, NpyReadError> {
    let mut data = bytes;
    let header =
        npyz::NpyHeader::from_reader(&mut data).map_err(|e| NpyReadError::Header(e.to_string()))?;
    if header.order() == npyz::Order::Fortran {
        return Err(NpyReadError::FortranOrder);
    }
    let descr = header.dtype().descr();
    if descr != "'<f8'" {
        return Err(NpyReadError::DType(descr));
    }
    let &[rows, cols] = header.shape() else {
        return Err(NpyReadError::Shape(header.shape().to_vec()));
    };
    let want = u128::from(rows) * u128::from(cols) * 8;
    if data.len() as u128 != want {
        return Err(NpyReadError::Size {
            bytes: data.len(),
            rows,
            cols,
            want,
        });
    }
    // Both fit: their product is the length of a slice in memory.
    Ok(NpyMatrix {
        rows: rows as usize,
        cols: cols as usize,
        data,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A .npy file of `version` (1, 2 or 3) with the header dict `dict`
    /// and `data`, padded as NumPy pads it.
    fn npy(version: u8, dict: &str, data: &[f64]) -> Vec<u8> {
        let len_bytes = if version == 1 { 2 } else { 4 };
        let mut body = dict.as_bytes().to_vec();
        while !(6 + 2 + len_bytes + body.len() + 1).is_multiple_of(64) {
            body.push(b' ');
        }
        body.push(b'\n');
        let mut b = b"\x93NUMPY".to_vec();
        b.extend_from_slice(&[version, 0]);
        if version == 1 {
            b.extend_from_slice(&(body.len() as u16).to_le_bytes());
        } else {
            b.extend_from_slice(&(body.len() as u32).to_le_bytes());
        }
        b.extend_from_slice(&body);
        for v in data {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b
    }

    const F8_2X3: &str = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";

    #[test]
    fn headers_of_versions_1_2_and_3_read_alike() {
        let data = [1.0, 2.0, 3.0, 4.0, 5.0, f64::NAN];
        for version in [1, 2, 3] {
            let b = npy(version, F8_2X3, &data);
            let m = read_matrix(&b).unwrap_or_else(|e| panic!("version {version}: {e}"));
            assert_eq!((m.rows, m.cols), (2, 3));
            let v: Vec<f64> = m.values().collect();
            assert_eq!(&v[..5], &data[..5]);
            assert!(v[5].is_nan());
            assert_eq!(m.row_bytes().count(), 2);
        }
        // Keys in another order, no trailing comma: still the same dict.
        let b = npy(
            2,
            "{'shape': (2, 3), 'fortran_order': False, 'descr': '<f8'}",
            &data,
        );
        assert_eq!(read_matrix(&b).unwrap().cols, 3);
    }

    #[test]
    fn the_writers_files_read_back() {
        let mut b = header(2, 2);
        for v in [0.5f64, -1.0, 2.0, 1e300] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let m = read_matrix(&b).unwrap();
        assert_eq!((m.rows, m.cols), (2, 2));
        assert_eq!(m.values().collect::<Vec<_>>(), [0.5, -1.0, 2.0, 1e300]);
    }

    #[test]
    fn fortran_order_is_refused() {
        let dict = "{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }";
        let e = read_matrix(&npy(1, dict, &[0.0; 6])).unwrap_err();
        assert!(matches!(e, NpyReadError::FortranOrder), "{e}");
        assert!(e.to_string().contains("fortran_order is True"), "{e}");
    }

    #[test]
    fn another_dtype_is_refused() {
        for descr in ["'>f8'", "'<f4'", "'<i8'"] {
            let dict = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (2, 3), }}");
            let e = read_matrix(&npy(1, &dict, &[0.0; 6])).unwrap_err();
            assert!(
                e.to_string()
                    .starts_with(&format!("dtype {descr}; allowed: '<f8'")),
                "{e}"
            );
        }
    }

    #[test]
    fn other_shapes_sizes_and_non_npy_bytes_are_refused() {
        let one_d = "{'descr': '<f8', 'fortran_order': False, 'shape': (6,), }";
        let e = read_matrix(&npy(1, one_d, &[0.0; 6])).unwrap_err();
        assert!(matches!(e, NpyReadError::Shape(_)), "{e}");
        let e = read_matrix(&npy(1, F8_2X3, &[0.0; 7])).unwrap_err();
        assert!(e.to_string().contains("56 data bytes"), "{e}");
        let e = read_matrix(b"f,lane\n0.5,1\n").unwrap_err();
        assert!(matches!(e, NpyReadError::Header(_)), "{e}");
    }

    #[test]
    fn header_is_128_bytes_and_names_the_shape() {
        let h = header(12345, 6);
        assert_eq!(h.len(), HEADER_LEN);
        let text = String::from_utf8_lossy(&h[10..]);
        assert!(text.contains("'shape': (12345, 6)"), "{text}");
        assert!(text.ends_with('\n'));
    }
}
