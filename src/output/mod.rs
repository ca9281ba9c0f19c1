//! Output: files that appear whole or not at all, CSV rows in round-trip
//! precision, JSON.

pub mod manifest;
pub mod npy;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The path names a directory.
    #[error("{flag} {path}: is a directory; allowed: a file path in an existing directory")]
    IsDirectory { flag: String, path: PathBuf },
    /// The parent directory does not exist.
    #[error(
        "{flag} {path}: directory {parent} does not exist; allowed: a file path in an existing directory"
    )]
    NoParent {
        flag: String,
        path: PathBuf,
        parent: PathBuf,
    },
    /// The file has an extension we do not write.
    #[error("{flag} {path}: unsupported file type; allowed: {allowed}")]
    BadExtension {
        flag: String,
        path: PathBuf,
        allowed: &'static str,
    },
    /// An I/O failure while writing.
    #[error("writing {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Checks, before any work, that `path` can take an output file: not a
/// directory, its directory exists, its extension is one of `extensions`
/// (empty: any).
pub fn check_output_path(
    flag: &str,
    path: &Path,
    extensions: &[&'static str],
    allowed: &'static str,
) -> Result<(), OutputError> {
    if path.is_dir() {
        return Err(OutputError::IsDirectory {
            flag: flag.to_string(),
            path: path.to_path_buf(),
        });
    }
    let parent = parent_dir(path);
    if !parent.is_dir() {
        return Err(OutputError::NoParent {
            flag: flag.to_string(),
            path: path.to_path_buf(),
            parent,
        });
    }
    if !extensions.is_empty() {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if !extensions.iter().any(|e| e.eq_ignore_ascii_case(ext)) {
            return Err(OutputError::BadExtension {
                flag: flag.to_string(),
                path: path.to_path_buf(),
                allowed,
            });
        }
    }
    Ok(())
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// A file written under a temporary name beside its target and renamed into
/// place by [`AtomicFile::commit`] after an fsync; dropped uncommitted, it
/// leaves nothing behind.
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Opens the temporary file for `target`.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let temp = parent_dir(target).join(format!(".{name}.{}.partial", std::process::id()));
        let file = File::create(&temp).map_err(|source| OutputError::Io {
            path: temp.clone(),
            source,
        })?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            temp,
            writer: Some(BufWriter::with_capacity(1 << 20, file)),
        })
    }

    /// The writer of the temporary file.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer
            .as_mut()
            .expect("writer is present until commit")
    }

    /// Flushes, fsyncs and renames the file into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| OutputError::Io { path, source }
        };
        let writer = self.writer.take().expect("commit runs once");
        let file = writer.into_inner().map_err(|e| OutputError::Io {
            path: self.temp.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(io(&self.temp))?;
        std::fs::rename(&self.temp, &self.target).map_err(io(&self.target))?;
        Ok(())
    }

    /// Writes a whole file at once.
    pub fn write_all(target: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        let mut f = AtomicFile::create(target)?;
        f.writer()
            .write_all(bytes)
            .map_err(|source| OutputError::Io {
                path: target.to_path_buf(),
                source,
            })?;
        f.commit()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Appends `v` in round-trip precision (Rust's shortest exact form).
pub fn push_f64(line: &mut String, v: f64) {
    use std::fmt::Write as _;
    let _ = write!(line, "{v:?}");
}
