//! A plant file's per-model `delay_s` in `ehvs analyze` and `ehvs design
//! pid`: each model's sampled loop has `z^-K`, `K = delay_s/ts` plus
//! `--delay-samples`.
//!
//! References: (a) identities that do not depend on the code path (a delay
//! of 0.2 s at 0.1 s is two samples: the same loop as `delay_s = 0` with
//! `--delay-samples 2`); (b) the mpmath numbers of
//! crates/ehvs/tests/refs/make_sampled_refs.py (cases `paper_t0p1_delay1`
//! and `third_order_delay2`, built there from first principles with the
//! delay line in the loop; the generated values are in
//! crates/ehvs/tests/refs/sampled_refs.rs), reached here through a plant
//! file's `delay_s` instead of `--delay-samples`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const PAPER_NUM: &str = "[21.620760, 14.488049]";
const PAPER_DEN: &str = "[1.0, 22.163734, 13.738445]";
const PAPER_GAINS: [&str; 6] = [
    "--kp",
    "0.01153700",
    "--ki",
    "3.67703857",
    "--kd",
    "0.00000918",
];

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

/// One line on stderr, exit status 2, containing every one of `parts`.
fn assert_error(out: &Output, parts: &[&str]) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    for p in parts {
        assert!(err.contains(p), "{p:?} not in {err}");
    }
}

/// A plant file: `[plant]` and `[[candidates]]`, each `(num, den, delay_s)`
/// (`None`: no `delay_s` key).
fn plant_file(dir: &Path, name: &str, models: &[(&str, &str, Option<f64>)]) -> PathBuf {
    let mut text = String::new();
    for (i, (n, d, delay)) in models.iter().enumerate() {
        text += if i == 0 {
            "[plant]\n"
        } else {
            "\n[[candidates]]\n"
        };
        text += &format!("num = {n}\nden = {d}\n");
        if let Some(k) = delay {
            text += &format!("delay_s = {k}\n");
        }
        if i > 0 {
            text += "objective = 1.0\n";
        }
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn close(got: f64, want: f64, rel: f64, what: &str) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: {got} vs {want} (rel {:e})",
        ((got - want) / want).abs()
    );
}

fn analyze(plant: &Path, extra: &[&str]) -> Value {
    let mut args = vec!["analyze", "--plant", plant.to_str().unwrap(), "--json"];
    args.extend_from_slice(&PAPER_GAINS);
    args.extend_from_slice(extra);
    json_of(&ehvs(&args))
}

#[test]
fn analyze_delay_s_is_the_same_loop_as_delay_samples() {
    let dir = tempfile::tempdir().unwrap();
    let delayed = plant_file(dir.path(), "d.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.2))]);
    let plain = plant_file(dir.path(), "p.toml", &[(PAPER_NUM, PAPER_DEN, None)]);
    let half = plant_file(dir.path(), "h.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.1))]);
    let a = analyze(&delayed, &["--ts", "0.1"]);
    let b = analyze(&plain, &["--ts", "0.1", "--delay-samples", "2"]);
    let c = analyze(&half, &["--ts", "0.1", "--delay-samples", "1"]);
    // The whole output: continuous (rational part) and sampled figures.
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert_eq!(a["sampled"]["delay_samples"], 2);
    // And it is not the delay-free loop.
    let d = analyze(&plain, &["--ts", "0.1"]);
    assert!(num(&a["sampled"], "ws_s_hinf") > num(&d["sampled"], "ws_s_hinf") + 0.1);
}

#[test]
fn analyze_delay_s_matches_the_mpmath_delay_line() {
    let dir = tempfile::tempdir().unwrap();
    // paper_t0p1_delay1: one sample at 0.1 s.
    let p = plant_file(dir.path(), "p.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.1))]);
    let v = analyze(&p, &["--ts", "0.1"]);
    let s = &v["sampled"];
    assert_eq!(s["delay_samples"], 1);
    close(num(s, "ws_s_hinf"), 1.871_312_682_974_799_2, 1e-9, "ws_s");
    close(num(s, "wt_t_hinf"), 1.166_142_286_537_564, 1e-9, "wt_t");
    close(
        num(s, "max_pole_abs"),
        0.934_662_874_665_344_5,
        1e-9,
        "|z|max",
    );
    // third_order_delay2: two samples at 0.02 s, one from delay_s and one
    // from --delay-samples.
    let p = plant_file(
        dir.path(),
        "t.toml",
        &[("[40.0, 120.0]", "[1.0, 6.0, 37.0, 58.0]", Some(0.02))],
    );
    let args = [
        "analyze",
        "--plant",
        p.to_str().unwrap(),
        "--json",
        "--kp",
        "0.08",
        "--ki",
        "1.5",
        "--kd",
        "0.004",
        "--ts",
        "0.02",
        "--tau-f",
        "0.004",
        "--delay-samples",
        "1",
        "--cutoff-hz",
        "0.5",
        "--m1",
        "0.8",
        "--n1",
        "0.05",
        "--m2",
        "0.3",
        "--n2",
        "0.05",
    ];
    let v = json_of(&ehvs(&args));
    let s = &v["sampled"];
    assert_eq!(s["delay_samples"], 2);
    close(num(s, "ws_s_hinf"), 2.615_303_921_751_261_3, 1e-9, "ws_s");
    close(num(s, "wt_t_hinf"), 1.785_505_133_781_271_5, 1e-9, "wt_t");
    close(
        num(s, "max_pole_abs"),
        0.985_803_985_951_144_4,
        1e-9,
        "|z|max",
    );
}

#[test]
fn analyze_robust_gives_each_model_its_own_delay() {
    let dir = tempfile::tempdir().unwrap();
    let cand = ("[21.5, 14.4]", "[1.0, 22.0, 13.7]");
    let set = plant_file(
        dir.path(),
        "set.toml",
        &[
            (PAPER_NUM, PAPER_DEN, Some(0.2)),
            (cand.0, cand.1, Some(0.1)),
            (cand.0, cand.1, None),
        ],
    );
    let v = analyze(&set, &["--ts", "0.1", "--robust", "--delay-samples", "1"]);
    let models = v["models"].as_array().unwrap();
    // The same transfer function with another delay is another model.
    assert_eq!(models.len(), 3);
    let k: Vec<u64> = models
        .iter()
        .map(|m| m["delay_samples"].as_u64().unwrap())
        .collect();
    assert_eq!(k, [3, 2, 1]);
    // Each model's sampled norms are those of that model alone, delay-free
    // in the file, with its total delay given as --delay-samples.
    let alone = plant_file(dir.path(), "c.toml", &[(cand.0, cand.1, None)]);
    for (m, k) in [(&models[1], "2"), (&models[2], "1")] {
        let a = analyze(&alone, &["--ts", "0.1", "--delay-samples", k]);
        for key in ["ws_s_hinf", "wt_t_hinf"] {
            close(num(&m["sampled"], key), num(&a["sampled"], key), 1e-12, key);
        }
    }
    let a = analyze(
        &plant_file(dir.path(), "n.toml", &[(PAPER_NUM, PAPER_DEN, None)]),
        &["--ts", "0.1", "--delay-samples", "3"],
    );
    close(
        num(&models[0]["sampled"], "ws_s_hinf"),
        num(&a["sampled"], "ws_s_hinf"),
        1e-12,
        "nominal ws_s",
    );
}

#[test]
fn a_delay_that_is_not_whole_samples_is_one_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = plant_file(
        dir.path(),
        "d.toml",
        &[
            (PAPER_NUM, PAPER_DEN, Some(0.2)),
            ("[21.5, 14.4]", "[1.0, 22.0, 13.7]", Some(0.05)),
        ],
    );
    let ps = p.to_str().unwrap();
    let mut args = vec!["analyze", "--plant", ps, "--ts", "0.15"];
    args.extend_from_slice(&PAPER_GAINS);
    assert_error(
        &ehvs(&args),
        &["d.toml", "model 0 (nominal)", "delay_s = 0.2", "0.15"],
    );
    let mut args = vec!["analyze", "--plant", ps, "--ts", "0.1", "--robust"];
    args.extend_from_slice(&PAPER_GAINS);
    assert_error(
        &ehvs(&args),
        &["d.toml", "model 1", "delay_s = 0.05", "whole number"],
    );
    let out = ehvs(&["design", "pid", "--plant", ps, "--ts", "0.15"]);
    assert_error(&out, &["d.toml", "model 0 (nominal)", "delay_s = 0.2"]);
    // Too many samples in total.
    let out = ehvs(&[
        "design",
        "pid",
        "--plant",
        ps,
        "--ts",
        "0.1",
        "--delay-samples",
        "15",
    ]);
    assert_error(&out, &["d.toml", "--delay-samples 15", "16"]);
}

#[test]
fn design_pid_without_ts_refuses_a_delayed_model() {
    let dir = tempfile::tempdir().unwrap();
    let p = plant_file(dir.path(), "d.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.2))]);
    let out = ehvs(&["design", "pid", "--plant", p.to_str().unwrap()]);
    assert_error(
        &out,
        &["d.toml", "model 0 (nominal)", "delay_s = 0.2", "give --ts"],
    );
    // Only a candidate delayed: refused with --robust, not without.
    let p = plant_file(
        dir.path(),
        "c.toml",
        &[
            (PAPER_NUM, PAPER_DEN, None),
            ("[21.5, 14.4]", "[1.0, 22.0, 13.7]", Some(0.1)),
        ],
    );
    let ps = p.to_str().unwrap();
    let out = ehvs(&["design", "pid", "--plant", ps, "--robust"]);
    assert_error(&out, &["c.toml", "model 1", "give --ts"]);
    assert!(
        ehvs(&["design", "pid", "--plant", ps, "--json"])
            .status
            .success()
    );
}

#[test]
fn design_pid_certifies_each_models_delay_and_writes_it() {
    let dir = tempfile::tempdir().unwrap();
    let weights = ["--cutoff-hz", "0.3", "--m1", "0.2"];
    let delayed = plant_file(dir.path(), "d.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.2))]);
    let plain = plant_file(dir.path(), "p.toml", &[(PAPER_NUM, PAPER_DEN, None)]);
    let design = |p: &Path, extra: &[&str]| {
        let mut args = vec!["design", "pid", "--plant", p.to_str().unwrap(), "--json"];
        args.extend_from_slice(&weights);
        args.extend_from_slice(extra);
        json_of(&ehvs(&args))
    };
    // The identity: the same search on the same loop gives the same gains.
    let a = design(&delayed, &["--ts", "0.1"]);
    let b = design(&plain, &["--ts", "0.1", "--delay-samples", "2"]);
    assert_eq!(a["feasible"], true);
    for key in ["kp", "ki", "kd", "objective"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    assert_eq!(a["sampled"], b["sampled"]);
    assert_eq!(a["sampled"]["delay_samples"], 2);

    // A two-model set with delays of 2 and 1 samples: controller.toml names
    // each model's, and analyze --pid reads it back.
    let set = plant_file(
        dir.path(),
        "set.toml",
        &[
            (PAPER_NUM, PAPER_DEN, Some(0.2)),
            ("[21.5, 14.4]", "[1.0, 22.0, 13.7]", Some(0.1)),
        ],
    );
    let ctl = dir.path().join("controller.toml");
    let mut args = vec![
        "design",
        "pid",
        "--plant",
        set.to_str().unwrap(),
        "--ts",
        "0.1",
    ];
    args.extend_from_slice(&["--robust", "--out", ctl.to_str().unwrap()]);
    args.extend_from_slice(&weights);
    let out = ehvs(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("(model: K = delay_s/T + --delay-samples): 0: 2, 1: 1"),
        "{text}"
    );
    let file =
        <ehvs::data::controller_file::ControllerFile as ehvs::data::toml::Artefact>::read(&ctl)
            .unwrap();
    let cert = file.certificate.unwrap();
    assert_eq!(cert.delay_samples, Some(2));
    let per: Vec<Option<u32>> = cert.per_model.iter().map(|m| m.delay_samples).collect();
    assert_eq!(per, [Some(2), Some(1)]);
    let mut args = vec![
        "analyze",
        "--plant",
        set.to_str().unwrap(),
        "--json",
        "--robust",
    ];
    args.extend_from_slice(&["--pid", ctl.to_str().unwrap()]);
    args.extend_from_slice(&weights);
    let v = json_of(&ehvs(&args));
    let ws: Vec<f64> = v["models"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| num(&m["sampled"], "ws_s_hinf"))
        .collect();
    let want: Vec<f64> = cert
        .per_model
        .iter()
        .map(|m| m.sampled_ws_s_hinf.unwrap())
        .collect();
    assert_eq!(ws.len(), want.len());
    for (g, w) in ws.iter().zip(&want) {
        close(*g, *w, 1e-12, "sampled ws_s read back");
    }
}

#[test]
fn design_cutoff_scan_reads_each_models_delay() {
    let dir = tempfile::tempdir().unwrap();
    let delayed = plant_file(dir.path(), "d.toml", &[(PAPER_NUM, PAPER_DEN, Some(0.1))]);
    let ds = delayed.to_str().unwrap();
    // Without --ts the continuous certificate cannot hold the delay.
    let out = ehvs(&["design", "cutoff", "--scan", "--plant", ds]);
    assert_error(&out, &["d.toml", "model 0 (nominal)", "give --ts"]);
    // With --ts the delay is in the sampled loop: the scan is not the
    // delay-free plant's (two samples of delay cost phase at every cutoff).
    let free = plant_file(dir.path(), "f.toml", &[(PAPER_NUM, PAPER_DEN, None)]);
    let scan = |p: &Path| {
        json_of(&ehvs(&[
            "design",
            "cutoff",
            "--scan",
            "--plant",
            p.to_str().unwrap(),
            "--ts",
            "0.05",
            "--json",
        ]))["scan"]
            .clone()
    };
    assert_ne!(scan(&delayed), scan(&free));
}
