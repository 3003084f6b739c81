//! `ehvs experiment`: an excitation file of `ehvs signal` run on the
//! virtual rig gives the measurement file `ehvs identify` and
//! `ehvs design cutoff` read, equal bit for bit to the library's own run;
//! bad input is one line and exit status 2, and leaves no output file.

use std::path::Path;
use std::process::{Command, Output};

use ehvs::core::structure::StructureKind;
use ehvs::data::csv::{ColumnSpec, Measurement, read_measurement};
use ehvs::rig::{RigConfig, VirtualRig, default_inverse};
use ehvs::signal::{Prbs, Signal, Triangle};
use ehvs::sim::{ControllerSpec, MetricsConfig, open_loop, run_reference};

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn ok(args: &[&str]) -> String {
    let o = ehvs(args);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// `ehvs experiment --signal SIG --out OUT EXTRA…`, which must succeed: stdout.
fn experiment(sig: &Path, out: &Path, extra: &[&str]) -> String {
    let mut args = vec!["experiment", "--signal", s(sig), "--out", s(out)];
    args.extend(extra);
    ok(&args)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> Measurement {
    read_measurement(p, &ColumnSpec::new().keep_all_columns()).unwrap()
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn triangle_open_loop_is_the_library_run_and_identifies() {
    let dir = tempfile::tempdir().unwrap();
    let (sig, out) = (dir.path().join("tri.csv"), dir.path().join("tri_run.csv"));
    ok(&["signal", "triangle", "--out", s(&sig)]);
    let text = experiment(&sig, &out, &["--seed", "7"]);
    assert!(
        text.contains("open-loop experiment") && text.contains("seed 7"),
        "{text}"
    );

    let m = read(&out);
    assert_eq!(m.table().names(), ["t", "v", "y"]);
    let tri = Triangle::section2_identification();
    assert_eq!(bits(m.t_s()), bits(&tri.times_s()));
    assert_eq!(bits(m.column("v").unwrap()), bits(&tri.samples()));
    // The library's open-loop run of the same rig and seed.
    let mut rig = VirtualRig::new(&RigConfig::default(), 7).unwrap();
    let run = open_loop(&mut rig, &tri.samples());
    assert_eq!(bits(m.column("y").unwrap()), bits(&run.y_lpm));

    // Same seed, same file; another seed, other noise.
    let again = dir.path().join("again.csv");
    experiment(&sig, &again, &["--seed", "7"]);
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());
    experiment(&sig, &again, &["--seed", "8"]);
    assert_ne!(std::fs::read(&out).unwrap(), std::fs::read(&again).unwrap());

    // The file is what `identify hysteresis` takes.
    let inv = dir.path().join("inverse.toml");
    let json = ok(&[
        "identify",
        "hysteresis",
        "--data",
        s(&out),
        "--out",
        s(&inv),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    let err_v = v["mean_abs_err_v"].as_f64().unwrap();
    // The fit on the built-in rig's triangle: under 0.1 V mean error (the
    // demo's fit of the same experiment: 0.086 V).
    assert!(err_v > 0.0 && err_v < 0.1, "{v}");
}

#[test]
fn prbs_through_the_inverse_is_the_library_run_and_identifies() {
    let dir = tempfile::tempdir().unwrap();
    let sig = dir.path().join("prbs.csv");
    ok(&["signal", "prbs", "--out", s(&sig)]);
    let prbs = Prbs::section3_identification();
    let r = prbs.samples();
    let spec = ControllerSpec {
        structure: StructureKind::FeedforwardOnly,
        inverse: default_inverse(),
        gains: ehvs::core::pid::PidGains::PAPER,
        integrator: Default::default(),
        ..ControllerSpec::section5(StructureKind::FeedforwardOnly)
    };
    let mut files = Vec::new();
    for seed in [1u64, 2, 3] {
        let out = dir.path().join(format!("prbs{seed}.csv"));
        let text = experiment(&sig, &out, &["--seed", &seed.to_string()]);
        assert!(text.contains("compensated experiment"), "{text}");
        let m = read(&out);
        assert_eq!(m.table().names(), ["t", "r", "v", "y"]);
        assert_eq!(bits(m.column("r").unwrap()), bits(&r));
        let lib = run_reference(
            &r,
            &RigConfig::default(),
            &spec,
            seed,
            &MetricsConfig::default(),
        )
        .unwrap()
        .run;
        assert_eq!(bits(m.column("v").unwrap()), bits(&lib.v_v));
        assert_eq!(bits(m.column("y").unwrap()), bits(&lib.y_lpm));
        files.push(out);
    }
    // Three repetitions are what `identify dynamics` takes.
    let plant = dir.path().join("plant.toml");
    let mut args = vec!["identify", "dynamics", "--data"];
    args.extend(files.iter().map(|f| s(f)));
    args.extend(["--out", s(&plant), "--json"]);
    let json = ok(&args);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(v["candidates"].as_array().unwrap().len(), 3, "{v}");
    assert!(plant.exists());
}

#[test]
fn json_summary_names_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let (sig, out) = (dir.path().join("sine.csv"), dir.path().join("run.csv"));
    ok(&["signal", "sine", "--preset", "cutoff", "--out", s(&sig)]);
    let json = experiment(&sig, &out, &["--noise-std", "0", "--json"]);
    let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
    assert_eq!(v["experiment"], "compensated");
    assert_eq!(v["samples"], 301);
    assert_eq!(v["seed"], 1);
    assert_eq!(v["noise_std_lpm"], 0.0);
    assert_eq!(v["ts_s"], 0.1);
    assert!(v["y_max_lpm"].as_f64().unwrap() > 9.0, "{v}");
    // What `design cutoff` takes (t, r, y).
    ok(&["design", "cutoff", "--data", s(&out)]);
}

#[test]
fn bad_input_is_one_line_exit_2_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let log = dir.path().join("run.log");
    let file = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let both = file("both.csv", "t,v,r\n0,0,0\n0.1,1,1\n0.2,0,0\n");
    let none = file("none.csv", "t,x\n0,0\n0.1,1\n0.2,0\n");
    let big = file("big.csv", "t,v\n0,0\n0.1,11\n0.2,0\n");
    let nan = file("nan.csv", "t,v\n0,0\n0.1,NaN\n0.2,0\n");
    let tri = file("tri.csv", "t,v\n0,0\n0.1,1\n0.2,0\n");
    // A port nobody listens on.
    let closed = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .to_string();
    let cases: [(&[&str], &str); 13] = [
        (&["--signal", s(&both)], "both a column 'v'"),
        (&["--signal", s(&none)], "columns found: 't', 'x'"),
        (
            &["--signal", s(&big)],
            "v = 11 V at t = 0.1 s (sample 1) is outside the actuator range",
        ),
        (&["--signal", s(&nan)], "nan.csv:3: column 'v'"),
        (
            &["--signal", s(&tri), "--inverse", s(&tri)],
            "--inverse applies to an r",
        ),
        (&["--signal", s(&tri), "--seed", "-1"], "--seed: `-1`"),
        (
            &["--signal", s(&tri), "--noise-std", "-1"],
            "--noise-std: -1",
        ),
        (
            &["--signal", &format!("{}/missing.csv", s(dir.path()))],
            "missing.csv",
        ),
        (
            &["--signal", s(&tri), "--log", s(&log)],
            "--log applies to a real-time run",
        ),
        (
            &["--signal", s(&tri), "--modbus", "localhost"],
            "--modbus: `localhost` is not HOST:PORT",
        ),
        (
            &["--signal", s(&tri), "--modbus", &closed, "--seed", "2"],
            "--seed applies to the virtual rig",
        ),
        (
            &["--signal", s(&tri), "--modbus", &closed, "--safe-v", "11"],
            "--safe-v: 11",
        ),
        (&["--signal", s(&tri), "--modbus", &closed], &closed),
    ];
    for (extra, needle) in cases {
        let mut args = vec!["experiment", "--out", s(&out)];
        args.extend(extra);
        let o = ehvs(&args);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {e}");
        assert_eq!(e.lines().count(), 1, "{args:?}: {e:?}");
        assert!(
            e.starts_with("error: ") && e.contains(needle),
            "{args:?}: {e:?} lacks {needle:?}"
        );
        assert!(!out.exists(), "{args:?} left {out:?}");
    }
}
