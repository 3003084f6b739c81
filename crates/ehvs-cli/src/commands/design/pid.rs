//! `ehvs design pid [--plant FILE | --num .. --den ..] [--ts T
//! [--delay-samples K]] [--robust]`: the robust PID of (23)–(25), certified
//! by the H∞ norm; with `--ts` the constraints hold on the sampled loop
//! too, with `--robust` on every model of the plant file; `--out` writes
//! `pid.toml`.
//!
//! A plant file's `delay_s` (per model) enters the sampled loop exactly as
//! `z^-K`, `K = delay_s / ts` (a whole number of samples, else exit 2);
//! `--delay-samples` adds computation delay to every model's own. The
//! continuous constraints are on the rational parts `P(s)`; without `--ts`
//! a model with `delay_s > 0` is refused (no pure delay in the continuous
//! certificate).
//!
//! `--json` prints `{"kp","ki","kd","ws_s_hinf","wt_t_hinf",
//! "max_pole_re","feasible","seed", …}` (more fields follow those, see
//! [`crate::view::analysis`]); an infeasible spec adds `"infeasible"` (the
//! min-max gains, `γ*` certified, the ways out) and exits 2.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::core::structure::StructureKind;
use ehvs::data::controller_file::{Certificate, CertifiedModel, ControllerFile, StructureSpec};
use ehvs::data::toml::Artefact;
use ehvs::design::analysis::{LoopAnalysis, analyze};
use ehvs::design::check::NormAt;
use ehvs::design::cutoff_scan::{CutoffPoint, default_candidates, nearest_feasible, scan_cutoffs};
use ehvs::design::gain_bounds::GainBounds;
use ehvs::design::infeasible::{Infeasibility, diagnose};
use ehvs::design::robust::{
    Goal, ModelCertificate, ModelSet, RobustCertificate, RobustOptions, RobustResult, certify,
    tune_robust,
};
use ehvs::design::sampled::{MAX_DELAY_SAMPLES, SampledSpec};
use ehvs::design::tuning::{TuningOptions, TuningResult, tune_pid};
use ehvs::design::weights::Weights;
use ehvs::lti::Tf;
use ehvs::optim::DEFAULT_SEED;
use ehvs::optim::StopReason;
use serde::Serialize;

use crate::args::{DelayedPlants, PlantArgs, WeightArgs, number, positive, seed, whole};
use crate::format::{opt_num, sig, tf_string};
use crate::output::{Layout, Out, outln};
use crate::view::analysis::{
    ActiveJson, AnalysisJson, Head, ModelJson, SampledCertJson, SetupJson, active_json,
    models_json, print_active, print_analysis, print_models, print_sampled_check,
};

/// Arguments of `ehvs design pid`.
#[derive(Debug, Args)]
pub struct PidArgs {
    #[command(flatten)]
    plant: PlantArgs,
    #[command(flatten)]
    weights: WeightArgs,
    /// Seed of the CNT-PSO swarm.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SEED,
          allow_negative_numbers = true, value_parser = seed)]
    seed: u64,
    /// Sample time of the loop that runs, s: (24)-(25) must hold on the sampled loop too; the objective becomes the largest sampled pole modulus.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive)]
    ts: Option<f64>,
    /// Derivative filter time constant of the discrete PID, s (with --ts). Default: ts/10.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = number,
          requires = "ts")]
    tau_f: Option<f64>,
    /// Samples of computation delay in the sampled loop (z^-K), added to every model's own delay_s/ts from the plant file; the total at most 16 (with --ts).
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = whole::<u32>)]
    delay_samples: u32,
    /// Constrain every model of the plant file (the nominal one and each [[candidates]] entry); the objective is the worst-case decay rate.
    #[arg(long)]
    robust: bool,
    /// k_v of the parallel structure, V per L/min, written to the controller file's [structure] (parallel); default: none written (run and simulate then take the inverse model's mean slope along the reference).
    #[arg(long, value_name = "V_PER_LPM", value_parser = positive)]
    kv: Option<f64>,
    /// Write the controller file (controller.toml: [pid] gains, ts_s, tau_f_s, integrator, anti-windup; [certificate] plant, weights, certified norms, seed); only if certified feasible.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// What `design pid --json` adds to the analysis.
#[derive(Debug, Serialize)]
struct TuningJson<'a> {
    #[serde(flatten)]
    analysis: AnalysisJson,
    #[serde(flatten)]
    setup: SetupJson<'a>,
    margin: f64,
    bounds: &'a GainBounds,
    evaluations: u64,
    swarm_iterations: u64,
    swarm_stop: StopReason,
    swarm_max_pole_re: f64,
    refine_stop: Option<String>,
    refine_iterations: Option<u64>,
    seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    infeasible: Option<InfeasibleJson>,
}

/// What `design pid --ts/--robust --json` adds to the nominal analysis.
#[derive(Debug, Serialize)]
struct RobustTuningJson<'a> {
    #[serde(flatten)]
    analysis: AnalysisJson,
    #[serde(flatten)]
    setup: SetupJson<'a>,
    margin: f64,
    bounds: &'a GainBounds,
    /// The objective's value, 1/s.
    objective: f64,
    objective_is: &'static str,
    worst_max_pole_re: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_pole_abs: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_pole_ln_over_ts: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sampled: Option<SampledCertJson>,
    #[serde(skip_serializing_if = "Option::is_none")]
    models: Option<Vec<ModelJson>>,
    active: Vec<ActiveJson>,
    evaluations: u64,
    swarm_iterations: u64,
    swarm_stop: StopReason,
    stop: String,
    seconds: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    infeasible: Option<InfeasibleJson>,
}

/// The `"infeasible"` block.
#[derive(Debug, Serialize)]
struct InfeasibleJson {
    /// `γ*`, proven lower bound.
    gamma: f64,
    gamma_upper_bound: f64,
    kp: f64,
    ki: f64,
    kd: f64,
    binding_models: Vec<usize>,
    active: Vec<ActiveJson>,
    ws_scale: Option<WsScaleJson>,
    sample_time: Option<SampleTimeJson>,
    nearest_feasible_cutoff_hz: Option<f64>,
    remedies: Vec<String>,
}

#[derive(Debug, Serialize)]
struct WsScaleJson {
    factor: f64,
    m1: f64,
    kp: f64,
    ki: f64,
    kd: f64,
}

#[derive(Debug, Serialize)]
struct SampleTimeJson {
    continuous_gamma_upper_bound: f64,
    ts_s: Option<f64>,
    trials: Vec<TrialJson>,
}

#[derive(Debug, Serialize)]
struct TrialJson {
    ts_s: f64,
    gamma_upper_bound: f64,
    feasible: bool,
}

/// The ways out, in words, each with the command to run next.
fn remedies(d: &Diagnosis, w: &Weights, limit: f64, next: &str) -> Vec<String> {
    let mut r = Vec::new();
    match d.nearest_cutoff {
        Some(p) => r.push(format!(
            "another cutoff: the nearest feasible one scanned is {} Hz (min-max gamma* = {}); next: ehvs design pid{next} --cutoff-hz {} (and this command's other flags)",
            sig(p.cutoff_hz, 4),
            sig(p.gamma_upper_bound, 10),
            sig(p.cutoff_hz, 4)
        )),
        None => r.push("no cutoff of the 0.1-10 Hz scan is feasible with these bounds".to_owned()),
    }
    let d = &d.diag;
    if let Some(t) = &d.sample_time {
        match t.ts_s {
            Some(ts) => r.push(format!(
                "a shorter sample time: feasible at T = {} s (min-max gamma* <= {}); next: ehvs design pid{next} --ts {} (and this command's other flags)",
                sig(ts, 4),
                sig(
                    t.trials
                        .iter()
                        .find(|x| x.ts_s.to_bits() == ts.to_bits())
                        .map_or(f64::INFINITY, |x| x.gamma_upper_bound),
                    10
                ),
                sig(ts, 4)
            )),
            None if t.continuous_gamma_upper_bound > limit => r.push(format!(
                "no sample time helps: the continuous constraints alone are infeasible (min-max gamma* = {})",
                sig(t.continuous_gamma_upper_bound, 10)
            )),
            None => r.push(format!(
                "no sample time down to {} s found feasible",
                sig(t.trials.last().map_or(f64::NAN, |x| x.ts_s), 4)
            )),
        }
    }
    match d.ws_scale {
        Some(s) => r.push(format!(
            "a looser W_S: scale W_S (that is M1, eq. 19) by {} (M1 = {} instead of {}); next: ehvs design pid{next} --m1 {}",
            sig(s.factor, 8),
            sig(s.m1, 8),
            w.bounds().m1,
            sig(s.m1 * (1.0 - 1e-6), 8)
        )),
        None => r.push(
            "no scaling of W_S alone helps: the W_T constraints alone cannot be met".to_owned(),
        ),
    }
    r.push(format!(
        "or accept gamma = {} > 1 with the min-max gains",
        sig(d.min_max.certificate.gamma_upper_bound, 10)
    ));
    r
}

fn infeasible_json(dd: &Diagnosis, w: &Weights, limit: f64, next: &str) -> InfeasibleJson {
    let d = &dd.diag;
    let c = &d.min_max.certificate;
    InfeasibleJson {
        gamma: c.gamma,
        gamma_upper_bound: c.gamma_upper_bound,
        kp: d.min_max.gains.kp,
        ki: d.min_max.gains.ki,
        kd: d.min_max.gains.kd,
        binding_models: d.binding_models.clone(),
        active: active_json(c),
        ws_scale: d.ws_scale.map(|s| WsScaleJson {
            factor: s.factor,
            m1: s.m1,
            kp: s.gains.kp,
            ki: s.gains.ki,
            kd: s.gains.kd,
        }),
        sample_time: d.sample_time.as_ref().map(|t| SampleTimeJson {
            continuous_gamma_upper_bound: t.continuous_gamma_upper_bound,
            ts_s: t.ts_s,
            trials: t
                .trials
                .iter()
                .map(|x| TrialJson {
                    ts_s: x.ts_s,
                    gamma_upper_bound: x.gamma_upper_bound,
                    feasible: x.feasible,
                })
                .collect(),
        }),
        nearest_feasible_cutoff_hz: dd.nearest_cutoff.map(|p| p.cutoff_hz),
        remedies: remedies(dd, w, limit, next),
    }
}

/// The diagnosis and the nearest feasible cutoff of a 0.1-10 Hz scan.
struct Diagnosis {
    diag: Infeasibility,
    nearest_cutoff: Option<CutoffPoint>,
}

fn diagnosis(set: &ModelSet, w: &Weights, opts: &RobustOptions) -> Result<Diagnosis> {
    let diag = diagnose(set, w, opts)?;
    let points = scan_cutoffs(set, w.bounds(), &default_candidates(), &[], opts)?;
    Ok(Diagnosis {
        diag,
        nearest_cutoff: nearest_feasible(&points, w.cutoff_hz()),
    })
}

fn print_infeasible(out: &mut Out, dd: &Diagnosis, w: &Weights, limit: f64, next: &str) {
    let d = &dd.diag;
    let c = &d.min_max.certificate;
    let g = d.min_max.gains;
    outln!(out);
    outln!(
        out,
        "  INFEASIBLE: no gains found with every constrained norm <= {limit}"
    );
    outln!(
        out,
        "  min-max gains (minimise gamma, the worst constrained norm): kp = {}, ki = {}, kd = {}",
        sig(g.kp, 10),
        sig(g.ki, 10),
        sig(g.kd, 10)
    );
    outln!(
        out,
        "    gamma* in [{:.12}, {:.12}] (certified for these gains; their optimality is a seeded search's), binding on model(s) {:?}",
        c.gamma,
        c.gamma_upper_bound,
        d.binding_models
    );
    print_active(out, c);
    outln!(out, "  ways out:");
    for r in remedies(dd, w, limit, next) {
        outln!(out, "    - {r}");
    }
}

/// The flags to repeat in a suggested next command.
fn next_flags(a: &PidArgs) -> String {
    let mut s = String::new();
    if a.robust {
        s.push_str(" --robust");
    }
    if a.delay_samples > 0 {
        s.push_str(&format!(" --delay-samples {}", a.delay_samples));
    }
    s
}

/// Runs `ehvs design pid`.
pub fn run(a: &PidArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--plant", a.plant.file())
        .output("--out", &a.out)
        .clean_on_signals(true)
        .check()?;
    if a.ts.is_none() {
        a.plant.load_with_delays()?.refuse_continuous(a.robust)?;
    }
    if a.ts.is_some() || a.robust {
        return run_robust(a, out);
    }
    let (plant, from) = a.plant.load()?;
    let w = a.weights.weights()?;
    let margin = a.weights.margin;
    let opts = TuningOptions {
        seed: a.seed,
        margin,
        ..TuningOptions::default()
    };
    let r = tune_pid(&plant, &w, &opts).with_context(|| format!("plant {from}"))?;
    let an = analyze(&plant, &r.gains, &w, margin).with_context(|| format!("plant {from}"))?;
    let diag = if r.feasible {
        None
    } else {
        let ro = RobustOptions {
            seed: a.seed,
            margin,
            ..RobustOptions::default()
        };
        Some(
            diagnosis(&ModelSet::nominal(plant.clone()), &w, &ro)
                .with_context(|| format!("plant {from}"))?,
        )
    };
    let next = next_flags(a);
    if a.json {
        let rest = TuningJson {
            analysis: AnalysisJson::from(&an),
            setup: SetupJson::new(&plant, &w),
            margin: r.margin,
            bounds: &r.bounds,
            evaluations: r.evaluations,
            swarm_iterations: r.swarm.iterations,
            swarm_stop: r.swarm.stop_reason,
            swarm_max_pole_re: r.swarm.best_max_pole_re,
            refine_stop: r.refinement.as_ref().map(|f| f.stop.to_string()),
            refine_iterations: r.refinement.as_ref().map(|f| f.iterations),
            seconds: r.elapsed.as_secs_f64(),
            infeasible: diag
                .as_ref()
                .map(|d| infeasible_json(d, &w, 1.0 - margin, &next)),
        };
        out.json_headed(
            &Head::new(&an, &r.gains, Some(r.seed)),
            &rest,
            Layout::Pretty,
        )?;
    } else {
        print_pid(out, &r, &an, &plant, &from, &w);
        if let Some(d) = &diag {
            print_infeasible(out, d, &w, 1.0 - margin, &next);
        }
    }
    if let Some(d) = &diag {
        bail!(
            "plant {from}, --margin {}: specification infeasible: no stable gains found with both norms <= {}; min-max gamma* = {} (ways out shown{})",
            crate::format::num(margin),
            crate::format::num(1.0 - margin),
            sig(d.diag.min_max.certificate.gamma_upper_bound, 10),
            if a.out.is_some() {
                "; nothing written"
            } else {
                ""
            }
        );
    }
    if let Some(path) = &a.out {
        let comment = vec![
            "ehvs design pid: robust PID of eqs. (23)-(25), certified by the H-infinity level set"
                .to_owned(),
            format!("plant: {} = {}", from, tf_string(&plant)),
            weights_comment(&w),
            format!(
                "||W_S S||inf = {}, ||W_T T||inf = {}, max Re(pole) = {} rad/s, seed {}",
                opt_num(r.check.ws_s.map(|n| n.value)),
                opt_num(r.check.wt_t.map(|n| n.value)),
                r.check.max_pole_re,
                r.seed
            ),
        ];
        let cert = certify(&ModelSet::nominal(plant.clone()), &r.gains, &w, margin)?;
        controller_file(a, &cert, None, &w, margin).write(path, &comment)?;
        if !a.json {
            outln!(out, "wrote {}", path.display());
        }
    }
    Ok(())
}

/// The controller file of a certified design: the discrete PID as it
/// runs (with `--ts`: its sample time, `τ_f`, Tustin integral, clamping
/// anti-windup, no output limits of its own) and the certificate.
fn controller_file(
    a: &PidArgs,
    c: &RobustCertificate,
    spec: Option<SampledSpec>,
    w: &Weights,
    margin: f64,
) -> ControllerFile {
    let b = w.bounds();
    let nominal = &c.models[0];
    let value = |n: Option<NormAt>| n.map_or(f64::INFINITY, |n| n.value);
    let sampled = |m: &ModelCertificate| {
        (
            m.sampled.as_ref().map(|s| s.ws_s_hinf()),
            m.sampled.as_ref().map(|s| s.wt_t_hinf()),
        )
    };
    let (sw, st) = sampled(nominal);
    ControllerFile {
        ts_s: spec.map(|s| s.ts_s),
        tau_f_s: spec.and_then(|s| s.tau_f_s),
        structure: a.kv.map(|kv| StructureSpec {
            kind: StructureKind::Parallel,
            kv_v_per_lpm: Some(kv),
        }),
        certificate: Some(Certificate {
            plant_file: a.plant.file().map(|p| p.display().to_string()),
            model_index: nominal.index,
            models: c.models.len(),
            cutoff_hz: w.cutoff_hz(),
            m1: b.m1,
            n1: b.n1,
            m2: b.m2,
            n2: b.n2,
            margin,
            seed: Some(a.seed),
            ws_s_hinf: value(nominal.continuous.ws_s),
            wt_t_hinf: value(nominal.continuous.wt_t),
            sampled_ws_s_hinf: sw,
            sampled_wt_t_hinf: st,
            delay_samples: nominal.sampled.as_ref().map(|s| s.spec.delay_samples),
            gamma: c.gamma_upper_bound,
            per_model: if c.models.len() > 1 {
                c.models
                    .iter()
                    .map(|m| {
                        let (sw, st) = sampled(m);
                        CertifiedModel {
                            index: m.index,
                            ws_s_hinf: value(m.continuous.ws_s),
                            wt_t_hinf: value(m.continuous.wt_t),
                            sampled_ws_s_hinf: sw,
                            sampled_wt_t_hinf: st,
                            delay_samples: m.sampled.as_ref().map(|s| s.spec.delay_samples),
                        }
                    })
                    .collect()
            } else {
                Vec::new()
            },
        }),
        ..ControllerFile::from_gains(c.gains)
    }
}

fn weights_comment(w: &Weights) -> String {
    format!(
        "weights: fc = {} Hz, M1 = {}, N1 = {}, M2 = {}, N2 = {}",
        w.cutoff_hz(),
        w.bounds().m1,
        w.bounds().n1,
        w.bounds().m2,
        w.bounds().n2
    )
}

/// The model set of `design pid --ts/--robust` (`p` without candidates
/// unless `--robust`): each model with its own
/// delay in samples of `--ts` (`delay_s / ts`); `--delay-samples` is added
/// to every model's (through the spec).
fn model_set(a: &PidArgs, p: &DelayedPlants, spec: Option<SampledSpec>) -> Result<ModelSet> {
    let (k0, ks) = match spec {
        Some(s) => p.delay_samples_with(s.ts_s, a.delay_samples)?,
        None => (0, vec![0; p.candidates.len()]),
    };
    Ok(p.model_set(k0, ks).with_sampled(spec))
}

/// `design pid --ts` and/or `--robust`: [`tune_robust`] on the model set.
fn run_robust(a: &PidArgs, out: &mut Out) -> Result<()> {
    let mut plants = a.plant.load_with_delays()?;
    if !a.robust {
        plants.candidates.clear();
    }
    let (plant, from) = (plants.plant.clone(), plants.from.clone());
    let w = a.weights.weights()?;
    let margin = a.weights.margin;
    if a.delay_samples > MAX_DELAY_SAMPLES {
        bail!(
            "--delay-samples: {}: must be at most {MAX_DELAY_SAMPLES}",
            a.delay_samples
        );
    }
    if a.delay_samples > 0 && a.ts.is_none() {
        bail!("--delay-samples: needs --ts (the delay is in samples of the sampled loop)");
    }
    let spec = a.ts.map(|ts| SampledSpec {
        tau_f_s: a.tau_f,
        delay_samples: a.delay_samples,
        ..SampledSpec::new(ts)
    });
    let set = model_set(a, &plants, spec)?;
    let opts = RobustOptions {
        seed: a.seed,
        margin,
        ..RobustOptions::default()
    };
    let r = tune_robust(&set, &w, Goal::Decay, &opts)?;
    let an = analyze(&plant, &r.gains, &w, margin)?;
    let diag = if r.feasible {
        None
    } else {
        Some(diagnosis(&set, &w, &opts)?)
    };
    let next = next_flags(a);
    let c = &r.certificate;
    let nominal_sampled = c.models[0].sampled.as_ref();
    if a.json {
        let rest = RobustTuningJson {
            analysis: AnalysisJson::from(&an),
            setup: SetupJson::new(&plant, &w),
            margin,
            bounds: &r.bounds,
            objective: r.objective,
            objective_is: objective_is(spec.is_some()),
            worst_max_pole_re: c.worst_max_pole_re,
            max_pole_abs: c.worst_max_pole_abs,
            max_pole_ln_over_ts: spec.map(|_| c.decay()),
            sampled: nominal_sampled.map(SampledCertJson::from),
            models: a.robust.then(|| models_json(c)),
            active: active_json(c),
            evaluations: r.evaluations,
            swarm_iterations: r.iterations,
            swarm_stop: r.swarm_stop,
            stop: format!("{:?}", r.stop),
            seconds: r.elapsed.as_secs_f64(),
            infeasible: diag
                .as_ref()
                .map(|d| infeasible_json(d, &w, 1.0 - margin, &next)),
        };
        out.json_headed(
            &Head::new(&an, &r.gains, Some(r.seed)).with_feasible(r.feasible),
            &rest,
            Layout::Pretty,
        )?;
    } else {
        print_robust(out, a, &r, &an, &plant, &from, &w);
        if let Some(d) = &diag {
            print_infeasible(out, d, &w, 1.0 - margin, &next);
        }
    }
    if let Some(d) = &diag {
        bail!(
            "specification infeasible on {}: min-max gamma* = {} (ways out shown{})",
            set_words(&set),
            sig(d.diag.min_max.certificate.gamma_upper_bound, 10),
            if a.out.is_some() {
                "; nothing written"
            } else {
                ""
            }
        );
    }
    if let Some(path) = &a.out {
        let comment = vec![
            format!(
                "ehvs design pid: PID of eqs. (23)-(25) on {}, certified (H-infinity level set; sampled: interval branch and bound)",
                set_words(&set)
            ),
            format!("plant: {} = {}", from, tf_string(&plant)),
            weights_comment(&w),
            format!(
                "worst constrained norm {} (certified upper bound), objective {} 1/s ({}), seed {}",
                c.gamma_upper_bound,
                r.objective,
                objective_is(spec.is_some()),
                r.seed
            ),
        ];
        controller_file(a, c, spec, &w, margin).write(path, &comment)?;
        if !a.json {
            outln!(out, "wrote {}", path.display());
        }
    }
    Ok(())
}

fn objective_is(sampled: bool) -> &'static str {
    if sampled {
        "worst ln|z|max/T over the models (the largest sampled pole modulus)"
    } else {
        "worst max Re(pole) over the models"
    }
}

fn set_words(set: &ModelSet) -> String {
    let models = if set.models.len() == 1 {
        "the nominal model".to_owned()
    } else {
        format!("{} models", set.models.len())
    };
    match set.sampled {
        Some(s) => format!(
            "{models}, continuous and sampled at T = {} s ({} samples of delay{})",
            sig(s.ts_s, 6),
            s.delay_samples,
            if set.delays.iter().any(|&k| k > 0) {
                " added to each model's own delay_s/T"
            } else {
                ""
            }
        ),
        None => format!("{models}, continuous"),
    }
}

fn print_robust(
    out: &mut Out,
    a: &PidArgs,
    r: &RobustResult,
    an: &LoopAnalysis,
    plant: &Tf,
    from: &str,
    w: &Weights,
) {
    let c = &r.certificate;
    let sampled = c.models[0].sampled.is_some();
    let b = w.bounds();
    outln!(
        out,
        "PID design, eqs. (23)-(25) on {} models{}",
        c.models.len(),
        if sampled {
            ", continuous and on the sampled loop"
        } else {
            ", continuous"
        }
    );
    outln!(out, "  nominal plant ({from}): P(s) = {}", tf_string(plant));
    outln!(
        out,
        "  weights: fc = {} Hz (wc = {:.6} rad/s), M1 = {}, N1 = {}, M2 = {}, N2 = {}",
        w.cutoff_hz(),
        w.cutoff_rad_s(),
        b.m1,
        b.n1,
        b.m2,
        b.n2
    );
    let g = r.bounds;
    outln!(
        out,
        "  search box: kp [{}, {}], ki [{}, {}], kd [{}, {}]",
        sig(g.kp[0], 6),
        sig(g.kp[1], 6),
        sig(g.ki[0], 6),
        sig(g.ki[1], 6),
        sig(g.kd[0], 6),
        sig(g.kd[1], 6)
    );
    outln!(out);
    outln!(out, "The nominal model, continuous:");
    print_analysis(out, an, &r.gains);
    if let Some(s) = &c.models[0].sampled {
        outln!(out);
        print_sampled_check(out, s);
    }
    if a.robust {
        outln!(out);
        outln!(out, "Every model:");
        print_models(out, c);
    }
    outln!(out);
    match c.worst_max_pole_abs {
        Some(z) => outln!(
            out,
            "  objective: worst sampled |z|max = {:.12} (ln|z|/T = {:.9} 1/s); worst continuous max Re = {:.9} 1/s",
            z,
            c.decay(),
            c.worst_max_pole_re
        ),
        None => outln!(
            out,
            "  objective: worst max Re(pole) = {:.12} 1/s",
            c.worst_max_pole_re
        ),
    }
    print_active(out, c);
    outln!(
        out,
        "  seed {}; swarm: {} iterations ({}); {:?}; {} evaluations in {:.3} s",
        r.seed,
        r.iterations,
        r.swarm_stop,
        r.stop,
        r.evaluations,
        r.elapsed.as_secs_f64()
    );
    if r.feasible {
        outln!(
            out,
            "  feasible: yes (every constrained norm certified <= {}; every loop certified stable)",
            c.limit
        );
    } else {
        outln!(out, "  feasible: NO");
    }
}

fn print_pid(
    out: &mut Out,
    r: &TuningResult,
    an: &LoopAnalysis,
    plant: &Tf,
    from: &str,
    w: &Weights,
) {
    let b = w.bounds();
    outln!(out, "Robust PID design, eqs. (23)-(25)");
    outln!(out, "  plant ({from}): P(s) = {}", tf_string(plant));
    outln!(
        out,
        "  weights: fc = {} Hz (wc = {:.6} rad/s), M1 = {}, N1 = {}, M2 = {}, N2 = {}",
        w.cutoff_hz(),
        w.cutoff_rad_s(),
        b.m1,
        b.n1,
        b.m2,
        b.n2
    );
    outln!(out, "    W_S(s) = {}", tf_string(w.ws()));
    outln!(out, "    W_T(s) = {}", tf_string(w.wt()));
    let g = r.bounds;
    outln!(
        out,
        "  search box: kp [{}, {}], ki [{}, {}], kd [{}, {}]",
        sig(g.kp[0], 6),
        sig(g.kp[1], 6),
        sig(g.ki[0], 6),
        sig(g.ki[1], 6),
        sig(g.kd[0], 6),
        sig(g.kd[1], 6)
    );
    outln!(out);
    print_analysis(out, an, &r.gains);
    outln!(out);
    let refine = r.refinement.as_ref().map_or("skipped".to_owned(), |f| {
        format!("{} after {} iterations", f.stop, f.iterations)
    });
    outln!(
        out,
        "  seed {}; swarm: {} iterations ({}), best max Re = {:.12}; refinement: {refine}; {} evaluations in {:.3} s",
        r.seed,
        r.swarm.iterations,
        r.swarm.stop_reason,
        r.swarm.best_max_pole_re,
        r.evaluations,
        r.elapsed.as_secs_f64()
    );
    if r.feasible {
        outln!(
            out,
            "  feasible: yes (both norms certified <= {} by the H-infinity level set; loop stable)",
            r.check.limit
        );
    } else {
        outln!(out, "  feasible: NO (least-violating gains shown)");
    }
}
