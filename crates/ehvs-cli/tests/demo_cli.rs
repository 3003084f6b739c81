//! `ehvs demo`: the CLI contract of issue 8 on the built binary. One
//! `--quick` run (twice, for reproducibility), its files fed unchanged to
//! the other subcommands, and the one-line errors.

use std::path::Path;
use std::process::{Command, Output};

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn text(b: &[u8]) -> String {
    String::from_utf8(b.to_vec()).unwrap()
}

/// Exit status 2 and exactly one line `error: …` containing `needle`.
fn assert_bad(args: &[&str], needle: &str) {
    let o = ehvs(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
    let e = text(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e:?}");
    assert!(e.starts_with("error: "), "{args:?}: {e:?}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    assert!(o.stdout.is_empty());
}

fn results(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap();
    v.as_object_mut()
        .unwrap()
        .remove("nonreproducible_wall_clock_s")
        .expect("the timing field exists");
    v
}

fn demo(out: &Path) -> String {
    let o = ehvs(&["demo", "--quick", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // Not a terminal: no progress lines, one summary line on stdout.
    assert!(o.stderr.is_empty(), "{}", text(&o.stderr));
    let s = text(&o.stdout);
    assert_eq!(s.lines().count(), 1, "{s:?}");
    s
}

#[test]
fn quick_demo_writes_a_complete_reproducible_report() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ehvs-report");
    let line = demo(&out);
    assert!(
        line.starts_with(&format!("wrote {}", out.join("index.html").display())),
        "{line}"
    );
    assert!(line.contains("master seed 1 (--quick)"), "{line}");

    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let ids: Vec<&str> = html
        .split("<meta name=\"ehvs-figures\" content=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .unwrap()
        .split_whitespace()
        .collect();
    for id in [
        "fig03", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig12", "fig13", "fig15",
        "fig16", "fig17a", "fig17b", "figC1",
    ] {
        assert!(ids.contains(&id), "{id} not listed");
        assert!(
            html.contains(&format!("<figure id=\"{id}\"")),
            "{id} not in index.html"
        );
        let svg = std::fs::read_to_string(out.join(format!("{id}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{id}.svg"
        );
    }
    for f in [
        "results.json",
        "inverse.toml",
        "plant.toml",
        "pid.toml",
        "rig.toml",
        "data/section2_triangle.csv",
        "data/section3_prbs01.csv",
        "data/section4_sine.csv",
        "data/section5_parallel.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let first = results(&out);
    assert_eq!(first["seed"], 1);
    assert_eq!(first["section4"]["pid"]["check"]["feasible"], true);

    // Same seed, a second time (replacing the report): same results.json.
    demo(&out);
    assert!(results(&out) == first, "same seed, different results.json");
}

#[test]
fn the_artefacts_drive_the_other_subcommands_unchanged() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    demo(&out);
    let p = |f: &str| out.join(f).to_str().unwrap().to_owned();
    let o = ehvs(&[
        "simulate",
        "--rig",
        &p("rig.toml"),
        "--inverse",
        &p("inverse.toml"),
        "--pid",
        &p("pid.toml"),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    assert_eq!(v["structure"], "parallel");
    assert_eq!(v["envelope_switches"], 1);
    let plant = tmp.path().join("plant.toml");
    let o = ehvs(&[
        "identify",
        "dynamics",
        "--data",
        &p("data/section3_prbs01.csv"),
        &p("data/section3_prbs02.csv"),
        "--out",
        plant.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(plant.is_file());

    // The design subcommands on the demo's own files give the demo's
    // numbers: the cutoff rule on the sine record, and the tuning on
    // plant.toml with the demo's cutoff and seed (same budget).
    let r = results(&out);
    let o = ehvs(&[
        "design",
        "cutoff",
        "--data",
        &p("data/section4_sine.csv"),
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let c: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    let rule = r["section4"]["cutoff"]["cutoff_hz"].as_f64().unwrap();
    let found = c["cutoff_hz"].as_f64().unwrap();
    assert!(
        (found - rule).abs() < 1e-12,
        "design cutoff {found}, demo {rule}"
    );
    let cutoff = r["section4"]["weights"]["cutoff_hz"]
        .as_f64()
        .unwrap()
        .to_string();
    let seed = r["stage_seeds"]["pid_tuning"].as_u64().unwrap().to_string();
    let o = ehvs(&[
        "design",
        "pid",
        "--plant",
        &p("plant.toml"),
        "--cutoff-hz",
        &cutoff,
        "--seed",
        &seed,
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let d: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    let g = &r["section4"]["pid"]["check"]["gains"];
    for k in ["kp", "ki", "kd"] {
        assert_eq!(d[k], g[k], "{k}: design pid {} vs demo {}", d[k], g[k]);
    }
    assert_eq!(d["feasible"], true);
}

/// The report's commands that run the demo's experiments again, run as
/// printed (seeds from results.json), give the demo's data files.
#[test]
fn the_experiments_run_again_from_the_cli() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    demo(&out);
    let r = results(&out);
    let seeds = &r["stage_seeds"];
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let tri_seed = seeds["triangle_rig"].as_u64().unwrap().to_string();
    let prbs_seed = seeds["prbs_rig"][0].as_u64().unwrap().to_string();
    assert!(html.contains(&format!("--seed {tri_seed} --out my_valve/tri_run.csv")));
    assert!(html.contains(&format!("--seed {prbs_seed} --out my_valve/prbs01.csv")));
    let p = |f: &str| out.join(f).to_str().unwrap().to_owned();
    let w = |f: &str| tmp.path().join(f).to_str().unwrap().to_owned();
    for args in [
        vec!["signal", "triangle", "--out", &w("tri.csv")],
        vec!["signal", "prbs", "--out", &w("prbs.csv")],
    ] {
        assert_eq!(ehvs(&args).status.code(), Some(0));
    }
    let o = ehvs(&[
        "experiment",
        "--signal",
        &w("tri.csv"),
        "--rig",
        &p("rig.toml"),
        "--seed",
        &tri_seed,
        "--out",
        &w("tri_run.csv"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        std::fs::read(w("tri_run.csv")).unwrap(),
        std::fs::read(p("data/section2_triangle.csv")).unwrap()
    );
    let o = ehvs(&[
        "experiment",
        "--signal",
        &w("prbs.csv"),
        "--rig",
        &p("rig.toml"),
        "--inverse",
        &p("inverse.toml"),
        "--seed",
        &prbs_seed,
        "--out",
        &w("prbs01.csv"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let spec = ehvs::data::csv::ColumnSpec::new().require("r").require("y");
    let again = ehvs::data::csv::read_measurement(Path::new(&w("prbs01.csv")), &spec).unwrap();
    let demo = ehvs::data::csv::read_measurement(Path::new(&p("data/section3_prbs01.csv")), &spec)
        .unwrap();
    for c in ["t", "r", "y"] {
        let bits = |m: &ehvs::data::csv::Measurement| -> Vec<u64> {
            m.column(c).unwrap().iter().map(|x| x.to_bits()).collect()
        };
        assert_eq!(bits(&again), bits(&demo), "column {c}");
    }
}

#[test]
fn bad_arguments_are_one_line_errors_with_status_2() {
    assert_bad(&["demo", "--quick", "--seed", "abc"], "--seed");
    assert_bad(&["demo", "--quick", "--seed", "-1"], "--seed");
    // An existing folder that is not an ehvs report is never replaced.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("keep.txt"), b"mine").unwrap();
    assert_bad(
        &["demo", "--quick", "--out", tmp.path().to_str().unwrap()],
        "not an ehvs report",
    );
    assert_eq!(std::fs::read(tmp.path().join("keep.txt")).unwrap(), b"mine");
}
