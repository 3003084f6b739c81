//! `ehvs simulate`: one closed-loop run of a controller structure on the
//! virtual rig (Section 5), written as `run.csv` and summarised by the
//! tracking and chatter metrics of [`ehvs::sim::metrics`].
//!
//! Defaults reproduce Section 5.1: the parallel structure, the triangle
//! 0.01 Hz 0–9.6 L/min for 100 s at T = 0.1 s, the paper's PID gains, the
//! built-in rig and its own inverse model ([`ehvs::rig::default_inverse`]),
//! seed 1. `--scenario` selects a Section 5 preset (reference, duration,
//! sample time and injected signals); explicit flags override it
//! ([`ehvs::sim::setup`]).
//!
//! With a step input disturbance (`--scenario step-disturbance` or
//! `--disturbance step:…`), `--json` adds `disturbance_recovery_s`: the time
//! from the step until |y_d − y_true| stays within 2 % of the reference
//! span (null if it never does).
//!
//! `run.csv` columns: `t` (s), `y_d` and `y` (desired and measured flow,
//! L/min), `u_ff` (feedforward part, V), `u_fb` (PID output, L/min), `v`
//! (valve command, V), `branch` (1 left/rising envelope, −1 right/falling,
//! 0 none), `saturated` (0/1).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use ehvs::core::inverse::InversePiParams;
use ehvs::core::pid::{Integrator, PidGains};
use ehvs::core::structure::StructureKind;
use ehvs::data::controller_file::ControllerFile;
use ehvs::data::toml::Artefact;
use ehvs::rig::{DisturbanceSpec, default_inverse};
use ehvs::sim::{
    ControllerSpec, Metrics, MetricsConfig, RunSetup, ScenarioKind, ScenarioOverrides,
    recovery_time_s, run_reference,
};
use serde::Serialize;

use crate::args::{
    IntegratorArg, ReferenceArgs, RigArgs, non_negative, positive, reference_error, structure,
};
use crate::output::{Layout, Out, outln};
use crate::view::metrics::print_metrics;

/// Band of `disturbance_recovery_s`: 2 % of the reference span.
const RECOVERY_BAND: f64 = 0.02;

/// Arguments of `ehvs simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Controller structure: ff (feedforward only), fb (PID only), cascade
    /// (Figure 14a) or parallel (Figure 14b) [default: the controller file's, else parallel].
    #[arg(long, value_name = "KIND")]
    structure: Option<String>,
    #[command(flatten)]
    rig: RigArgs,
    /// Inverse model (inverse.toml); default: the built-in rig's own.
    #[arg(long, value_name = "FILE")]
    inverse: Option<PathBuf>,
    /// PID gains and settings (controller.toml or pid.toml; its ts_s, integrator, structure and k_v are the defaults of the flags); default: the paper's gains (0.01153700, 3.67703857, 0.00000918).
    #[arg(long, value_name = "FILE")]
    pid: Option<PathBuf>,
    /// Discretisation of the PID's integral: tustin (trapezoid, as LabVIEW's PID VIs), backward-euler, forward-euler (Simulink's default).
    /// [default: the controller file's, else tustin]
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// PID output scaling k_v of the fb and parallel structures, V per L/min;
    /// default: the inverse model's mean slope over 40–60 % of the reference range.
    #[arg(long, value_name = "V_PER_LPM", allow_negative_numbers = true, value_parser = positive)]
    kv: Option<f64>,
    /// Section 5 preset: tracking, step-disturbance (d = 1 V at 10 s) or
    /// white-noise (n: σ = 0.2 L/min from 10 s); replaces the rig file's
    /// injected signals, and other flags override it.
    #[arg(long, value_name = "NAME")]
    scenario: Option<ScenarioKind>,
    #[command(flatten)]
    reference: ReferenceArgs,
    /// Standard deviation of the sensor's white noise, L/min [default: the rig's, 0.05].
    #[arg(long, value_name = "LPM", allow_negative_numbers = true, value_parser = non_negative)]
    noise_std: Option<f64>,
    // Input disturbance (help text with brackets, see --reference).
    #[arg(
        long,
        value_name = "SPEC",
        allow_hyphen_values = true,
        help = "Input disturbance d(t), V, added to the valve command: none | step:START_S:AMPLITUDE | sine:START_S:AMPLITUDE:FREQ_HZ[:PHASE_RAD] | white:START_S:STD | band:START_S:STD:CUTOFF_HZ [default: the rig's or the scenario's]"
    )]
    disturbance: Option<DisturbanceSpec>,
    /// Output noise n(t), L/min, added to the measured flow (same grammar as --disturbance).
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    output_noise: Option<DisturbanceSpec>,
    /// Write the time series to this CSV file (atomically).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print the metrics as one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// The JSON of `ehvs simulate`: the metrics and the run's settings.
#[derive(Debug, Serialize)]
struct SimulateJson<'a> {
    #[serde(flatten)]
    metrics: &'a Metrics,
    structure: &'a str,
    reference: String,
    ts_s: f64,
    seed: u64,
    kv_v_per_lpm: Option<f64>,
    integrator: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    disturbance_recovery_s: Option<Option<f64>>,
}

/// Where the controller came from, for an error of the run.
fn controller_source(args: &SimulateArgs) -> String {
    let file = |flag: &str, p: &Option<std::path::PathBuf>, default: &str| match p {
        Some(p) => format!("{flag} {}", p.display()),
        None => format!("{default} (no {flag})"),
    };
    format!(
        "{}, {}",
        file("--inverse", &args.inverse, "the built-in inverse"),
        file("--pid", &args.pid, "the paper's gains")
    )
}

/// Runs `ehvs simulate`.
///
/// # Errors
/// Any bad file, flag value or run, as one line.
pub fn run(args: &SimulateArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--rig", &args.rig.rig)
        .input("--inverse", &args.inverse)
        .input("--pid", &args.pid)
        .input("--reference", &args.reference.reference)
        .output("--out", &args.out)
        .clean_on_signals(true)
        .check()?;
    let controller = match &args.pid {
        Some(path) => Some(ControllerFile::read(path)?),
        None => None,
    };
    let file_structure = controller.as_ref().and_then(|c| c.structure);
    let structure = match &args.structure {
        Some(s) => structure(s)?,
        None => file_structure.map_or(StructureKind::Parallel, |s| s.kind),
    };
    let seed = args.rig.seed();
    let overrides = ScenarioOverrides {
        reference: args.reference.reference.clone(),
        ts_s: args
            .reference
            .ts
            .or_else(|| controller.as_ref().and_then(|c| c.ts_s)),
        duration_s: args.reference.duration,
        noise_std_lpm: args.noise_std,
        input_disturbance: args.disturbance,
        output_noise: args.output_noise,
    };
    let setup = RunSetup::resolve(args.rig.config()?, args.scenario, &overrides)
        .map_err(reference_error)?;
    let RunSetup {
        rig,
        reference,
        y_d_lpm: y_d,
    } = setup;

    let inverse = match &args.inverse {
        Some(path) => InversePiParams::read(path)?,
        None => default_inverse(),
    };
    let gains = controller.as_ref().map_or(PidGains::PAPER, |c| c.gains);
    let integrator = match args.integrator {
        Some(i) => i.into(),
        None => controller
            .as_ref()
            .map_or(Integrator::Tustin, |c| c.integrator),
    };
    let mut spec = ControllerSpec {
        structure,
        inverse,
        gains,
        integrator,
        kv_v_per_lpm: args
            .kv
            .or_else(|| file_structure.and_then(|s| s.kv_v_per_lpm)),
        ..ControllerSpec::section5(structure)
    };
    if let (Some(file), Some(path)) = (&controller, &args.pid) {
        // τ_f and anti-windup from the file; the flags above keep priority.
        let from_file = spec
            .with_file(file)
            .with_context(|| format!("{}", path.display()))?;
        spec.tau_f_s = from_file.tau_f_s;
        spec.anti_windup = from_file.anti_windup;
    }
    let result = run_reference(&y_d, &rig, &spec, seed, &MetricsConfig::default())
        .with_context(|| controller_source(args))?;
    if let Some(path) = &args.out {
        result.run.write_csv(path)?;
    }

    let m = &result.metrics;
    let kv = result.kv_v_per_lpm;
    // After a step disturbance: the time until the true flow error is back
    // within 2 % of the reference span for good.
    let recovery_s = match rig.input_disturbance {
        DisturbanceSpec::Step { start_s, .. } => {
            let (lo, hi) = ehvs::signal::min_max(&y_d);
            let r = &result.run;
            Some(recovery_time_s(
                r.ts_s,
                &r.y_d_lpm,
                &r.y_true_lpm,
                start_s,
                RECOVERY_BAND * (hi - lo),
            ))
        }
        _ => None,
    };
    if args.json {
        let doc = SimulateJson {
            metrics: m,
            structure: structure.as_str(),
            reference: reference.to_string(),
            ts_s: rig.ts_s,
            seed,
            kv_v_per_lpm: kv,
            integrator: spec.integrator.name(),
            disturbance_recovery_s: recovery_s,
        };
        return out.json(&doc, Layout::Line);
    }
    outln!(
        out,
        "ehvs simulate: {} structure, reference {}, {} samples at {} s, {} integrator, seed {seed}",
        structure,
        reference,
        m.samples,
        rig.ts_s,
        spec.integrator.name()
    );
    if let Some(kv) = kv {
        outln!(out, "k_v               = {kv:.6} V per L/min");
    }
    print_metrics(out, m);
    if let (Some(rms), Some(max)) = (m.true_tracking_rms_lpm, m.true_tracking_max_lpm) {
        outln!(
            out,
            "true flow: tracking_rms = {rms:.6} L/min, tracking_max = {max:.6} L/min"
        );
    }
    match recovery_s {
        Some(Some(t)) => {
            outln!(
                out,
                "step disturbance: error back within 2 % of span after {t:.1} s"
            );
        }
        Some(None) => {
            outln!(
                out,
                "step disturbance: error not back within 2 % of span by the end"
            );
        }
        None => {}
    }
    if let Some(path) = &args.out {
        outln!(out, "wrote {}", path.display());
    }
    Ok(())
}
