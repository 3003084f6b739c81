//! "Model mismatch": the identification chain on the realistic rig
//! ([`RigConfig::realistic`]: spool dynamics, transport delay, sensor lag,
//! gain drift, supply ripple), where the paper's second-order model is no
//! longer the rig's structure. Three PRBS records through the section-2
//! inverse; the paper's eq. (12) fits and nominal model, and the structure
//! chosen by cross-validation across the records (N ≤ 3 poles, K ≤ 4
//! samples of delay) fitted jointly; both validated on a fresh sine record
//! with [`ehvs::ident::validate::validate_dynamics`] (NRMSE fit, residual
//! whiteness, input–residual correlation). What the second-order model
//! misses shows in the residual tests, and in the fit on held-out data.
//!
//! Then what it costs in closed loop: the cutoff rule on a sine
//! experiment of the realistic rig (as Section 4 does on the default one),
//! the Section 4 design ([`section4::design`]) on each of the two models,
//! and each controller run in the parallel structure on the Section 5.1
//! triangle on the realistic rig. The continuous design sees the model's
//! rational part, with a delay of K samples as the first-order Padé
//! approximant (1 − sKT/2)/(1 + sKT/2); the gains are then checked on the
//! sampled loop that runs (T of the run, z^−K exact, [`sampled_check`]),
//! on their own model and on the cross-validated one, which stands in for
//! the rig. Section 4's controller (designed on the default rig's nominal
//! model) is checked and run the same way: what the mismatch costs a
//! controller designed on the idealised rig.

use ehvs::core::inverse::InversePiParams;
use ehvs::core::structure::StructureKind;
use ehvs::design::DesignError;
use ehvs::design::check::DEFAULT_MARGIN;
use ehvs::design::cutoff::CutoffChoice;
use ehvs::design::sampled::{SampledCheck, SampledSpec, sampled_check};
use ehvs::ident::model_structure::{
    DEFAULT_MARGIN_PERCENT, IoRecord, LinearModel, ModelStructure, StructureSelection,
    cross_validate,
};
use ehvs::ident::validate::{DynamicsMetrics, validate_dynamics};
use ehvs::ident::{DynamicsFit, DynamicsRecord, InitialState, StructureFit, identify_plant};
use ehvs::lti::Tf;
use ehvs::rig::RigConfig;
use ehvs::rig::mismatch::MismatchConfig;
use ehvs::signal::{Prbs, Signal, Sine};
use ehvs::sim::metrics::Metrics;
use ehvs::sim::{
    ControllerSpec, Excitation, MetricsConfig, Scenario, ScenarioKind, ScenarioRun, run_experiment,
    run_scenario,
};
use rayon::prelude::*;

use super::StageSeeds;
use super::error::{DemoError, InStage};
use super::section2::feedforward_run;
use super::section4::{self, Design};

const STAGE: &str = "model mismatch";

/// PRBS records on the realistic rig.
pub const RECORDS: usize = 3;
/// Largest number of poles the cross-validation tries.
pub const MAX_POLES: usize = 3;
/// Largest delay (samples) the cross-validation tries.
pub const MAX_DELAY_SAMPLES: usize = 4;

/// One model's validation on the fresh record.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCheck {
    /// Its structure.
    pub structure: ModelStructure,
    /// The model.
    pub model: LinearModel,
    /// The validation metrics on the sine record.
    pub metrics: DynamicsMetrics,
    /// The controller designed on it, checked and run.
    pub controller: ControllerCheck,
}

/// A controller designed on one identified model (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerCheck {
    /// The plant the continuous design saw: the model's rational part,
    /// times (1 − sτ/2)/(1 + sτ/2) with τ = K·T when it has a delay.
    pub design_plant: Tf,
    /// τ of that Padé approximant, s (`None`: no delay).
    pub pade_delay_s: Option<f64>,
    /// The Section 4 design on `design_plant`.
    pub design: Design,
    /// The gains on the sampled loop of their own model (z^−K exact).
    pub sampled_own: SampledCheck,
    /// The gains on the sampled loop of the cross-validated model.
    pub sampled_auto: SampledCheck,
    /// Parallel structure, Section 5.1 triangle, on the realistic rig.
    pub tracking: ScenarioRun,
}

/// Everything the section computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// The mismatches switched on.
    pub config: MismatchConfig,
    /// Rig seeds of the PRBS records.
    pub rig_seeds: Vec<u64>,
    /// Rig seed of the validation record.
    pub validation_seed: u64,
    /// The paper's order (N = 2, M = 1, K = 0), nominal of the per-record fits.
    pub paper: ModelCheck,
    /// The cross-validated structure, fitted to all records jointly.
    pub auto: ModelCheck,
    /// The cross-validation table.
    pub selection: StructureSelection,
    /// Rig seed of the sine experiment the cutoff is chosen from.
    pub spectrum_seed: u64,
    /// The cutoff rule on it (the Section 4 rule).
    pub cutoff: CutoffChoice,
    /// Rig seed of the closed-loop runs (the same for every controller).
    pub closed_loop_seed: u64,
    /// Section 4's controller (designed on the default rig's nominal
    /// model), checked and run the same way; its own model is that nominal.
    pub default_controller: ControllerCheck,
}

/// Runs the section (module docs); `default_design` is Section 4's
/// design on the default rig's nominal model, also run on the realistic
/// rig.
///
/// # Errors
/// [`DemoError`] from the rig runs, the fits or the validation.
pub fn run(
    inverse: &InversePiParams,
    seeds: &StageSeeds,
    default_design: &Design,
) -> Result<Mismatch, DemoError> {
    let rig = RigConfig::realistic();
    let prbs = Prbs::section3_identification();
    let r = prbs.samples();
    let ts_s = prbs.sampling().ts_s();
    let rig_seeds: Vec<u64> = (0..RECORDS as u64)
        .map(|i| seeds.validation_rig.wrapping_add(0x4D15_0000 + i))
        .collect();
    let ys = rig_seeds
        .par_iter()
        .map(|&seed| {
            let e = Excitation::Flow { r_lpm: &r, inverse };
            run_experiment(e, &rig, seed).map(|run| run.y_lpm)
        })
        .collect::<Result<Vec<_>, _>>()
        .in_stage(STAGE)?;
    let records: Vec<DynamicsRecord<'_>> = ys
        .iter()
        .map(|y| DynamicsRecord { r: &r, y, ts_s })
        .collect();
    let paper_id = identify_plant(
        &records,
        &DynamicsFit::new().with_seed(seeds.dynamics_fit),
        None,
    )
    .in_stage(STAGE)?;
    let paper_model = LinearModel::from_tf(&paper_id.nominal().plant, 0.0, ts_s).in_stage(STAGE)?;

    // The paper-order design does not wait for the cross-validation.
    let spectrum_seed = seeds.validation_rig.wrapping_add(0x4D15_2000);
    let (paper_side, auto_side) = rayon::join(
        || -> Result<(CutoffChoice, Designed), DemoError> {
            let cutoff = section4::run_spectrum(&rig, inverse, spectrum_seed)?.cutoff;
            let designed = design_on(&paper_model, ts_s, &cutoff, seeds)?;
            Ok((cutoff, designed))
        },
        || -> Result<(StructureSelection, LinearModel), DemoError> {
            let io: Vec<IoRecord<'_>> = ys.iter().map(|y| IoRecord { r: &r, y, ts_s }).collect();
            let candidates =
                ModelStructure::all_up_to(MAX_POLES, MAX_DELAY_SAMPLES).in_stage(STAGE)?;
            let search = StructureFit::new()
                .with_seed(seeds.dynamics_fit)
                .with_runs(1)
                .in_stage(STAGE)?;
            let selection = cross_validate(&io, &candidates, DEFAULT_MARGIN_PERCENT, |s, rec| {
                search.run(s, std::slice::from_ref(rec)).map(|f| f.model)
            })
            .in_stage(STAGE)?;
            let joint = StructureFit::new()
                .with_seed(seeds.dynamics_fit)
                .run(&selection.chosen_structure(), &io)
                .in_stage(STAGE)?;
            Ok((selection, joint.model))
        },
    );
    let (cutoff, paper_designed) = paper_side?;
    let (selection, auto_model) = auto_side?;
    let chosen = selection.chosen_structure();

    let validation_seed = seeds.validation_rig.wrapping_add(0x4D15_1000);
    let sine = Sine::section3_validation();
    let rv = sine.samples();
    let yv = feedforward_run(&rv, &rig, inverse, validation_seed)
        .in_stage(STAGE)?
        .run
        .y_lpm;
    let validate = |model: &LinearModel| -> Result<DynamicsMetrics, DemoError> {
        let v = validate_dynamics(model, &rv, &yv, sine.sampling().ts_s(), InitialState::Auto)
            .in_stage(STAGE)?;
        Ok(v.metrics)
    };
    let (paper_metrics, auto_metrics) = (validate(&paper_model)?, validate(&auto_model)?);

    let auto_designed = design_on(&auto_model, ts_s, &cutoff, seeds)?;
    let default_model = LinearModel::from_tf(&default_design.plant, 0.0, ts_s).in_stage(STAGE)?;
    let default_designed = Designed {
        design_plant: default_design.plant.clone(),
        pade_delay_s: None,
        design: default_design.clone(),
    };
    let closed_loop_seed = seeds.validation_rig.wrapping_add(0x4D15_3000);
    let setup = Setup {
        rig: &rig,
        inverse,
        seed: closed_loop_seed,
        id_ts_s: ts_s,
        auto: &auto_model,
    };
    let jobs = [
        (paper_designed, &paper_model),
        (auto_designed, &auto_model),
        (default_designed, &default_model),
    ];
    let checks = jobs
        .into_par_iter()
        .map(|(d, own)| check_and_run(&setup, d, own))
        .collect::<Result<Vec<_>, _>>()?;
    let Ok([paper_ctl, auto_ctl, default_ctl]) = <[ControllerCheck; 3]>::try_from(checks) else {
        unreachable!("three jobs give three checks")
    };
    Ok(Mismatch {
        config: rig.mismatch,
        rig_seeds,
        validation_seed,
        paper: ModelCheck {
            structure: ModelStructure::paper(),
            model: paper_model,
            metrics: paper_metrics,
            controller: paper_ctl,
        },
        auto: ModelCheck {
            structure: chosen,
            model: auto_model,
            metrics: auto_metrics,
            controller: auto_ctl,
        },
        default_controller: default_ctl,
        selection,
        spectrum_seed,
        cutoff,
        closed_loop_seed,
    })
}

/// What the closed-loop checks share.
struct Setup<'a> {
    rig: &'a RigConfig,
    inverse: &'a InversePiParams,
    seed: u64,
    /// Sample time of the identification records (the models' K), s.
    id_ts_s: f64,
    /// The cross-validated model.
    auto: &'a LinearModel,
}

/// A design and the plant it was made on.
struct Designed {
    design_plant: Tf,
    pade_delay_s: Option<f64>,
    design: Design,
}

const CLOSED_LOOP_STAGE: &str = "model mismatch (closed loop)";

/// The Section 4 design on `model` (its delay as a first-order Padé
/// approximant, module docs).
fn design_on(
    model: &LinearModel,
    id_ts_s: f64,
    cutoff: &CutoffChoice,
    seeds: &StageSeeds,
) -> Result<Designed, DemoError> {
    const STAGE: &str = CLOSED_LOOP_STAGE;
    let rational = model.tf().in_stage(STAGE)?;
    let delay_s = model.delay_s(id_ts_s);
    let (design_plant, pade_delay_s) = if model.delay_samples == 0 {
        (rational, None)
    } else {
        let pade = Tf::new([-delay_s / 2.0, 1.0], [delay_s / 2.0, 1.0])
            .map_err(DesignError::from)
            .in_stage(STAGE)?;
        let p = rational
            .series(&pade)
            .map_err(DesignError::from)
            .in_stage(STAGE)?;
        (p, Some(delay_s))
    };
    let design = section4::design(&design_plant, cutoff, seeds)?;
    Ok(Designed {
        design_plant,
        pade_delay_s,
        design,
    })
}

/// The sampled loop of the run for `model`: the scenario's T, the model's
/// delay in whole samples of it.
fn sampled_spec(model: &LinearModel, id_ts_s: f64, ts_s: f64) -> SampledSpec {
    SampledSpec {
        delay_samples: (model.delay_s(id_ts_s) / ts_s).round() as u32,
        ..SampledSpec::new(ts_s)
    }
}

/// Checks `d`'s gains on the sampled loops of `own` and of the
/// cross-validated model, and runs them on the realistic rig.
fn check_and_run(
    setup: &Setup<'_>,
    d: Designed,
    own: &LinearModel,
) -> Result<ControllerCheck, DemoError> {
    const STAGE: &str = CLOSED_LOOP_STAGE;
    let scenario = Scenario::preset(ScenarioKind::Tracking);
    let gains = d.design.tuning.gains;
    let check = |m: &LinearModel| -> Result<SampledCheck, DemoError> {
        let plant = m.tf().in_stage(STAGE)?;
        let spec = sampled_spec(m, setup.id_ts_s, scenario.ts_s);
        sampled_check(&plant, &gains, &d.design.weights, spec, DEFAULT_MARGIN).in_stage(STAGE)
    };
    let sampled_own = check(own)?;
    let sampled_auto = check(setup.auto)?;
    let spec = ControllerSpec {
        inverse: *setup.inverse,
        gains,
        ..ControllerSpec::section5(StructureKind::Parallel)
    };
    let tracking = run_scenario(
        &scenario,
        setup.rig,
        &spec,
        setup.seed,
        &MetricsConfig::default(),
    )
    .in_stage(STAGE)?;
    Ok(ControllerCheck {
        design_plant: d.design_plant,
        pade_delay_s: d.pade_delay_s,
        design: d.design,
        sampled_own,
        sampled_auto,
        tracking,
    })
}

/// The numbers of `results.json` (`model_mismatch`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct MismatchOut {
    /// Rig seeds of the PRBS records.
    pub rig_seeds: Vec<u64>,
    /// Rig seed of the validation record.
    pub validation_seed: u64,
    /// The paper's order: structure, model, metrics, controller.
    pub paper: ModelOut,
    /// The cross-validated structure.
    pub auto: ModelOut,
    /// Rig seed of the sine experiment of the cutoff.
    pub spectrum_seed: u64,
    /// The cutoff rule's f_c on it, Hz.
    pub rule_cutoff_hz: f64,
    /// Rig seed of the closed-loop runs.
    pub closed_loop_seed: u64,
    /// Section 4's controller on the realistic rig.
    pub default_controller: ControllerOut,
}

/// One model in `results.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModelOut {
    /// The structure.
    pub structure: ModelStructure,
    /// Numerator, highest power first.
    pub num: Vec<f64>,
    /// Denominator, highest power first.
    pub den: Vec<f64>,
    /// The validation metrics.
    pub metrics: DynamicsMetrics,
    /// The controller designed on the model.
    pub controller: ControllerOut,
}

/// One controller in `results.json`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ControllerOut {
    /// τ of the Padé approximant of the delay in the design plant, s.
    pub pade_delay_s: Option<f64>,
    /// The cutoff used, Hz.
    pub cutoff_hz: f64,
    /// K_P.
    pub kp: f64,
    /// K_I.
    pub ki: f64,
    /// K_D.
    pub kd: f64,
    /// (24)–(25) certified on the continuous design plant.
    pub feasible: bool,
    /// Certified ‖W_S S‖∞ upper bound on the design plant (`None`: unstable).
    pub ws_s_upper: Option<f64>,
    /// Certified ‖W_T T‖∞ upper bound on the design plant.
    pub wt_t_upper: Option<f64>,
    /// Largest Re λ on the design plant, rad/s.
    pub max_pole_re: f64,
    /// The gains on the sampled loop of their own model.
    pub sampled_own: SampledOut,
    /// The gains on the sampled loop of the cross-validated model.
    pub sampled_auto: SampledOut,
    /// Parallel tracking on the realistic rig.
    pub tracking: Metrics,
}

/// A sampled check in `results.json`.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct SampledOut {
    /// T, s.
    pub ts_s: f64,
    /// K, samples.
    pub delay_samples: u32,
    /// Certified stable.
    pub stable: bool,
    /// |z|max.
    pub max_pole_abs: f64,
    /// Certified ‖W_S S_d‖ upper bound (`None`: unstable).
    pub ws_s_upper: Option<f64>,
    /// Certified ‖W_T T_d‖ upper bound (`None`: unstable).
    pub wt_t_upper: Option<f64>,
    /// Stable and both bounds within the limit.
    pub feasible: bool,
}

impl From<&SampledCheck> for SampledOut {
    fn from(c: &SampledCheck) -> Self {
        Self {
            ts_s: c.spec.ts_s,
            delay_samples: c.spec.delay_samples,
            stable: c.stability.is_stable(),
            max_pole_abs: c.stability.max_pole_abs,
            ws_s_upper: c.ws_s.map(|n| n.upper_bound),
            wt_t_upper: c.wt_t.map(|n| n.upper_bound),
            feasible: c.feasible,
        }
    }
}

impl From<&ControllerCheck> for ControllerOut {
    fn from(c: &ControllerCheck) -> Self {
        let t = &c.design.tuning;
        Self {
            pade_delay_s: c.pade_delay_s,
            cutoff_hz: c.design.cutoff_hz(),
            kp: t.gains.kp,
            ki: t.gains.ki,
            kd: t.gains.kd,
            feasible: t.feasible,
            ws_s_upper: t.check.ws_s.map(|n| n.upper_bound),
            wt_t_upper: t.check.wt_t.map(|n| n.upper_bound),
            max_pole_re: t.check.max_pole_re,
            sampled_own: (&c.sampled_own).into(),
            sampled_auto: (&c.sampled_auto).into(),
            tracking: c.tracking.metrics,
        }
    }
}

impl From<&Mismatch> for MismatchOut {
    fn from(m: &Mismatch) -> Self {
        let out = |c: &ModelCheck| ModelOut {
            structure: c.structure,
            num: c.model.num.clone(),
            den: c.model.den.clone(),
            metrics: c.metrics,
            controller: (&c.controller).into(),
        };
        Self {
            rig_seeds: m.rig_seeds.clone(),
            validation_seed: m.validation_seed,
            paper: out(&m.paper),
            auto: out(&m.auto),
            spectrum_seed: m.spectrum_seed,
            rule_cutoff_hz: m.cutoff.cutoff_hz,
            closed_loop_seed: m.closed_loop_seed,
            default_controller: (&m.default_controller).into(),
        }
    }
}

/// The report section; `reference` is Section 5's parallel tracking run
/// on the default rig.
#[must_use]
pub fn section(m: &Mismatch, reference: &Metrics) -> ehvs_report::Section {
    use ehvs_report::{Cell, Section, Table};
    let c = &m.config;
    let spool = c.spool.map_or_else(
        || "none".to_owned(),
        |s| format!("{} Hz, ζ = {}", s.natural_freq_hz, s.damping),
    );
    let drift = c.gain_drift.map_or_else(
        || "none".to_owned(),
        |d| {
            format!(
                "{:+} % over τ = {} s",
                100.0 * d.amplitude,
                d.time_constant_s
            )
        },
    );
    let ripple = c.supply_ripple.map_or_else(
        || "none".to_owned(),
        |r| format!("{} % at {} Hz", 100.0 * r.amplitude, r.freq_hz),
    );
    let mut t = Table::new([
        "Model",
        "Poles N",
        "Zeros M",
        "Delay K (samples)",
        "Fit %",
        "VAF %",
        "max |e| (L/min)",
        "Residual lags outside 99 %",
        "Input–residual lags outside 99 %",
    ])
    .caption("Validation on a fresh sine record of the realistic rig (lags 1–25 and 0–25)");
    for (name, k) in [
        ("paper's order, nominal of the per-record fits", &m.paper),
        ("cross-validated structure, joint fit", &m.auto),
    ] {
        t = t.row(vec![
            Cell::text(name),
            Cell::text(k.structure.poles.to_string()),
            Cell::text(k.structure.zeros.to_string()),
            Cell::text(k.structure.delay_samples.to_string()),
            Cell::num(k.metrics.fit_percent, 4),
            Cell::num(k.metrics.vaf_percent, 4),
            Cell::num(k.metrics.max_abs_err, 3),
            Cell::text(k.metrics.residual_autocorr_outside.to_string()),
            Cell::text(k.metrics.cross_corr_outside.to_string()),
        ]);
    }
    let mut cv = Table::new(["Poles N", "Zeros M", "Delay K", "Mean validation fit %", "Worst %"])
        .caption("Cross-validation across the PRBS records (fit on one, validate on the others); the chosen structure has the fewest parameters within 0.5 points of the best");
    for (i, row) in m.selection.table.iter().enumerate() {
        let pct = |v: Option<f64>| v.map_or_else(|| Cell::text("–"), |x| Cell::num(x, 4));
        cv = cv.row(vec![
            Cell::text(format!(
                "{}{}",
                row.structure.poles,
                if i == m.selection.chosen {
                    " (chosen)"
                } else {
                    ""
                }
            )),
            Cell::text(row.structure.zeros.to_string()),
            Cell::text(row.structure.delay_samples.to_string()),
            pct(row.mean_fit_percent),
            pct(row.min_fit_percent),
        ]);
    }
    let norms = |c: &SampledCheck| -> Cell {
        match (c.ws_s, c.wt_t) {
            (Some(s), Some(t)) => Cell::text(format!(
                "{} / {}{}",
                ehvs_report::format_sig(s.upper_bound, 4),
                ehvs_report::format_sig(t.upper_bound, 4),
                if c.feasible { "" } else { " (violated)" }
            )),
            _ => Cell::text(format!(
                "unstable, |z|max = {}",
                ehvs_report::format_sig(c.stability.max_pole_abs, 4)
            )),
        }
    };
    let mut cl = Table::new([
        "Designed on",
        "f_c (Hz)",
        "K_P",
        "K_I",
        "K_D",
        "Design plant: ‖W_S S‖∞ / ‖W_T T‖∞",
        "Sampled, own model: ‖W_S S_d‖ / ‖W_T T_d‖",
        "Sampled, cross-validated model",
        "Tracking RMS (L/min)",
        "max |e| (L/min)",
    ])
    .caption(format!(
        "The Section 4 design on each model, run in the parallel structure on the Section 5.1 triangle on the realistic rig (seed {}); norms are certified upper bounds, sampled at T = {} s with the model's delay as z^−K (limit {})",
        m.closed_loop_seed,
        m.paper.controller.sampled_own.spec.ts_s,
        m.paper.controller.sampled_own.limit
    ));
    for (name, c) in [
        ("paper's order", &m.paper.controller),
        ("cross-validated structure", &m.auto.controller),
        (
            "Section 4's controller (default rig's nominal)",
            &m.default_controller,
        ),
    ] {
        let t = &c.design.tuning;
        let cont = match (t.check.ws_s, t.check.wt_t) {
            (Some(s), Some(w)) => format!(
                "{} / {}{}",
                ehvs_report::format_sig(s.upper_bound, 4),
                ehvs_report::format_sig(w.upper_bound, 4),
                if t.feasible { "" } else { " (violated)" }
            ),
            _ => "unstable".to_owned(),
        };
        let label = match c.pade_delay_s {
            Some(d) => format!("{name} (delay {d} s as Padé)"),
            None => name.to_owned(),
        };
        cl = cl.row(vec![
            Cell::text(label),
            Cell::num(c.design.cutoff_hz(), 4),
            Cell::num(t.gains.kp, 4),
            Cell::num(t.gains.ki, 4),
            Cell::num(t.gains.kd, 4),
            Cell::text(cont),
            norms(&c.sampled_own),
            norms(&c.sampled_auto),
            Cell::num(c.tracking.metrics.tracking_rms_lpm, 4),
            Cell::num(c.tracking.metrics.tracking_max_lpm, 4),
        ]);
    }
    let (p, a, d) = (
        &m.paper.controller,
        &m.auto.controller,
        &m.default_controller,
    );
    let sig = |x: f64| ehvs_report::format_sig(x, 4);
    let feasibility = |on: &str, d: &Design| -> String {
        if d.tuning.feasible {
            format!("{on} (24)–(25) hold at f_c = {} Hz", sig(d.cutoff_hz()))
        } else {
            let tried: Vec<String> = d.attempts.iter().map(|a| sig(a.cutoff_hz)).collect();
            format!(
                "{on} no cutoff tried ({} Hz) meets (24)–(25), and the design keeps the least-violating gains at {} Hz",
                tried.join(", "),
                sig(d.cutoff_hz())
            )
        }
    };
    let (rel_degree, hf_gain) = high_frequency(&m.auto.model);
    let cost = format!(
        "Closed loop: the cutoff rule on a sine experiment of the realistic rig (seed {}) gives f_c = {} Hz, and the Section 4 design is run on each model (the delay of the cross-validated model as a Padé approximant), then in the parallel structure on the realistic rig. {}; {}. The search box of the gains is |k_p| ≤ {} on the paper-order model and ≤ {} on the cross-validated one: (25)'s high-frequency weight M₂/N₂² caps the loop gain wherever the model has not rolled off, and the cross-validated model keeps a high-frequency gain of {} (relative degree {}). On the triangle of Section 5.1, the controller designed on the paper's second-order model tracks with RMS error {} L/min (largest {}), the one designed on the cross-validated model {} L/min (largest {}), and Section 4's controller {} L/min (largest {}; {} L/min, largest {}, on the default rig in Section 5). Checked on the sampled loop of the cross-validated model, which has the rig's extra lag, the paper-order design is {}; the cross-validated design {}; Section 4's controller {}.",
        m.spectrum_seed,
        sig(m.cutoff.cutoff_hz),
        feasibility("On the paper-order model", &p.design),
        feasibility("on the cross-validated model", &a.design),
        sig(p.design.tuning.bounds.kp[1]),
        sig(a.design.tuning.bounds.kp[1]),
        sig(hf_gain),
        rel_degree,
        sig(p.tracking.metrics.tracking_rms_lpm),
        sig(p.tracking.metrics.tracking_max_lpm),
        sig(a.tracking.metrics.tracking_rms_lpm),
        sig(a.tracking.metrics.tracking_max_lpm),
        sig(d.tracking.metrics.tracking_rms_lpm),
        sig(d.tracking.metrics.tracking_max_lpm),
        sig(reference.tracking_rms_lpm),
        sig(reference.tracking_max_lpm),
        verdict(&p.sampled_auto),
        verdict(&a.sampled_auto),
        verdict(&d.sampled_auto),
    );
    Section::new("Model mismatch: a rig that is not the model")
        .paragraph(format!(
            "The rig above is P_n(s)/P_n(0) behind the valve: exactly the structure eq. (12) fits, so nothing it leaves out can show. The realistic rig (rig preset `realistic`) adds what a bench has: spool dynamics {spool}, a transport delay of {} s, a sensor lag of {} s, a valve-gain drift of {drift} and a supply ripple of {ripple}. {} PRBS records through the section-2 inverse (rig seeds {:?}); the paper's second-order model, and the structure chosen by cross-validation over N ≤ {MAX_POLES} poles, M < N zeros and K ≤ {MAX_DELAY_SAMPLES} samples of delay, both validated on a fresh sine record (seed {}) with `ehvs validate dynamics`'s code. A model that captures the rig leaves white residuals, uncorrelated with the input: about 1 % of the lags outside the 99 % band.",
            c.delay_s,
            c.sensor_time_constant_s,
            m.rig_seeds.len(),
            m.rig_seeds,
            m.validation_seed
        ))
        .table(t)
        .table(cv)
        .paragraph(cost)
        .table(cl)
}

/// The relative degree d of `m` and lim s^d·P(s) (the leading
/// coefficients' ratio; leading zeros of the numerator skipped).
fn high_frequency(m: &LinearModel) -> (usize, f64) {
    let lead = m.num.iter().position(|&c| c != 0.0).unwrap_or(0);
    let num_degree = m.num.len() - 1 - lead;
    (m.order() - num_degree, m.num[lead] / m.den[0])
}

/// A sampled check in words.
fn verdict(c: &SampledCheck) -> String {
    if !c.stability.is_stable() {
        format!(
            "unstable (|z|max = {})",
            ehvs_report::format_sig(c.stability.max_pole_abs, 4)
        )
    } else if c.feasible {
        format!(
            "stable with (24)–(25) met (‖W_S S_d‖ ≤ {}, ‖W_T T_d‖ ≤ {})",
            ehvs_report::format_sig(c.ws_s.map_or(f64::INFINITY, |n| n.upper_bound), 4),
            ehvs_report::format_sig(c.wt_t.map_or(f64::INFINITY, |n| n.upper_bound), 4)
        )
    } else {
        format!(
            "stable but (24)–(25) violated (‖W_S S_d‖ ≤ {}, ‖W_T T_d‖ ≤ {})",
            ehvs_report::format_sig(c.ws_s.map_or(f64::INFINITY, |n| n.upper_bound), 4),
            ehvs_report::format_sig(c.wt_t.map_or(f64::INFINITY, |n| n.upper_bound), 4)
        )
    }
}
