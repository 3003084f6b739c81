//! `ehvs signal` and `ehvs identify`: files written, JSON shape, artefacts
//! that read back, one-line errors with exit status 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ehvs::core::actuator::VoltRange;
use ehvs::core::inverse::InversePi;
use ehvs::core::inverse::InversePiParams;
use ehvs::data::csv::{ColumnSpec, read_measurement, write_csv};
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::rig::hysteresis::{ValveConfig, ValveModel};
use ehvs::rig::{RigConfig, VirtualRig, default_inverse};
use ehvs::signal::{Prbs, Signal, Triangle};
use serde_json::Value;

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn path(dir: &Path, name: &str) -> PathBuf {
    dir.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// stderr as text, asserting the CLI failed with status 2 and one line.
fn one_line_error(out: &Output) -> String {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err:?}");
    err
}

/// The Section 2.2 triangle through the (noise-free) forward valve, with
/// custom column names.
fn write_triangle(file: &Path, v_name: &str, y_name: &str) {
    let tri = Triangle::section2_identification();
    let v = tri.samples();
    let mut valve = ValveModel::new(ValveConfig::default()).unwrap();
    let y: Vec<f64> = v.iter().map(|&x| valve.step(x)).collect();
    write_csv(file, &[("t", &tri.times_s()), (v_name, &v), (y_name, &y)]).unwrap();
}

/// A PRBS record of the default rig under its feedforward, noise seed `seed`.
fn write_prbs(file: &Path, seed: u64) {
    let p = Prbs::section3_identification();
    let r = p.samples();
    let mut rig = VirtualRig::new(&RigConfig::default(), seed).unwrap();
    let mut inv = InversePi::new(default_inverse(), VoltRange::default()).unwrap();
    let y: Vec<f64> = r
        .iter()
        .map(|&rk| {
            let y = rig.output().y_meas_lpm;
            rig.step(inv.step(rk).v);
            y
        })
        .collect();
    write_csv(file, &[("t", &p.times_s()), ("r", &r), ("y", &y)]).unwrap();
}

#[test]
fn signal_files_have_the_paper_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let tri = path(dir.path(), "tri.csv");
    let out = ehvs(&["signal", "triangle", "--out", s(&tri)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = read_measurement(&tri, &ColumnSpec::new().require("v")).unwrap();
    assert_eq!(m.len(), 1001);
    assert!((m.ts_s() - 0.1).abs() < 1e-12);
    let v = m.column("v").unwrap();
    assert_eq!((v[0], v[500], v[1000]), (0.0, 7.5, 0.0));

    let prbs = path(dir.path(), "prbs.csv");
    assert!(
        ehvs(&[
            "signal",
            "prbs",
            "--out",
            s(&prbs),
            "--bits",
            "7",
            "--seed",
            "0x2A"
        ])
        .status
        .success()
    );
    let m = read_measurement(&prbs, &ColumnSpec::new().require("r")).unwrap();
    assert_eq!(m.len(), 251);
    let want = Prbs::section3_identification()
        .with_register_bits(7)
        .unwrap()
        .with_seed(42)
        .unwrap()
        .samples();
    assert_eq!(m.column("r").unwrap(), want.as_slice());

    let sine = path(dir.path(), "sine.csv");
    assert!(
        ehvs(&[
            "signal",
            "sine",
            "--preset",
            "cutoff",
            "--column",
            "yd",
            "--out",
            s(&sine)
        ])
        .status
        .success()
    );
    let m = read_measurement(&sine, &ColumnSpec::new().require("yd")).unwrap();
    assert_eq!(m.len(), 301);
    let yd = m.column("yd").unwrap();
    // 4.8 + 4.8 sin(0.8πt − π/2): 0 at t = 0 and t = 2.5 s (period 2.5 s).
    assert!(
        yd[0].abs() < 1e-12 && yd[25].abs() < 1e-12,
        "{} {}",
        yd[0],
        yd[25]
    );
    assert!(yd.iter().all(|&x| (-1e-12..=9.6 + 1e-12).contains(&x)));

    let sine2 = path(dir.path(), "sine2.csv");
    assert!(
        ehvs(&[
            "signal",
            "sine",
            "--phase-rad",
            "-pi/2",
            "--amplitude",
            "4",
            "--out",
            s(&sine2)
        ])
        .status
        .success()
    );
    assert_eq!(
        read_measurement(&sine2, &ColumnSpec::new().require("r"))
            .unwrap()
            .len(),
        401
    );

    let err = one_line_error(&ehvs(&[
        "signal",
        "triangle",
        "--freq-hz",
        "-1",
        "--out",
        s(&tri),
    ]));
    assert_eq!(
        err.trim_end(),
        "error: --freq-hz: -1: must be finite and > 0"
    );
}

#[test]
fn identify_hysteresis_writes_the_inverse_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let data = path(dir.path(), "tri.csv");
    write_triangle(&data, "volts", "flow");
    let inv = path(dir.path(), "inverse.toml");
    let out = ehvs(&[
        "identify",
        "hysteresis",
        "--data",
        s(&data),
        "--out",
        s(&inv),
        "--input-col",
        "volts",
        "--output-col",
        "flow",
        "--seed",
        "5",
        "--runs",
        "1",
        "--iterations",
        "60",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Not a terminal: no progress bar.
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "objective",
        "mean_abs_err_v",
        "params",
        "seed",
        "evaluations",
        "seconds",
    ] {
        assert!(j.get(key).is_some(), "missing {key}: {j}");
    }
    assert_eq!(j["seed"], 5);
    assert!(j["mean_abs_err_v"].as_f64().unwrap() < 0.1, "{j}");
    // No deadband: the auto resolution is the fine default.
    assert_eq!(j["resolution"], serde_json::json!([0.005, 0.005]), "{j}");
    // The file and the JSON hold the same numbers (compared as floats:
    // serde_json's default parser may be 1 ulp off the shortest text).
    let params = InversePiParams::read(&inv).unwrap();
    let flat = |v: &Value| -> Vec<f64> {
        let p = &v["params"];
        let mut x = vec![
            p["n"].as_f64().unwrap(),
            p["c_v"].as_f64().unwrap(),
            p["c_y"].as_f64().unwrap(),
            p["b_q"].as_f64().unwrap(),
        ];
        for key in ["a_l", "a_r", "c_g"] {
            x.extend(
                p[key]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|e| e.as_f64().unwrap()),
            );
        }
        x
    };
    let mut file = vec![params.n as f64, params.c_v, params.c_y, params.b_q];
    file.extend(params.a_l.iter().chain(&params.a_r).chain(&params.c_g));
    for (a, b) in file.iter().zip(flat(&j)) {
        assert!((a - b).abs() <= 4.0 * f64::EPSILON * a.abs(), "{a} vs {b}");
    }

    // The table form names the objective, the error in V and the seed.
    let out = ehvs(&[
        "identify",
        "hysteresis",
        "--data",
        s(&data),
        "--out",
        s(&inv),
        "--input-col",
        "volts",
        "--output-col",
        "flow",
        "--runs",
        "1",
        "--iterations",
        "20",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("objective (eq. 6)") && text.contains(" V") && text.contains("seed 1"),
        "{text}"
    );
}

#[test]
fn identify_dynamics_writes_the_plant_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<PathBuf> = (0..3)
        .map(|i| {
            let f = path(dir.path(), &format!("prbs{i}.csv"));
            write_prbs(&f, i);
            f
        })
        .collect();
    let plant = path(dir.path(), "plant.toml");
    let mut args = vec!["identify", "dynamics", "--data"];
    args.extend(files.iter().map(|f| s(f)));
    args.extend(["--out", s(&plant), "--json"]);
    let out = ehvs(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    let cands = j["candidates"].as_array().unwrap();
    assert_eq!(cands.len(), 3);
    for c in cands {
        assert!(c["objective"].as_f64().unwrap() > 0.0);
        assert_eq!(c["den"].as_array().unwrap().len(), 3);
    }
    let f = PlantFile::read(&plant).unwrap();
    assert_eq!(f.candidates.len(), 3);
    let nominal = j["nominal"]["index"].as_u64().unwrap() as usize;
    assert_eq!(f.candidates[nominal].plant, f.plant);
    let den = j["nominal"]["den"].as_array().unwrap();
    for (a, b) in f.plant.den().coeffs().iter().zip(den) {
        assert!((a - b.as_f64().unwrap()).abs() <= 4.0 * f64::EPSILON * a.abs());
    }
}

#[test]
fn bad_files_fail_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let inv = path(dir.path(), "inverse.toml");
    let run = |file: &Path| {
        ehvs(&[
            "identify",
            "hysteresis",
            "--data",
            s(file),
            "--out",
            s(&inv),
        ])
    };

    let missing = path(dir.path(), "missing.csv");
    write_csv(
        &missing,
        &[("t", &[0.0, 0.1, 0.2]), ("v", &[0.0, 1.0, 2.0])],
    )
    .unwrap();
    let err = one_line_error(&run(&missing));
    assert!(err.contains("missing.csv:1: missing column 'y'"), "{err}");

    let nan = path(dir.path(), "nan.csv");
    std::fs::write(&nan, "t,v,y\n0,0,0\n0.1,1,nan\n").unwrap();
    let err = one_line_error(&run(&nan));
    assert!(err.contains("nan.csv:3: column 'y'"), "{err}");

    let jitter = path(dir.path(), "jitter.csv");
    let t: Vec<f64> = (0..40)
        .map(|k| k as f64 * 0.1 + if k == 20 { 0.02 } else { 0.0 })
        .collect();
    let x: Vec<f64> = (0..40).map(f64::from).collect();
    write_csv(&jitter, &[("t", &t), ("v", &x), ("y", &x)]).unwrap();
    let err = one_line_error(&run(&jitter));
    assert!(err.contains("sampling is not uniform"), "{err}");

    let short = path(dir.path(), "short.csv");
    write_csv(
        &short,
        &[
            ("t", &[0.0, 0.1, 0.2]),
            ("v", &[0.0, 1.0, 2.0]),
            ("y", &[0.0, 1.0, 2.0]),
        ],
    )
    .unwrap();
    let err = one_line_error(&run(&short));
    assert!(
        err.contains("short.csv: 3 samples but at least 24 needed"),
        "{err}"
    );

    let flat = path(dir.path(), "flat.csv");
    let t: Vec<f64> = (0..40).map(|k| f64::from(k) * 0.1).collect();
    write_csv(&flat, &[("t", &t), ("r", &[4.8; 40]), ("y", &x)]).unwrap();
    let plant = path(dir.path(), "plant.toml");
    let err = one_line_error(&ehvs(&[
        "identify",
        "dynamics",
        "--data",
        s(&flat),
        "--out",
        s(&plant),
    ]));
    assert!(err.contains("r is constant (4.8)"), "{err}");
    assert!(!plant.exists() && !inv.exists());
}

/// A record of 40/((s + 1)(s² + 4s + 40)) with 3 samples (0.3 s) of input
/// delay under the paper's PRBS (register seed `seed`), simulated by RK4 on
/// the state equations (100 steps per sample, input held), plus noise of
/// σ = 0.05 L/min (sum of 12 xorshift uniforms).
fn write_third_order(file: &Path, seed: u32) {
    let p = Prbs::section3_identification().with_seed(seed).unwrap();
    let r = p.samples();
    let den = [1.0, 5.0, 44.0, 40.0];
    let f = |x: [f64; 3], u: f64| {
        [
            -den[1] * x[0] - den[2] * x[1] - den[3] * x[2] + u,
            x[0],
            x[1],
        ]
    };
    let h = 0.1 / 100.0;
    let mut x = [0.0f64; 3];
    let mut state = 0x9E37_79B9_7F4A_7C15_u64 ^ u64::from(seed);
    let mut uniform = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut y = Vec::with_capacity(r.len());
    for k in 0..r.len() {
        let noise: f64 = (0..12).map(|_| uniform()).sum::<f64>() - 6.0;
        y.push(40.0 * x[2] + 0.05 * noise);
        let u = if k >= 3 { r[k - 3] } else { 0.0 };
        for _ in 0..100 {
            let add = |a: [f64; 3], b: [f64; 3], s: f64| {
                [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
            };
            let k1 = f(x, u);
            let k2 = f(add(x, k1, h / 2.0), u);
            let k3 = f(add(x, k2, h / 2.0), u);
            let k4 = f(add(x, k3, h), u);
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    write_csv(file, &[("t", &p.times_s()), ("r", &r), ("y", &y)]).unwrap();
}

#[test]
fn identify_dynamics_order_auto_finds_third_order_with_delay() {
    let dir = tempfile::tempdir().unwrap();
    let files: Vec<PathBuf> = [3, 11, 23]
        .iter()
        .map(|&seed| {
            let f = path(dir.path(), &format!("prbs{seed}.csv"));
            write_third_order(&f, seed);
            f
        })
        .collect();
    let plant = path(dir.path(), "plant.toml");
    let mut args = vec!["identify", "dynamics", "--out", s(&plant), "--data"];
    args.extend(files.iter().map(|f| s(f)));
    args.extend([
        "--order",
        "auto",
        "--max-poles",
        "3",
        "--max-delay-samples",
        "4",
        "--runs",
        "1",
        "--json",
    ]);
    let out = ehvs(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    // The known structure: 3 poles, no zero, 3 samples of delay.
    assert_eq!(j["structure"]["poles"], 3, "{j}");
    assert_eq!(j["structure"]["zeros"], 0, "{j}");
    assert_eq!(j["structure"]["delay_samples"], 3, "{j}");
    assert_eq!(j["selection"].as_array().unwrap().len(), 6 * 5);
    let f = PlantFile::read(&plant).unwrap();
    assert!((f.delay_s - 0.3).abs() < 1e-12, "{}", f.delay_s);
    assert_eq!(f.plant.den().coeffs().len(), 4);
    assert_eq!(f.candidates.len(), 3);

    // A fixed structure fitted jointly, validated on a record it was fitted
    // to and on one it was not.
    let joint = path(dir.path(), "joint.toml");
    let out = ehvs(&[
        "identify",
        "dynamics",
        "--out",
        s(&joint),
        "--data",
        s(&files[0]),
        s(&files[1]),
        "--poles",
        "3",
        "--zeros",
        "0",
        "--delay-samples",
        "3",
        "--joint",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        j["nominal_index"].is_null() && j["joint"].is_object(),
        "{j}"
    );
    let den = PlantFile::read(&joint)
        .unwrap()
        .plant
        .den()
        .coeffs()
        .to_vec();
    for (got, want) in den.iter().zip([1.0, 5.0, 44.0, 40.0]) {
        assert!((got - want).abs() < 0.05 * want, "{den:?}");
    }
    let out = ehvs(&[
        "validate",
        "dynamics",
        "--plant",
        s(&joint),
        "--data",
        s(&files[2]),
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // Noise-limited: mean |e| of the σ = 0.05 noise alone is 0.040 L/min.
    let rec = &v["records"][0];
    assert!(rec["mean_abs_err"].as_f64().unwrap() < 0.045, "{v}");
    assert!(rec["fit_percent"].as_f64().unwrap() > 94.0, "{v}");

    // Cross-validation needs two records.
    let err = one_line_error(&ehvs(&[
        "identify",
        "dynamics",
        "--out",
        s(&joint),
        "--data",
        s(&files[0]),
        "--order",
        "auto",
    ]));
    assert!(
        err.contains("--order auto") && err.contains("2 or more"),
        "{err}"
    );
}

/// A 5 s PRBS record at 1 kHz (0.1 s bits) of the default rig with its
/// sensor noise, under its feedforward.
fn write_prbs_1khz(file: &Path) {
    let (ts, n, per_bit) = (0.001, 5001, 100);
    let cfg = RigConfig {
        ts_s: ts,
        ..RigConfig::default()
    };
    let mut rig = VirtualRig::new(&cfg, 3).unwrap();
    let mut inv = InversePi::new(default_inverse(), VoltRange::default()).unwrap();
    let bits = Prbs::section3_identification().samples();
    let r: Vec<f64> = (0..n).map(|k| bits[(k / per_bit) % bits.len()]).collect();
    let t: Vec<f64> = (0..n).map(|k| k as f64 * ts).collect();
    let y: Vec<f64> = r
        .iter()
        .map(|&rk| {
            let y = rig.output().y_meas_lpm;
            rig.step(inv.step(rk).v);
            y
        })
        .collect();
    write_csv(file, &[("t", &t), ("r", &r), ("y", &y)]).unwrap();
}

#[test]
fn identify_dynamics_searches_on_blocks_by_default() {
    let dir = tempfile::tempdir().unwrap();
    let data = path(dir.path(), "prbs1k.csv");
    write_prbs_1khz(&data);
    let plant = path(dir.path(), "plant.toml");
    let fit = |blocks: &str| -> Value {
        let out = ehvs(&[
            "identify",
            "dynamics",
            "--data",
            s(&data),
            "--out",
            s(&plant),
            "--search-blocks",
            blocks,
            "--json",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice::<Value>(&out.stdout).unwrap()["candidates"][0].clone()
    };
    let (auto, off) = (fit("auto"), fit("off"));
    // 5001 samples: m = 20 (250 blocks, and 20 divides the 100-sample
    // bits); the fitted pole near 21.6 rad/s allows m <= pi/(4 * 21.6 *
    // 0.001) = 36.
    assert_eq!(auto["search_block_samples"], 20, "{auto}");
    assert_eq!(off["search_block_samples"], 1, "{off}");
    // Both finish on every sample: the same eq. (12) optimum.
    let (la, lo) = (
        auto["objective"].as_f64().unwrap(),
        off["objective"].as_f64().unwrap(),
    );
    assert!((la - lo).abs() <= 1e-6 * lo, "{la} vs {lo}");

    let out = ehvs(&[
        "identify",
        "dynamics",
        "--data",
        s(&data),
        "--out",
        s(&plant),
        "--search-blocks",
        "0",
    ]);
    let err = one_line_error(&out);
    assert!(err.contains("--search-blocks"), "{err}");
}
