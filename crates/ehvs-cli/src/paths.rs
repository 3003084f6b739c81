//! The files a command reads and writes, checked before anything runs
//! ([`Files::check`]), and the removal of half-written outputs on SIGINT
//! and SIGTERM ([`Files::clean_on_signals`]).
//!
//! # Rules
//! - An output may not be the same file as an input or as another output.
//!   Files are compared by identity (device and inode, after every symbolic
//!   link), not by name: `--out ./a.csv`, `--out a.csv` and a link to
//!   `a.csv` are one file. An output that does not exist yet is its folder's
//!   identity plus its name. Files that are not regular files (`/dev/null`,
//!   a pipe) are never in conflict.
//! - A log (`--log`) is a measurement: an existing one is refused unless
//!   `--force`.

use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use ehvs::signal::ReferenceSpec;

/// What can name files: a path, an optional path, a list of paths.
pub trait FileNames<'a> {
    /// The paths named.
    fn paths(self) -> Vec<&'a Path>;
}

impl<'a> FileNames<'a> for &'a Path {
    fn paths(self) -> Vec<&'a Path> {
        vec![self]
    }
}

impl<'a> FileNames<'a> for &'a PathBuf {
    fn paths(self) -> Vec<&'a Path> {
        vec![self.as_path()]
    }
}

impl<'a> FileNames<'a> for &'a Option<PathBuf> {
    fn paths(self) -> Vec<&'a Path> {
        self.as_deref().into_iter().collect()
    }
}

impl<'a> FileNames<'a> for Option<&'a Path> {
    fn paths(self) -> Vec<&'a Path> {
        self.into_iter().collect()
    }
}

impl<'a> FileNames<'a> for &'a Vec<PathBuf> {
    fn paths(self) -> Vec<&'a Path> {
        self.iter().map(PathBuf::as_path).collect()
    }
}

impl<'a> FileNames<'a> for &'a Option<ReferenceSpec> {
    fn paths(self) -> Vec<&'a Path> {
        match self {
            Some(ReferenceSpec::File(p)) => vec![p.as_path()],
            _ => Vec::new(),
        }
    }
}

/// The inputs and outputs of one command (see the [module docs](self)).
#[derive(Debug, Default)]
#[must_use = "call check()"]
pub struct Files<'a> {
    inputs: Vec<(&'static str, &'a Path)>,
    outputs: Vec<(&'static str, &'a Path)>,
    /// Logs that must not exist yet (`--force` not given).
    new_logs: Vec<(&'static str, &'a Path)>,
    clean: bool,
}

impl<'a> Files<'a> {
    /// No files yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Files read, named by `flag`.
    pub fn input(mut self, flag: &'static str, files: impl FileNames<'a>) -> Self {
        self.inputs
            .extend(files.paths().into_iter().map(|p| (flag, p)));
        self
    }

    /// Files written, named by `flag`.
    pub fn output(mut self, flag: &'static str, files: impl FileNames<'a>) -> Self {
        self.outputs
            .extend(files.paths().into_iter().map(|p| (flag, p)));
        self
    }

    /// A log written as the run goes: an output that must not exist yet
    /// unless `force`.
    pub fn log(mut self, flag: &'static str, files: impl FileNames<'a>, force: bool) -> Self {
        let paths = files.paths();
        if !force {
            self.new_logs.extend(paths.iter().map(|p| (flag, *p)));
        }
        self.outputs.extend(paths.into_iter().map(|p| (flag, p)));
        self
    }

    /// On SIGINT or SIGTERM, remove the temporary files of the outputs
    /// being written, then exit (status 130 or 143). Not for a real-time
    /// run, whose own handler ends the loop and writes the safe command.
    pub fn clean_on_signals(mut self, on: bool) -> Self {
        self.clean = on;
        self
    }

    /// Refuses an output that is an input or another output, and an
    /// existing log; then installs the signal handler if asked.
    ///
    /// # Errors
    /// One line naming both flags and files.
    pub fn check(self) -> Result<()> {
        for (flag, path) in &self.new_logs {
            if fs::symlink_metadata(path).is_ok() {
                bail!(
                    "{flag} {}: the file exists; a log is a measurement and is not overwritten \
                     (give another file, or --force to replace it)",
                    path.display()
                );
            }
        }
        let ins: Vec<_> = self
            .inputs
            .iter()
            .filter_map(|(f, p)| Some((*f, *p, identity(p)?)))
            .collect();
        let outs: Vec<_> = self
            .outputs
            .iter()
            .filter_map(|(f, p)| Some((*f, *p, identity(p)?)))
            .collect();
        for (i, (oflag, opath, oid)) in outs.iter().enumerate() {
            if let Some((iflag, ipath, _)) = ins.iter().find(|(_, _, id)| id == oid) {
                bail!(
                    "{oflag} {} is the same file as {iflag} {}: refusing to overwrite an input \
                     (give another output file)",
                    opath.display(),
                    ipath.display()
                );
            }
            if let Some((flag2, path2, _)) = outs[..i].iter().find(|(_, _, id)| id == oid) {
                bail!(
                    "{oflag} {} is the same file as {flag2} {}: two outputs cannot share a file",
                    opath.display(),
                    path2.display()
                );
            }
        }
        if self.clean {
            let outputs = self.outputs.iter().map(|(_, p)| p.to_path_buf()).collect();
            install_cleanup(outputs)?;
        }
        Ok(())
    }
}

/// Who a path is: an existing regular file or folder by device and inode,
/// a file yet to be made by its folder's identity and its name; `None` for
/// what is never in conflict (a device, a pipe, a folder that does not
/// exist).
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    Existing(u64, u64),
    New(u64, u64, OsString),
}

#[cfg(unix)]
fn identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt as _;
    match fs::metadata(path) {
        Ok(m) if m.is_file() || m.is_dir() => Some(Identity::Existing(m.dev(), m.ino())),
        Ok(_) => None,
        Err(_) => {
            // A dangling link names the file it would create.
            let path = match fs::read_link(path) {
                Ok(target) => path.parent().unwrap_or(Path::new("")).join(target),
                Err(_) => path.to_owned(),
            };
            let name = path.file_name()?.to_owned();
            let dir = match path.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            let m = fs::metadata(dir).ok()?;
            Some(Identity::New(m.dev(), m.ino(), name))
        }
    }
}

#[cfg(not(unix))]
fn identity(path: &Path) -> Option<Identity> {
    // No inodes: the canonical path stands for the file.
    let p = fs::canonicalize(path).ok()?;
    Some(Identity::New(0, 0, p.into_os_string()))
}

/// Removes, on SIGINT/SIGTERM, every live temporary file of
/// [`ehvs::data::atomic`] and the temporary folder of a report being
/// written (`.NAME.tmp-PID-N` beside an output), then exits with 128 plus
/// the signal's number.
fn install_cleanup(outputs: Vec<PathBuf>) -> Result<()> {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_io()
        .build()?;
    #[cfg(unix)]
    let (mut interrupt, mut terminate) = {
        use tokio::signal::unix::{SignalKind, signal};
        let _guard = rt.enter();
        (
            signal(SignalKind::interrupt())?,
            signal(SignalKind::terminate())?,
        )
    };
    std::thread::Builder::new()
        .name("ehvs-cleanup".into())
        .spawn(move || {
            #[cfg(unix)]
            let (name, code) = rt.block_on(async move {
                tokio::select! {
                    _ = interrupt.recv() => ("SIGINT", 130),
                    _ = terminate.recv() => ("SIGTERM", 143),
                }
            });
            #[cfg(not(unix))]
            let (name, code) = {
                let _ = rt.block_on(tokio::signal::ctrl_c());
                ("Ctrl-C", 130)
            };
            let mut removed = ehvs::data::atomic::remove_temp_files().len();
            for out in &outputs {
                removed += remove_temp_siblings(out);
            }
            eprintln!("error: stopped by {name}; {removed} temporary file(s) removed");
            std::process::exit(code);
        })?;
    Ok(())
}

/// Removes `.NAME.tmp-PID…` beside `out` (a report folder in the making).
fn remove_temp_siblings(out: &Path) -> usize {
    let Some(name) = out.file_name() else {
        return 0;
    };
    let prefix = format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id());
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .filter(|e| {
            let p = e.path();
            if p.is_dir() {
                fs::remove_dir_all(&p).is_ok()
            } else {
                fs::remove_file(&p).is_ok()
            }
        })
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ehvs-paths-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn the_same_file_by_another_name_is_refused() {
        let d = dir("same");
        let a = d.join("a.csv");
        fs::write(&a, "t,v\n").unwrap();
        let dotted = d.join(".").join("a.csv");
        let e = Files::new()
            .input("--data", &a)
            .output("--out", &dotted)
            .check()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--out "), "{e}");
        assert!(e.contains("is the same file as --data"), "{e}");
        #[cfg(unix)]
        {
            let link = d.join("link.csv");
            std::os::unix::fs::symlink(&a, &link).unwrap();
            assert!(
                Files::new()
                    .input("--data", &a)
                    .output("--out", &link)
                    .check()
                    .is_err()
            );
        }
        // Two new outputs with one name.
        let n = d.join("new.csv");
        let e = Files::new()
            .output("--out", &n)
            .output("--log", &d.join(".").join("new.csv"))
            .check()
            .unwrap_err()
            .to_string();
        assert!(e.contains("two outputs cannot share a file"), "{e}");
        // Distinct files, /dev/null twice: fine.
        Files::new()
            .input("--data", &a)
            .output("--out", &n)
            .check()
            .unwrap();
        #[cfg(unix)]
        Files::new()
            .output("--out", Path::new("/dev/null"))
            .output("--log", Path::new("/dev/null"))
            .check()
            .unwrap();
        fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn an_existing_log_needs_force() {
        let d = dir("log");
        let log = d.join("log.csv");
        assert!(Files::new().log("--log", &log, false).check().is_ok());
        fs::write(&log, "old").unwrap();
        let e = Files::new()
            .log("--log", &log, false)
            .check()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--force"), "{e}");
        assert!(Files::new().log("--log", &log, true).check().is_ok());
        fs::remove_dir_all(&d).unwrap();
    }
}
