//! Issue 9 acceptance: `ehvs rig-server` and `ehvs run` on loopback at
//! 100 Hz-equivalent (T_s = 0.1 s at time scale 10: a 10 ms cycle), against
//! `ehvs simulate` of the same scenario (reference, seed, rig, controller
//! files).
//!
//! What makes them comparable: the server holds the rig at rest until the
//! first command write and then steps it half a period after each of the
//! client's cycles, so the client reads y(k) and its v(k) is held over the
//! rig's next step, the simulation's order. `ehvs run` checks every reading
//! (sample counter +1, applied command = the one it wrote) and reports
//! "sample slips". With none, the run is the simulation bit for bit, which
//! this test then requires; a slip (a stall of half a period, possible on a
//! loaded machine without real-time scheduling) perturbs a few samples, and
//! then the tracking metrics must agree within 5 % (rms) and 0.25 L/min
//! (max): a scaling or sign error in the transport would be far outside.

mod runtime_support;

use runtime_support::{
    Bench, Server, ehvs, number_after, read_log, serial, success_stdout, texts, until_clean,
};

const SEED: u64 = 7;
/// The reference, duration and sample time both the run and the
/// simulation take.
const SCENARIO: [&str; 6] = [
    "--reference",
    "triangle:0.02:9.6",
    "--duration",
    "50",
    "--ts",
    "0.1",
];

fn rms_max(rows: &[(f64, f64)]) -> (f64, f64) {
    let n = rows.len() as f64;
    let s2: f64 = rows.iter().map(|(a, b)| (a - b).powi(2)).sum();
    let m = rows.iter().map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    ((s2 / n).sqrt(), m)
}

#[test]
fn hardware_in_the_loop_matches_the_simulation() {
    let _serial = serial();
    let b = Bench::new();
    let (inv, pid, log) = (&b.inv, &b.pid, &b.log);
    let sim_csv = b.path("sim.csv");

    // A run with an I/O fault (a scheduler stall of both processes past the
    // 4 ms timeout, seen about once in six runs of the whole suite on the
    // loaded 2-core CI machine) puts the safe command on the valve and so
    // cannot equal the simulation; the fault handling itself is
    // runtime_fault's test. Such a run (or one that failed) is repeated, up
    // to two more times, each against a fresh server, and the last must be
    // clean.
    let out = until_clean(
        "hardware in the loop",
        || {
            let server = Server::start("127.0.0.1:0", 10.0, SEED);
            b.run(server.addr)
                .args(SCENARIO)
                .args(["--time-scale", "10", "--force"])
                .output()
                .unwrap()
        },
        |o| match texts(o) {
            (s, e) if !o.status.success() => Err(format!("failed: {s}{e}")),
            (s, _) if !s.contains("io errors: 0 cycles") => Err(format!("had an I/O fault:\n{s}")),
            _ => Ok(()),
        },
    );
    let stdout = success_stdout(&out);

    let sim = ehvs()
        .args(["simulate", "--structure", "parallel"])
        .args([
            "--inverse",
            inv.to_str().unwrap(),
            "--pid",
            pid.to_str().unwrap(),
        ])
        .args(SCENARIO)
        .args([
            "--seed",
            &SEED.to_string(),
            "--out",
            sim_csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    success_stdout(&sim);

    // Every cycle logged, none faulted.
    let rows = read_log(log);
    assert_eq!(rows.len(), 501, "{stdout}");
    assert!(rows.iter().all(|r| !r.io_error && !r.safe), "{stdout}");
    // At most 1 % of the deadlines missed at 100 Hz-equivalent. Under
    // SCHED_FIFO (granted to root) there are usually none, but on a virtual
    // machine the host can still stall the vCPU for longer than a period
    // (seen: 1 miss in 501 cycles, once in about ten runs); a miss that
    // causes no sample slip leaves the run equal to the simulation.
    let misses = rows.iter().filter(|r| r.deadline_miss).count();
    // The printed count is an integer; compare it as one.
    assert_eq!(misses, number_after(&stdout, "deadline misses:") as usize);
    assert!(misses <= 5, "{stdout}");

    // The simulation's y and v, column by column.
    let text = std::fs::read_to_string(&sim_csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (iy, iv, iyd) = (col("y"), col("v"), col("y_d"));
    let sim_rows: Vec<(f64, f64, f64)> = lines
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (f[iyd], f[iy], f[iv])
        })
        .collect();
    assert_eq!(sim_rows.len(), rows.len());
    for (r, s) in rows.iter().zip(&sim_rows) {
        assert_eq!(
            r.y_d.to_bits(),
            s.0.to_bits(),
            "same reference at t = {}",
            r.t
        );
    }

    let slips = number_after(&stdout, "sample slips:");
    eprintln!("sample slips: {slips} (0: compared bit for bit)");
    if slips == 0.0 {
        for (r, s) in rows.iter().zip(&sim_rows) {
            assert_eq!(r.y.unwrap().to_bits(), s.1.to_bits(), "y at t = {}", r.t);
            assert_eq!(r.v.to_bits(), s.2.to_bits(), "v at t = {}", r.t);
        }
    }
    let run_e: Vec<(f64, f64)> = rows.iter().map(|r| (r.y_d, r.y.unwrap())).collect();
    let sim_e: Vec<(f64, f64)> = sim_rows.iter().map(|s| (s.0, s.1)).collect();
    let (rms_run, max_run) = rms_max(&run_e);
    let (rms_sim, max_sim) = rms_max(&sim_e);
    assert!(
        (rms_run - rms_sim).abs() <= 0.05 * rms_sim,
        "rms {rms_run} vs {rms_sim}"
    );
    assert!(
        (max_run - max_sim).abs() <= 0.25,
        "max {max_run} vs {max_sim}"
    );
    // The printed metric is the log's.
    let printed = number_after(&stdout, "tracking_rms      =");
    assert!(
        (printed - rms_run).abs() <= 1e-6 * rms_run.max(1e-9) + 1e-6,
        "{printed} vs {rms_run}"
    );
}

/// Exit status 2 and one line `error: …` containing `needle`.
fn assert_bad<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(args: &[S], needle: &str) {
    let o = ehvs().args(args).output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e:?}");
    assert!(
        e.starts_with("error: ") && e.contains(needle),
        "{args:?}: {e:?} lacks {needle:?}"
    );
}

#[test]
fn bad_flags_and_no_rig_are_one_line_errors() {
    let _serial = serial();
    let b = Bench::new();
    let (inv, pid) = (b.inv.to_str().unwrap(), b.pid.to_str().unwrap());
    // A port nobody listens on.
    let closed = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .to_string();
    let run = |extra: &[&'static str]| -> Vec<String> {
        [
            "run",
            "--modbus",
            closed.as_str(),
            "--inverse",
            inv,
            "--pid",
            pid,
        ]
        .iter()
        .chain(extra)
        .map(|s| (*s).to_owned())
        .collect()
    };
    assert_bad(&run(&[]), "connect");
    assert_bad(
        &run(&["--time-scale", "0"]),
        "--time-scale: 0: must be finite and > 0",
    );
    assert_bad(
        &run(&["--safe-v", "11"]),
        "--safe-v: 11: must be within ±10 V",
    );
    assert_bad(&run(&["--structure", "serial"]), "--structure `serial`");
    assert_bad(&run(&["--ts", "abc"]), "--ts: `abc` is not a number");
    assert_bad(
        &[
            "run",
            "--modbus",
            "localhost",
            "--inverse",
            inv,
            "--pid",
            pid,
        ],
        "--modbus: `localhost` is not HOST:PORT",
    );
    assert_bad(
        &["rig-server", "--listen", "nowhere"],
        "--listen: `nowhere` is not an address",
    );
    assert_bad(
        &["rig-server", "--time-scale", "-1"],
        "--time-scale: -1: must be finite and > 0",
    );
}
