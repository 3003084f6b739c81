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

use ehvs::core::inverse::InversePiParams;
use ehvs::ident::model_structure::{
    DEFAULT_MARGIN_PERCENT, IoRecord, LinearModel, ModelStructure, StructureSelection,
    cross_validate,
};
use ehvs::ident::validate::{DynamicsMetrics, validate_dynamics};
use ehvs::ident::{DynamicsFit, DynamicsRecord, InitialState, StructureFit, identify_plant};
use ehvs::rig::RigConfig;
use ehvs::rig::mismatch::MismatchConfig;
use ehvs::signal::{Prbs, Signal, Sine};
use ehvs::sim::{Excitation, run_experiment};
use rayon::prelude::*;

use super::StageSeeds;
use super::error::{DemoError, InStage};
use super::section2::feedforward_run;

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
}

/// Runs the section (module docs).
///
/// # Errors
/// [`DemoError`] from the rig runs, the fits or the validation.
pub fn run(inverse: &InversePiParams, seeds: &StageSeeds) -> Result<Mismatch, DemoError> {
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

    let io: Vec<IoRecord<'_>> = ys.iter().map(|y| IoRecord { r: &r, y, ts_s }).collect();
    let candidates = ModelStructure::all_up_to(MAX_POLES, MAX_DELAY_SAMPLES).in_stage(STAGE)?;
    let search = StructureFit::new()
        .with_seed(seeds.dynamics_fit)
        .with_runs(1)
        .in_stage(STAGE)?;
    let selection = cross_validate(&io, &candidates, DEFAULT_MARGIN_PERCENT, |s, rec| {
        search.run(s, std::slice::from_ref(rec)).map(|f| f.model)
    })
    .in_stage(STAGE)?;
    let chosen = selection.chosen_structure();
    let joint = StructureFit::new()
        .with_seed(seeds.dynamics_fit)
        .run(&chosen, &io)
        .in_stage(STAGE)?;

    let validation_seed = seeds.validation_rig.wrapping_add(0x4D15_1000);
    let sine = Sine::section3_validation();
    let rv = sine.samples();
    let yv = feedforward_run(&rv, &rig, inverse, validation_seed)
        .in_stage(STAGE)?
        .run
        .y_lpm;
    let check = |structure: ModelStructure, model: LinearModel| -> Result<ModelCheck, DemoError> {
        let v = validate_dynamics(&model, &rv, &yv, sine.sampling().ts_s(), InitialState::Auto)
            .in_stage(STAGE)?;
        Ok(ModelCheck {
            structure,
            model,
            metrics: v.metrics,
        })
    };
    Ok(Mismatch {
        config: rig.mismatch,
        rig_seeds,
        validation_seed,
        paper: check(ModelStructure::paper(), paper_model)?,
        auto: check(chosen, joint.model)?,
        selection,
    })
}

/// The numbers of `results.json` (`model_mismatch`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct MismatchOut {
    /// Rig seeds of the PRBS records.
    pub rig_seeds: Vec<u64>,
    /// Rig seed of the validation record.
    pub validation_seed: u64,
    /// The paper's order: structure, model and metrics.
    pub paper: ModelOut,
    /// The cross-validated structure.
    pub auto: ModelOut,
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
}

impl From<&Mismatch> for MismatchOut {
    fn from(m: &Mismatch) -> Self {
        let out = |c: &ModelCheck| ModelOut {
            structure: c.structure,
            num: c.model.num.clone(),
            den: c.model.den.clone(),
            metrics: c.metrics,
        };
        Self {
            rig_seeds: m.rig_seeds.clone(),
            validation_seed: m.validation_seed,
            paper: out(&m.paper),
            auto: out(&m.auto),
        }
    }
}

/// The report section.
#[must_use]
pub fn section(m: &Mismatch) -> ehvs_report::Section {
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
}
