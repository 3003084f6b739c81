//! Atomic file output: write to a temporary file beside the target, then
//! rename, so a failed run never leaves a half-written artefact.
//!
//! Two kinds of targets are not replaced by the rename:
//! - **a symbolic link** is followed: its target is replaced and the link
//!   stays;
//! - **an existing file that is not a regular file** (`/dev/null`, a
//!   device, a named pipe) is written directly, as a shell redirection
//!   would. A rename would swap the device node for a regular file: run as
//!   root, `--out /dev/null` would turn `/dev/null` into a file that every
//!   later reader of `/dev/null` reads back.
//!
//! The temporary files alive at any moment are kept in a registry, so
//! that a program's signal handler can remove them before it exits
//! ([`remove_temp_files`]); the library installs no handler itself.

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

/// The temporary files of [`write_atomic`] that exist now.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Removes every temporary file of [`write_atomic`] that exists now, and
/// blocks any later one until the process ends: the registry stays locked,
/// so a write in progress on another thread can neither create a new
/// temporary file nor rename one into place. For a signal handler that
/// exits the process right after (SIGINT, SIGTERM); SIGKILL leaves the
/// file behind, nothing can be done about that.
///
/// Returns the paths removed.
pub fn remove_temp_files() -> Vec<PathBuf> {
    let guard = live();
    let removed = guard
        .iter()
        .filter(|p| fs::remove_file(p).is_ok())
        .cloned()
        .collect();
    // Held for the rest of the process (see above).
    std::mem::forget(guard);
    removed
}

/// The temporary files of [`write_atomic`] that exist now (tests).
pub fn temp_files() -> Vec<PathBuf> {
    live().clone()
}

/// A temporary path in the same directory as `path` (so the final rename
/// stays on one file system), unique to this process.
fn temp_path_for(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".to_owned());
    let tmp = format!(".{name}.tmp-{}", std::process::id());
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(tmp),
        _ => PathBuf::from(tmp),
    }
}

/// Writes `bytes` to `path` atomically: the data goes to a temporary file in
/// the same directory, is flushed to disk, and is renamed over `path` (over
/// the final target of a symbolic link). An existing target that is not a
/// regular file (a device such as `/dev/null`, a named pipe) is written
/// directly instead (see the module docs).
///
/// # Errors
/// Any I/O error of creating, writing, syncing or renaming; on error the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    // Follow a symbolic link (and only then: a plain path keeps its
    // spelling, so errors name what the user gave).
    let is_link = fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_symlink());
    let target = if is_link {
        fs::canonicalize(path)?
    } else {
        path.to_owned()
    };
    if let Ok(meta) = fs::metadata(&target)
        && !meta.is_file()
        && !meta.is_dir()
    {
        let mut f = fs::OpenOptions::new().write(true).open(&target)?;
        return f.write_all(bytes);
    }
    let tmp = temp_path_for(&target);
    let result = (|| {
        // Created and registered in one step, renamed and unregistered in
        // another: a signal handler's sweep sees every file that exists.
        let mut f = {
            let mut live = live();
            let f = fs::File::create(&tmp)?;
            live.push(tmp.clone());
            f
        };
        f.write_all(bytes)?;
        f.sync_all()?;
        let mut live = live();
        let renamed = fs::rename(&tmp, &target);
        if renamed.is_ok() {
            live.retain(|p| p != &tmp);
        }
        renamed
    })();
    if result.is_err() {
        let mut live = live();
        let _ = fs::remove_file(&tmp);
        live.retain(|p| p != &tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces() {
        let dir = std::env::temp_dir().join(format!("ehvs-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A named pipe stays a pipe: written to, not renamed over (the same
    /// path as `/dev/null` takes; a pipe in a temporary folder is what a
    /// regression may safely break).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_named_pipe_is_written_not_replaced() {
        use std::os::unix::fs::FileTypeExt as _;
        let dir = std::env::temp_dir().join(format!("ehvs-atomic-fifo-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let fifo = dir.join("pipe.csv");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .is_ok_and(|s| s.success());
        if !made {
            return; // no mkfifo here
        }
        let reader = {
            let f = fifo.clone();
            std::thread::spawn(move || fs::read(f))
        };
        write_atomic(&fifo, b"through the pipe").unwrap();
        assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(reader.join().unwrap().unwrap(), b"through the pipe");
        fs::remove_dir_all(&dir).unwrap();
    }

    /// A symbolic link keeps pointing at its target, whose content is
    /// replaced.
    #[cfg(unix)]
    #[test]
    fn a_symlink_is_followed() {
        let dir = std::env::temp_dir().join(format!("ehvs-atomic-link-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let (target, link) = (dir.join("target.csv"), dir.join("link.csv"));
        fs::write(&target, b"old").unwrap();
        std::os::unix::fs::symlink(&target, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&target).unwrap(), b"new");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_registry_is_empty_after_writes() {
        let dir = std::env::temp_dir().join(format!("ehvs-atomic-reg-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        write_atomic(&dir.join("r.txt"), b"x").unwrap();
        assert!(!temp_files().iter().any(|p| p.starts_with(&dir)));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failure_leaves_target_untouched() {
        let p = Path::new("/nonexistent-dir-ehvs/x.txt");
        assert!(write_atomic(p, b"x").is_err());
    }
}
