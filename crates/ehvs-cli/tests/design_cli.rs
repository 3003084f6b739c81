//! `ehvs design cutoff`, `ehvs design pid` and `ehvs analyze` end to end:
//! JSON fields, files written, one-line errors with exit status 2.
//! Reference numbers: see crates/ehvs/tests/design_paper.rs (mpmath scripts
//! in crates/ehvs/tests/refs/).

use std::f64::consts::PI;
use std::path::Path;
use std::process::{Command, Output};

use ehvs::core::pid::PidGains;
use ehvs::data::controller_file::ControllerFile;
use ehvs::data::toml::Artefact;
use serde_json::Value;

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

/// One line on stderr, exit status 2.
fn assert_error(out: &Output, contains: &str) {
    assert_eq!(
        out.status.code(),
        Some(2),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(contains), "{err}");
}

#[test]
fn design_pid_json_on_the_paper_case() {
    let out = ehvs(&["design", "pid", "--json"]);
    let v = json_of(&out);
    // The fields the issue names come first and in its order (checked on
    // the text: a parsed map forgets the order).
    let text = String::from_utf8_lossy(&out.stdout);
    let keys: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("  \"") && !l.starts_with("   "))
        .map(|l| l.trim().split('"').nth(1).unwrap())
        .collect();
    assert_eq!(
        keys[..8],
        [
            "kp",
            "ki",
            "kd",
            "ws_s_hinf",
            "wt_t_hinf",
            "max_pole_re",
            "feasible",
            "seed"
        ],
        "{keys:?}"
    );
    assert_eq!(v["feasible"], Value::Bool(true));
    assert_eq!(v["seed"], Value::from(1));
    assert!(num(&v, "ws_s_upper_bound") <= 1.0 - 1e-9 && num(&v, "wt_t_upper_bound") <= 1.0 - 1e-9);
    assert!(
        (num(&v, "max_pole_re") - -0.676_993_429_702_655_6).abs() < 1e-10,
        "{v}"
    );
    assert!((num(&v, "ws_s_peak_rad_s") - 1.1004).abs() < 1e-3);
    assert!((num(&v, "wt_t_peak_rad_s") - 195.68).abs() < 0.01);
    assert_eq!(v["poles"].as_array().unwrap().len(), 3);
    // An infinite gain margin is null, not a string or NaN.
    assert_eq!(v["gain_margin_db"], Value::Null);
}

#[test]
fn design_pid_writes_a_pid_file_the_other_commands_read() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pid.toml");
    let o = ehvs(&[
        "design",
        "pid",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("feasible: yes") && text.contains("wrote"),
        "{text}"
    );
    let g = PidGains::read(&out).unwrap();
    let c = ControllerFile::read(&out).unwrap();
    assert_eq!(c.gains, g);
    let cert = c.certificate.expect("the certificate is written");
    assert_eq!((cert.models, cert.seed), (1, Some(7)));
    assert!(cert.gamma <= 1.0 - 1e-9);
    let a = json_of(&ehvs(&[
        "analyze",
        "--pid",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(a["feasible"], Value::Bool(true));
    assert_eq!(num(&a, "kp").to_bits(), g.kp.to_bits());
    assert!((num(&a, "max_pole_re") - -0.676_993_429_702_655_6).abs() < 1e-10);
}

#[test]
fn analyze_reports_the_true_norms_of_the_paper_gains() {
    let v = json_of(&ehvs(&[
        "analyze",
        "--kp",
        "0.01153700",
        "--ki",
        "3.67703857",
        "--kd",
        "0.00000918",
        "--json",
    ]));
    // mpmath, 40 digits (tests/refs/paper_norms.py): 1.000038159803869 and
    // 1.000053083638523; the paper prints 0.99999999 and 0.99983193.
    assert!((num(&v, "ws_s_hinf") - 1.000_038_159_803_869).abs() < 2e-15);
    assert!((num(&v, "wt_t_hinf") - 1.000_053_083_638_523).abs() < 2e-15);
    assert!((num(&v, "max_pole_re") - -0.676_993_735_266_624).abs() < 1e-12);
    assert_eq!(v["feasible"], Value::Bool(false));
    assert_eq!(v["paper_printed"]["wt_t_hinf"], Value::from(0.99983193));
    let s = &v["sampled"];
    assert!((num(s, "ts_s") - 0.1).abs() < 1e-15);
    assert_eq!(s["stable"], Value::Bool(true));
    assert!(num(s, "max_pole_abs") < 1.0);
    assert_eq!(s["poles_z"].as_array().unwrap().len(), 4);
    assert!(
        s["discretisation"]
            .as_str()
            .unwrap()
            .contains("zero-order hold")
    );
    assert!(s["warnings"].as_array().unwrap().is_empty(), "{s}");
    // Text output: aligned table with the violation spelled out.
    let t = ehvs(&[
        "analyze",
        "--kp",
        "0.01153700",
        "--ki",
        "3.67703857",
        "--kd",
        "0.00000918",
    ]);
    let text = String::from_utf8_lossy(&t.stdout);
    assert!(t.status.success());
    assert!(
        text.contains("1.000038159803869")
            && text.contains("VIOLATED")
            && text.contains("0.99983193"),
        "{text}"
    );
}

#[test]
fn analyze_warns_when_sampling_is_too_slow() {
    let v = json_of(&ehvs(&[
        "analyze",
        "--kp",
        "0.01153700",
        "--ki",
        "3.67703857",
        "--kd",
        "0.00000918",
        "--ts",
        "1",
        "--json",
    ]));
    let w = v["sampled"]["warnings"].as_array().unwrap();
    assert!(!w.is_empty(), "{v}");
}

fn write_sine_error(path: &Path) {
    // r = 4.8 + 4.8 sin(0.8πt − π/2), y = r − e with harmonics of 0.4 Hz.
    let mut s = String::from("t,r,y\n");
    for k in 0..301 {
        let t = k as f64 * 0.1;
        let r = 4.8 + 4.8 * (0.8 * PI * t - PI / 2.0).sin();
        let e = 0.2
            + 0.6 * (0.8 * PI * t).sin()
            + 0.25 * (1.6 * PI * t + 0.3).sin()
            + 0.08 * (2.4 * PI * t + 0.6).sin()
            + 0.04 * (3.2 * PI * t + 0.9).sin();
        s.push_str(&format!("{t:.1},{r},{}\n", r - e));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn design_cutoff_json_and_text() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("sine.csv");
    write_sine_error(&f);
    let v = json_of(&ehvs(&[
        "design",
        "cutoff",
        "--data",
        f.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(num(&v, "cutoff_hz").to_bits(), 1.0f64.to_bits());
    assert!((num(&v, "fundamental_hz") - 0.4).abs() < 1e-9);
    assert_eq!(v["dominant"], Value::from(2));
    assert_eq!(v["spectrum"]["freq_hz"].as_array().unwrap().len(), 151);
    let t = ehvs(&["design", "cutoff", "--data", f.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&t.stdout).contains("= 1 Hz"));
    assert!(String::from_utf8_lossy(&t.stdout).contains("next: ehvs design pid --cutoff-hz 1"));
    assert_eq!(v["next"], "ehvs design pid --cutoff-hz 1");
}

#[test]
fn design_pid_accepts_a_plant_file_and_other_weights() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("plant.toml");
    std::fs::write(
        &f,
        "[plant]\nnum = [400.0]\nden = [1.0, 3.0, 402.0, 400.0]\n",
    )
    .unwrap();
    let fc = format!("{}", 0.5 / (2.0 * PI));
    let v = json_of(&ehvs(&[
        "design",
        "pid",
        "--plant",
        f.to_str().unwrap(),
        "--cutoff-hz",
        &fc,
        "--json",
    ]));
    assert_eq!(v["feasible"], Value::Bool(true));
    assert_eq!(v["poles"].as_array().unwrap().len(), 4);
    assert!(
        (num(&v, "max_pole_re") - -0.500_697_920_795).abs() < 1e-9,
        "{v}"
    );
}

#[test]
fn errors_are_one_line_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("plant.toml");
    std::fs::write(&bad, "[plant]\nnum = [1.0]\nden = [1.0, 2.0]\ngain = 3\n").unwrap();
    assert_error(
        &ehvs(&["design", "pid", "--plant", bad.to_str().unwrap()]),
        "plant.toml:4: unknown field `gain`",
    );
    assert_error(
        &ehvs(&["design", "pid", "--num", "1", "2", "3", "--den", "1", "1"]),
        "improper",
    );
    assert_error(
        &ehvs(&["design", "pid", "--num", "1", "--den", "1", "nan"]),
        "non-finite",
    );
    assert_error(&ehvs(&["design", "pid", "--m1", "-1"]), "m1");
    assert_error(
        &ehvs(&[
            "analyze", "--kp", "1", "--ki", "1", "--kd", "0", "--ts", "0",
        ]),
        "--ts",
    );
    let csv = dir.path().join("x.csv");
    std::fs::write(
        &csv,
        "t,x\n0,1\n0.1,2\n0.2,3\n0.3,4\n0.4,5\n0.5,6\n0.6,7\n0.7,8\n",
    )
    .unwrap();
    assert_error(
        &ehvs(&["design", "cutoff", "--data", csv.to_str().unwrap()]),
        "needs a column 'e'",
    );
    // An infeasible specification prints the least-violating gains, then
    // says so (and writes nothing).
    let pid = dir.path().join("pid.toml");
    let o = ehvs(&[
        "design",
        "pid",
        "--num",
        "2",
        "--den",
        "1",
        "0.5",
        "0",
        "--out",
        pid.to_str().unwrap(),
    ]);
    assert_error(&o, "specification infeasible");
    assert!(String::from_utf8_lossy(&o.stdout).contains("feasible: NO"));
    assert!(!pid.exists());
}

#[test]
fn every_flag_has_help_text() {
    for cmd in [
        &["design", "cutoff", "--help"][..],
        &["design", "pid", "--help"],
        &["analyze", "--help"],
    ] {
        let o = ehvs(cmd);
        assert!(o.status.success());
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        let lines: Vec<&str> = text.lines().collect();
        for (i, l) in lines.iter().enumerate() {
            let t = l.trim_start();
            if t.starts_with("--")
                || (t.starts_with('-') && t.chars().nth(1).is_some_and(char::is_alphabetic))
            {
                // Help is on the same line after the flag, or on the next.
                let same = t.split("  ").filter(|s| !s.trim().is_empty()).count() > 1;
                let next = lines
                    .get(i + 1)
                    .is_some_and(|n| n.starts_with("          ") && !n.trim().is_empty());
                assert!(same || next, "{cmd:?}: no help for {t}");
            }
        }
    }
}

/// Issue 14: the paper's gains on the sampled loop at 0.1 s. Reference:
/// `crates/ehvs/tests/refs/sampled_refs.rs` case `paper_t0p1` (mpmath,
/// 50 digits): ||W_S S_d|| = 1.105_208_526_883_431_5 at 5.00715613 rad/s.
#[test]
fn analyze_ts_reports_the_sampled_violation_of_24() {
    let gains = [
        "--kp",
        "0.01153700",
        "--ki",
        "3.67703857",
        "--kd",
        "0.00000918",
    ];
    let mut args = vec!["analyze", "--ts", "0.1", "--json"];
    args.extend(gains);
    let v = json_of(&ehvs(&args));
    let s = &v["sampled"];
    assert!((num(s, "ws_s_hinf") - 1.105_208_526_883_431_5).abs() < 1e-9);
    assert!(num(s, "ws_s_upper_bound") >= 1.105_208_526_883_431_5 - 1e-12);
    assert!((num(s, "ws_s_peak_rad_s") - 5.007156131405509).abs() < 1e-3);
    assert!(num(s, "wt_t_hinf") < 1.0);
    assert_eq!(s["feasible"], Value::Bool(false));
    assert!((num(s, "nyquist_rad_s") - PI / 0.1).abs() < 1e-12);
    assert_eq!(s["continuous_peak_above_nyquist"], Value::Bool(true));
    let mut args = vec!["analyze", "--ts", "0.1"];
    args.extend(gains);
    let text = String::from_utf8(ehvs(&args).stdout).unwrap();
    assert!(
        text.contains("WARNING: the sampled loop violates (24): ||W_S S_d|| = 1.105208527"),
        "{text}"
    );
    assert!(text.contains("above the Nyquist frequency"), "{text}");
}

/// The demo's plant file (ehvs demo, master seed 1): the nominal model and
/// 10 candidates, candidate 3 equal to the nominal one.
const DEMO_PLANT: &str = "[plant]
num = [20.78546990492194, 10.61009678269729]
den = [1.0, 21.94562971036534, 10.691542840311003]
[[candidates]]
num = [20.7730158738471, 9.105238457244598]
den = [1.0, 21.899978670194024, 9.172425275187711]
objective = 11.288618270010861
[[candidates]]
num = [20.879612591548376, 8.826707869179112]
den = [1.0, 21.978467055783035, 8.888538984666516]
objective = 10.679913144402109
[[candidates]]
num = [20.907439551550144, 15.945366044323144]
den = [1.0, 22.46541631241653, 16.086768736686487]
objective = 10.816265435990248
[[candidates]]
num = [20.78546990492194, 10.61009678269729]
den = [1.0, 21.94562971036534, 10.691542840311003]
objective = 11.02602058085434
[[candidates]]
num = [20.692965704246255, 11.502067479192]
den = [1.0, 21.952419008183018, 11.601457184567241]
objective = 9.906714182739146
[[candidates]]
num = [20.704415813615277, 12.095572008048798]
den = [1.0, 21.941683979627367, 12.178949211501216]
objective = 10.880797145510956
[[candidates]]
num = [20.89437174555856, 12.513044386146305]
den = [1.0, 22.273112977523002, 12.618836700087387]
objective = 10.615978286583955
[[candidates]]
num = [20.948121115118784, 22.368783191445026]
den = [1.0, 22.80219475838304, 22.53865288603386]
objective = 9.956089825633597
[[candidates]]
num = [20.72023169242632, 14.873894742666927]
den = [1.0, 22.132319890527654, 14.999092479077678]
objective = 10.0941977924019
[[candidates]]
num = [20.87921062015753, 14.518908661679006]
den = [1.0, 22.278977473231947, 14.631474844475978]
objective = 10.670958399705544
";

/// Reference: `sampled_refs.rs` case `demo_candidate7_paper_t0p1`
/// (mpmath): the paper's gains on candidates[7] (model 8) at 0.1 s.
#[test]
fn analyze_robust_prints_every_model() {
    let dir = tempfile::tempdir().unwrap();
    let plant = dir.path().join("plant.toml");
    std::fs::write(&plant, DEMO_PLANT).unwrap();
    let p = plant.to_str().unwrap();
    let v = json_of(&ehvs(&[
        "analyze",
        "--plant",
        p,
        "--robust",
        "--ts",
        "0.1",
        "--kp",
        "0.01153700",
        "--ki",
        "3.67703857",
        "--kd",
        "0.00000918",
        "--json",
    ]));
    let models = v["models"].as_array().unwrap();
    assert_eq!(models.len(), 10);
    let m8 = models.iter().find(|m| m["index"] == 8).unwrap();
    assert!((num(&m8["sampled"], "ws_s_hinf") - 1.114650905).abs() < 1e-8);
    for m in models {
        for k in ["ws_s_hinf", "wt_t_hinf", "max_pole_re"] {
            assert!(m[k].is_f64(), "{k} in {m}");
        }
    }
    assert_eq!(v["robust"]["feasible"], Value::Bool(false));
}

/// Issue 14: at 0.1 s the spec is infeasible on the sampled loop (an
/// independent min-max search: about 1.097); at 0.05 s it is feasible.
#[test]
fn design_pid_ts_infeasible_prints_the_min_max_and_the_ways_out() {
    let out = ehvs(&["design", "pid", "--ts", "0.1", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let v: Value = serde_json::from_slice(&out.stdout).expect("JSON still printed");
    assert_eq!(v["feasible"], Value::Bool(false));
    let inf = &v["infeasible"];
    assert!((num(inf, "gamma_upper_bound") - 1.097).abs() < 1.5e-3);
    // Feasible at 0.05 s, not at 0.075 s; bisected inside that bracket.
    let ts = num(&inf["sample_time"], "ts_s");
    assert!((0.05..0.075).contains(&ts), "{ts}");
    assert!(num(&inf["ws_scale"], "factor") < 1.0);
    let remedies = inf["remedies"].to_string();
    assert!(remedies.contains(&format!("--ts {ts}")), "{remedies}");
    // The reported sample time is feasible as a design of its own.
    let v = json_of(&ehvs(&["design", "pid", "--ts", &ts.to_string(), "--json"]));
    assert_eq!(v["feasible"], Value::Bool(true));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("specification infeasible"), "{err}");
    let v = json_of(&ehvs(&["design", "pid", "--ts", "0.05", "--json"]));
    assert_eq!(v["feasible"], Value::Bool(true));
    assert!(num(&v["sampled"], "ws_s_upper_bound") <= 1.0);
    assert!(num(&v, "max_pole_abs") < 1.0);
}

/// Issue 14: at --cutoff-hz 0.6 the old least-violating gains have 1.447,
/// while 1.227 is achievable (independent min-max search).
#[test]
fn design_pid_infeasible_continuous_gives_min_max_gains() {
    let out = ehvs(&["design", "pid", "--cutoff-hz", "0.6", "--json"]);
    assert_eq!(out.status.code(), Some(2));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(num(&v["infeasible"], "gamma_upper_bound") <= 1.227);
}

/// Issue 14, item 7: the scan marks 1 Hz (the paper's cutoff, feasible:
/// the paper's design) feasible and 0.6 Hz's neighbour 0.631 Hz not (the
/// issue's independent search: 1.227 at 0.6 Hz); an infeasible design pid
/// names the nearest feasible cutoff.
#[test]
fn design_cutoff_scan_marks_the_feasible_window() {
    let v = json_of(&ehvs(&["design", "cutoff", "--scan", "--json"]));
    let scan = v["scan"].as_array().unwrap();
    let at = |f: f64| {
        scan.iter()
            .find(|p| (num(p, "cutoff_hz") - f).abs() < 1e-3)
            .unwrap()
    };
    assert_eq!(at(1.0)["feasible"], Value::Bool(true));
    assert_eq!(at(0.631)["feasible"], Value::Bool(false));
    assert!(num(at(0.631), "gamma_upper_bound") > 1.0);
    let w = v["feasible_window_hz"].as_array().unwrap();
    assert!(w[0].as_f64().unwrap() <= 1.0 && w[1].as_f64().unwrap() >= 1.0);
    assert!(v["next"].as_str().unwrap().contains("--cutoff-hz 1"));
    let out = ehvs(&["design", "pid", "--cutoff-hz", "0.6", "--json"]);
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((num(&v["infeasible"], "nearest_feasible_cutoff_hz") - 1.0).abs() < 1e-12);
}

/// Issue 14 item 1: k_v where it applies. The loop gain g_v = k_v / slope
/// multiplies the discrete PID, which is linear in its gains, so the
/// sampled loop with g_v equals the loop of the gains scaled by g_v with
/// g_v = 1: an identity independent of how g_v enters the code.
#[test]
fn analyze_kv_scales_the_sampled_loop_as_the_gains_would() {
    let dir = tempfile::tempdir().unwrap();
    let inv = dir.path().join("inverse.toml");
    ehvs::rig::default_inverse().write(&inv, &[]).unwrap();
    let inv_s = inv.to_str().unwrap();
    let (kp, ki, kd) = (0.011537, 3.67703857, 0.00000918);
    let run = |g: f64, kv: Option<&str>| {
        let (p, i, d) = (
            (g * kp).to_string(),
            (g * ki).to_string(),
            (g * kd).to_string(),
        );
        let mut args = vec![
            "analyze", "--ts", "0.1", "--json", "--kp", &p, "--ki", &i, "--kd", &d,
        ];
        if let Some(kv) = kv {
            args.extend(["--kv", kv, "--inverse", inv_s]);
        }
        json_of(&ehvs(&args))
    };
    let with_kv = run(1.0, Some("1"));
    let g = num(&with_kv, "loop_gain");
    assert!(g > 1.0, "{g}");
    let scaled = run(g, None);
    assert!((num(&scaled, "loop_gain") - 1.0).abs() < 1e-15);
    for key in ["ws_s_hinf", "wt_t_hinf"] {
        let (a, b) = (num(&with_kv["sampled"], key), num(&scaled["sampled"], key));
        assert!((a - b).abs() <= 1e-9 * b, "{key}: {a} vs {b}");
    }
    // --kv without an inverse model is refused by clap (exit 2).
    assert_eq!(
        ehvs(&[
            "analyze", "--kp", "1", "--ki", "1", "--kd", "0", "--kv", "1"
        ])
        .status
        .code(),
        Some(2)
    );
}
