//! `ehvs run --device` and `ehvs experiment --device` over Modbus RTU, on a
//! pseudo-terminal pair this test makes itself (`serialport::TTYPort::pair`,
//! no hardware, no external tool): the virtual rig is served on the master
//! side in this process (`RigServer::start_rtu`), the CLI opens the slave
//! side by its path through an RTU profile with 32-bit values in both word
//! orders and unit id 7. Every cycle is logged and, with no fault, each row
//! has a reading; the experiment writes its file.

#![cfg(unix)]

mod runtime_support;

use std::time::Duration;

use ehvs::rig::{RigConfig, VirtualRig};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::server::{RigServer, SerialLine, ServerConfig};
use runtime_support::{controller_files, ehvs, ehvs_run_device, read_log, serial};
use serialport::SerialPort as _;

/// 20 ms per cycle (T_s 0.1 s at time scale 5): each crosses the pty four
/// times at 115200 baud.
const TIME_SCALE: f64 = 5.0;

/// The profile, on the serial line `path` (the server ignores the link).
fn profile(path: &str) -> String {
    format!(
        r#"[device]
protocol = "rtu"
serial = "{path}"
baud = 115200
parity = "even"
stop_bits = 1
unit_id = 7
timeout_ms = 8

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
    let dir = tempfile::tempdir().unwrap();
    let (inv, pid) = controller_files(dir.path());
    let log = dir.path().join("run.csv");
    let (srv, _slave, file) = rig_on_pty(dir.path());
    // 10 s of rig time: 101 cycles.
    let out = ehvs_run_device(&file, &inv, &pid)
        .args(["--duration", "10", "--time-scale", "5"])
        .args(["--log", log.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stdout}{stderr}");
    let rows = read_log(&log);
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
    let sig = dir.path().join("tri.csv");
    let o = ehvs()
        .args([
            "signal",
            "triangle",
            "--freq-hz",
            "0.1",
            "--duration-s",
            "10",
        ])
        .args(["--out", sig.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let meas = dir.path().join("meas.csv");
    let mut last = String::new();
    for _ in 0..3 {
        let (srv, _slave, file) = rig_on_pty(dir.path());
        let o = ehvs()
            .args(["experiment", "--signal", sig.to_str().unwrap()])
            .args(["--out", meas.to_str().unwrap(), "--time-scale", "5"])
            .args(["--max-slips", "1000", "--device", file.to_str().unwrap()])
            .output()
            .unwrap();
        srv.shutdown();
        last = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        if o.status.success() {
            break;
        }
        assert_eq!(o.status.code(), Some(3), "{last}");
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(meas.exists(), "three runs faulted: {last}");
    assert!(last.contains("open-loop experiment on"), "{last}");
    let text = std::fs::read_to_string(&meas).unwrap();
    assert_eq!(
        text.lines().count(),
        1 + 101,
        "header and one row per sample"
    );
}
