//! `ehvs simulate`: the CLI contract of issue 7, item 3, on the built
//! binary.

use std::path::Path;
use std::process::{Command, Output};

use ehvs::data::toml::Artefact;
use ehvs::rig::{RigConfig, default_inverse};

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .arg("simulate")
        .args(args)
        .output()
        .expect("run ehvs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    let mut a = args.to_vec();
    a.push("--json");
    let o = ehvs(&a);
    assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).unwrap()
}

/// Exit status 2 and exactly one line `error: …` containing `needle`.
fn assert_bad(args: &[&str], needle: &str) {
    let o = ehvs(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{args:?}: not one line: {e:?}");
    assert!(e.starts_with("error: "), "{args:?}: {e:?}");
    assert!(e.contains(needle), "{args:?}: {e:?} lacks {needle:?}");
    assert!(stdout(&o).is_empty());
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn path(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_owned()
}

#[test]
fn defaults_are_section_5_1_parallel_and_reproducible() {
    let v = json(&[]);
    for key in [
        "tracking_rms",
        "tracking_max",
        "envelope_switches",
        "switches_per_s",
        "control_tv",
        "control_hf_power",
        "saturated_samples",
    ] {
        assert!(v.get(key).is_some(), "{key} missing in {v}");
    }
    assert_eq!(v["structure"], "parallel");
    assert_eq!(v["reference"], "triangle:0.01:9.6:0");
    assert_eq!(v["samples"], 1001);
    assert_eq!(v["seed"], 1);
    assert_eq!(v["envelope_switches"], 1);
    assert!(f(&v, "kv_v_per_lpm") > 0.0);
    assert_eq!(v, json(&[]));
    let other = json(&["--seed", "2"]);
    assert_eq!(other["seed"], 2);
    assert!((f(&other, "tracking_rms") - f(&v, "tracking_rms")).abs() > 1e-6);
}

#[test]
fn cascade_chatters_more_than_parallel() {
    let c = json(&["--structure", "cascade"]);
    let p = json(&["--structure", "parallel"]);
    assert!(f(&c, "envelope_switches") >= 20.0 * f(&p, "envelope_switches"));
    assert!(f(&c, "control_hf_power") >= 20.0 * f(&p, "control_hf_power"));
    assert!(f(&p, "tracking_rms") <= f(&c, "tracking_rms"));
    assert_eq!(c["kv_v_per_lpm"], serde_json::Value::Null);
    for s in ["ff", "fb"] {
        assert_eq!(json(&["--structure", s])["structure"], s);
    }
}

#[test]
fn integrator_flag() {
    let t = json(&["--structure", "cascade"]);
    assert_eq!(t["integrator"], "tustin");
    let b = json(&["--structure", "cascade", "--integrator", "backward-euler"]);
    assert_eq!(b["integrator"], "backward-euler");
    assert!(f(&b, "envelope_switches") > 2.0 * f(&t, "envelope_switches"));
    let fe = json(&["--structure", "cascade", "--integrator", "forward-euler"]);
    assert_eq!(fe["integrator"], "forward-euler");
    // clap's whole message: the possible values, and the subcommand's help.
    let o = ehvs(&["--integrator", "trapezoid"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("--integrator") && e.contains("possible values: tustin"),
        "{e}"
    );
    assert!(e.contains("try 'ehvs simulate --help'"), "{e}");
}

#[test]
fn run_csv_has_the_issue_columns() {
    let dir = tempfile::tempdir().unwrap();
    let out = path(dir.path(), "run.csv");
    let o = ehvs(&["--scenario", "step-disturbance", "--out", &out]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stdout(&o).contains("seed 1"), "{}", stdout(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,y_d,y,u_ff,u_fb,v,branch,saturated"));
    assert_eq!(lines.count(), 1001);
}

#[test]
fn scenarios_and_injected_signals() {
    let quiet = json(&["--noise-std", "0"]);
    let step = json(&["--scenario", "step-disturbance"]);
    assert!(f(&step, "true_tracking_max") > 1.5, "{step}");
    // The same step by flag.
    let by_flag = json(&["--disturbance", "step:10:1"]);
    assert_eq!(step, by_flag);
    let noise = json(&["--scenario", "white-noise"]);
    assert!(f(&noise, "tracking_rms") > 3.0 * f(&json(&[]), "tracking_rms"));
    assert_eq!(noise["envelope_switches"], 1);
    let banded = json(&["--output-noise", "band:10:0.2:1"]);
    assert!(f(&banded, "tracking_rms") > f(&quiet, "tracking_rms"));
    // A scenario's reference can be overridden.
    let sine = json(&[
        "--scenario",
        "tracking",
        "--reference",
        "sine:4.8:4:0.2",
        "--duration",
        "40",
    ]);
    assert_eq!(sine["samples"], 401);
}

#[test]
fn files_for_rig_inverse_pid_and_reference() {
    let dir = tempfile::tempdir().unwrap();
    let (rig, inv, pid, refp) = (
        path(dir.path(), "rig.toml"),
        path(dir.path(), "inverse.toml"),
        path(dir.path(), "pid.toml"),
        path(dir.path(), "ref.csv"),
    );
    // The default rig, inverse and gains written out give the default run.
    RigConfig::default().write(Path::new(&rig), &[]).unwrap();
    default_inverse().write(Path::new(&inv), &[]).unwrap();
    ehvs::core::pid::PidGains::PAPER
        .write(Path::new(&pid), &[])
        .unwrap();
    let from_files = json(&["--rig", &rig, "--inverse", &inv, "--pid", &pid]);
    assert_eq!(from_files, json(&[]));
    // A reference file with columns t and y_d.
    let mut csv = String::from("t,y_d\n");
    for k in 0..301 {
        csv.push_str(&format!("{},{}\n", f64::from(k) * 0.1, 5.0));
    }
    std::fs::write(&refp, csv).unwrap();
    let v = json(&["--reference", &refp, "--noise-std", "0"]);
    assert_eq!(v["samples"], 301);
    // Holding 5 L/min, the parallel loop settles: the last error is small.
    assert!(f(&v, "true_tracking_rms") < 1.0, "{v}");
    // A different k_v is used as given.
    assert_eq!(
        f(&json(&["--kv", "0.6"]), "kv_v_per_lpm").to_bits(),
        0.6f64.to_bits()
    );
}

#[test]
fn bad_input_is_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let rig = path(dir.path(), "rig.toml");
    std::fs::write(&rig, "ts_s = 0.1\n[sensor]\nnoise_std_lpm = -1\n").unwrap();
    assert_bad(
        &["--rig", &rig],
        "rig.toml:3: sensor.noise_std_lpm: -1: must be finite and >= 0",
    );
    std::fs::write(&rig, "[sensor]\nnoise = 1\n").unwrap();
    assert_bad(&["--rig", &rig], "rig.toml:2: unknown field `noise`");
    assert_bad(
        &["--inverse", &path(dir.path(), "missing.toml")],
        "missing.toml",
    );
    // The operating system's reason once, not once per level of the chain.
    let missing = path(dir.path(), "missing.csv");
    let o = ehvs(&["--reference", &missing]);
    let os = std::fs::read(&missing).unwrap_err().to_string();
    assert_eq!(stderr(&o), format!("error: {missing}: {os}\n"));
    assert_bad(
        &["--structure", "series"],
        "--structure `series`: unknown structure",
    );
    assert_bad(
        &["--scenario", "storm"],
        "--scenario: unknown scenario `storm`",
    );
    assert_bad(&["--ts", "0"], "--ts: 0: must be finite and > 0");
    assert_bad(&["--ts", "x"], "--ts: `x` is not a number");
    assert_bad(
        &["--noise-std", "-0.1"],
        "--noise-std: -0.1: must be finite and >= 0",
    );
    assert_bad(&["--kv", "-1"], "--kv: -1: must be finite and > 0");
    assert_bad(&["--seed", "-3"], "--seed: `-3` is not an integer");
    assert_bad(
        &["--disturbance", "step:10"],
        "--disturbance: disturbance `step:10`: step takes 2 fields",
    );
    assert_bad(
        &["--output-noise", "white:0:-1"],
        "std: -1: must be finite and >= 0",
    );
    assert_bad(
        &["--disturbance", "sine:0:1:6"],
        "freq_hz: 6 Hz: must be below the Nyquist frequency 5 Hz",
    );
    assert_bad(
        &["--reference", "square:1"],
        "--reference: unknown reference `square`",
    );
    assert_bad(&["--reference", "triangle:9"], "Nyquist");
    let refp = path(dir.path(), "ref.csv");
    std::fs::write(&refp, "t,y_d\n0,1\n0.1,1\n0.2,x\n").unwrap();
    assert_bad(&["--reference", &refp], "ref.csv:4: column 'y_d'");
    std::fs::write(&refp, "t,y_d\n0,1\n0.1,1\n0.2,1\n").unwrap();
    assert_bad(
        &["--reference", &refp, "--duration", "5"],
        "--duration applies to signal references only",
    );
    assert_bad(&["--reference", &refp, "--ts", "0.2"], "differs from --ts");
}

#[test]
fn every_flag_has_help() {
    let o = ehvs(&["--help"]);
    let help = stdout(&o);
    let flags: Vec<&str> = help
        .lines()
        .filter(|l| l.trim_start().starts_with("--"))
        .collect();
    assert!(flags.len() >= 15, "{help}");
    for line in flags {
        let text = line
            .trim_start()
            .split_once("  ")
            .map_or("", |(_, t)| t)
            .trim();
        assert!(!text.is_empty(), "no help for {line:?}");
    }
}

/// A reader that has gone (`ehvs simulate | head -0`) ends the output
/// quietly: exit status 0 and no panic message.
#[test]
fn closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .arg("simulate")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run ehvs");
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(0), "{err}");
}
