//! `ehvs analyze`: the figures of (23)–(25) for given PID gains (e.g. the
//! paper's), computed, not copied: both H∞ norms with their peak
//! frequencies, the closed-loop poles and the margins; then the
//! sampled-data check at the controller's sample time (ZOH plant, the rig's
//! discrete PID) with warnings when sampling loses stability or margin.
//!
//! A plant file's `delay_s` (per model) is in the sampled loop exactly,
//! `z^-K` with `K = delay_s / ts` (whole samples, else exit 2), plus
//! `--delay-samples`; the continuous figures are of the rational part
//! `P(s)` and the text says so when a model has a delay.
//!
//! `--json` prints `{"kp","ki","kd","ws_s_hinf","wt_t_hinf","max_pole_re",
//! "feasible", …, "sampled": {…}}`.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::core::inverse::InversePiParams;
use ehvs::core::pid::{Integrator, PidGains};
use ehvs::data::controller_file::ControllerFile;
use ehvs::data::toml::Artefact;
use ehvs::design::analysis::{SampledDataCheck, analyze, sampled_data_check_spec};
use ehvs::design::closed_loop::{PAPER_PLANT_DEN, PAPER_PLANT_NUM};
use ehvs::design::robust::{RobustCertificate, certify};
use ehvs::design::sampled::{MAX_DELAY_SAMPLES, SampledCheck, SampledSpec, sampled_check};
use ehvs::design::weights::Weights;
use ehvs::lti::Tf;
use serde::Serialize;

use crate::args::{PlantArgs, WeightArgs, number, positive, whole};
use crate::format::{TfJson, im_sign, sig, tf_string};
use crate::output::{Layout, Out, outln};
use crate::view::analysis::{
    ActiveJson, AnalysisJson, Head, ModelJson, SampledCertJson, SetupJson, active_json,
    models_json, print_active, print_analysis, print_models, print_sampled_check,
};

/// What the discrete check runs, in words (also in the JSON).
const DISCRETISATION: &str = "plant: zero-order hold (exact for the held actuator command); PID: ehvs-core discrete PID, integral by Tustin, derivative by backward Euler through k_d s/(tau_f s + 1)";

/// The sample time of the check when neither `--ts` nor the controller
/// file gives one, s (the paper's rig).
const DEFAULT_TS_S: f64 = 0.1;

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
    /// Read the gains from a controller.toml or pid.toml instead (its ts_s and tau_f_s are the defaults of --ts and --tau-f).
    #[arg(long, value_name = "FILE")]
    pid: Option<PathBuf>,
    #[command(flatten)]
    weights: WeightArgs,
    /// Sample time of the discrete controller for the sampled-data check, s [default: the controller file's, else 0.1].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive)]
    ts: Option<f64>,
    /// Derivative filter time constant of the discrete PID, s. Default: ts/10.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = number)]
    tau_f: Option<f64>,
    /// Samples of computation delay in the sampled loop (z^-K), added to every model's own delay_s/ts from the plant file; the total at most 16.
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = whole::<u32>)]
    delay_samples: u32,
    /// Check every model of the plant file (the nominal one and each [[candidates]] entry), continuous and sampled.
    #[arg(long)]
    robust: bool,
    /// k_v of the parallel structure, V per L/min [default: the controller file's, else the inverse model's own slope, loop gain 1]; needs --inverse.
    #[arg(long, value_name = "V_PER_LPM", value_parser = positive, requires = "inverse")]
    kv: Option<f64>,
    /// Inverse model (inverse.toml): with a k_v, the sampled loop's gain is k_v over its mean slope along the Section 5.1 triangle at --ts.
    #[arg(long, value_name = "FILE")]
    inverse: Option<PathBuf>,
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
    #[serde(skip_serializing_if = "Option::is_none")]
    models: Option<Vec<ModelJson>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    robust: Option<RobustJson>,
    /// The sampled loop's gain factor g_v = k_v / slope (1: k_v equal to
    /// the inverse model's slope).
    loop_gain: f64,
}

/// The verdict over the model set (`--robust`).
#[derive(Debug, Serialize)]
struct RobustJson {
    feasible: bool,
    gamma: f64,
    gamma_upper_bound: f64,
    worst_max_pole_re: f64,
    worst_max_pole_abs: Option<f64>,
    active: Vec<ActiveJson>,
}

impl From<&RobustCertificate> for RobustJson {
    fn from(c: &RobustCertificate) -> Self {
        Self {
            feasible: c.feasible,
            gamma: c.gamma,
            gamma_upper_bound: c.gamma_upper_bound,
            worst_max_pole_re: c.worst_max_pole_re,
            worst_max_pole_abs: c.worst_max_pole_abs,
            active: active_json(c),
        }
    }
}

/// The norms the paper prints for its gains.
#[derive(Debug, Serialize)]
struct PaperPrinted {
    ws_s_hinf: f64,
    wt_t_hinf: f64,
}

/// The sampled-data check: constraints (24)-(25) certified, then the
/// margins and unweighted peaks.
#[derive(Debug, Serialize)]
struct SampledJson<'a> {
    #[serde(flatten)]
    certified: SampledCertJson,
    discretisation: &'static str,
    plant_z: TfJson<'a>,
    pid_z: TfJson<'a>,
    poles_z: Vec<PoleZ>,
    equivalent_max_pole_re: f64,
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

impl<'a> SampledJson<'a> {
    fn new(sd: &'a SampledDataCheck, c: &SampledCheck) -> Self {
        let m = sd.margins;
        Self {
            certified: SampledCertJson::from(c),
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
            equivalent_max_pole_re: sd.equivalent_max_pole_re,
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
    let mut plants = a.plant.load_with_delays()?;
    if !a.robust {
        plants.candidates.clear();
    }
    let (plant, from) = (plants.plant.clone(), plants.from.clone());
    let w = a.weights.weights()?;
    let margin = a.weights.margin;
    let controller = match &a.pid {
        Some(path) => Some(ControllerFile::read(path)?),
        None => None,
    };
    let gains = match (&controller, a.kp, a.ki, a.kd) {
        (Some(c), ..) => c.gains,
        (None, Some(kp), Some(ki), Some(kd)) => PidGains { kp, ki, kd },
        _ => bail!("give --kp, --ki and --kd, or --pid FILE"),
    };
    let ts =
        a.ts.or_else(|| controller.as_ref().and_then(|c| c.ts_s))
            .unwrap_or(DEFAULT_TS_S);
    let tau_f = a
        .tau_f
        .or_else(|| controller.as_ref().and_then(|c| c.tau_f_s));
    let integrator = controller
        .as_ref()
        .map_or(Integrator::Tustin, |c| c.integrator);
    let src = || match &a.pid {
        Some(p) => format!("gains of --pid {}, plant {from}", p.display()),
        None => format!("gains --kp/--ki/--kd, plant {from}"),
    };
    let an = analyze(&plant, &gains, &w, margin).with_context(src)?;
    if a.delay_samples > MAX_DELAY_SAMPLES {
        bail!(
            "--delay-samples: {}: must be at most {MAX_DELAY_SAMPLES}",
            a.delay_samples
        );
    }
    // Each model's own delay in samples of ts; --delay-samples adds
    // computation delay to every model's.
    let (k0, ks) = plants.delay_samples_with(ts, a.delay_samples)?;
    let loop_gain = loop_gain(a, controller.as_ref(), ts)?;
    // The set's spec carries --delay-samples only; the nominal loop's
    // spec adds the nominal model's own delay (ModelSet::sampled_spec).
    let base = SampledSpec {
        tau_f_s: tau_f,
        delay_samples: a.delay_samples,
        integrator,
        loop_gain: loop_gain.as_ref().map_or(1.0, |g| g.gain),
        ..SampledSpec::new(ts)
    };
    let spec = SampledSpec {
        delay_samples: a.delay_samples + k0,
        ..base
    };
    let sd = sampled_data_check_spec(&plant, &gains, spec, &an)
        .with_context(|| format!("--ts/--tau-f, {}", src()))?;
    let sc = sampled_check(&plant, &gains, &w, spec, margin)
        .with_context(|| format!("--ts/--tau-f, {}", src()))?;
    let robust = if a.robust {
        let set = plants.model_set(k0, ks).with_sampled(Some(base));
        Some(certify(&set, &gains, &w, margin).with_context(src)?)
    } else {
        None
    };
    let paper = is_paper_case(&plant, &w, &gains);
    if a.json {
        let rest = AnalyzeJson {
            analysis: AnalysisJson::from(&an),
            setup: SetupJson::new(&plant, &w),
            sampled: SampledJson::new(&sd, &sc),
            paper_printed: paper.then_some(PaperPrinted {
                ws_s_hinf: 0.99999999,
                wt_t_hinf: 0.99983193,
            }),
            models: robust.as_ref().map(models_json),
            robust: robust.as_ref().map(RobustJson::from),
            loop_gain: spec.loop_gain,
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
    if let Some((label, d)) = plants.first_delayed() {
        outln!(
            out,
            "  delay: {label} has delay_s = {d} s; the continuous figures below are of the rational part P(s) without it, the sampled loop has it exactly (z^-K)"
        );
    }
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
    if let Some(g) = &loop_gain {
        outln!(
            out,
            "  loop gain of the sampled loop: g_v = k_v / slope = {} / {} = {} (slope: the inverse model's mean dv/dr along the Section 5.1 triangle)",
            sig(g.kv_v_per_lpm, 6),
            sig(g.slope_v_per_lpm, 6),
            sig(g.gain, 6)
        );
    }
    print_sampled_check(out, &sc);
    outln!(out);
    print_sampled(out, &sd, an.check.max_pole_re);
    if let Some(c) = &robust {
        outln!(out);
        outln!(
            out,
            "Model set: the nominal plant and the plant file's candidates ({} models), continuous and sampled at T = {} s",
            c.models.len(),
            sig(ts, 6)
        );
        print_models(out, c);
        print_active(out, c);
        outln!(
            out,
            "  feasible on every model: {} (worst constrained norm gamma in [{:.12}, {:.12}])",
            if c.feasible { "yes" } else { "NO" },
            c.gamma,
            c.gamma_upper_bound
        );
    }
    Ok(())
}

/// A k_v's loop-gain factor on the sampled loop.
struct LoopGain {
    kv_v_per_lpm: f64,
    slope_v_per_lpm: f64,
    gain: f64,
}

/// `g_v = k_v / slope` for a given k_v (`--kv`, else the controller
/// file's), the slope being the inverse model's mean along the Section 5.1
/// triangle sampled at `ts_s`; `None` without a k_v (the default k_v is
/// that slope: g_v = 1).
fn loop_gain(
    a: &AnalyzeArgs,
    controller: Option<&ehvs::data::controller_file::ControllerFile>,
    ts_s: f64,
) -> Result<Option<LoopGain>> {
    use ehvs::core::actuator::VoltRange;
    use ehvs::core::inverse::InversePi;
    use ehvs::core::structure::trajectory_slope;
    let structure = controller.and_then(|c| c.structure);
    let Some(kv) = a.kv.or_else(|| structure.and_then(|s| s.kv_v_per_lpm)) else {
        return Ok(None);
    };
    let Some(path) = &a.inverse else {
        bail!(
            "--kv {kv} (or the controller file's k_v) needs --inverse: the loop gain is k_v over the inverse model's slope"
        );
    };
    let params = InversePiParams::read(path)?;
    let default = ehvs::sim::Scenario::section5_tracking();
    let reference = ehvs::sim::sample_reference(
        &ehvs::signal::ReferenceSpec::Signal(default.reference),
        Some(ts_s),
        None,
        (default.ts_s, default.duration_s),
    )
    .map_err(crate::args::reference_error)?;
    let range = VoltRange {
        min_v: -10.0,
        max_v: 10.0,
    };
    let mut ff = InversePi::new(params, range).with_context(|| path.display().to_string())?;
    let slope = trajectory_slope(&mut ff, &reference.y_d_lpm)
        .with_context(|| format!("--inverse {}", path.display()))?
        .kv_v_per_lpm;
    let kind = structure.map_or(ehvs::core::structure::StructureKind::Parallel, |s| s.kind);
    Ok(
        ehvs::design::sampled::structure_loop_gain(kind, kv, slope).map(|gain| LoopGain {
            kv_v_per_lpm: kv,
            slope_v_per_lpm: slope,
            gain,
        }),
    )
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
        "Sampled-data margins at Ts = {} s (tau_f = {} s)",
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
        outln!(
            out,
            "  no margin warnings (constraints (24)-(25) on the sampled loop: above)"
        );
    }
    for wng in &sd.warnings {
        outln!(out, "  WARNING: {wng}");
    }
}
