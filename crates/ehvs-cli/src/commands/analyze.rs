//! `ehvs analyze`: the figures of (23)–(25) for given PID gains (e.g. the
//! paper's), computed, not copied: both H∞ norms with their peak
//! frequencies, the closed-loop poles and the margins; then the
//! sampled-data check at the controller's sample time (ZOH plant, the rig's
//! discrete PID) with warnings when sampling loses stability or margin.
//!
//! `--json` prints `{"kp","ki","kd","ws_s_hinf","wt_t_hinf","max_pole_re",
//! "feasible", …, "sampled": {…}}`.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::core::pid::PidGains;
use ehvs::data::pid_file::read_pid_file;
use ehvs::design::analysis::{SampledDataCheck, analyze, sampled_data_check};
use ehvs::design::closed_loop::{PAPER_PLANT_DEN, PAPER_PLANT_NUM};
use ehvs::design::weights::Weights;
use ehvs::lti::Tf;
use serde::Serialize;

use crate::args::{PlantArgs, WeightArgs, number, positive};
use crate::format::{TfJson, im_sign, sig, tf_string};
use crate::output::{Layout, Out, outln};
use crate::view::analysis::{AnalysisJson, Head, SetupJson, print_analysis};

/// What the discrete check runs, in words (also in the JSON).
const DISCRETISATION: &str = "plant: zero-order hold (exact for the held actuator command); PID: ehvs-core discrete PID, integral by Tustin, derivative by backward Euler through k_d s/(tau_f s + 1)";

/// Arguments of `ehvs analyze`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("gains").required(true).args(["kp", "pid"])))]
pub struct AnalyzeArgs {
    #[command(flatten)]
    plant: PlantArgs,
    /// Proportional gain kp (dimensionless). The paper prints 0.01153700.
    #[arg(long, allow_negative_numbers = true, value_parser = number,
          requires_all = ["ki", "kd"], conflicts_with = "pid")]
    kp: Option<f64>,
    /// Integral gain ki, 1/s. The paper prints 3.67703857.
    #[arg(long, allow_negative_numbers = true, value_parser = number, requires = "kp")]
    ki: Option<f64>,
    /// Derivative gain kd, s. The paper prints 0.00000918.
    #[arg(long, allow_negative_numbers = true, value_parser = number, requires = "kp")]
    kd: Option<f64>,
    /// Read the gains from a pid.toml ([pid] kp/ki/kd) instead.
    #[arg(long, value_name = "FILE")]
    pid: Option<PathBuf>,
    #[command(flatten)]
    weights: WeightArgs,
    /// Sample time of the discrete controller for the sampled-data check, s.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, default_value_t = 0.1,
          value_parser = positive)]
    ts: f64,
    /// Derivative filter time constant of the discrete PID, s. Default: ts/10.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = number)]
    tau_f: Option<f64>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// What `analyze --json` adds to the analysis.
#[derive(Debug, Serialize)]
struct AnalyzeJson<'a> {
    #[serde(flatten)]
    analysis: AnalysisJson,
    #[serde(flatten)]
    setup: SetupJson<'a>,
    sampled: SampledJson<'a>,
    #[serde(skip_serializing_if = "Option::is_none")]
    paper_printed: Option<PaperPrinted>,
}

/// The norms the paper prints for its gains.
#[derive(Debug, Serialize)]
struct PaperPrinted {
    ws_s_hinf: f64,
    wt_t_hinf: f64,
}

/// The sampled-data check.
#[derive(Debug, Serialize)]
struct SampledJson<'a> {
    ts_s: f64,
    tau_f_s: f64,
    discretisation: &'static str,
    plant_z: TfJson<'a>,
    pid_z: TfJson<'a>,
    poles_z: Vec<PoleZ>,
    max_pole_abs: f64,
    equivalent_max_pole_re: f64,
    stable: bool,
    gain_margin_db: Option<f64>,
    phase_margin_deg: Option<f64>,
    w_gc_rad_s: Option<f64>,
    w_pc_rad_s: Option<f64>,
    s_hinf: Option<f64>,
    t_hinf: Option<f64>,
    warnings: Vec<String>,
}

/// A discrete pole with its modulus.
#[derive(Debug, Serialize)]
struct PoleZ {
    re: f64,
    im: f64,
    abs: f64,
}

impl<'a> From<&'a SampledDataCheck> for SampledJson<'a> {
    fn from(sd: &'a SampledDataCheck) -> Self {
        let m = sd.margins;
        Self {
            ts_s: sd.ts_s,
            tau_f_s: sd.tau_f_s,
            discretisation: DISCRETISATION,
            plant_z: (&sd.plant_z).into(),
            pid_z: (&sd.controller_z).into(),
            poles_z: sd
                .poles_z
                .iter()
                .map(|p| PoleZ {
                    re: p.re,
                    im: p.im,
                    abs: p.norm(),
                })
                .collect(),
            max_pole_abs: sd.max_pole_abs,
            equivalent_max_pole_re: sd.equivalent_max_pole_re,
            stable: sd.stable,
            gain_margin_db: m.gain_margin.map(|g| 20.0 * g.log10()),
            phase_margin_deg: m.phase_margin_deg,
            w_gc_rad_s: m.w_gc_rad_s,
            w_pc_rad_s: m.w_pc_rad_s,
            s_hinf: sd.s_peak.map(|n| n.value),
            t_hinf: sd.t_peak.map(|n| n.value),
            warnings: sd.warnings.iter().map(ToString::to_string).collect(),
        }
    }
}

/// Runs `ehvs analyze`.
pub fn run(a: &AnalyzeArgs, out: &mut Out) -> Result<()> {
    let (plant, from) = a.plant.load()?;
    let w = a.weights.weights()?;
    let margin = a.weights.margin;
    let gains = match (&a.pid, a.kp, a.ki, a.kd) {
        (Some(path), ..) => read_pid_file(path)?,
        (None, Some(kp), Some(ki), Some(kd)) => PidGains { kp, ki, kd },
        _ => bail!("give --kp, --ki and --kd, or --pid FILE"),
    };
    let src = || match &a.pid {
        Some(p) => format!("gains of --pid {}, plant {from}", p.display()),
        None => format!("gains --kp/--ki/--kd, plant {from}"),
    };
    let an = analyze(&plant, &gains, &w, margin).with_context(src)?;
    let sd = sampled_data_check(&plant, &gains, a.ts, a.tau_f, &an)
        .with_context(|| format!("--ts/--tau-f, {}", src()))?;
    let paper = is_paper_case(&plant, &w, &gains);
    if a.json {
        let rest = AnalyzeJson {
            analysis: AnalysisJson::from(&an),
            setup: SetupJson::new(&plant, &w),
            sampled: SampledJson::from(&sd),
            paper_printed: paper.then_some(PaperPrinted {
                ws_s_hinf: 0.99999999,
                wt_t_hinf: 0.99983193,
            }),
        };
        return out.json_headed(&Head::new(&an, &gains, None), &rest, Layout::Pretty);
    }
    outln!(out, "Analysis of K(s) = kp + ki/s + kd s");
    outln!(out, "  plant ({from}): P(s) = {}", tf_string(&plant));
    let b = w.bounds();
    outln!(
        out,
        "  weights: fc = {} Hz, M1 = {}, N1 = {}, M2 = {}, N2 = {}",
        w.cutoff_hz(),
        b.m1,
        b.n1,
        b.m2,
        b.n2
    );
    outln!(out);
    print_analysis(out, &an, &gains);
    outln!(
        out,
        "  feasible (both norms certified <= {}, stable): {}",
        an.check.limit,
        if an.check.feasible { "yes" } else { "NO" }
    );
    if paper {
        outln!(
            out,
            "  note: these are the paper's gains; it prints ||W_S S|| = 0.99999999 and ||W_T T|| = 0.99983193 for them, which they do not give"
        );
    }
    outln!(out);
    print_sampled(out, &sd, an.check.max_pole_re);
    Ok(())
}

/// Whether the plant, weights and gains are the paper's printed ones.
fn is_paper_case(plant: &Tf, w: &Weights, g: &PidGains) -> bool {
    plant.num().coeffs() == PAPER_PLANT_NUM.as_slice()
        && plant.den().coeffs() == PAPER_PLANT_DEN.as_slice()
        && *w == Weights::paper()
        && *g == PidGains::PAPER
}

fn print_sampled(out: &mut Out, sd: &SampledDataCheck, max_re: f64) {
    outln!(
        out,
        "Sampled-data check at Ts = {} s (tau_f = {} s)",
        sig(sd.ts_s, 6),
        sig(sd.tau_f_s, 6)
    );
    outln!(out, "  {DISCRETISATION}");
    outln!(out, "  discrete closed-loop poles (z):");
    for p in &sd.poles_z {
        outln!(
            out,
            "    {:>18.12} {} {:.12}j   |z| = {:.12}",
            p.re,
            im_sign(p.im),
            p.im.abs(),
            p.norm()
        );
    }
    outln!(
        out,
        "  max |z| = {:.12}: equivalent max Re = ln|z|/Ts = {:.9} rad/s (continuous: {:.9})",
        sd.max_pole_abs,
        sd.equivalent_max_pole_re,
        max_re
    );
    let m = sd.margins;
    let gm = m
        .gain_margin
        .map_or("inf".to_owned(), |g| format!("{:.3} dB", 20.0 * g.log10()));
    let pm = m
        .phase_margin_deg
        .map_or("inf".to_owned(), |p| format!("{p:.3} deg"));
    outln!(out, "  margins of L_d = P_d K_d: gain {gm}, phase {pm}");
    if let (Some(s), Some(t)) = (sd.s_peak, sd.t_peak) {
        outln!(
            out,
            "  ||S_d||inf = {:.6}, ||T_d||inf = {:.6}",
            s.value,
            t.value
        );
    }
    outln!(out, "  stable: {}", if sd.stable { "yes" } else { "NO" });
    if sd.warnings.is_empty() {
        outln!(out, "  no warnings: sampling keeps stability and margins");
    }
    for wng in &sd.warnings {
        outln!(out, "  WARNING: {wng}");
    }
}
