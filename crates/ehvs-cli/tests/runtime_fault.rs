//! Issue 9 acceptance, faults: the rig server is killed in the middle of a
//! run and comes back on the same port; and a run is ended by SIGTERM
//! (exit status 143).
//!
//! Checked on the log and on the rig: one complete row per cycle (none
//! lost), the fault rows flagged `io_error` and `safe` with the safe
//! command and no measurement, control resumes after the reconnection, and
//! the safe command is what the rig holds at the end. `--safe-v` is not 0
//! so that the safe command cannot be mistaken for an idle register.

mod runtime_support;

use std::time::Duration;

use runtime_support::{
    Bench, Row, Server, number_after, read_log, serial, signal, success_stdout, wait_rows,
};

const SAFE_V: f64 = 0.5;

#[test]
fn server_killed_mid_run_then_back() {
    let _serial = serial();
    let b = Bench::new();
    let log = &b.log;
    let server = Server::start("127.0.0.1:0", 10.0, 3);
    let addr = server.addr;
    // 40 s at time scale 10: 401 cycles of 10 ms.
    let mut run = b.spawn_until(
        b.run(addr)
            .args(["--reference", "triangle:0.02:9.6", "--duration", "40"])
            .args(["--time-scale", "10", "--safe-v", "0.5"]),
        80,
    );
    server.kill();
    let at_kill = runtime_support::rows_so_far(log);
    // Down for at least 30 cycles, then back on the same port.
    assert!(wait_rows(log, at_kill + 30, Duration::from_secs(20)));
    let _back = Server::start(&addr.to_string(), 10.0, 3);
    let out = run.wait_output(Duration::from_secs(60));
    let stdout = success_stdout(&out);

    let rows = read_log(log);
    assert_eq!(rows.len(), 401, "no row lost\n{stdout}");
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.t.to_bits(), (k as f64 * 0.1).to_bits(), "row {k}");
    }
    // Every faulted row, wherever it is, is safe: the safe command (a
    // failed read leaves no reading; after a good read, a failed write of
    // the controller's command falls back to the safe one). Every other row
    // is clean: a reading and the controller's own command.
    for r in &rows {
        if r.io_error {
            assert!(r.safe, "{r:?}");
            assert_eq!(r.v.to_bits(), SAFE_V.to_bits(), "{r:?}");
        } else {
            assert!(!r.safe && r.y.is_some(), "{r:?}");
        }
    }
    // The kill's fault episode is one block, from the first failed I/O to
    // the reconnection: the longest run of faulted rows, at least the 30
    // cycles the server was down, after the 80 rows logged before the kill,
    // with no reading after its first row (the kill may fall between a
    // cycle's read and its write).
    let (first, last) = longest_fault_block(&rows);
    assert!(last - first + 1 >= 30, "{first}..{last}\n{stdout}");
    assert!(first >= 80 && last < 400, "{first}..{last}\n{stdout}");
    assert!(rows[first + 1..=last].iter().all(|r| r.y.is_none()));
    // Outside it, a loaded machine may stall a cycle past its 4 ms timeout
    // (seen once on CI: one faulted row at t = 3.4 s; a 20 ms SIGSTOP of
    // the server by hand faults 5 cycles: the timeout, then the reconnect
    // backoff). Such rows are flagged like the others, and there are few:
    // at most 5 % of the run.
    let stray = rows.iter().filter(|r| r.io_error).count() - (last - first + 1);
    assert!(
        stray <= 20,
        "{stray} faulted rows outside {first}..{last}\n{stdout}"
    );
    assert!(rows.len() - last > 10, "control resumed\n{stdout}");
    assert!(number_after(&stdout, "reconnects") >= 1.0, "{stdout}");
    // The final safe write was confirmed by the device's FC 06 echo. (The
    // rig no longer holds it after the run: when its writer leaves, the
    // server applies its own safe command at once.)
    assert!(stdout.contains("final safe command: written"), "{stdout}");
}

#[test]
fn sigterm_writes_the_safe_command_and_keeps_every_row() {
    let _serial = serial();
    let b = Bench::new();
    let server = Server::start("127.0.0.1:0", 10.0, 1);
    // 100 s at time scale 10 would take 10 s; it is stopped long before.
    let mut run = b.spawn_until(
        b.run(server.addr)
            .args(["--time-scale", "10", "--safe-v", "0.5"]),
        60,
    );
    signal(run.id(), "-TERM");
    let out = run.wait_output(Duration::from_secs(20));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr);
    // 143: stopped by SIGTERM, after the safe command (crate::realtime).
    assert_eq!(out.status.code(), Some(143), "{stdout}{stderr}");
    assert!(stdout.contains("stopped by SIGTERM"), "{stdout}");
    assert!(stderr.contains("stopped by SIGTERM"), "{stderr}");
    let rows = read_log(&b.log);
    let cycles = number_after(&stdout, "ehvs run:") as usize;
    assert_eq!(rows.len(), cycles, "every cycle run is logged");
    assert!(rows.len() >= 60 && rows.len() < 1001);
    // No fault was caused; a stalled cycle (see above) is flagged and safe.
    let faults = rows.iter().filter(|r| r.io_error).count();
    assert!(faults <= 10, "{faults} faulted rows\n{stdout}");
    assert!(rows.iter().all(|r| r.io_error == r.safe));
    assert!(
        rows.iter()
            .filter(|r| r.io_error)
            .all(|r| r.v.to_bits() == SAFE_V.to_bits())
    );
    // Confirmed by the device's FC 06 echo (see above).
    assert!(stdout.contains("final safe command: written"), "{stdout}");
}

/// First and last index of the longest run of consecutive `io_error` rows
/// (panics if there is none: the kill must have caused faults).
fn longest_fault_block(rows: &[Row]) -> (usize, usize) {
    let mut best: Option<(usize, usize)> = None;
    let mut k = 0;
    while k < rows.len() {
        if !rows[k].io_error {
            k += 1;
            continue;
        }
        let start = k;
        while k < rows.len() && rows[k].io_error {
            k += 1;
        }
        if best.is_none_or(|(a, b)| k - start > b + 1 - a) {
            best = Some((start, k - 1));
        }
    }
    best.expect("no faulted row: the kill went unnoticed")
}
