//! Identification from measurements (Sections 2.2 and 3 of the paper).
//!
//! | step | paper | here |
//! |---|---|---|
//! | inverse hysteresis model Φ̂⁻¹ from a triangle experiment | eq. (6), Figures 3–5 | [`hysteresis`]: [`HysteresisFit`] |
//! | linear model P(s) of the compensated valve from a PRBS run | eqs. (11)–(12), Figures 7, 9 | [`dynamics`]: [`DynamicsFit`] |
//! | nominal model out of several PRBS runs | Figure 8, eq. (13) | [`nominal`]: [`select_nominal`], [`identify_plant`] |
//! | any structure (poles, zeros, delay), one record or jointly | — | [`structure_fit`]: [`StructureFit`] |
//! | structure by cross-validation across records | — | [`model_structure`]: [`model_structure::cross_validate`] |
//! | validation on held-out records | Figure 10 | [`validate`] |
//!
//! Every fit is a plan (options, checked by `with_*` setters) that is then
//! run on data: its model options, and how the optimiser searches as one
//! [`ehvs_optim::Plan`] (solver, stop rules, runs, polish). It returns a
//! result struct with everything a report needs (parameters, objective,
//! per-sample model output, convergence history, seed, evaluation count,
//! time). Nothing here prints or reads files; the
//! CLI (`ehvs identify`) and the demo do that. Every random choice comes
//! from the seed in the options ([`ehvs_optim::DEFAULT_SEED`] by default),
//! and the seed is in the result.

mod error;

pub mod compress;
pub mod dynamics;
pub mod hysteresis;
pub mod model_structure;
pub mod nominal;
pub mod structure_fit;
pub mod validate;

pub use dynamics::{DynamicsFit, DynamicsFitResult, InitialState, SearchBlocks};
pub use error::IdentError;
pub use hysteresis::{HysteresisBounds, HysteresisFit, HysteresisFitResult, PolishRun, SwarmRun};
pub use nominal::{
    DynamicsRecord, NominalRule, NominalSelection, PlantIdentification, identify_plant,
    select_nominal,
};
pub use structure_fit::{StructureFit, StructureFitResult};

/// The seed of run `i` of a fit: [`ehvs_optim::run_seed`], used by every fit
/// that runs several independent swarms ([`ehvs_optim::Plan`]).
pub use ehvs_optim::run_seed;

/// Σ|a − b| and max |a − b| over `pairs`, summed in their order (0 for none).
pub(crate) fn abs_dev_sum_max(pairs: impl IntoIterator<Item = (f64, f64)>) -> (f64, f64) {
    pairs.into_iter().fold((0.0, 0.0), |(sum, max), (a, b)| {
        let d = (a - b).abs();
        (sum + d, max.max(d))
    })
}

/// A count option (iterations, runs) that must be at least 1.
pub(crate) fn check_at_least_one(name: &'static str, n: u64) -> Result<(), IdentError> {
    if n == 0 {
        return Err(IdentError::InvalidOption {
            name,
            value: 0.0,
            requirement: ">= 1",
        });
    }
    Ok(())
}

/// Checks that a signal is long enough and finite; `what` names it in errors.
pub(crate) fn check_signal(what: &'static str, x: &[f64], needed: usize) -> Result<(), IdentError> {
    if x.len() < needed {
        return Err(IdentError::TooFewSamples {
            signal: what,
            found: x.len(),
            needed,
        });
    }
    if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(IdentError::NotFinite {
            signal: what,
            index,
            value,
        });
    }
    Ok(())
}
