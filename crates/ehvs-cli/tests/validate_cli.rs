//! `ehvs validate dynamics|hysteresis`: metrics against a hand-computed
//! case, the plant file's delay, JSON shape, one-line errors with exit
//! status 2.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ehvs::core::actuator::VoltRange;
use ehvs::core::inverse::InversePi;
use ehvs::data::csv::write_csv;
use ehvs::data::toml::Artefact;
use ehvs::rig::default_inverse;
use ehvs::rig::hysteresis::{ValveConfig, ValveModel};
use ehvs::signal::{Signal, Triangle};
use serde_json::Value;

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok_json(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON document")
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

/// The record of `tests/refs/validate_cli_refs.py`: P(s) = ln2/(s + ln2),
/// 1 s of delay, T = 1 s, from rest; y = ŷ + a known perturbation.
fn hand_record(dir: &Path) -> (PathBuf, PathBuf) {
    let n = 30;
    let r: Vec<f64> = (0..n)
        .map(|k| if (5 * k) % 7 >= 3 { 1.0 } else { 0.0 })
        .collect();
    let mut yh = vec![0.0];
    for k in 0..n - 1 {
        let u = if k >= 1 { r[k - 1] } else { 0.0 };
        yh.push(yh[k] / 2.0 + u / 2.0);
    }
    let y: Vec<f64> = (0..n)
        .map(|k| yh[k] + (((13 * k + 5) % 9) as f64 - 4.0) / 64.0)
        .collect();
    let t: Vec<f64> = (0..n).map(|k| k as f64).collect();
    let data = dir.join("rec.csv");
    write_csv(&data, &[("t", &t), ("r", &r), ("y", &y)]).unwrap();
    let plant = dir.join("plant.toml");
    std::fs::write(
        &plant,
        format!(
            "[plant]\nnum = [{l}]\nden = [1.0, {l}]\ndelay_s = 1.0\n\n[[candidates]]\nnum = [{l}]\nden = [1.0, {l}]\nobjective = 1.0\n",
            l = std::f64::consts::LN_2
        ),
    )
    .unwrap();
    (plant, data)
}

#[test]
fn dynamics_metrics_match_a_hand_computed_case() {
    let dir = tempfile::tempdir().unwrap();
    let (plant, data) = hand_record(dir.path());
    let j = ok_json(&ehvs(&[
        "validate",
        "dynamics",
        "--plant",
        s(&plant),
        "--data",
        s(&data),
        "--initial-state",
        "zero",
        "--json",
    ]));
    let rec = &j["records"][0];
    // Reference: `python3 tests/refs/validate_cli_refs.py` (exact sums,
    // 40-digit roots); the ZOH pole e^{-ln2} is 1/2 to one ulp.
    let close = |key: &str, want: f64| {
        let got = rec[key].as_f64().unwrap();
        assert!((got - want).abs() < 1e-10, "{key}: {got} vs {want}");
    };
    close("fit_percent", 85.069_589_085_931_19);
    close("vaf_percent", 97.774_222_977_087_24);
    close("max_abs_err", 0.0625);
    assert_eq!(rec["residual_autocorr_outside"], 2);
    assert_eq!(rec["cross_corr_outside"], 0);
    assert_eq!(rec["n"], 30);
    assert_eq!(rec["delay_samples"], 1);
    assert_eq!(rec["lags"], 25);
    assert_eq!(j["delay_s"], 1.0);
    assert_eq!(j["model"], "nominal");

    // Candidate 0 has no delay: the same record fits worse.
    let j = ok_json(&ehvs(&[
        "validate",
        "dynamics",
        "--plant",
        s(&plant),
        "--data",
        s(&data),
        "--data",
        s(&data),
        "--model",
        "0",
        "--initial-state",
        "zero",
        "--json",
    ]));
    assert_eq!(j["records"].as_array().unwrap().len(), 2);
    assert_eq!(j["records"][0]["delay_samples"], 0);
    assert!(j["records"][0]["fit_percent"].as_f64().unwrap() < 80.0);

    // The text table: one row per file.
    let out = ehvs(&[
        "validate",
        "dynamics",
        "--plant",
        s(&plant),
        "--data",
        s(&data),
        "--initial-state",
        "zero",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("85.07"), "{text}");
    assert!(text.contains("2/25"), "{text}");
}

#[test]
fn dynamics_bad_input_is_one_line_and_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let (plant, data) = hand_record(dir.path());
    let run = |extra: &[&str], plant: &Path| {
        let mut args = vec![
            "validate",
            "dynamics",
            "--plant",
            s(plant),
            "--data",
            s(&data),
        ];
        args.extend_from_slice(extra);
        ehvs(&args)
    };
    let e = one_line_error(&run(&["--model", "3"], &plant));
    assert!(e.contains("--model: 3") && e.contains("1 candidate"), "{e}");
    let e = one_line_error(&run(&["--model", "x"], &plant));
    assert!(e.contains("--model"), "{e}");

    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[plant]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay_s = -0.5\n",
    )
    .unwrap();
    let e = one_line_error(&run(&[], &bad));
    assert!(e.contains("bad.toml:4: plant.delay_s"), "{e}");

    // Half a sample of delay cannot be simulated as z^-K.
    std::fs::write(
        &bad,
        "[plant]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay_s = 0.5\n",
    )
    .unwrap();
    let e = one_line_error(&run(&[], &bad));
    assert!(
        e.contains("delay") && e.contains("whole number of samples"),
        "{e}"
    );

    let e = one_line_error(&ehvs(&[
        "validate",
        "dynamics",
        "--plant",
        s(&plant),
        "--data",
        s(&data),
        "--input-col",
        "u",
    ]));
    assert!(e.contains("rec.csv") && e.contains('u'), "{e}");
}

#[test]
fn hysteresis_reports_the_objective_and_the_compensation() {
    let dir = tempfile::tempdir().unwrap();
    let tri = Triangle::section2_identification();
    let v = tri.samples();
    let mut valve = ValveModel::new(ValveConfig::default()).unwrap();
    let y: Vec<f64> = v.iter().map(|&x| valve.step(x)).collect();
    let data = dir.path().join("tri.csv");
    write_csv(&data, &[("t", &tri.times_s()), ("v", &v), ("y", &y)]).unwrap();
    let inverse = dir.path().join("inverse.toml");
    default_inverse().write(&inverse, &[]).unwrap();

    // A feedforward record: r through the inverse into the valve.
    let r: Vec<f64> = y.iter().map(|x| 0.9 * x + 0.3).collect();
    let mut inv = InversePi::new(default_inverse(), VoltRange::default()).unwrap();
    let mut valve = ValveModel::new(ValveConfig::default()).unwrap();
    let (mut vf, mut yf) = (Vec::new(), Vec::new());
    for &rk in &r {
        let vk = inv.step(rk).v;
        vf.push(vk);
        yf.push(valve.step(vk));
    }
    let ff = dir.path().join("ff.csv");
    write_csv(
        &ff,
        &[("t", &tri.times_s()), ("v", &vf), ("y", &yf), ("r", &r)],
    )
    .unwrap();

    let j = ok_json(&ehvs(&[
        "validate",
        "hysteresis",
        "--inverse",
        s(&inverse),
        "--data",
        s(&data),
        "--data",
        s(&ff),
        "--json",
    ]));
    let recs = j["records"].as_array().unwrap();
    assert_eq!(recs.len(), 2);
    let obj = recs[0]["objective"].as_f64().unwrap();
    let mean = recs[0]["mean_abs_err_v"].as_f64().unwrap();
    // L of eq. (6) is Σ|e|/c_v: the two columns agree.
    let n = recs[0]["n"].as_f64().unwrap();
    let c_v = j["params"]["c_v"].as_f64().unwrap();
    assert!(
        (obj - mean * n / c_v).abs() < 1e-9 * obj.max(1.0),
        "{obj} {mean}"
    );
    assert!(recs[0]["compensation"].is_null());
    let c = &recs[1]["compensation"];
    // The record was made with this inverse: its v is Φ̂⁻¹[r] exactly.
    assert!(c["command_max_dev_v"].as_f64().unwrap() < 1e-12, "{c}");
    assert!(c["mean_abs_err_lpm"].as_f64().unwrap() > 0.0);

    let e = one_line_error(&ehvs(&[
        "validate",
        "hysteresis",
        "--inverse",
        s(&inverse),
        "--data",
        s(&data),
        "--reference-col",
        "r",
    ]));
    assert!(e.contains("tri.csv"), "{e}");
}
