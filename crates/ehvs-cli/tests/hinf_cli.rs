//! `ehvs hinf`: the CLI contract of issue 2, item 4, on the built binary.

use std::path::Path;
use std::process::{Command, Output};

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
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

fn json(o: &Output) -> serde_json::Value {
    assert_eq!(o.status.code(), Some(0), "{}", stderr(o));
    serde_json::from_str(stdout(o).trim()).unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

#[test]
fn transfer_function_text_and_json() {
    // (s+2)/(s²+3s+2) = 1/(s+1): ‖·‖∞ = 1 at ω = 0.
    let o = ehvs(&["hinf", "--num", "1", "2", "--den", "1", "3", "2"]);
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(stdout(&o).trim(), "hinf = 1 at 0 rad/s");
    let v = json(&ehvs(&[
        "hinf", "--num", "1", "2", "--den", "1", "3", "2", "--json",
    ]));
    assert_eq!(
        v,
        serde_json::json!({"hinf": 1.0, "peak_rad_s": 0.0, "stable": true, "stability": "stable"})
    );
}

#[test]
fn resonance_negative_numbers_and_discrete() {
    // -1/(s² + 0.2s + 1): peak 1/(2ζ√(1−ζ²)) at √(1−2ζ²), ζ = 0.1.
    let v = json(&ehvs(&[
        "hinf", "--num", "-1", "--den", "1", "0.2", "1", "--json",
    ]));
    let z: f64 = 0.1;
    let want = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
    assert!((v["hinf"].as_f64().unwrap() - want).abs() < 1e-13 * want);
    assert!((v["peak_rad_s"].as_f64().unwrap() - (1.0 - 2.0 * z * z).sqrt()).abs() < 1e-12);
    // 0.5/(z − 0.5), dt = 0.1: DC gain 1 is the peak.
    let v = json(&ehvs(&[
        "hinf", "--num", "0.5", "--den", "1", "-0.5", "--dt", "0.1", "--json",
    ]));
    assert!((v["hinf"].as_f64().unwrap() - 1.0).abs() < 1e-15);
    // z/(z + 0.95): peak 20 at the Nyquist frequency π/dt.
    let v = json(&ehvs(&[
        "hinf", "--num", "1", "0", "--den", "1", "0.95", "--dt", "0.1", "--json",
    ]));
    assert!((v["hinf"].as_f64().unwrap() - 20.0).abs() < 1e-12);
    assert!((v["peak_rad_s"].as_f64().unwrap() - std::f64::consts::PI / 0.1).abs() < 1e-9);
}

#[test]
fn infinite_norms_and_peak_at_infinity() {
    for args in [
        vec!["hinf", "--num", "1", "--den", "-1", "1", "--json"], // pole at +1
        vec!["hinf", "--num", "1", "--den", "1", "0", "1", "--json"], // poles ±j
    ] {
        let v = json(&ehvs(&args));
        assert_eq!(
            v,
            serde_json::json!({"hinf": null, "peak_rad_s": null, "stable": false, "stability": "unstable"})
        );
    }
    let o = ehvs(&["hinf", "--num", "1", "--den", "-1", "1"]);
    assert_eq!(o.status.code(), Some(0));
    assert!(stdout(&o).starts_with("hinf = infinity (unstable"));
    // (2s² + s + 3)/(s² + 1.5s + 2): sup = 2 as ω → ∞.
    let v = json(&ehvs(&[
        "hinf", "--num", "2", "1", "3", "--den", "1", "1.5", "2", "--json",
    ]));
    assert_eq!(
        v,
        serde_json::json!({"hinf": 2.0, "peak_rad_s": null, "stable": true, "stability": "stable"})
    );
}

#[test]
fn state_space_file_matlab_value() {
    let dir = tempfile::tempdir().unwrap();
    // python-control sysnorm_test.py G4; MATLAB: 4.276759162964244.
    let f = write(
        dir.path(),
        "g4.json",
        r#"{"a": [[-1.017041847539126, -0.224182952826418, 0.042538079149249],
                  [-0.310374015319095, -0.516461581407780, -0.119195790221750],
                  [-1.452723568727942, 1.7995860837102088, -1.491935830615152]],
            "b": [[0.312858596637428, -0.164879019209038],
                  [-0.864879917324456, 0.627707287528727],
                  [-0.030051296196269, 1.093265669039484]],
            "c": [[1.109273297614398, 0.077359091130425, -1.113500741486764],
                  [-0.863652821988714, -1.214117043615409, -0.006849328103348]],
            "d": [[0, 0], [0, 0]]}"#,
    );
    let v = json(&ehvs(&["hinf", "--ss", &f, "--json", "--repeat", "3"]));
    let h = v["hinf"].as_f64().unwrap();
    assert!((h - 4.276759162964244).abs() < 5e-15 * h, "{h}");
    assert_eq!(v["stable"], true);
    // Discrete state space with "dt".
    let f = write(
        dir.path(),
        "d.json",
        r#"{"a": [[0.5]], "b": [[1]], "c": [[0.5]], "d": [[0]], "dt": 0.1}"#,
    );
    let v = json(&ehvs(&["hinf", "--ss", &f, "--json"]));
    assert!((v["hinf"].as_f64().unwrap() - 1.0).abs() < 1e-15);
}

#[test]
fn batch_keeps_order() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "batch.json",
        r#"[{"num": [1], "den": [1, 1]},
            {"num": [1], "den": [-1, 1]},
            {"a": [[-2]], "b": [[1]], "c": [[4]], "d": [[0]]},
            {"num": [0.5], "den": [1, -0.5], "dt": 0.1}]"#,
    );
    let o = ehvs(&["hinf", "--batch", &f]);
    let v = json(&o);
    let a = v.as_array().unwrap();
    assert_eq!(a.len(), 4);
    assert_eq!(
        a[0],
        serde_json::json!({"hinf": 1.0, "peak_rad_s": 0.0, "stable": true, "stability": "stable"})
    );
    assert_eq!(
        a[1],
        serde_json::json!({"hinf": null, "peak_rad_s": null, "stable": false, "stability": "unstable"})
    );
    assert!((a[2]["hinf"].as_f64().unwrap() - 2.0).abs() < 1e-15);
    assert!((a[3]["hinf"].as_f64().unwrap() - 1.0).abs() < 1e-15);
}

#[test]
fn bad_arguments() {
    assert_bad(
        &["hinf", "--num", "1", "--den", "0", "0"],
        "denominator is empty or all zero",
    );
    assert_bad(
        &["hinf", "--num", "1", "2", "3", "--den", "1", "1"],
        "improper",
    );
    assert_bad(
        &["hinf", "--num", "1", "x", "--den", "1", "1"],
        "--num: \"x\" is not a number",
    );
    assert_bad(
        &["hinf", "--num", "1", "--den", "1", "y"],
        "--den: \"y\" is not a number",
    );
    assert_bad(&["hinf", "--num", "nan", "--den", "1", "1"], "non-finite");
    assert_bad(
        &["hinf", "--num", "1", "--den", "1", "1", "--dt", "0"],
        "invalid sample time",
    );
    assert_bad(
        &["hinf", "--num", "1", "--den", "1", "1", "--dt", "fast"],
        "--dt",
    );
    assert_bad(
        &["hinf", "--ss", "/nonexistent/ehvs/sys.json"],
        "cannot read /nonexistent/ehvs/sys.json",
    );
    // clap's own usage errors (missing values, missing input) also exit 2.
    for args in [
        &["hinf", "--num", "1", "--den"][..],
        &["hinf"][..],
        &["hinf", "--num", "1"][..],
    ] {
        assert_eq!(ehvs(args).status.code(), Some(2), "{args:?}");
    }
}

#[test]
fn bad_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let shape = write(
        d,
        "s.json",
        r#"{"a": [[-1, 0], [0, -2]], "b": [[1], [1], [1]], "c": [[1, 0]], "d": [[0]]}"#,
    );
    assert_bad(
        &["hinf", "--ss", &shape],
        "shape mismatch in B: expected 2x1, got 3x1",
    );
    let ragged = write(
        d,
        "r.json",
        r#"{"a": [[-1, 0], [0]], "b": [[1], [1]], "c": [[1, 0]], "d": [[0]]}"#,
    );
    assert_bad(
        &["hinf", "--ss", &ragged],
        "field \"a\": row 2 has 1 entries, expected 2",
    );
    let nonnum = write(
        d,
        "n.json",
        r#"{"a": [["x"]], "b": [[1]], "c": [[1]], "d": [[0]]}"#,
    );
    assert_bad(&["hinf", "--ss", &nonnum], "line 1");
    let unknown = write(
        d,
        "u.json",
        r#"{"a": [[-1]], "b": [[1]], "c": [[1]], "d": [[0]], "e": 1}"#,
    );
    assert_bad(&["hinf", "--ss", &unknown], "unknown field `e`");
    let empty_den = write(
        d,
        "b.json",
        r#"[{"num": [1], "den": [1, 1]}, {"num": [1], "den": []}]"#,
    );
    assert_bad(
        &["hinf", "--batch", &empty_den],
        "item 2 of 2: denominator is empty or all zero",
    );
    let not_json = write(d, "x.json", "this is not json");
    assert_bad(&["hinf", "--batch", &not_json], "not a JSON array");
    let missing = write(d, "m.json", r#"[{"num": [1]}]"#);
    assert_bad(&["hinf", "--batch", &missing], "missing field `den`");
}

/// Issue 18: extreme scales and stability verdicts that do not rest on
/// computed roots. References: the closed form `1/(2ζ√(1 − ζ²))` of a
/// second-order lag's peak (ζ = 0.1 → 5.025189076296…, ζ = 5e-13), 1 for
/// 1/(s + 1), and `crates/ehvs-lti/tests/refs/stability_refs.py` for the
/// doubles of (z − 0.9)²⁰ having a root outside the unit circle.
#[test]
fn extreme_scales_and_certified_stability() {
    let second_order = |z: f64| 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
    let hinf = |args: &[&str]| {
        let mut a = vec!["hinf"];
        a.extend_from_slice(args);
        a.push("--json");
        json(&ehvs(&a))
    };
    let v = hinf(&["--num", "1e-200", "--den", "1", "2e-101", "1e-200"]);
    let want = second_order(0.1);
    assert!(
        (v["hinf"].as_f64().unwrap() - want).abs() < 1e-12 * want,
        "{v}"
    );
    let v = hinf(&[
        "--num", "1e160", "2e160", "--den", "1e160", "3e160", "2e160",
    ]);
    assert!((v["hinf"].as_f64().unwrap() - 1.0).abs() < 1e-12, "{v}");
    let v = hinf(&["--num", "1", "--den", "1", "1e-12", "1"]);
    assert_eq!(v["stability"], "stable", "{v}");
    let want = second_order(5e-13);
    assert!(
        (v["hinf"].as_f64().unwrap() - want).abs() < 1e-9 * want,
        "{v}"
    );

    // (z − 0.9)^20 at dt = 0.1, expanded in binary64.
    let mut c = vec![1.0_f64];
    for _ in 0..20 {
        let mut next = c.clone();
        next.push(0.0);
        for i in 1..next.len() {
            next[i] -= 0.9 * c[i - 1];
        }
        c = next;
    }
    let den: Vec<String> = c.iter().map(|v| format!("{v:?}")).collect();
    let mut args = vec!["hinf", "--num", "1", "--dt", "0.1", "--den"];
    args.extend(den.iter().map(String::as_str));
    let o = ehvs(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.contains("hinf = unknown") && text.contains("cannot be certified in double precision"),
        "{text}"
    );
    args.push("--json");
    let v = json(&ehvs(&args));
    assert_eq!(v["stability"], "undecided", "{v}");
    assert!(v["hinf"].is_null() && v["stable"] == false, "{v}");
}
