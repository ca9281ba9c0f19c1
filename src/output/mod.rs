//! Output: files that appear whole or not at all, typed rows as CSV in
//! round-trip precision or .npy float64 (and CSV read back by column
//! name), JSON.

pub mod manifest;
pub mod npy;
pub mod rows;
pub mod temp;

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The path names a directory.
    #[error("{flag} {path}: is a directory; allowed: a file path in an existing directory")]
    IsDirectory {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
    },
    /// The parent directory does not exist.
    #[error(
        "{flag} {path}: directory {parent} does not exist; allowed: a file path in an existing directory"
    )]
    NoParent {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
        /// The directory the file would be created in.
        parent: PathBuf,
    },
    /// A file cannot be created in the parent directory.
    #[error(
        "{flag} {path}: cannot create a file in {parent} ({reason}); allowed: a file path in a writable directory"
    )]
    NotWritable {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
        /// The directory the file would be created in.
        parent: PathBuf,
        /// The operating system's error from the trial create.
        reason: String,
    },
    /// The path exists and is not a regular file (a device, pipe, socket).
    #[error("{flag} {path}: is not a regular file; allowed: a new or regular file")]
    NotRegular {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
    },
    /// Two outputs of one run, or an output and an input, on one path.
    #[error("{flag} {path}: is also {other}; allowed: a different path for each file")]
    SamePath {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
        /// What else the path is (`the file of --out`).
        other: String,
    },
    /// The file has an extension we do not write.
    #[error("{flag} {path}: unsupported file type; allowed: {allowed}")]
    BadExtension {
        /// The flag that named the file (`--out`).
        flag: String,
        /// The path given.
        path: PathBuf,
        /// The file types accepted, in words (`a .csv file`).
        allowed: &'static str,
    },
    /// An I/O failure while writing.
    #[error("writing {path}: {source}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A table read back lacks a column its reader needs.
    #[error("column '{column}' missing in {path}; columns are {columns}")]
    MissingColumn {
        /// The column asked for.
        column: String,
        /// The file read.
        path: PathBuf,
        /// The columns it has, comma-separated.
        columns: String,
    },
    /// A CSV file could not be read back.
    #[error("reading {path}: {source}")]
    Read {
        /// The file read.
        path: PathBuf,
        /// What went wrong (I/O, not UTF-8).
        source: csv::Error,
    },
}

/// Checks, before any work, that `path` can take an output file: not a
/// directory or another non-regular file, its directory exists and a file
/// can be created there (an exclusive temporary is made and removed), its
/// extension is one of `extensions` (empty: any).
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
    // A link is replaced by the rename, never followed: allowed. A device
    // or pipe would be replaced too (`--out /dev/null` as root): refused.
    if let Ok(meta) = std::fs::symlink_metadata(path)
        && !meta.is_file()
        && !meta.file_type().is_symlink()
    {
        return Err(OutputError::NotRegular {
            flag: flag.to_string(),
            path: path.to_path_buf(),
        });
    }
    probe_dir(&parent).map_err(|e| OutputError::NotWritable {
        flag: flag.to_string(),
        path: path.to_path_buf(),
        parent,
        reason: e.kind().to_string(),
    })
}

/// Creates and removes an exclusive temporary in `dir`: whether outputs can
/// be written there, found before any work.
pub fn probe_dir(dir: &Path) -> std::io::Result<()> {
    let (file, temp) = temp::create(&dir.join("sdsweep-probe"))?;
    drop(file);
    temp::discard(&temp);
    Ok(())
}

/// What identifies a file path for "the same file": the canonical parent
/// directory and the file name; None when the parent does not resolve.
fn identity(path: &Path) -> Option<PathBuf> {
    let parent = std::fs::canonicalize(parent_dir(path)).ok()?;
    Some(parent.join(path.file_name()?))
}

/// Whether `a` and `b` name one file: the same canonical path, or two
/// existing names (hard links) of one inode.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if identity(a).is_some_and(|x| Some(x) == identity(b)) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// Checks that no two of a run's outputs (each named by its flag) are one
/// file: they would overwrite each other.
pub fn check_distinct(outputs: &[(String, PathBuf)]) -> Result<(), OutputError> {
    for (i, (flag, path)) in outputs.iter().enumerate() {
        if let Some((other, _)) = outputs[..i].iter().find(|(_, q)| same_file(path, q)) {
            return Err(OutputError::SamePath {
                flag: flag.clone(),
                path: path.clone(),
                other: format!("the file of {other}"),
            });
        }
    }
    Ok(())
}

/// An output and, after it, the manifest written beside it, each with the
/// flag that names it: what [`check_distinct`] takes.
pub fn with_manifests(outputs: &[(&str, &Path)]) -> Vec<(String, PathBuf)> {
    let mut all: Vec<(String, PathBuf)> = outputs
        .iter()
        .map(|(f, p)| (f.to_string(), p.to_path_buf()))
        .collect();
    for (flag, path) in outputs {
        all.push((
            format!("{flag}'s manifest"),
            manifest::Manifest::path_for(path),
        ));
    }
    all
}

/// Removes dead runs' temporaries of `targets` (kill -9 leaves them) and
/// says so on stderr.
pub fn remove_stale_temporaries(targets: &[&Path]) {
    let (n, bytes) = temp::remove_stale(targets);
    if n > 0 {
        eprintln!("sdsweep: removed {n} temporary files ({bytes} bytes) left by killed runs");
    }
}

use temp::parent_dir;

/// The permissions a finished output gets: what `File::create` gives
/// (0o666 less the umask), read from /proc (umask(2) would change it for
/// every thread); 0o644 where it cannot be read.
#[cfg(unix)]
fn finished_mode() -> u32 {
    static MODE: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    *MODE.get_or_init(|| {
        let umask = std::fs::read_to_string("/proc/self/status")
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix("Umask:"))
                    .and_then(|v| u32::from_str_radix(v.trim(), 8).ok())
            })
            .unwrap_or(0o022);
        0o666 & !umask
    })
}

/// A file written under an exclusive temporary name beside its target and
/// renamed into place by [`AtomicFile::commit`] after an fsync (at the
/// commit of the [`OutputSet`] when one is open on this thread); dropped
/// uncommitted, it leaves nothing behind.
pub struct AtomicFile {
    target: PathBuf,
    temp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Opens a fresh temporary for `target`: created exclusively (never an
    /// existing file, never through a link), under an unpredictable name.
    pub fn create(target: &Path) -> Result<Self, OutputError> {
        let (file, temp) = temp::create(target).map_err(|source| OutputError::Io {
            path: target.to_path_buf(),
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

    /// Flushes and fsyncs the temporary and gives it its final permissions.
    fn finish(&mut self) -> Result<(), OutputError> {
        let io = |source| OutputError::Io {
            path: self.target.clone(),
            source,
        };
        let writer = self.writer.take().expect("commit runs once");
        let file = writer.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            file.set_permissions(std::fs::Permissions::from_mode(finished_mode()))
                .map_err(io)?;
        }
        Ok(())
    }

    /// Flushes, fsyncs and renames the file into place; with an
    /// [`OutputSet`] open on this thread, the rename waits for the set's
    /// commit.
    pub fn commit(mut self) -> Result<(), OutputError> {
        self.finish()?;
        let (temp, target) = (
            std::mem::take(&mut self.temp),
            std::mem::take(&mut self.target),
        );
        match set::stage(temp, target) {
            None => Ok(()),
            Some((temp, target)) => persist(&temp, &target),
        }
    }

    /// Like [`AtomicFile::commit`] but renames now, open set or not: for
    /// files that must survive a failed run (a run directory's chunks).
    pub fn commit_now(mut self) -> Result<(), OutputError> {
        self.finish()?;
        let (temp, target) = (
            std::mem::take(&mut self.temp),
            std::mem::take(&mut self.target),
        );
        persist(&temp, &target)
    }

    /// Writes a whole file at once (through the open [`OutputSet`], if any).
    pub fn write_all(target: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        Self::filled(target, bytes)?.commit()
    }

    /// Writes a whole file at once and renames it now.
    pub fn write_all_now(target: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        Self::filled(target, bytes)?.commit_now()
    }

    fn filled(target: &Path, bytes: &[u8]) -> Result<Self, OutputError> {
        let mut f = AtomicFile::create(target)?;
        f.writer()
            .write_all(bytes)
            .map_err(|source| OutputError::Io {
                path: target.to_path_buf(),
                source,
            })?;
        Ok(f)
    }
}

fn persist(temp: &Path, target: &Path) -> Result<(), OutputError> {
    temp::persist(temp, target).map_err(|source| {
        temp::discard(temp);
        OutputError::Io {
            path: target.to_path_buf(),
            source,
        }
    })?;
    sync_dir(&parent_dir(target));
    Ok(())
}

/// Makes a rename durable (best effort: not every system can fsync a
/// directory).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            temp::discard(&self.temp);
        }
    }
}

/// The files of one run, committed together or not at all: while an
/// `OutputSet` is open on a thread, [`AtomicFile::commit`] there fsyncs the
/// file and stages it; [`OutputSet::commit`] renames every staged file once
/// all are written, and a set dropped uncommitted (an error, a panic)
/// removes them all. Manifests and PNGs join through the same commit.
pub struct OutputSet {
    /// Tied to its thread (the staging list is per thread).
    _thread: std::marker::PhantomData<*const ()>,
}

mod set {
    use std::cell::RefCell;
    use std::path::PathBuf;

    thread_local! {
        /// (temporary, target) of every staged file, while a set is open.
        pub(super) static STAGED: RefCell<Option<Vec<(PathBuf, PathBuf)>>> =
            const { RefCell::new(None) };
    }

    /// Stages a finished file in the open set; gives it back when none is open.
    pub(super) fn stage(temp: PathBuf, target: PathBuf) -> Option<(PathBuf, PathBuf)> {
        STAGED.with(|s| match s.borrow_mut().as_mut() {
            Some(list) => {
                list.push((temp, target));
                None
            }
            None => Some((temp, target)),
        })
    }
}

impl OutputSet {
    /// Opens the set of this thread's run. One at a time.
    pub fn begin() -> OutputSet {
        set::STAGED.with(|s| {
            let mut s = s.borrow_mut();
            assert!(s.is_none(), "one OutputSet per thread at a time");
            *s = Some(Vec::new());
        });
        OutputSet {
            _thread: std::marker::PhantomData,
        }
    }

    /// Where a staged output can be read before the commit (the PNG of a
    /// bifurcation is drawn from its CSV): its temporary, else `target`.
    pub fn readable(target: &Path) -> PathBuf {
        set::STAGED.with(|s| {
            s.borrow()
                .iter()
                .flatten()
                .rev()
                .find(|(_, t)| t == target)
                .map_or_else(|| target.to_path_buf(), |(temp, _)| temp.clone())
        })
    }

    /// Renames every staged file into place and returns their targets. A
    /// target that turned into a directory since the up-front checks fails
    /// the commit before anything is renamed.
    pub fn commit(self) -> Result<Vec<PathBuf>, OutputError> {
        let all = set::STAGED
            .with(|s| s.borrow_mut().take())
            .unwrap_or_default();
        if let Some((_, target)) = all.iter().find(|(_, t)| t.is_dir()) {
            let err = OutputError::IsDirectory {
                flag: "output".into(),
                path: target.clone(),
            };
            for (temp, _) in &all {
                temp::discard(temp);
            }
            return Err(err);
        }
        let mut done = Vec::with_capacity(all.len());
        let mut rest = all.into_iter();
        while let Some((temp, target)) = rest.next() {
            if let Err(e) = persist(&temp, &target) {
                for (temp, _) in rest {
                    temp::discard(&temp);
                }
                return Err(e);
            }
            done.push(target);
        }
        Ok(done)
    }
}

impl Drop for OutputSet {
    fn drop(&mut self) {
        let staged = set::STAGED.with(|s| s.borrow_mut().take());
        for (temp, _) in staged.into_iter().flatten() {
            temp::discard(&temp);
        }
    }
}

/// Appends `v` in round-trip precision (Rust's shortest exact form).
pub fn push_f64(line: &mut String, v: f64) {
    use std::fmt::Write as _;
    let _ = write!(line, "{v:?}");
}
