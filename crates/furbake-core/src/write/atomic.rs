//! Atomic file replacement: temporary file in the destination's folder, fsync, rename.
//! [`write_atomically_segmented`] fills the temporary file piece by piece (segments.rs),
//! so a large output's bytes are written once, into the page cache, with no buffer of their own.
//!
//! Nothing is lost and nothing is left behind:
//! - a reader never sees half a file: the destination changes only by `rename`;
//! - a failed write removes its temporary file (tempfile deletes it on drop);
//! - an interrupted one (SIGINT, SIGTERM, SIGHUP) removes it too, if the program installs
//!   [`cleanup_and_exit`] as its signal handler (the `furbake` binary does): every temporary file
//!   in flight is registered here, and once the handler runs no new one is created or renamed;
//! - SIGKILL (or a power cut) runs no code at all. Temporary files are therefore named
//!   `.furbake-<pid>-<random>.tmp`, and every write first removes the ones in its folder whose
//!   process is gone (on Linux, where `/proc` tells; elsewhere they stay until removed by hand).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, SystemTime};

use crate::error::{Error, Result};
use crate::segments::Segment;

/// Temporary files being written now.
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Set once [`cleanup_and_exit`] runs: no temporary file is created or renamed after that.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// A stale temporary file is removed only when it is at least this old, as well as orphaned:
/// a live writer whose process id this one cannot see (another PID namespace on a shared
/// folder) keeps touching its file.
const STALE_AGE: Duration = Duration::from_secs(60);

const PREFIX: &str = ".furbake-";
const SUFFIX: &str = ".tmp";

fn in_flight() -> MutexGuard<'static, Vec<PathBuf>> {
    IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner())
}

fn interrupted() -> std::io::Error {
    std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted")
}

pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    replace_atomically(path, |mut file| file.write_all(bytes))
}

/// Write a file of `len` bytes made of `segments` (segments.rs: filled piece by piece,
/// in parallel, each byte written once), then replace `path` with it like
/// [`write_atomically`]. A full disk is an error of the write, never a signal.
pub fn write_atomically_segmented(path: &Path, len: usize, segments: &[Segment<'_>]) -> Result<()> {
    replace_atomically(path, |file| crate::segments::write_all(file, len, segments))
}

/// A new temporary file beside `path`, registered for the signal handler.
fn create_temp(path: &Path) -> std::io::Result<(tempfile::NamedTempFile, PathBuf)> {
    let dir = folder_of(path);
    remove_stale_temp_files(dir);
    let mut registry = in_flight();
    if INTERRUPTED.load(Ordering::SeqCst) {
        return Err(interrupted());
    }
    let prefix = format!("{PREFIX}{}-", std::process::id());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(SUFFIX);
    // tempfile's default is 0600; an output is an ordinary file: 0666 less the umask.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o666));
    }
    let tmp = builder.tempfile_in(dir)?;
    registry.push(tmp.path().to_path_buf());
    // A replaced file keeps its permissions.
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_file() {
            tmp.as_file().set_permissions(meta.permissions())?;
        }
    }
    let tmp_path = tmp.path().to_path_buf();
    Ok((tmp, tmp_path))
}

fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The temporary file, its registration for the signal handler, its permissions, fsync, rename
/// and cleanup around `write`, which writes the temporary file's contents.
fn replace_atomically(path: &Path, write: impl FnOnce(&File) -> std::io::Result<()>) -> Result<()> {
    write_group_atomically(vec![(
        path.to_path_buf(),
        Box::new(write) as GroupWrite<'_>,
    )])
}

/// How one file of a group is written into its temporary file.
pub type GroupWrite<'a> = Box<dyn FnOnce(&File) -> std::io::Result<()> + 'a>;

/// A file of `len` bytes made of `segments` (see [`write_atomically_segmented`]), as one file
/// of a group.
pub fn segmented<'a>(len: usize, segments: Vec<Segment<'a>>) -> GroupWrite<'a> {
    Box::new(move |file| crate::segments::write_all(file, len, &segments))
}

/// Bytes as one file of a group.
pub fn bytes<'a>(bytes: &'a [u8]) -> GroupWrite<'a> {
    Box::new(move |mut file| file.write_all(bytes))
}

/// Write several files as one group: each into its own temporary file beside its destination,
/// synced, and only once all are complete, all renamed into place under the registry's lock
/// (which the signal handler takes too), so an interrupt or a failure leaves either the whole
/// group or none of it. A `.gltf` with its `.bin` and images is one group.
pub fn write_group_atomically(files: Vec<(PathBuf, GroupWrite<'_>)>) -> Result<()> {
    // (destination, temporary file, its path as registered)
    let mut temps: Vec<(PathBuf, tempfile::NamedTempFile, PathBuf)> = Vec::new();
    let unregister = |temps: &[(PathBuf, tempfile::NamedTempFile, PathBuf)]| {
        in_flight().retain(|p| !temps.iter().any(|(_, _, t)| t == p));
    };
    for (path, write) in files {
        let err = |source| Error::Write {
            path: path.clone(),
            source,
        };
        let step = create_temp(&path).map_err(err).and_then(|(tmp, tmp_path)| {
            let written = write(tmp.as_file()).and_then(|()| tmp.as_file().sync_all());
            temps.push((path.clone(), tmp, tmp_path));
            written.map_err(err)
        });
        if let Err(e) = step {
            // Dropping the temporary files deletes them.
            unregister(&temps);
            return Err(e);
        }
    }
    let registry = in_flight();
    if INTERRUPTED.load(Ordering::SeqCst) {
        drop(registry);
        let path = temps.first().map(|t| t.0.clone()).unwrap_or_default();
        unregister(&temps);
        return Err(Error::Write {
            path,
            source: interrupted(),
        });
    }
    let mut folders = Vec::new();
    let mut result = Ok(());
    let mut registered = Vec::new();
    // Files this group put where nothing was: removed again if a later rename fails.
    let mut created = Vec::new();
    for (path, tmp, tmp_path) in temps {
        registered.push(tmp_path);
        if result.is_err() {
            continue; // dropped: deleted
        }
        let existed = std::fs::symlink_metadata(&path).is_ok();
        match tmp.persist(&path) {
            Ok(_) => {
                if !existed {
                    created.push(path.clone());
                }
                let dir = folder_of(&path).to_path_buf();
                if !folders.contains(&dir) {
                    folders.push(dir);
                }
            }
            Err(e) => {
                result = Err(Error::Write {
                    path: path.clone(),
                    source: e.error,
                })
            }
        }
    }
    if result.is_err() {
        for path in &created {
            let _ = std::fs::remove_file(path);
        }
    }
    drop(registry);
    in_flight().retain(|p| !registered.contains(p));
    for dir in folders {
        sync_dir(&dir);
    }
    result
}

/// Make the rename durable (best effort: not every platform can open a folder).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Remove every temporary file in flight and exit with `code`, holding the registry so that no
/// other thread creates or renames one meanwhile. For a signal handler (it runs on a normal
/// thread with `ctrlc`, so locking is allowed).
pub fn cleanup_and_exit(code: i32) -> ! {
    INTERRUPTED.store(true, Ordering::SeqCst);
    let registry = in_flight();
    for p in registry.iter() {
        let _ = std::fs::remove_file(p);
    }
    std::process::exit(code)
}

/// The process id in a temporary file name of ours, `.furbake-<pid>-<random>.tmp`.
fn owner_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(PREFIX)?.strip_suffix(SUFFIX)?;
    let (pid, random) = rest.split_once('-')?;
    if random.is_empty() {
        return None;
    }
    pid.parse().ok()
}

/// Remove temporary files left in `dir` by furbake processes that no longer exist (killed with
/// SIGKILL mid-write). Best effort, Linux only (`/proc` says whether a process exists).
pub fn remove_stale_temp_files(dir: &Path) {
    let proc_root = Path::new("/proc");
    if !proc_root.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(owner_pid) else {
            continue;
        };
        if pid == me || proc_root.join(pid.to_string()).exists() {
            continue;
        }
        let Ok(meta) = entry.metadata() else {
            continue;
        };
        let old = meta
            .modified()
            .ok()
            .and_then(|m| SystemTime::now().duration_since(m).ok())
            .is_some_and(|age| age >= STALE_AGE);
        if meta.is_file() && old {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_only_our_temp_names() {
        assert_eq!(owner_pid(".furbake-123-abc.tmp"), Some(123));
        assert_eq!(owner_pid(".furbake-abc.tmp"), None);
        assert_eq!(owner_pid(".furbake-123-.tmp"), None);
        assert_eq!(owner_pid("furbake-123-abc.tmp"), None);
        assert_eq!(owner_pid(".furbake-123-abc.glb"), None);
    }

    #[test]
    fn writes_replace_and_leave_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.glb");
        write_atomically(&out, b"first").unwrap();
        write_atomically(&out, b"second").unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"second");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = std::fs::metadata(&out).unwrap().permissions().mode();
            assert_ne!(
                mode & 0o044,
                0,
                "an output must not be private to its owner: {mode:o}"
            );
            std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
            write_atomically(&out, b"third").unwrap();
            let mode = std::fs::metadata(&out).unwrap().permissions().mode();
            assert_eq!(mode & 0o777, 0o640, "a replaced file keeps its permissions");
        }
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.glb")]);
        assert!(!in_flight().iter().any(|p| p.starts_with(dir.path())));
    }

    #[test]
    fn a_filled_write_replaces_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("a.glb");
        write_atomically(&out, b"an older file").unwrap();
        let len = (1 << 20) + 12;
        let pattern = |offset: usize| {
            move |bytes: &mut [u8]| {
                for (i, b) in bytes.iter_mut().enumerate() {
                    *b = ((offset + i) % 251) as u8;
                }
            }
        };
        let segments = [
            Segment::filled(0, 1 << 19, pattern(0)),
            Segment::filled(1 << 19, len - (1 << 19), pattern(1 << 19)),
        ];
        write_atomically_segmented(&out, len, &segments).unwrap();
        let back = std::fs::read(&out).unwrap();
        assert_eq!(back.len(), len);
        assert!(back.iter().enumerate().all(|(i, &b)| b == (i % 251) as u8));
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.glb")]);
    }

    #[test]
    fn a_failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        // The destination is a non-empty folder: the rename fails.
        let out = dir.path().join("busy");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("x"), b"x").unwrap();
        assert!(write_atomically(&out, b"data").is_err());
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("busy")]);
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn removes_old_orphans_only() {
        let dir = tempfile::tempdir().unwrap();
        // pid_max is at most 2^22 on Linux: this process cannot exist.
        let orphan = dir.path().join(".furbake-4294967-x1.tmp");
        let fresh_orphan = dir.path().join(".furbake-4294967-x2.tmp");
        let live = dir
            .path()
            .join(format!(".furbake-{}-x3.tmp", std::process::id()));
        let other = dir.path().join(".furbake-x4.tmp");
        for p in [&orphan, &fresh_orphan, &live, &other] {
            std::fs::write(p, b"x").unwrap();
        }
        let past = SystemTime::now() - Duration::from_secs(3600);
        for p in [&orphan, &live, &other] {
            std::fs::File::options()
                .write(true)
                .open(p)
                .unwrap()
                .set_modified(past)
                .unwrap();
        }
        remove_stale_temp_files(dir.path());
        assert!(!orphan.exists());
        assert!(fresh_orphan.exists() && live.exists() && other.exists());
    }
}
