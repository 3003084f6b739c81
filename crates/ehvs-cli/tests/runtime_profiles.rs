//! Issue 16, done when: the controller and an experiment through `ehvs
//! rig-server --profile P`, from the command line, for profiles that
//! together cover every register type (i16, u16, i32, u32, f32), both word
//! orders, both tables and unit ids 0, 1, 2, 17, 247, 255 (the set of
//! crates/ehvs-runtime/tests/server_profiles.rs, which runs the library's
//! loop through them). Server and client read the same profile file (the
//! server ignores its address).
//!
//! References, computed by the commands on the virtual rig with the
//! server's seed, not over Modbus: `ehvs experiment` (no `--device`) for
//! the open-loop triangle (−4 … 8 V: both signs, so offset binary and two's
//! complement are both exercised), `ehvs simulate` for `ehvs run` (T_s 0.1
//! s at time scale 10: a 10 ms cycle). A profile that carries the native
//! map's counts (the first six; an f32 holding counts is exact) must give
//! the reference bit for bit when the run saw no sample slip. The last two
//! carry volts and L/min as f32 (24-bit rounding of every value, and one
//! has no sample counter, so a slip cannot be seen): the experiment's t and
//! v are still exact (v is the signal), y agrees within 0.05 L/min on at
//! least 95 % of the samples (experiment_hil's bound), and the run's
//! tracking rms within 5 % and max within 0.25 L/min (runtime_hil's).
//!
//! A run with an I/O fault or a slip (a loaded machine) is repeated, up to
//! three runs; the retry decision looks at the exit status and the printed
//! counts only, and every assertion comes after it.

mod runtime_support;

use std::path::Path;

use ehvs::data::csv::read_table;
use runtime_support::{
    Bench, Server, Spec, covering_specs, ehvs, number_after, profile_text, read_log, serial,
    success_stdout, texts, until_clean,
};

const SEED: u64 = 11;
/// The closed-loop scenario of `ehvs run` and `ehvs simulate`: 201 cycles.
const SCENARIO: [&str; 6] = [
    "--reference",
    "triangle:0.02:9.6",
    "--duration",
    "20",
    "--ts",
    "0.1",
];

/// A fresh server through `spec`, and the client's profile file at its
/// address (`server.toml` and `device.toml` in `dir`).
fn serve(dir: &Path, spec: &Spec) -> (Server, std::path::PathBuf) {
    let server_file = dir.join("server.toml");
    std::fs::write(&server_file, profile_text("127.0.0.1:1", spec)).unwrap();
    let server = Server::start_with(
        "127.0.0.1:0",
        10.0,
        SEED,
        &["--profile", server_file.to_str().unwrap()],
    );
    let device = dir.join("device.toml");
    std::fs::write(&device, profile_text(&server.addr.to_string(), spec)).unwrap();
    (server, device)
}

/// A file's columns, by name.
fn columns(path: &Path) -> ehvs::data::csv::Table {
    read_table(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rms_max(pairs: impl Iterator<Item = (f64, f64)>) -> (f64, f64) {
    let (mut s2, mut m, mut n) = (0.0, 0.0_f64, 0.0);
    for (a, b) in pairs {
        s2 += (a - b) * (a - b);
        m = m.max((a - b).abs());
        n += 1.0;
    }
    ((s2 / n).sqrt(), m)
}

#[test]
fn run_and_experiment_through_every_type_word_order_and_table() {
    let _serial = serial();
    let b = Bench::new();
    let p = |name: &str| b.path(name);
    let (inv, pid, dir) = (&b.inv, &b.pid, &b.dir);
    let ok = |args: &[&str]| success_stdout(&ehvs().args(args).output().unwrap());

    // The references, on the virtual rig with the server's seed.
    let (tri, virt, sim) = (p("tri.csv"), p("virtual.csv"), p("sim.csv"));
    ok(&[
        "signal",
        "triangle",
        "--freq-hz",
        "0.05",
        "--amplitude",
        "12",
        "--offset",
        "-4",
        "--duration",
        "20",
        "--out",
        tri.to_str().unwrap(),
    ]);
    let seed = SEED.to_string();
    ok(&[
        "experiment",
        "--signal",
        tri.to_str().unwrap(),
        "--out",
        virt.to_str().unwrap(),
        "--seed",
        &seed,
    ]);
    let mut simulate = vec![
        "simulate",
        "--structure",
        "parallel",
        "--inverse",
        inv.to_str().unwrap(),
        "--pid",
        pid.to_str().unwrap(),
        "--seed",
        &seed,
        "--out",
        sim.to_str().unwrap(),
    ];
    simulate.extend(SCENARIO);
    ok(&simulate);
    let (virt, sim) = (columns(&virt), columns(&sim));

    for (name, spec, same_information) in covering_specs() {
        // The experiment: strict about faults (exit 3, no file), not about
        // slips (judged below).
        let real = p("real.csv");
        let experiment = until_clean(
            name,
            || {
                let (_server, device) = serve(dir.path(), &spec);
                ehvs()
                    .args(["experiment", "--signal", tri.to_str().unwrap()])
                    .args(["--out", real.to_str().unwrap(), "--time-scale", "10"])
                    .args(["--max-slips", "1000", "--device", device.to_str().unwrap()])
                    .output()
                    .unwrap()
            },
            |o| {
                let (stdout, stderr) = texts(o);
                if !o.status.success() {
                    Err(format!("failed: {stdout}{stderr}"))
                } else if !stdout.contains(" 0 sample slips") {
                    Err(format!("slipped: {stdout}"))
                } else {
                    Ok(())
                }
            },
        );
        let stdout = success_stdout(&experiment);
        assert!(
            stdout.contains("open-loop experiment on"),
            "{name}: {stdout}"
        );
        let exact = same_information && stdout.contains(" 0 sample slips");
        let real = columns(&real);
        assert_eq!(real.names(), virt.names(), "{name}");
        for col in real.names() {
            let (a, b) = (real.column(col).unwrap(), virt.column(col).unwrap());
            assert_eq!(a.len(), b.len(), "{name}: {col}");
            if col == "y" && !exact {
                let worst = a
                    .iter()
                    .zip(b)
                    .map(|(x, z)| (x - z).abs())
                    .fold(0.0, f64::max);
                eprintln!("{name}: experiment max |y - y_virtual| = {worst:.4} L/min");
                let off = a
                    .iter()
                    .zip(b)
                    .filter(|(x, z)| (*x - *z).abs() > 0.05)
                    .count();
                assert!(
                    off * 20 <= a.len(),
                    "{name}: y differs by more than 0.05 L/min on {off} of {} samples\n{stdout}",
                    a.len()
                );
            } else {
                for (k, (x, z)) in a.iter().zip(b).enumerate() {
                    assert_eq!(x.to_bits(), z.to_bits(), "{name}: {col} at sample {k}");
                }
            }
        }

        // The controller: no limit on faults, so a faulted run exits 0 and
        // says so; such a run, or one that slipped, is repeated.
        let log = &b.log;
        let run = until_clean(
            name,
            || {
                let (_server, device) = serve(dir.path(), &spec);
                b.run_device(&device)
                    .args(SCENARIO)
                    .args(["--time-scale", "10", "--force"])
                    .output()
                    .unwrap()
            },
            |o| {
                let (stdout, stderr) = texts(o);
                if !o.status.success() {
                    Err(format!("failed: {stdout}{stderr}"))
                } else if !stdout.contains("io errors: 0 cycles") {
                    Err(format!("faulted: {stdout}"))
                } else if !stdout.contains("sample slips: 0\n") {
                    Err(format!("slipped: {stdout}"))
                } else {
                    Ok(())
                }
            },
        );
        let stdout = success_stdout(&run);
        let rows = read_log(log);
        assert_eq!(rows.len(), 201, "{name}: {stdout}");
        assert!(
            rows.iter().all(|r| !r.io_error && !r.safe && r.y.is_some()),
            "{name}: a faulted run after three: {stdout}"
        );
        let (y_d, y, v) = (
            sim.column("y_d").unwrap(),
            sim.column("y").unwrap(),
            sim.column("v").unwrap(),
        );
        assert_eq!(y.len(), rows.len(), "{name}");
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(r.y_d.to_bits(), y_d[k].to_bits(), "{name}: y_d at {k}");
        }
        let slips = number_after(&stdout, "sample slips:");
        if same_information && slips == 0.0 {
            for (k, r) in rows.iter().enumerate() {
                assert_eq!(r.y.unwrap().to_bits(), y[k].to_bits(), "{name}: y at {k}");
                assert_eq!(r.v.to_bits(), v[k].to_bits(), "{name}: v at {k}");
            }
        } else {
            let (rms_run, max_run) = rms_max(rows.iter().map(|r| (r.y_d, r.y.unwrap())));
            let (rms_sim, max_sim) = rms_max(y_d.iter().copied().zip(y.iter().copied()));
            eprintln!(
                "{name}: run tracking rms {rms_run:.4} (simulation {rms_sim:.4}), max {max_run:.4} ({max_sim:.4}) L/min"
            );
            assert!(
                (rms_run - rms_sim).abs() <= 0.05 * rms_sim,
                "{name}: rms {rms_run} vs {rms_sim}\n{stdout}"
            );
            assert!(
                (max_run - max_sim).abs() <= 0.25,
                "{name}: max {max_run} vs {max_sim}\n{stdout}"
            );
        }
        eprintln!("{name}: experiment exact {exact}, run slips {slips}");
    }
}
