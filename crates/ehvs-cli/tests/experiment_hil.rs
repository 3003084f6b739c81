//! `ehvs experiment --modbus` against `ehvs rig-server` on loopback (T_s
//! 0.1 s at time scale 10: a 10 ms cycle) writes the same file, byte for
//! byte, as `ehvs experiment` on the virtual rig with the server's seed:
//! the open-loop triangle and the PRBS through the inverse model. So does
//! `--device` with a profile file that carries the native map's
//! information (the shipped ehvs-native.toml at the server's address).
//!
//! Byte equality needs a run without an I/O fault (a stall of the loaded
//! machine past the 4 ms timeout: such a run writes no file and ends with an
//! error) and without a sample slip (a stall of half a period, see
//! runtime_hil). Either is repeated, up to three times. If the third run
//! still slipped, t, the signal and v (which never depends on y here) must
//! be equal to the bit, and y close: a slip holds one command one step
//! longer, which at a PRBS edge moves y by up to a whole step for a sample
//! or two (seen: 0.66 L/min after 2 slips), then by the slow mode's small
//! tail. Two slips emulated offline at PRBS edges moved 3 of 251 samples by
//! more than 0.05 L/min. So at most 5 % of the samples may differ by more
//! than 0.05 L/min; a scaling, sign or offset
//! error in the transport moves almost all of them.

mod runtime_support;

use std::path::Path;

use ehvs::data::csv::read_table;
use runtime_support::{
    Server, ehvs, native_profile_at, serial, success_stdout, texts, triangle, until_clean,
};

const SEED: u64 = 5;

fn experiment_over_modbus(signal: &Path, out: &Path, profile: Option<&Path>) -> String {
    let o = until_clean(
        "experiment",
        || {
            let server = Server::start("127.0.0.1:0", 10.0, SEED);
            let mut c = ehvs();
            c.args(["experiment", "--signal", signal.to_str().unwrap()])
                .args(["--out", out.to_str().unwrap(), "--time-scale", "10"])
                // Slips are judged below, not by the strict default.
                .args(["--max-slips", "1000"]);
            match profile {
                Some(p) => {
                    native_profile_at(p, server.addr, &[]);
                    c.arg("--device").arg(p)
                }
                None => c.args(["--modbus", &server.addr.to_string()]),
            };
            c.output().unwrap()
        },
        // Only a faulted (no file written) or slipped run is repeated.
        |o| match texts(o) {
            (s, e) if !o.status.success() && e.contains("not written") => {
                Err(format!("faulted: {s}{e}"))
            }
            (s, _) if o.status.success() && !s.contains(" 0 sample slips") => {
                Err(format!("slipped: {s}"))
            }
            _ => Ok(()),
        },
    );
    let (stdout, stderr) = texts(&o);
    assert!(
        o.status.success(),
        "three runs faulted, or one failed: {stdout}{stderr}"
    );
    stdout
}

#[test]
fn modbus_experiments_equal_the_virtual_rig() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name);
    let ok = |args: &[&str]| {
        success_stdout(&ehvs().args(args).output().unwrap());
    };
    // A 30 s triangle (3 s of wall time) and the paper's 25 s PRBS.
    let tri = p("tri.csv");
    triangle(&tri, "0.05", "30");
    let prbs = p("prbs.csv");
    ok(&["signal", "prbs", "--out", prbs.to_str().unwrap()]);
    let native = p("native.toml");
    for (signal, kind, profile) in [
        (&tri, "open-loop", None),
        (&prbs, "compensated", None),
        (&prbs, "compensated", Some(native.as_path())),
    ] {
        let (real, virt) = (p("real.csv"), p("virtual.csv"));
        let stdout = experiment_over_modbus(signal, &real, profile);
        let place = if profile.is_some() { "" } else { "127.0.0.1:" };
        assert!(
            stdout.contains(&format!("{kind} experiment on {place}")),
            "{stdout}"
        );
        ok(&[
            "experiment",
            "--signal",
            signal.to_str().unwrap(),
            "--out",
            virt.to_str().unwrap(),
            "--seed",
            &SEED.to_string(),
        ]);
        if stdout.contains(" 0 sample slips") {
            assert_eq!(
                std::fs::read(&real).unwrap(),
                std::fs::read(&virt).unwrap(),
                "{kind}: the rig over Modbus and the virtual rig differ"
            );
            continue;
        }
        eprintln!("{kind}: {stdout}(sample slips: y compared sample by sample)");
        let (a, b) = (read_table(&real).unwrap(), read_table(&virt).unwrap());
        assert_eq!(a.names(), b.names());
        for name in a.names() {
            let (x, z) = (a.column(name).unwrap(), b.column(name).unwrap());
            if name == "y" {
                let off = x
                    .iter()
                    .zip(z)
                    .filter(|(p, q)| (*p - *q).abs() > 0.05)
                    .count();
                assert!(
                    off * 20 <= x.len(),
                    "{kind}: y differs by more than 0.05 L/min on {off} of {} samples",
                    x.len()
                );
            } else {
                assert!(
                    x.iter().zip(z).all(|(p, q)| p.to_bits() == q.to_bits()),
                    "{kind}: {name}"
                );
            }
        }
    }
}
