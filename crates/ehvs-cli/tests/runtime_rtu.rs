//! `ehvs run --device` and `ehvs experiment --device` over Modbus RTU, on a
//! pseudo-terminal pair this test makes itself (`serialport::TTYPort::pair`,
//! no hardware, no external tool): the virtual rig is served on the master
//! side in this process (`RigServer::start_rtu`), the CLI opens the slave
//! side by its path through an RTU profile with 32-bit values in both word
//! orders and unit id 7. Every cycle is logged and, with no fault, each row
//! has a reading; the experiment writes its file.
//!
//! And the same run against the `ehvs rig-server` binary serving RTU
//! (`--profile` of a `protocol = "rtu"` profile naming its serial line):
//! two pty pairs joined master to master by the test (a null-modem cable),
//! the server on one slave side, `ehvs run` on the other.

#![cfg(unix)]

mod runtime_support;

use std::time::Duration;

use ehvs::rig::{RigConfig, VirtualRig};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::server::{RigServer, SerialLine, ServerConfig};
use runtime_support::{
    Bench, Server, ehvs, read_log, serial, success_stdout, texts, triangle, until_clean,
};
use serialport::SerialPort as _;

/// 20 ms per cycle (T_s 0.1 s at time scale 5): each crosses the pty four
/// times at 115200 baud.
const TIME_SCALE: f64 = 5.0;

/// The profile, on the serial line `path` (the in-process server ignores
/// the link), with the I/O timeout `timeout_ms`.
fn profile_with_timeout(path: &str, timeout_ms: u32) -> String {
    format!(
        r#"[device]
protocol = "rtu"
serial = "{path}"
baud = 115200
parity = "even"
stop_bits = 1
unit_id = 7
timeout_ms = {timeout_ms}

[command]
register = 0
type = "i32"
word_order = "low-first"
raw = [-32767, 32767]
volts = [-10.0, 10.0]
min_v = -10.0
max_v = 10.0
safe_v = 0.0

[flow]
table = "input"
register = 0
type = "i32"
word_order = "high-first"
raw = [-32767, 32767]
lpm = [-40.0, 40.0]

[sample_counter]
table = "input"
register = 2
type = "u32"
word_order = "low-first"
"#
    )
}

/// The profile with an 8 ms timeout.
fn profile(path: &str) -> String {
    profile_with_timeout(path, 8)
}

fn rig_on_pty(dir: &std::path::Path) -> (RigServer, serialport::TTYPort, std::path::PathBuf) {
    let (master, slave) = serialport::TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    let file = dir.join("rtu.toml");
    std::fs::write(&file, profile(&path)).unwrap();
    let srv = RigServer::start_rtu(
        VirtualRig::new(&RigConfig::default(), 3).unwrap(),
        &ServerConfig {
            time_scale: TIME_SCALE,
            realtime_priority: None,
            profile: DeviceProfile::read(&file).unwrap(),
            ..ServerConfig::default()
        },
        SerialLine::Port(master),
        |_| {},
    )
    .unwrap();
    (srv, slave, file)
}

#[test]
fn run_and_experiment_over_rtu_on_a_pty_pair() {
    let _serial = serial();
    let b = Bench::new();
    let (srv, _slave, file) = rig_on_pty(b.dir.path());
    // 10 s of rig time: 101 cycles.
    let out = b
        .run_device(&file)
        .args(["--duration", "10", "--time-scale", "5"])
        .output()
        .unwrap();
    let stdout = success_stdout(&out);
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 101, "{stdout}");
    // A loaded machine may stall a cycle past its 8 ms timeout: such a row
    // is flagged and safe; there are few.
    let faults = rows.iter().filter(|r| r.io_error).count();
    assert!(faults <= 5, "{faults} faulted rows\n{stdout}");
    // A missing reading is a fault; a failed write after a good read is a
    // fault with its reading kept.
    assert!(rows.iter().all(|r| r.y.is_some() || r.io_error));
    assert!(
        rows.iter()
            .filter(|r| r.io_error)
            .all(|r| r.safe && r.v == 0.0)
    );
    assert!(stdout.contains("final safe command: written"), "{stdout}");
    let stats = srv.shutdown();
    assert!(stats.writes >= 90, "{stats:?}");

    // The experiment: a 10 s triangle, strict about faults (a stalled
    // cycle is repeated, up to three runs) but not about slips here.
    let sig = b.path("tri.csv");
    triangle(&sig, "0.1", "10");
    let meas = b.path("meas.csv");
    let o = until_clean(
        "experiment over RTU",
        || {
            let (srv, _slave, file) = rig_on_pty(b.dir.path());
            let o = ehvs()
                .args(["experiment", "--signal", sig.to_str().unwrap()])
                .args(["--out", meas.to_str().unwrap(), "--time-scale", "5"])
                .args(["--max-slips", "1000", "--device", file.to_str().unwrap()])
                .output()
                .unwrap();
            srv.shutdown();
            std::thread::sleep(Duration::from_millis(100));
            o
        },
        // A fault (status 3) is repeated; anything else is judged below.
        |o| match texts(o) {
            (s, e) if o.status.code() == Some(3) => Err(format!("faulted: {s}{e}")),
            _ => Ok(()),
        },
    );
    let (stdout, stderr) = texts(&o);
    assert_eq!(
        o.status.code(),
        Some(0),
        "three runs faulted: {stdout}{stderr}"
    );
    assert!(meas.exists());
    assert!(stdout.contains("open-loop experiment on"), "{stdout}");
    let text = std::fs::read_to_string(&meas).unwrap();
    assert_eq!(
        text.lines().count(),
        1 + 101,
        "header and one row per sample"
    );
}

/// Two pseudo-terminal pairs whose master sides two threads join (what one
/// slave side writes, the other reads): a null-modem cable between the
/// slave paths. The slave ports are kept open, so a master never sees the
/// hang-up of a side that nobody has opened yet.
struct NullModem {
    paths: [String; 2],
    _slaves: [serialport::TTYPort; 2],
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    pumps: Vec<std::thread::JoinHandle<()>>,
}

impl NullModem {
    fn new() -> Self {
        let (a, sa) = serialport::TTYPort::pair().unwrap();
        let (b, sb) = serialport::TTYPort::pair().unwrap();
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let pump = |from: &serialport::TTYPort, to: &serialport::TTYPort| {
            let (mut from, mut to) = (
                from.try_clone_native().unwrap(),
                to.try_clone_native().unwrap(),
            );
            from.set_timeout(Duration::from_millis(20)).unwrap();
            let stop = std::sync::Arc::clone(&stop);
            std::thread::spawn(move || {
                use std::io::{Read as _, Write as _};
                let mut buf = [0_u8; 512];
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    match from.read(&mut buf) {
                        Ok(n) if n > 0 => {
                            let _ = to.write_all(&buf[..n]);
                        }
                        Ok(_) | Err(_) => std::thread::sleep(Duration::from_millis(1)),
                    }
                }
            })
        };
        let pumps = vec![pump(&a, &b), pump(&b, &a)];
        Self {
            paths: [sa.name().unwrap(), sb.name().unwrap()],
            _slaves: [sa, sb],
            stop,
            pumps,
        }
    }
}

impl Drop for NullModem {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        for p in self.pumps.drain(..) {
            let _ = p.join();
        }
    }
}

/// 50 ms per cycle (T_s 0.1 s at time scale 2): each request and reply
/// crosses two ptys and a relay thread per direction, on a loaded machine.
const BINARY_TIME_SCALE: &str = "2";

#[test]
fn run_against_rig_server_serving_rtu() {
    let _serial = serial();
    let b = Bench::new();
    let cable = NullModem::new();
    let server_file = b.path("rtu-server.toml");
    std::fs::write(&server_file, profile_with_timeout(&cable.paths[0], 20)).unwrap();
    let client_file = b.path("rtu.toml");
    std::fs::write(&client_file, profile_with_timeout(&cable.paths[1], 20)).unwrap();

    // An RTU profile is served on its serial line: --listen is refused.
    let o = ehvs()
        .args(["rig-server", "--listen", "127.0.0.1:0", "--profile"])
        .arg(&server_file)
        .output()
        .unwrap();
    let (_, stderr) = texts(&o);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("--listen") && stderr.contains("RTU profile"),
        "{stderr}"
    );

    let server = Server::start_rtu(&server_file, &cable.paths[0], 2.0, 3);
    // 10 s of rig time: 101 cycles, 5 s of wall time.
    let out = b
        .run_device(&client_file)
        .args(["--duration", "10", "--time-scale", BINARY_TIME_SCALE])
        .output()
        .unwrap();
    let stdout = success_stdout(&out);
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 101, "{stdout}");
    // A stalled cycle of a loaded machine is flagged and safe; there are few.
    let faults = rows.iter().filter(|r| r.io_error).count();
    assert!(faults <= 10, "{faults} faulted rows\n{stdout}");
    assert!(rows.iter().all(|r| r.y.is_some() || r.io_error));
    assert!(
        rows.iter()
            .filter(|r| r.io_error)
            .all(|r| r.safe && r.v == 0.0)
    );
    assert!(stdout.contains("final safe command: written"), "{stdout}");
    // The readings are the rig's: the flow follows the reference.
    let worst = rows[20..]
        .iter()
        .filter_map(|r| r.y.map(|y| (r.y_d - y).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 2.0, "tracking error {worst} L/min\n{stdout}");
    assert!(
        server.wait_event("session started", Duration::from_secs(5)),
        "{}",
        server.events()
    );
}
