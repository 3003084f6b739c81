//! Issue 16 acceptance through the CLI, against `ehvs rig-server` on
//! loopback: `run --device` through a 32-bit float profile, `device check`,
//! a time scale or sample time that disagrees with the device (exit 2,
//! nothing run), each exit status (130 SIGINT, 143 SIGTERM in
//! runtime_fault, 3 over `--max-faults`, 2 when the safe command could not
//! be written at exit, also with stdout closed), the rig server's command
//! watchdog after the client hung and after it was killed, a second
//! writer refused while a run goes on, and commands limited (not faulted)
//! to a profile's narrower [min_v, max_v].
//!
//! The expectations come from the issue's rules and from the register map
//! (crates/ehvs-runtime/REGISTERS.md: status bit 4 = command watchdog,
//! input register 4 = the applied command), not from the code under test.

#![allow(clippy::float_cmp)] // safe commands compared are exact by construction

mod runtime_support;

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use runtime_support::{
    Bench, Guard, Server, ehvs, ehvs_run, native_profile_at, number_after, read_log, serial,
    signal, success_stdout, texts, triangle, until_clean,
};
use tokio_modbus::client::{Context, Reader as _, Writer as _};
use tokio_modbus::{ExceptionCode, Slave};

/// The f32 profile both sides use: command f32 volts (FC 16, low word
/// first), flow f32 L/min in holding registers, a u32 sample counter low
/// word first, unit id 7; no identity block (so no timing check).
fn f32_profile(addr: SocketAddr) -> String {
    format!(
        r#"[device]
protocol = "tcp"
address = "{addr}"
unit_id = 7
timeout_ms = 50

[command]
register = 10
type = "f32"
word_order = "low-first"
raw = [-10.0, 10.0]
volts = [-10.0, 10.0]
min_v = -10.0
max_v = 10.0
safe_v = 0.25

[flow]
table = "holding"
register = 20
type = "f32"
word_order = "low-first"
raw = [-40.0, 40.0]
lpm = [-40.0, 40.0]

[sample_counter]
table = "holding"
register = 22
type = "u32"
word_order = "low-first"
"#
    )
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
}

fn client(rt: &tokio::runtime::Runtime, addr: SocketAddr) -> Context {
    rt.block_on(tokio_modbus::client::tcp::connect_slave(addr, Slave(1)))
        .unwrap()
}

/// Polls `f` every 5 ms for up to `limit` until it is true.
fn eventually(limit: Duration, mut f: impl FnMut() -> bool) -> bool {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    false
}

#[test]
fn run_and_device_check_through_an_f32_profile() {
    let _serial = serial();
    let b = Bench::new();
    let server_profile = b.path("server.toml");
    std::fs::write(&server_profile, f32_profile("127.0.0.1:1".parse().unwrap())).unwrap();
    let server = Server::start_with(
        "127.0.0.1:0",
        10.0,
        3,
        &["--profile", server_profile.to_str().unwrap()],
    );
    let profile = b.path("device.toml");
    std::fs::write(&profile, f32_profile(server.addr)).unwrap();

    // device check: reads, writes nothing.
    let out = ehvs()
        .args(["device", "check", "--device", profile.to_str().unwrap()])
        .output()
        .unwrap();
    let text = success_stdout(&out);
    assert!(text.contains("nothing written"), "{text}");
    assert!(text.contains("flow") && text.contains("holding"), "{text}");
    assert!(!text.contains("MISMATCH"), "{text}");
    assert!(server.events().contains("opened"), "{}", server.events());
    assert!(
        !server.events().contains("session started"),
        "a write happened"
    );
    // --write-safe: the profile's safe command, confirmed.
    let out = ehvs()
        .args(["device", "check", "--device", profile.to_str().unwrap()])
        .arg("--write-safe")
        .output()
        .unwrap();
    let text = success_stdout(&out);
    assert!(text.contains("wrote the safe command 0.25 V"), "{text}");
    assert!(server.wait_event("session started", Duration::from_secs(5)));

    // 5 s at time scale 10: 51 cycles, every one logged.
    let out = b
        .run_device(&profile)
        .args(["--duration", "5", "--time-scale", "10"])
        .output()
        .unwrap();
    let stdout = success_stdout(&out);
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 51, "{stdout}");
    for r in &rows {
        if r.io_error {
            // A stall of the loaded machine: flagged, the safe command.
            assert!(r.safe && r.v == 0.25, "{r:?}");
        } else {
            // FC 16 has no echo of the value and no read-back: nothing
            // confirmed beyond the reply's address and count.
            assert!(r.y.is_some(), "{r:?}");
        }
    }
    let faults = rows.iter().filter(|r| r.io_error).count();
    assert!(faults <= 5, "{faults} faulted rows\n{stdout}");
    // The flow follows the reference: the scaling is the rig's.
    let late: Vec<_> = rows[20..]
        .iter()
        .filter_map(|r| r.y.map(|y| (r.y_d, y)))
        .collect();
    let worst = late.iter().map(|(d, y)| (d - y).abs()).fold(0.0, f64::max);
    assert!(worst < 2.0, "tracking error {worst} L/min\n{stdout}");
    assert!(stdout.contains("final safe command: written"), "{stdout}");

    // A bad profile: one line naming file, line and key; exit 2.
    let bad = b.path("bad.toml");
    std::fs::write(
        &bad,
        f32_profile(server.addr).replace("type = \"f32\"", "type = \"f64\""),
    )
    .unwrap();
    for args in [
        vec!["device", "check", "--device", bad.to_str().unwrap()],
        vec![
            "run",
            "--device",
            bad.to_str().unwrap(),
            "--inverse",
            b.inv.to_str().unwrap(),
            "--pid",
            b.pid.to_str().unwrap(),
        ],
    ] {
        let out = ehvs().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(
            stderr.contains("bad.toml:") && stderr.contains("command.type"),
            "{stderr}"
        );
    }
}

#[test]
fn timing_that_disagrees_with_the_device_is_an_error() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 3);
    for (flags, needle) in [
        (["--time-scale", "5", "--ts", "0.1"], "step period"),
        (["--time-scale", "1", "--ts", "0.01"], "sample time"),
    ] {
        let out = ehvs_run(server.addr, &b.inv, &b.pid)
            .args(flags)
            .args(["--duration", "2"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flags:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{stderr}");
        assert!(stderr.contains(needle), "{stderr}");
        assert!(out.stdout.is_empty(), "nothing ran");
    }
    // Nothing was written: no session started.
    assert!(
        !server.events().contains("session started"),
        "{}",
        server.events()
    );
}

#[test]
fn sigint_is_130_after_the_safe_command() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 1);
    let mut run = b.spawn_until(
        b.run(server.addr)
            .args(["--time-scale", "10", "--safe-v", "0.5"]),
        30,
    );
    signal(run.id(), "-INT");
    let out = run.wait_output(Duration::from_secs(20));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(130), "{stdout}{stderr}");
    assert!(stdout.contains("stopped by SIGINT"), "{stdout}");
    assert!(stdout.contains("final safe command: written"), "{stdout}");
    assert!(stderr.contains("stopped by SIGINT"), "{stderr}");
    let cycles = number_after(&stdout, "ehvs run:") as usize;
    assert_eq!(read_log(&b.log).len(), cycles, "every cycle run is logged");
}

#[test]
fn over_max_faults_is_3_and_every_fault_row_is_safe() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 2);
    // The native map, but flows beyond ±100 counts (±0.122 L/min) are
    // refused: the loop faults (with the link up) once the flow rises.
    let profile = b.path("narrow.toml");
    native_profile_at(
        &profile,
        server.addr,
        &[(
            "lpm = [-40.0, 40.0]\nvalid_raw = [-32767, 32767]",
            "lpm = [-40.0, 40.0]\nvalid_raw = [-100, 100]",
        )],
    );
    let out = b
        .run_device(&profile)
        .args(["--time-scale", "10", "--safe-v", "0.5", "--max-faults", "3"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stdout}{stderr}");
    assert!(stderr.contains("more than --max-faults 3"), "{stderr}");
    assert!(
        stdout.contains("stopped at the fault or slip limit"),
        "{stdout}"
    );
    assert!(stdout.contains("final safe command: written"), "{stdout}");
    let rows = read_log(&b.log);
    let faults: Vec<_> = rows.iter().filter(|r| r.io_error).collect();
    // Stopped after the cycle of the fourth fault.
    assert_eq!(faults.len(), 4, "{stdout}");
    assert!(rows.last().unwrap().io_error);
    assert!(faults.iter().all(|r| r.safe && r.v == 0.5 && r.y.is_none()));
    assert!(rows.len() < 1001);

    // An experiment is strict by default: the first fault stops it, exit 3,
    // no output file.
    let sig = b.path("tri.csv");
    triangle(&sig, "0.05", "30");
    let meas = b.path("meas.csv");
    let o = ehvs()
        .args(["experiment", "--signal", sig.to_str().unwrap()])
        .args(["--out", meas.to_str().unwrap(), "--time-scale", "10"])
        .args(["--device", profile.to_str().unwrap()])
        // Only the fault limit is under test: a loaded machine may slip.
        .args(["--max-slips", "1000000"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("more than --max-faults 0"), "{stderr}");
    assert!(stderr.contains("not written"), "{stderr}");
    assert!(!meas.exists());
}

#[test]
fn a_safe_command_that_fails_at_exit_is_2_even_with_stdout_closed() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 4);
    // 10 s at time scale 10: 101 cycles; stdout is a pipe nobody reads.
    let mut run = Guard::spawn(b.run(server.addr).args([
        "--duration",
        "10",
        "--time-scale",
        "10",
        "--safe-v",
        "0.5",
    ]));
    drop(run.0.as_mut().unwrap().stdout.take());
    assert!(
        runtime_support::wait_rows(&b.log, 30, Duration::from_secs(20)),
        "run did not start"
    );
    // The rig goes away for good: the rest of the run faults, and so does
    // the safe write at exit.
    server.kill();
    let out = run.wait_output(Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("could not be written at exit"), "{stderr}");
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 101, "every cycle logged");
    assert!(
        rows.iter()
            .filter(|r| r.io_error)
            .all(|r| r.safe && r.v == 0.5)
    );
    assert!(rows.last().unwrap().io_error);
}

#[test]
fn a_closed_stdout_does_not_stop_a_good_run() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 4);
    let mut run = Guard::spawn(
        b.run(server.addr)
            .args(["--duration", "3", "--time-scale", "10"]),
    );
    drop(run.0.as_mut().unwrap().stdout.take());
    let out = run.wait_output(Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // Status 0 means the final safe command was written and confirmed
    // (else 2, as above).
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert_eq!(read_log(&b.log).len(), 31);
    // The writer left after its safe write: the server ended the session.
    assert!(
        server.wait_event("ended after", Duration::from_secs(5)),
        "{}",
        server.events()
    );
}

#[test]
fn the_watchdog_acts_when_the_client_hangs_or_is_killed() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start_with("127.0.0.1:0", 10.0, 5, &["--watchdog-ms", "150"]);
    let mut run = b.spawn_until(b.run(server.addr).args(["--time-scale", "10"]), 60);
    let rt = runtime();
    let mut watcher = client(&rt, server.addr);
    let held = |ctx: &mut Context| {
        let w = rt
            .block_on(ctx.read_input_registers(1, 4))
            .unwrap()
            .unwrap();
        (w[0], w[3])
    };
    // The client hangs with its connection open (SIGSTOP): no write for
    // 150 ms trips the watchdog: status bit 4, the rig holds 0 counts.
    let child = run.id();
    signal(child, "-STOP");
    assert!(
        server.wait_event(
            "command watchdog: no valid write for 150 ms",
            Duration::from_secs(5)
        ),
        "{}",
        server.events()
    );
    assert!(eventually(Duration::from_secs(5), || {
        let (status, applied) = held(&mut watcher);
        status & (1 << 4) != 0 && applied == 0
    }));
    // Killed outright (SIGKILL: no safe write of its own): the server ends
    // its session and holds the safe command.
    signal(child, "-KILL");
    let _ = run.wait_output(Duration::from_secs(10));
    assert!(
        server.wait_event("ended after", Duration::from_secs(10)),
        "{}",
        server.events()
    );
    assert_eq!(
        rt.block_on(watcher.read_holding_registers(0, 1))
            .unwrap()
            .unwrap(),
        vec![0]
    );
}

#[test]
fn a_second_writer_is_refused_during_a_run() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 6);
    let mut run = b.spawn_until(
        b.run(server.addr)
            .args(["--duration", "8", "--time-scale", "10"]),
        20,
    );
    let rt = runtime();
    let mut rogue = client(&rt, server.addr);
    for _ in 0..30 {
        let e = rt
            .block_on(rogue.write_single_register(0, 32767))
            .unwrap()
            .unwrap_err();
        assert_eq!(e, ExceptionCode::ServerDeviceBusy);
    }
    let out = run.wait_output(Duration::from_secs(60));
    let stdout = success_stdout(&out);
    let refused = server.events().matches("refused with exception 06").count();
    assert_eq!(refused, 30, "{}", server.events());
    // The rogue writes never reached the valve: no +10 V in the log, and
    // every confirmed command is the logged one.
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 81, "{stdout}");
    for r in rows.iter().filter(|r| !r.io_error) {
        assert!(r.v.abs() < 9.9, "{r:?}");
        if let Some(c) = r.v_confirmed {
            assert!((c - r.v).abs() <= 10.0 / 32767.0, "{r:?}");
        }
    }
}

/// The profile schema: "commands are limited to [min_v, max_v]". A device
/// that takes [-2, 5] V only, and a reference beyond what 5 V gives (the
/// rig gives about 7.7 L/min at 5 V): the controller's command stops at 5 V
/// (the logged command is the limited one, and the device confirms it),
/// nothing faults, and the anti-windup knows the limit: once the reference
/// is reachable again the flow tracks it at once (a PID that integrated the
/// 7 s of up to 22 L/min of error would hold the valve at 5 V for seconds
/// more).
#[test]
fn commands_are_limited_to_the_profiles_range() {
    let _serial = serial();
    let b = Bench::new();
    let profile = b.path("narrow.toml");
    let out = until_clean(
        "limited",
        || {
            let server = Server::start("127.0.0.1:0", 10.0, 8);
            native_profile_at(
                &profile,
                server.addr,
                &[("min_v = -10.0\nmax_v = 10.0", "min_v = -2.0\nmax_v = 5.0")],
            );
            // Up to 30 L/min and back in 20 s.
            b.run_device(&profile)
                .args(["--reference", "triangle:0.05:30", "--duration", "20"])
                .args(["--time-scale", "10", "--force"])
                .output()
                .unwrap()
        },
        |o| match texts(o) {
            (_, e) if !o.status.success() => Err(format!("failed: {e}")),
            (s, _) if !s.contains("io errors: 0 cycles") => Err(format!("faulted: {s}")),
            _ => Ok(()),
        },
    );
    let stdout = success_stdout(&out);
    let rows = read_log(&b.log);
    assert_eq!(rows.len(), 201, "{stdout}");
    assert!(rows.iter().all(|r| !r.io_error && !r.safe), "{stdout}");
    let lsb = 10.0 / 32767.0;
    for r in &rows {
        assert!((-2.0..=5.0).contains(&r.v), "{r:?}");
        let confirmed = r.v_confirmed.unwrap();
        assert!((confirmed - r.v).abs() <= lsb, "{r:?}");
    }
    let at_limit = rows.iter().filter(|r| r.v == 5.0).count();
    assert!(at_limit >= 100, "{at_limit} rows at 5 V\n{stdout}");
    let falling = rows.iter().filter(|r| r.t > 10.5 && r.y_d < 6.0);
    for r in falling {
        let e = (r.y_d - r.y.unwrap()).abs();
        assert!(e < 0.75, "wound up: {r:?}\n{stdout}");
    }
}
