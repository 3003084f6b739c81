//! `ehvs demo --quick` end to end through the library: one run written to a
//! temporary folder, then every promise of issue 8 checked on the files:
//! every figure in index.html and as SVG, all of it well-formed XML,
//! results.json with the seed, a certified-feasible PID, parallel beating
//! cascade on chatter, artefacts that the real readers accept, CSV files
//! that the measurement reader accepts, and the same results.json for the
//! same seed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ehvs::core::inverse::InversePiParams;
use ehvs::core::pid::PidGains;
use ehvs::data::csv::{ColumnSpec, read_measurement};
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::rig::RigConfig;
use ehvs_demo::{DemoOptions, DemoRun, NoProgress, figures, run, write_report};
use serde_json::Value;

const SEED: u64 = 1;

/// A fresh folder under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let p = std::env::temp_dir().join(format!("ehvs-demo-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        Self(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The quick run of seed 1 and its report folder, made once.
fn shared() -> &'static (DemoRun, TempDir) {
    static RUN: OnceLock<(DemoRun, TempDir)> = OnceLock::new();
    RUN.get_or_init(|| {
        let r = run(
            &DemoOptions {
                seed: SEED,
                quick: true,
            },
            &NoProgress,
        )
        .unwrap();
        let dir = TempDir::new("shared");
        write_report(&r, &dir.0.join("report"), &NoProgress).unwrap();
        (r, dir)
    })
}

fn report_dir() -> PathBuf {
    shared().1.0.join("report")
}

fn results(dir: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(dir.join("results.json")).unwrap()).unwrap()
}

/// results.json without its one machine-dependent field.
fn reproducible(mut v: Value) -> Value {
    v.as_object_mut()
        .unwrap()
        .remove("nonreproducible_wall_clock_s")
        .expect("the field exists");
    v
}

#[test]
fn every_figure_is_in_index_html_and_as_svg_all_well_formed() {
    let dir = report_dir();
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(&html, opts)
        .expect("index.html is well-formed XML");
    let listed: Vec<&str> = doc
        .descendants()
        .find(|n| n.has_tag_name("meta") && n.attribute("name") == Some("ehvs-figures"))
        .and_then(|n| n.attribute("content"))
        .unwrap()
        .split_whitespace()
        .collect();
    assert_eq!(listed, figures::IDS);
    for id in figures::IDS {
        let fig = doc
            .descendants()
            .find(|n| n.has_tag_name("figure") && n.attribute("id") == Some(id))
            .unwrap_or_else(|| panic!("{id}: no <figure> in index.html"));
        assert!(
            fig.descendants().any(|n| n.has_tag_name("svg")),
            "{id}: no inline svg"
        );
        let svg = std::fs::read_to_string(dir.join(format!("{id}.svg"))).unwrap();
        let d = roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{id}.svg: {e}"));
        // Something is drawn, and no coordinate is NaN or infinite.
        assert!(
            d.descendants()
                .filter(|n| n.has_tag_name("polyline")
                    || n.has_tag_name("circle")
                    || n.has_tag_name("line"))
                .count()
                > 3,
            "{id}.svg draws nothing"
        );
        assert!(
            !svg.contains("NaN") && !svg.contains("inf\""),
            "{id}.svg has a non-finite value"
        );
    }
    // Every paper figure the issue lists is there.
    for id in [
        "fig03", "fig05", "fig06", "fig07", "fig08", "fig09", "fig10", "fig12", "fig13", "fig15",
        "fig16", "fig17a", "fig17b",
    ] {
        assert!(listed.contains(&id), "{id} missing");
    }
    // Self-contained: no script, and the only URLs are XML namespace names
    // (never fetched), so nothing is loaded from the network.
    assert!(!html.contains("<script"));
    for (i, _) in html.match_indices("http") {
        let url = &html[i..];
        assert!(
            url.starts_with("http://www.w3.org/1999/xhtml\"")
                || url.starts_with("http://www.w3.org/2000/svg\""),
            "external reference: {}",
            &url[..url.len().min(60)]
        );
    }
    assert!(!html.contains("NaN"));
}

#[test]
fn results_json_holds_the_seed_and_every_table_row() {
    let (r, _) = shared();
    let v = results(&report_dir());
    assert_eq!(v["seed"], SEED);
    assert_eq!(v["quick"], true);
    assert_eq!(v["stage_seeds"]["master"], SEED);
    assert_eq!(
        v["stage_seeds"]["prbs_rig"].as_array().unwrap().len(),
        r.budget.prbs_repetitions
    );
    let rows = v["paper_vs_run"].as_array().unwrap();
    assert_eq!(rows.len(), ehvs_demo::comparison::rows(r).len());
    for row in rows {
        let verdict = row["verdict"].as_str().unwrap();
        assert!(
            matches!(
                verdict,
                "reproduces" | "differs" | "paper_misprint" | "not_comparable"
            ),
            "{row}"
        );
    }
    // Issue 18: eq. (22)'s 5002 is the paper's misprint (eq. (20) gives
    // 0.5/0.01² = 5000), not a deviation of this run.
    let misprint = rows.iter().find(|r| r["paper"] == "5002").unwrap();
    assert_eq!(misprint["verdict"], "paper_misprint", "{misprint}");
    // Issue 18: one number notation in the table (×10ⁿ, as the numeric
    // cells), never Rust's `1.234e-4` in a text cell.
    for row in rows {
        if let Some(t) = row["run"].as_str() {
            let b = t.as_bytes();
            let e_notation = b.windows(3).any(|w| {
                w[0].is_ascii_digit() && w[1] == b'e' && (w[2] == b'-' || w[2].is_ascii_digit())
            });
            assert!(!e_notation, "{t}");
        }
    }
    // The paper's printed gains: computed norms above 1, as the design
    // helper certifies (1.0000381598, 1.0000530836; see design::check).
    let pg = &v["section4"]["paper_case"]["paper_gains"];
    assert!((pg["ws_s"]["value"].as_f64().unwrap() - 1.000_038_159_803_869).abs() < 1e-9);
    assert!((pg["wt_t"]["value"].as_f64().unwrap() - 1.000_053_083_638_523).abs() < 1e-9);
    assert_eq!(pg["feasible"], false);
}

#[test]
fn the_tuned_pid_is_certified_feasible() {
    let (r, _) = shared();
    let v = results(&report_dir());
    for pid in [
        &v["section4"]["pid"]["check"],
        &v["section4"]["paper_case"]["tuned"]["check"],
    ] {
        assert_eq!(pid["feasible"], true, "{pid}");
        assert_eq!(pid["stable"], true);
        for norm in ["ws_s", "wt_t"] {
            let ub = pid[norm]["upper_bound"].as_f64().unwrap();
            assert!(ub <= 1.0 - 1e-9, "{norm} = {ub}");
        }
        assert!(pid["max_pole_re"].as_f64().unwrap() < 0.0);
    }
    // The gains of Section 5 are the tuned ones.
    assert_eq!(r.section5.gains, r.design.tuning.gains);
}

#[test]
fn parallel_beats_cascade_on_chatter() {
    let (r, _) = shared();
    let s = &r.section5;
    let (c, p) = (&s.cascade.metrics, &s.parallel.metrics);
    // Parallel: Φ̂⁻¹ sees y_d only, so its branch changes only where the
    // triangle turns (once in 100 s).
    assert_eq!(p.envelope_switches, 1);
    assert!(
        c.envelope_switches >= 20 * p.envelope_switches,
        "{} vs {}",
        c.envelope_switches,
        p.envelope_switches
    );
    assert!(c.control_tv_v_per_s > p.control_tv_v_per_s);
    assert!(c.control_hf_power_v2 > p.control_hf_power_v2);
    assert!(p.tracking_rms_lpm <= c.tracking_rms_lpm);
    // With the noise-free-fitted built-in inverse the paper's picture.
    let (bc, bp) = (&s.builtin_cascade.metrics, &s.builtin_parallel.metrics);
    assert!(bc.control_hf_power_v2 >= 20.0 * bp.control_hf_power_v2);
    // Robustness: the step is removed, the noise above the cutoff damped.
    assert!(s.summary.step_recovery_s.is_some());
    assert!(s.summary.noise_share_above_cutoff < 0.5);
}

#[test]
fn measured_noise_transmission_matches_the_linear_sampled_loop() {
    // Two independent computations: the share of white measurement noise
    // reaching the true flow on the nonlinear virtual rig (k_v along the
    // reference), and ‖T_d‖₂ of the linear sampled loop on the design plant.
    // Seed 1, quick: 0.50 measured against 0.48 predicted.
    let (r, _) = shared();
    let s = &r.section5;
    let predicted = s.predicted_noise_share.unwrap();
    let measured = s.summary.noise_share;
    assert!(
        (measured / predicted - 1.0).abs() < 0.2,
        "measured {measured}, predicted {predicted}"
    );
}

#[test]
fn artefacts_parse_with_the_real_readers() {
    let (r, _) = shared();
    let dir = report_dir();
    let inverse = InversePiParams::read(&dir.join("inverse.toml")).unwrap();
    assert_eq!(inverse, r.section2.fit.params);
    let plant = PlantFile::read(&dir.join("plant.toml")).unwrap();
    assert_eq!(plant.plant, r.section3.ident.nominal().plant);
    assert_eq!(plant.candidates.len(), r.budget.prbs_repetitions);
    let pid = PidGains::read(&dir.join("pid.toml")).unwrap();
    assert_eq!(pid, r.design.tuning.gains);
    let rig = RigConfig::read(&dir.join("rig.toml")).unwrap();
    assert_eq!(rig, r.rig);
}

#[test]
fn experiment_csv_files_parse_with_the_measurement_reader() {
    let (r, _) = shared();
    let dir = report_dir().join("data");
    let tri = read_measurement(
        &dir.join("section2_triangle.csv"),
        &ColumnSpec::new().require("v").require("y"),
    )
    .unwrap();
    assert_eq!(tri.column("v").unwrap(), r.section2.v_v.as_slice());
    for i in 1..=r.budget.prbs_repetitions {
        let m = read_measurement(
            &dir.join(format!("section3_prbs{i:02}.csv")),
            &ColumnSpec::new().require("r").require("y"),
        )
        .unwrap();
        assert_eq!(m.len(), 251);
    }
    read_measurement(
        &dir.join("section4_sine.csv"),
        &ColumnSpec::new().require("r").require("y").require("e"),
    )
    .unwrap();
    for f in [
        "section2_compensation",
        "section5_cascade",
        "section5_parallel",
        "section5_step_disturbance",
        "section5_white_noise",
    ] {
        let m = read_measurement(
            &dir.join(format!("{f}.csv")),
            &ColumnSpec::new().require("y_d").require("y").require("v"),
        )
        .unwrap();
        assert_eq!(m.len(), 1001, "{f}");
    }
}

#[test]
fn same_seed_same_results_json() {
    let first = reproducible(results(&report_dir()));
    let again = run(
        &DemoOptions {
            seed: SEED,
            quick: true,
        },
        &NoProgress,
    )
    .unwrap();
    let dir = TempDir::new("again");
    write_report(&again, &dir.0.join("report"), &NoProgress).unwrap();
    let second = reproducible(results(&dir.0.join("report")));
    assert!(first == second, "same seed, different results.json");
    // And the seed matters.
    let other = run(
        &DemoOptions {
            seed: SEED + 1,
            quick: true,
        },
        &NoProgress,
    )
    .unwrap();
    assert_ne!(other.section2.y_lpm, shared().0.section2.y_lpm);
}

#[test]
fn a_failed_write_leaves_no_half_report() {
    // The output path is a file: the write fails and nothing is left behind.
    let (r, _) = shared();
    let dir = TempDir::new("blocked");
    let out = dir.0.join("report");
    std::fs::write(&out, b"not a folder").unwrap();
    assert!(write_report(r, &out, &NoProgress).is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"not a folder");
    let left: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

#[test]
fn figure_10_is_validate_dynamics_and_its_metrics_hold_by_hand() {
    use ehvs::ident::InitialState;
    use ehvs::ident::model_structure::LinearModel;
    use ehvs::ident::validate::validate_dynamics;
    // Issue 15: Figure 10 is `ehvs validate dynamics`'s code on the run's
    // record, and its numbers are the plain definitions recomputed here.
    let (r, _) = shared();
    let v = &r.validation;
    let ts_s = v.t_s[1] - v.t_s[0];
    let model = LinearModel::from_tf(&r.section3.ident.nominal().plant, 0.0, ts_s).unwrap();
    let lib = validate_dynamics(&model, &v.r_lpm, &v.y_lpm, ts_s, InitialState::Auto).unwrap();
    assert_eq!(lib.metrics, v.metrics);
    assert_eq!(lib.model_y, v.y_model_lpm);
    let n = v.y_lpm.len() as f64;
    let e: Vec<f64> = v
        .y_lpm
        .iter()
        .zip(&v.y_model_lpm)
        .map(|(a, b)| a - b)
        .collect();
    let mean = v.y_lpm.iter().sum::<f64>() / n;
    let spread = v
        .y_lpm
        .iter()
        .map(|y| (y - mean).powi(2))
        .sum::<f64>()
        .sqrt();
    let err = e.iter().map(|x| x * x).sum::<f64>().sqrt();
    let fit = 100.0 * (1.0 - err / spread);
    let max = e.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    assert!(
        close(v.metrics.fit_percent, fit),
        "{}",
        v.metrics.fit_percent
    );
    assert!(close(v.metrics.max_abs_err, max));
    assert!(close(v.rms_err_lpm, err / n.sqrt()));
    assert!(close(
        v.mean_abs_err_lpm,
        e.iter().map(|x| x.abs()).sum::<f64>() / n
    ));
}

/// p(jω) of coefficients highest power first (Horner).
fn poly_at(c: &[f64], w: f64) -> ehvs::lti::Complex64 {
    let s = ehvs::lti::Complex64::new(0.0, w);
    c.iter()
        .fold(ehvs::lti::Complex64::new(0.0, 0.0), |acc, &k| acc * s + k)
}

#[test]
fn mismatch_controllers_norms_hold_on_a_dense_grid_and_the_mismatch_costs() {
    use ehvs::lti::{Complex64, Tf};
    let (r, _) = shared();
    let m = &r.mismatch;
    let tf_at = |p: &Tf, w: f64| poly_at(p.num().coeffs(), w) / poly_at(p.den().coeffs(), w);
    // An independent evaluation of (24)–(25): S = 1/(1 + P·K), T = P·K/(1 + P·K)
    // with K = kp + ki/s + kd·s (eq. 14) on 20 000 log-spaced frequencies.
    for (name, c) in [
        ("paper", &m.paper.controller),
        ("auto", &m.auto.controller),
        ("default", &m.default_controller),
    ] {
        let g = c.design.tuning.gains;
        let w = &c.design.weights;
        let (mut ws_max, mut wt_max) = (0.0_f64, 0.0_f64);
        let at = |x: f64| -> (f64, f64) {
            let k = Complex64::new(g.kp, g.kd * x - g.ki / x);
            let l = tf_at(&c.design_plant, x) * k;
            let s = (Complex64::new(1.0, 0.0) + l).inv();
            (
                (tf_at(w.ws(), x) * s).norm(),
                (tf_at(w.wt(), x) * l * s).norm(),
            )
        };
        for i in 0..20_000 {
            let x = 10f64.powf(-3.0 + 7.0 * f64::from(i) / 19_999.0);
            let (a, b) = at(x);
            ws_max = ws_max.max(a);
            wt_max = wt_max.max(b);
        }
        let check = &c.design.tuning.check;
        if let (Some(s), Some(t)) = (check.ws_s, check.wt_t) {
            assert!(
                ws_max <= s.upper_bound * (1.0 + 1e-9),
                "{name}: {ws_max} > {s:?}"
            );
            assert!(
                wt_max <= t.upper_bound * (1.0 + 1e-9),
                "{name}: {wt_max} > {t:?}"
            );
            for (norm, i) in [(s, 0), (t, 1)] {
                if norm.peak_rad_s.is_finite() {
                    let (a, b) = at(norm.peak_rad_s);
                    let mine = [a, b][i];
                    assert!(
                        (mine / norm.value - 1.0).abs() < 1e-6,
                        "{name}: {mine} vs {norm:?}"
                    );
                }
            }
        }
        // The design plant: the model's rational part, times the Padé
        // approximant of its delay.
        let model = match name {
            "paper" => Some(&m.paper.model),
            "auto" => Some(&m.auto.model),
            _ => None,
        };
        if let Some(model) = model {
            let tau = model.delay_samples as f64 * r.section3.ts_s;
            assert_eq!(c.pade_delay_s.is_some(), model.delay_samples > 0);
            for x in [0.1, 1.0, 10.0] {
                let want = poly_at(&model.num, x) / poly_at(&model.den, x)
                    * Complex64::new(1.0, -x * tau / 2.0)
                    / Complex64::new(1.0, x * tau / 2.0);
                let got = tf_at(&c.design_plant, x);
                assert!((got - want).norm() <= 1e-9 * want.norm(), "{name} at {x}");
            }
            assert_eq!(
                c.sampled_own.spec.delay_samples as usize,
                model.delay_samples
            );
        }
        assert_eq!(
            c.sampled_auto.spec.delay_samples as usize,
            m.auto.model.delay_samples
        );
        let t = &c.tracking.metrics;
        assert_eq!(t.samples, 1001, "{name}");
        assert!(t.tracking_rms_lpm.is_finite() && t.tracking_max_lpm.is_finite());
    }
    // The same controller costs more on the realistic rig than on the
    // default one (Section 5).
    assert!(
        m.default_controller.tracking.metrics.tracking_rms_lpm
            > r.section5.parallel.metrics.tracking_rms_lpm
    );
    let v = results(&report_dir());
    for k in ["paper", "auto"] {
        let t = &v["model_mismatch"][k]["controller"]["tracking"]["tracking_rms"];
        assert!(t.as_f64().unwrap() > 0.0, "{k}: {t}");
    }
    assert!(v["model_mismatch"]["default_controller"]["kp"].is_number());
}
