//! Shared by the `runtime_*` tests: start `ehvs rig-server` on a loopback
//! port, run `ehvs run`, write the controller files, read the run log.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The runtime tests of one test binary run one at a time: each starts a
/// rig server and an `ehvs run` with a 10 ms cycle, and two such pairs on a
/// 2-core machine can stall a loop for longer than its 4 ms I/O timeout.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Holds the lock of [`SERIAL`] for the rest of a test (a test that
/// panicked while holding it does not block the others).
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// The binary under test.
pub fn ehvs() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
}

/// `ehvs run --modbus ADDR --inverse INV --pid PID`; the caller adds the
/// reference, time scale, log and so on.
pub fn ehvs_run(addr: impl std::fmt::Display, inv: &Path, pid: &Path) -> Command {
    let mut c = ehvs();
    c.args(["run", "--modbus", &addr.to_string()])
        .arg("--inverse")
        .arg(inv)
        .arg("--pid")
        .arg(pid);
    c
}

/// The stdout of a finished `ehvs` process, asserting exit status 0 (the
/// failure message carries stdout and stderr).
pub fn success_stdout(out: &Output) -> String {
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// A rig server process, killed on drop.
pub struct Server {
    pub child: Child,
    pub addr: SocketAddr,
    /// Its stderr so far (one line per server event).
    pub events: std::sync::Arc<std::sync::Mutex<String>>,
}

impl Server {
    /// `ehvs rig-server --listen LISTEN --time-scale SCALE --seed SEED`;
    /// waits for its first line and takes the bound address from it.
    pub fn start(listen: &str, time_scale: f64, seed: u64) -> Self {
        Self::start_with(listen, time_scale, seed, &[])
    }

    /// As [`start`](Self::start), with more flags (`--profile`, …).
    pub fn start_with(listen: &str, time_scale: f64, seed: u64, extra: &[&str]) -> Self {
        let (mut child, line, events) = Self::spawn(&["--listen", listen], time_scale, seed, extra);
        let addr = line
            .strip_prefix("ehvs rig-server: listening on ")
            .unwrap_or_else(|| {
                let _ = child.kill();
                panic!("unexpected first line {line:?}")
            })
            .parse()
            .unwrap();
        Self {
            child,
            addr,
            events,
        }
    }

    /// `ehvs rig-server --profile PROFILE` of an RTU profile (served on its
    /// serial line); waits for its first line, which must name `serial`.
    /// Its `addr` is 0.0.0.0:0.
    pub fn start_rtu(profile: &Path, serial: &str, time_scale: f64, seed: u64) -> Self {
        let profile = profile.to_str().unwrap();
        let (mut child, line, events) = Self::spawn(&["--profile", profile], time_scale, seed, &[]);
        if !line.starts_with(&format!("ehvs rig-server: serving Modbus RTU on {serial} ")) {
            let _ = child.kill();
            panic!("unexpected first line {line:?}");
        }
        Self {
            child,
            addr: SocketAddr::from(([0, 0, 0, 0], 0)),
            events,
        }
    }

    /// Spawns `ehvs rig-server ARGS --time-scale … --seed … EXTRA`, collects
    /// its stderr, and returns it with its first line of stdout (trimmed).
    fn spawn(
        args: &[&str],
        time_scale: f64,
        seed: u64,
        extra: &[&str],
    ) -> (Child, String, std::sync::Arc<std::sync::Mutex<String>>) {
        let mut child = ehvs()
            .arg("rig-server")
            .args(args)
            .args(["--time-scale", &time_scale.to_string()])
            .args(["--seed", &seed.to_string()])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn rig-server");
        let events = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
        let sink = std::sync::Arc::clone(&events);
        let mut err = BufReader::new(child.stderr.take().unwrap());
        std::thread::spawn(move || {
            let mut line = String::new();
            while err.read_line(&mut line).is_ok_and(|n| n > 0) {
                sink.lock().unwrap().push_str(&line);
                line.clear();
            }
        });
        let mut line = String::new();
        let mut reader = BufReader::new(child.stdout.take().unwrap());
        reader.read_line(&mut line).expect("rig-server output");
        // Keep draining its output so that it never writes into a closed pipe.
        std::thread::spawn(move || std::io::copy(&mut reader, &mut std::io::sink()));
        (child, line.trim().to_owned(), events)
    }

    /// Its stderr so far.
    pub fn events(&self) -> String {
        self.events.lock().unwrap().clone()
    }

    /// Waits until its stderr contains `needle`, at most `limit`.
    pub fn wait_event(&self, needle: &str, limit: Duration) -> bool {
        let t0 = Instant::now();
        while t0.elapsed() < limit {
            if self.events().contains(needle) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    /// Kills the process (SIGKILL: no goodbye) and waits for it.
    pub fn kill(mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A child killed on drop (for `ehvs run` in the background).
pub struct Guard(pub Option<Child>);

impl Guard {
    /// Spawns `cmd` with stdout and stderr piped.
    pub fn spawn(cmd: &mut Command) -> Self {
        Self(Some(
            cmd.stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .expect("spawn ehvs"),
        ))
    }

    /// Its process id.
    pub fn id(&self) -> u32 {
        self.0.as_ref().unwrap().id()
    }

    /// Waits for the child to exit, at most `limit`; kills it past that.
    pub fn wait_output(&mut self, limit: Duration) -> Output {
        let mut child = self.0.take().unwrap();
        let t0 = Instant::now();
        while child.try_wait().unwrap().is_none() {
            if t0.elapsed() > limit {
                let _ = child.kill();
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        child.wait_with_output().unwrap()
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A test's files: a temporary directory with the controller files of
/// [`controller_files`] and the path of the run log (`run.csv`, not yet
/// written).
pub struct Bench {
    /// The directory, removed on drop.
    pub dir: tempfile::TempDir,
    /// inverse.toml.
    pub inv: PathBuf,
    /// pid.toml.
    pub pid: PathBuf,
    /// run.csv.
    pub log: PathBuf,
}

impl Bench {
    /// A fresh directory with the controller files.
    pub fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let (inv, pid) = controller_files(dir.path());
        let log = dir.path().join("run.csv");
        Self { dir, inv, pid, log }
    }

    /// `name` in its directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// `ehvs run --modbus ADDR --inverse INV --pid PID --log LOG`.
    pub fn run(&self, addr: impl std::fmt::Display) -> Command {
        let mut c = ehvs_run(addr, &self.inv, &self.pid);
        c.arg("--log").arg(&self.log);
        c
    }

    /// `ehvs run --device PROFILE --inverse INV --pid PID --log LOG`.
    pub fn run_device(&self, profile: &Path) -> Command {
        let mut c = ehvs_run_device(profile, &self.inv, &self.pid);
        c.arg("--log").arg(&self.log);
        c
    }

    /// Spawns `cmd` ([`Guard::spawn`]) and waits until the log has `rows`
    /// rows, at most 20 s ("run did not start" otherwise).
    pub fn spawn_until(&self, cmd: &mut Command, rows: usize) -> Guard {
        let run = Guard::spawn(cmd);
        assert!(
            wait_rows(&self.log, rows, Duration::from_secs(20)),
            "run did not start"
        );
        run
    }
}

/// `ehvs signal triangle --freq-hz FREQ --duration S --out PATH` (0 to
/// 7.5 V and back, T_s 0.1 s), asserting success.
pub fn triangle(path: &Path, freq_hz: &str, duration_s: &str) {
    let o = ehvs()
        .args(["signal", "triangle", "--freq-hz", freq_hz])
        .args(["--duration", duration_s, "--out"])
        .arg(path)
        .output()
        .unwrap();
    success_stdout(&o);
}

/// Writes the built-in rig's inverse model and the paper's PID gains
/// (the defaults of `ehvs simulate`) into `dir`.
pub fn controller_files(dir: &Path) -> (PathBuf, PathBuf) {
    let inv = dir.join("inverse.toml");
    let pid = dir.join("pid.toml");
    ehvs::data::toml::Artefact::write(&ehvs::rig::default_inverse(), &inv, &[]).unwrap();
    ehvs::data::toml::Artefact::write(&ehvs::core::pid::PidGains::PAPER, &pid, &[]).unwrap();
    (inv, pid)
}

/// `ehvs run --device PROFILE --inverse INV --pid PID`.
pub fn ehvs_run_device(profile: &Path, inv: &Path, pid: &Path) -> Command {
    let mut c = ehvs();
    c.args(["run", "--device"])
        .arg(profile)
        .arg("--inverse")
        .arg(inv)
        .arg("--pid")
        .arg(pid);
    c
}

/// The shipped native profile with its address set to `addr` and `edits`
/// applied (each `(from, to)` replaced once), written to `path`.
pub fn native_profile_at(path: &Path, addr: SocketAddr, edits: &[(&str, &str)]) {
    let mut text = ehvs_runtime::register_map::NATIVE_PROFILE_TOML.replace(
        "address = \"127.0.0.1:5020\"",
        &format!("address = \"{addr}\""),
    );
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    std::fs::write(path, text).unwrap();
}

/// Sends `signal` (`-INT`, `-TERM`, `-STOP`, `-CONT`, `-KILL`) to `pid`.
pub fn signal(pid: u32, signal: &str) {
    let ok = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status()
        .unwrap();
    assert!(ok.success(), "kill {signal} {pid}");
}

/// One row of the run log.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub t: f64,
    pub y_d: f64,
    pub y: Option<f64>,
    pub u_ff: f64,
    pub u_fb: f64,
    pub v: f64,
    pub v_confirmed: Option<f64>,
    pub deadline_miss: bool,
    pub io_error: bool,
    pub safe: bool,
    pub slip: bool,
}

/// Reads the run log, checking the header and that every row is complete.
pub fn read_log(path: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,y_d,y,u_ff,u_fb,v,v_confirmed,deadline_miss,io_error,safe,slip")
    );
    assert!(text.ends_with('\n'), "last row cut off");
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 11, "row {l:?}");
            let num = |s: &str| {
                s.parse::<f64>()
                    .unwrap_or_else(|_| panic!("{s:?} in {l:?}"))
            };
            let flag = |s: &str| match s {
                "0" => false,
                "1" => true,
                _ => panic!("flag {s:?} in {l:?}"),
            };
            Row {
                t: num(f[0]),
                y_d: num(f[1]),
                y: (!f[2].is_empty()).then(|| num(f[2])),
                u_ff: num(f[3]),
                u_fb: num(f[4]),
                v: num(f[5]),
                v_confirmed: (!f[6].is_empty()).then(|| num(f[6])),
                deadline_miss: flag(f[7]),
                io_error: flag(f[8]),
                safe: flag(f[9]),
                slip: flag(f[10]),
            }
        })
        .collect()
}

/// Rows of a log so far (complete lines after the header).
pub fn rows_so_far(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// Waits until the log has at least `n` rows, at most `limit`.
pub fn wait_rows(path: &Path, n: usize, limit: Duration) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if rows_so_far(path) >= n {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    false
}

/// The number after `key` in `text` (e.g. "sample slips: 3").
pub fn number_after(text: &str, key: &str) -> f64 {
    let rest = &text[text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in {text}"))
        + key.len()..];
    rest.trim_start()
        .split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == 'e'))
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

/// Runs `attempt` until `clean` accepts its outcome, at most three times,
/// and returns the last outcome. `clean` says why an outcome is to be
/// repeated (a fault or a slip of a loaded machine); it must not assert:
/// the caller checks the returned outcome, after the retry decision.
pub fn until_clean<T>(
    what: &str,
    mut attempt: impl FnMut() -> T,
    clean: impl Fn(&T) -> Result<(), String>,
) -> T {
    let mut out = attempt();
    for k in 2..=3 {
        match clean(&out) {
            Ok(()) => break,
            Err(why) => {
                eprintln!("{what}: run {} {why}; again ({k} of 3)", k - 1);
                out = attempt();
            }
        }
    }
    out
}

/// A finished process's stdout and stderr, as text.
pub fn texts(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[path = "../../../ehvs-runtime/tests/common/profile_set.rs"]
mod profile_set;
#[allow(unused_imports)]
pub use profile_set::*;
