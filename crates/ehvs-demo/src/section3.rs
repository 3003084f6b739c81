//! Section 3: PRBS experiments on the compensated rig (Figure 7), one
//! eq. (12) fit per repetition, the nominal model (Figures 8 and 9), and
//! the sine validation (Figure 10).

use ehvs::core::inverse::InversePiParams;
use rayon::prelude::*;

use super::error::{DemoError, InStage};
use super::section2::feedforward_run;
use super::section4::paper_plant;
use super::{Budget, StageSeeds};
use ehvs::ident::dynamics::InitialState;
use ehvs::ident::model_structure::LinearModel;
use ehvs::ident::validate::{DynamicsMetrics, validate_dynamics};
use ehvs::ident::{DynamicsFit, DynamicsRecord, IdentError, PlantIdentification, identify_plant};
use ehvs::lti::{BodeData, bode};

use ehvs::rig::RigConfig;
use ehvs::signal::{Prbs, Signal, Sine};
use ehvs::sim::{Excitation, run_experiment};

const STAGE: &str = "section 3 (linear dynamics)";

/// The PRBS repetitions and the identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Section3 {
    /// Sample time, s.
    pub ts_s: f64,
    /// Sample times of a record, s.
    pub t_s: Vec<f64>,
    /// The PRBS r(k), L/min (the same in every repetition).
    pub r_lpm: Vec<f64>,
    /// The PRBS: offset, L/min.
    pub prbs_offset_lpm: f64,
    /// The PRBS: amplitude, L/min.
    pub prbs_amplitude_lpm: f64,
    /// The PRBS: register length, bits.
    pub prbs_register_bits: u32,
    /// The measured y_dyna(k) of each repetition, L/min.
    pub y_lpm: Vec<Vec<f64>>,
    /// The rig seed of each repetition.
    pub rig_seeds: Vec<u64>,
    /// The fits, the nominal selection and the Bode data.
    pub ident: PlantIdentification,
    /// Bode data of the paper's P_n (eq. 13) on the grid of `ident.bode`
    /// (Figure 8).
    pub paper_bode: BodeData,
}

/// Runs the repetitions (in parallel) and identifies the plant.
///
/// # Errors
/// [`DemoError`] from the rig runs or the fits.
pub fn run(
    rig: &RigConfig,
    inverse: &InversePiParams,
    seeds: &StageSeeds,
    budget: &Budget,
) -> Result<Section3, DemoError> {
    debug_assert_eq!(seeds.prbs_rig.len(), budget.prbs_repetitions);
    let prbs = Prbs::section3_identification();
    let r = prbs.samples();
    let y_lpm = seeds
        .prbs_rig
        .par_iter()
        .map(|&seed| {
            let prbs = Excitation::Flow { r_lpm: &r, inverse };
            run_experiment(prbs, rig, seed).map(|run| run.y_lpm)
        })
        .collect::<Result<Vec<_>, _>>()
        .in_stage(STAGE)?;
    let ts_s = prbs.sampling().ts_s();
    let records: Vec<DynamicsRecord<'_>> = y_lpm
        .iter()
        .map(|y| DynamicsRecord { r: &r, y, ts_s })
        .collect();
    let fit = DynamicsFit::new().with_seed(seeds.dynamics_fit);
    let ident = identify_plant(&records, &fit, None).in_stage(STAGE)?;
    let grid = &ident.bode[ident.nominal_index()].w_rad_s;
    let paper_bode = bode(&paper_plant(), grid)
        .map_err(IdentError::from)
        .in_stage(STAGE)?;
    Ok(Section3 {
        ts_s,
        t_s: prbs.times_s(),
        r_lpm: r,
        prbs_offset_lpm: prbs.offset(),
        prbs_amplitude_lpm: prbs.amplitude(),
        prbs_register_bits: prbs.register_bits(),
        y_lpm,
        rig_seeds: seeds.prbs_rig.clone(),
        ident,
        paper_bode,
    })
}

/// Figure 10: the nominal model against the compensated rig under
/// r(t) = 4.8 + 4 sin(0.4πt − π/2), 40 s.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// r(k), L/min.
    pub r_lpm: Vec<f64>,
    /// Measured y_dyna(k), L/min.
    pub y_lpm: Vec<f64>,
    /// y_nomi(k) of the nominal model, L/min.
    pub y_model_lpm: Vec<f64>,
    /// The model's initial state.
    pub initial_state: InitialState,
    /// Mean |y − y_nomi|, L/min.
    pub mean_abs_err_lpm: f64,
    /// RMS of y − y_nomi, L/min.
    pub rms_err_lpm: f64,
    /// The metrics of `ehvs validate dynamics`: the normalised fit
    /// 100·(1 − ‖y − y_nomi‖/‖y − mean y‖) %, the largest |y − y_nomi|
    /// L/min, the residual tests.
    pub metrics: DynamicsMetrics,
    /// The rig's seed.
    pub rig_seed: u64,
}

/// Runs the Figure 10 validation of `section3`'s nominal model with
/// [`validate_dynamics`], the code of `ehvs validate dynamics`.
///
/// # Errors
/// [`DemoError`] from the rig run or the model simulation.
pub fn validate(
    rig: &RigConfig,
    inverse: &InversePiParams,
    section3: &Section3,
    seed: u64,
) -> Result<Validation, DemoError> {
    const STAGE: &str = "section 3 (validation)";
    let sine = Sine::section3_validation();
    let r = sine.samples();
    let run = feedforward_run(&r, rig, inverse, seed).in_stage(STAGE)?;
    let y = run.run.y_lpm;
    let ts_s = sine.sampling().ts_s();
    let model = LinearModel::from_tf(&section3.ident.nominal().plant, 0.0, ts_s).in_stage(STAGE)?;
    let v = validate_dynamics(&model, &r, &y, ts_s, InitialState::Auto).in_stage(STAGE)?;
    Ok(Validation {
        t_s: sine.times_s(),
        r_lpm: r,
        y_lpm: y,
        initial_state: v.initial_state,
        mean_abs_err_lpm: v.mean_abs_err,
        rms_err_lpm: v.rms_err,
        metrics: v.metrics,
        y_model_lpm: v.model_y,
        rig_seed: seed,
    })
}
