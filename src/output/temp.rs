//! Temporary files: created exclusively (O_EXCL: never an existing file, never
//! through a planted link) under unpredictable names beside their targets,
//! registered while they live so that a signal or a failure removes them, and
//! named after their writer (pid and host) so that a later run can tell a
//! dead writer's leftovers (kill -9) from a live run's file.
//!
//! A temporary of `DIR/NAME` is `DIR/.NAME.PID-HOST.RANDOM.partial`, RANDOM
//! 64 bits from the OS.

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// Every temporary this process has open and not yet renamed or removed.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

const SUFFIX: &str = ".partial";

/// The directory a file lives in (`.` for a bare name).
pub(crate) fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The target's file name as temporaries carry it: cut to 120 bytes so the
/// temporary's name stays within the 255 bytes file systems allow.
fn stem(target: &Path) -> String {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let mut end = name.len().min(120);
    while !name.is_char_boundary(end) {
        end -= 1;
    }
    name[..end].to_string()
}

/// This machine's name as temporaries carry it (letters, digits, `-`).
fn host() -> &'static str {
    static HOST: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    HOST.get_or_init(|| {
        let raw = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .or_else(|_| std::fs::read_to_string("/etc/hostname"))
            .unwrap_or_default();
        let h: String = raw
            .trim()
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
            .take(40)
            .collect();
        if h.is_empty() { "host".into() } else { h }
    })
}

/// 64 unpredictable bits: the OS's random source, or (should it fail) the
/// clock, pid and a counter mixed, which is unique but guessable; exclusive
/// creation keeps even a guessed name safe.
fn random_tag() -> u64 {
    getrandom::u64().unwrap_or_else(|_| {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let t = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        let c = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut h = 0xcbf2_9ce4_8422_2325u64;
        for v in [t, u64::from(std::process::id()), c] {
            h = (h ^ v).wrapping_mul(0x0100_0000_01b3).rotate_left(29);
        }
        h
    })
}

/// Creates a fresh temporary for `target` beside it: exclusively, readable
/// and writable by the owner only, registered until [`persist`] or
/// [`discard`]. The registry lock is held across the creation, so a signal
/// never misses a file that exists.
pub(crate) fn create(target: &Path) -> io::Result<(File, PathBuf)> {
    let dir = parent_dir(target);
    let stem = stem(target);
    let mut live = live();
    for _ in 0..64 {
        let temp = dir.join(format!(
            ".{stem}.{}-{}.{:016x}{SUFFIX}",
            std::process::id(),
            host(),
            random_tag()
        ));
        let mut o = OpenOptions::new();
        o.write(true).create_new(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            o.mode(0o600);
        }
        match o.open(&temp) {
            Ok(f) => {
                live.push(temp.clone());
                return Ok((f, temp));
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(io::Error::new(
        io::ErrorKind::AlreadyExists,
        "no free temporary name in 64 tries",
    ))
}

/// Renames a temporary onto its target (a link planted at the target is
/// replaced, never followed) and forgets it.
pub(crate) fn persist(temp: &Path, target: &Path) -> io::Result<()> {
    let mut live = live();
    std::fs::rename(temp, target)?;
    live.retain(|p| p != temp);
    Ok(())
}

/// Removes a temporary and forgets it.
pub(crate) fn discard(temp: &Path) {
    let mut live = live();
    let _ = std::fs::remove_file(temp);
    live.retain(|p| p != temp);
}

/// Removes every temporary of this process; the number removed.
pub fn remove_all() -> usize {
    let mut live = live();
    live.drain(..)
        .filter(|p| std::fs::remove_file(p).is_ok())
        .count()
}

/// Installs handlers for SIGINT, SIGTERM (what Slurm sends) and SIGHUP: a
/// thread that, on the first of them, removes every live temporary and exits
/// with 128 + the signal's number (130, 143, 129). Finished files and a run
/// directory's finished chunks stay. kill -9 cannot be caught: see
/// [`remove_stale`].
#[cfg(unix)]
pub fn remove_on_signals() -> io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("sdsweep-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                // Held until exit: no temporary is created or renamed after.
                let mut live = live();
                let n = live
                    .drain(..)
                    .filter(|p| std::fs::remove_file(p).is_ok())
                    .count();
                let name = match sig {
                    SIGINT => "SIGINT",
                    SIGTERM => "SIGTERM",
                    _ => "SIGHUP",
                };
                eprintln!("\nsdsweep: stopped by {name}; removed {n} temporary files");
                std::process::exit(128 + sig);
            }
        })?;
    Ok(())
}

/// Without unix signals there is nothing to install.
#[cfg(not(unix))]
pub fn remove_on_signals() -> io::Result<()> {
    Ok(())
}

/// A temporary's name taken apart: `.STEM.PID-HOST.RANDOM.partial`, or the
/// older `.STEM.PID.partial` (host unknown: taken as this one).
struct TempName<'a> {
    stem: &'a str,
    pid: u32,
    host: Option<&'a str>,
}

fn parse(name: &str) -> Option<TempName<'_>> {
    let rest = name.strip_prefix('.')?.strip_suffix(SUFFIX)?;
    let (head, last) = rest.rsplit_once('.')?;
    if last.len() == 16 && last.bytes().all(|b| b.is_ascii_hexdigit()) {
        let (stem, writer) = head.rsplit_once('.')?;
        let (pid, host) = writer.split_once('-')?;
        Some(TempName {
            stem,
            pid: pid.parse().ok()?,
            host: Some(host),
        })
    } else {
        Some(TempName {
            stem: head,
            pid: last.parse().ok()?,
            host: None,
        })
    }
}

/// Whether process `pid` of this host is alive; true when it cannot be told
/// (no /proc), so that nothing of a live run is ever removed.
fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.join("self").exists() || proc.join(pid.to_string()).exists()
}

/// Removes, in `dir`, the temporaries left by dead writers on this host
/// (kill -9, a crash) whose target name `wanted` accepts; another host's
/// temporaries (a shared file system) and live processes' are kept. Returns
/// the number of files and bytes removed.
pub fn remove_stale_in(dir: &Path, wanted: &dyn Fn(&str) -> bool) -> (usize, u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (0, 0);
    };
    let (mut n, mut bytes) = (0, 0);
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(t) = name.to_str().and_then(parse) else {
            continue;
        };
        let ours = t.host.is_none_or(|h| h == host());
        if !wanted(t.stem) || !ours || t.pid == std::process::id() || alive(t.pid) {
            continue;
        }
        // Only plain files: a link or directory under such a name is left.
        let Ok(meta) = std::fs::symlink_metadata(entry.path()) else {
            continue;
        };
        if meta.is_file() && std::fs::remove_file(entry.path()).is_ok() {
            n += 1;
            bytes += meta.len();
        }
    }
    (n, bytes)
}

/// Removes the dead writers' temporaries of `targets` (only names derived
/// from them); the number of files and bytes removed.
pub fn remove_stale(targets: &[&Path]) -> (usize, u64) {
    let mut total = (0, 0);
    for target in targets {
        let want = stem(target);
        let (n, b) = remove_stale_in(&parent_dir(target), &|s| s == want);
        total.0 += n;
        total.1 += b;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_to_their_stem_and_writer() {
        let t = parse(".a.csv.123-box-1.0123456789abcdef.partial").unwrap();
        assert_eq!((t.stem, t.pid, t.host), ("a.csv", 123, Some("box-1")));
        let old = parse(".a.csv.manifest.json.77.partial").unwrap();
        assert_eq!(
            (old.stem, old.pid, old.host),
            ("a.csv.manifest.json", 77, None)
        );
        assert!(parse(".a.csv.partial").is_none());
        assert!(parse("a.csv").is_none());
    }

    #[test]
    fn stems_of_long_names_are_cut_on_a_char_boundary() {
        let long = "é".repeat(200);
        let s = stem(Path::new(&long));
        assert!(s.len() <= 120 && s.chars().all(|c| c == 'é'));
    }
}
