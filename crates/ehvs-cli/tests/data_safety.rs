//! Data safety on the binary: an output that is the same file as an input
//! or another output is refused before anything runs (by identity: another
//! spelling or a symbolic link is the same file), an existing `--log` needs
//! `--force`, and SIGINT/SIGTERM during a write leave no temporary file.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn ehvs(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run ehvs")
}

fn temp_dir(tag: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("ehvs-safety-{tag}-"))
        .tempdir()
        .expect("temp dir")
}

/// Status 2, one line on stderr containing `needle`, and every file in
/// `kept` unchanged.
fn assert_refused(dir: &Path, args: &[&str], needle: &str, kept: &[&str]) {
    let before: Vec<_> = kept.iter().map(|f| fs::read(dir.join(f)).ok()).collect();
    let o = ehvs(dir, args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: {err}");
    let after: Vec<_> = kept.iter().map(|f| fs::read(dir.join(f)).ok()).collect();
    assert_eq!(before, after, "{args:?} changed an input");
}

#[test]
fn an_output_that_is_an_input_is_refused() {
    let d = temp_dir("same");
    let dir = d.path();
    fs::write(dir.join("tri_run.csv"), "t,v,y\n0,0,0\n0.1,1,1\n").unwrap();
    fs::write(dir.join("plant.toml"), "[plant]\nnum = [1]\nden = [1, 1]\n").unwrap();
    fs::write(dir.join("inverse.toml"), "[inverse]\n").unwrap();
    fs::write(dir.join("pid.toml"), "[pid]\n").unwrap();
    let same = "is the same file as";
    assert_refused(
        dir,
        &[
            "identify",
            "hysteresis",
            "--data",
            "tri_run.csv",
            "--out",
            "tri_run.csv",
        ],
        "--out tri_run.csv is the same file as --data tri_run.csv",
        &["tri_run.csv"],
    );
    assert_refused(
        dir,
        &[
            "design",
            "pid",
            "--plant",
            "plant.toml",
            "--out",
            "./plant.toml",
        ],
        same,
        &["plant.toml"],
    );
    assert_refused(
        dir,
        &[
            "run",
            "--modbus",
            "127.0.0.1:9",
            "--inverse",
            "inverse.toml",
            "--pid",
            "pid.toml",
            "--log",
            "inverse.toml",
            "--force",
        ],
        "--log inverse.toml is the same file as --inverse inverse.toml",
        &["inverse.toml"],
    );
    assert_refused(
        dir,
        &[
            "experiment",
            "--signal",
            "tri_run.csv",
            "--out",
            "same.csv",
            "--log",
            "same.csv",
        ],
        "--log same.csv is the same file as --out same.csv",
        &[],
    );
    assert!(!dir.join("same.csv").exists());
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("tri_run.csv", dir.join("link.csv")).unwrap();
        assert_refused(
            dir,
            &[
                "identify",
                "dynamics",
                "--data",
                "tri_run.csv",
                "--out",
                "link.csv",
            ],
            "--out link.csv is the same file as --data tri_run.csv",
            &["tri_run.csv"],
        );
    }
}

#[test]
fn an_existing_log_needs_force() {
    let d = temp_dir("log");
    let dir = d.path();
    fs::write(dir.join("sig.csv"), "t,v\n0,0\n0.1,1\n").unwrap();
    fs::write(dir.join("old.log"), "a measurement").unwrap();
    assert_refused(
        dir,
        &[
            "experiment",
            "--signal",
            "sig.csv",
            "--out",
            "o.csv",
            "--log",
            "old.log",
        ],
        "--log old.log: the file exists",
        &["old.log"],
    );
    // --force gets past the check (the run itself then fails: nothing
    // listens on the discard port).
    let o = ehvs(
        dir,
        &[
            "run",
            "--modbus",
            "127.0.0.1:9",
            "--inverse",
            "inv.toml",
            "--pid",
            "pid.toml",
            "--log",
            "old.log",
            "--force",
        ],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!err.contains("the file exists"), "{err}");
}

/// SIGINT and SIGTERM while `ehvs signal` writes a large file: the hidden
/// temporary file is removed, the exit status is 128 + the signal.
#[cfg(unix)]
#[test]
fn a_signal_during_a_write_leaves_no_temporary_file() {
    use std::time::{Duration, Instant};
    for (sig, code) in [("-INT", 130), ("-TERM", 143)] {
        let d = temp_dir("sig");
        let dir = d.path();
        // 3·10⁶ rows (about 80 MB): long enough to catch the temporary file.
        let mut child = Command::new(env!("CARGO_BIN_EXE_ehvs"))
            .current_dir(dir)
            .args([
                "signal",
                "triangle",
                "--ts",
                "1e-5",
                "--duration",
                "30",
                "--out",
                "big.csv",
            ])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("spawn");
        let has_tmp = || {
            fs::read_dir(dir)
                .unwrap()
                .filter_map(|e| e.ok())
                .any(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        };
        let start = Instant::now();
        let mut caught = false;
        while start.elapsed() < Duration::from_secs(60) {
            if has_tmp() {
                caught = true;
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        if !caught {
            // The write finished between two looks: nothing to check.
            let _ = child.wait();
            continue;
        }
        let pid = child.id().to_string();
        assert!(
            Command::new("kill")
                .args([sig, &pid])
                .status()
                .unwrap()
                .success()
        );
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        if out.status.code() == Some(0) {
            continue; // renamed into place before the signal arrived
        }
        assert_eq!(out.status.code(), Some(code), "{sig}: {err}");
        assert!(!has_tmp(), "{sig}: temporary file left: {err}");
        assert!(err.contains("temporary file(s) removed"), "{err}");
    }
}
