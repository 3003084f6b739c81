//! Validation of identified models on a record they may not have been
//! fitted to: MATLAB's `compare` (NRMSE fit) and `resid` (residual
//! whiteness, input–residual correlation) for the linear dynamics, and the
//! eq. (6) error and compensation error of an inverse hysteresis model.
//!
//! # Dynamics: [`validate_dynamics`], [`dynamics_metrics`]
//! The model is simulated from the record's r as `identify dynamics`
//! simulates it ([`LinearModel::simulate`]: exact ZOH, the initial state of
//! [`InitialState::resolve`]), and with e = y − ŷ over the N samples:
//!
//! | metric | definition | unit |
//! |---|---|---|
//! | `fit_percent` | 100·(1 − ‖y − ŷ‖₂/‖y − ȳ‖₂), MATLAB `compare`'s NRMSE fit | % (100 = perfect, may be < 0) |
//! | `vaf_percent` | 100·(1 − var(e)/var(y)), variance accounted for (population variances, means removed) | % |
//! | `max_abs_err` | max_k \|y(k) − ŷ(k)\| | L/min (the unit of y) |
//! | `residual_autocorr_outside` | lags τ = 1..=L with \|ρ_e(τ)\| > 2.576/√N | count (of L) |
//! | `cross_corr_outside` | lags τ = 0..=L with \|ρ_eu(τ)\| > 2.576/√N | count (of L + 1) |
//! | `n` | N | samples |
//!
//! with L = min(25, N − 1), the means removed from e and u = r,
//!
//! ```text
//! ρ_e(τ)  = Σ_{k=τ}^{N−1} ẽ(k) ẽ(k−τ) / Σ_k ẽ(k)²,
//! ρ_eu(τ) = Σ_{k=τ}^{N−1} ẽ(k) ũ(k−τ) / √(Σ_k ẽ(k)² · Σ_k ũ(k)²),
//! ```
//!
//! (the biased estimates, 1/N in numerator and denominator, as `resid`).
//! ±2.576/√N is the two-sided 99 % band of a correlation estimate of white
//! noise (and of e independent of u): a good model leaves about 1 % of the
//! lags outside. Lag 0 of the autocorrelation is 1 by definition and is not
//! counted; cross-correlation lag 0 is counted (ŷ(k) does not use r(k), so
//! e(k) should not correlate with it either). τ ≥ 0 only: past inputs
//! against the present residual, the direction a missing pole, zero or
//! delay shows up in (an open-loop record has no feedback to make negative
//! lags informative). If e is identically zero every correlation is taken
//! as 0.
//!
//! # Hysteresis: [`validate_hysteresis`]
//! For a triangle record (v, y): the eq. (6) objective
//! L = Σ_k |v(k)/c_v − Φ⁻¹[y/c_y](k)| exactly as the fit computes it
//! ([`InversePi::sum_abs_error`], from rest, clamps included), and the mean
//! and largest |v − Φ̂⁻¹[y]| in volts. For a record with r (the
//! feedforward run of Figure 6: r through Φ̂⁻¹ into the valve), the
//! compensation error y − r in L/min, and how far the record's v is from
//! Φ̂⁻¹[r] (0 when the record was made with this inverse).

use ehvs_core::actuator::VoltRange;
use ehvs_core::inverse::{InversePi, InversePiParams, SeriesStats};
use serde::{Deserialize, Serialize};

use super::dynamics::InitialState;
use super::model_structure::LinearModel;
use super::{IdentError, abs_dev_sum_max, check_signal};

/// Largest lag of the correlation tests.
pub const MAX_LAG: usize = 25;

/// The 99 % two-sided standard normal quantile of the correlation band.
pub const BAND_Z_99: f64 = 2.576;

/// The dynamics metrics: the JSON of `ehvs validate dynamics`
/// (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DynamicsMetrics {
    /// NRMSE fit, %.
    pub fit_percent: f64,
    /// Variance accounted for, %.
    pub vaf_percent: f64,
    /// Largest |y − ŷ|, in y's unit (L/min).
    pub max_abs_err: f64,
    /// Autocorrelation lags 1..=L of the residuals outside the 99 % band.
    pub residual_autocorr_outside: usize,
    /// Input–residual cross-correlation lags 0..=L outside the 99 % band.
    pub cross_corr_outside: usize,
    /// Samples.
    pub n: usize,
}

/// Everything [`validate_dynamics`] computes.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsValidation {
    /// The six metrics.
    pub metrics: DynamicsMetrics,
    /// Mean |y − ŷ|, L/min.
    pub mean_abs_err: f64,
    /// RMS of y − ŷ, L/min.
    pub rms_err: f64,
    /// ρ_e(τ) for τ = 0..=L (ρ_e(0) = 1, or 0 for zero residuals).
    pub residual_autocorr: Vec<f64>,
    /// ρ_eu(τ) for τ = 0..=L.
    pub cross_corr: Vec<f64>,
    /// The band 2.576/√N.
    pub band: f64,
    /// ŷ(k).
    pub model_y: Vec<f64>,
    /// The initial state used (never `Auto`).
    pub initial_state: InitialState,
}

/// Simulates `model` from the record's `r` (sample time `ts_s`, initial
/// state `x0` resolved against `y`) and compares it with `y`.
///
/// # Errors
/// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`] (fewer
/// than 2), [`IdentError::NotFinite`], [`IdentError::ConstantSignal`] (y
/// constant: the fit is undefined), and the errors of
/// [`LinearModel::simulate`].
pub fn validate_dynamics(
    model: &LinearModel,
    r: &[f64],
    y: &[f64],
    ts_s: f64,
    x0: InitialState,
) -> Result<DynamicsValidation, IdentError> {
    check_pair("r", r, y)?;
    let x0 = x0.resolve(r, y);
    let model_y = model.simulate(r, ts_s, x0)?;
    let mut v = validation(y, &model_y, r)?;
    v.model_y = model_y;
    v.initial_state = x0;
    Ok(v)
}

/// The metrics of a model output `y_model` against the measurement `y`,
/// with input `u` for the cross-correlation (module docs).
///
/// # Errors
/// As [`validate_dynamics`], less the simulation.
pub fn dynamics_metrics(
    y: &[f64],
    y_model: &[f64],
    u: &[f64],
) -> Result<DynamicsMetrics, IdentError> {
    Ok(validation(y, y_model, u)?.metrics)
}

fn check_pair(name: &'static str, u: &[f64], y: &[f64]) -> Result<(), IdentError> {
    if u.len() != y.len() {
        return Err(IdentError::LengthMismatch {
            input: name,
            input_len: u.len(),
            output: "y",
            output_len: y.len(),
        });
    }
    check_signal(name, u, 2)?;
    check_signal("y", y, 2)
}

/// The metrics and the correlation sequences; `model_y` left empty.
fn validation(y: &[f64], y_model: &[f64], u: &[f64]) -> Result<DynamicsValidation, IdentError> {
    check_pair("u", u, y)?;
    if y_model.len() != y.len() {
        return Err(IdentError::LengthMismatch {
            input: "y_model",
            input_len: y_model.len(),
            output: "y",
            output_len: y.len(),
        });
    }
    check_signal("y_model", y_model, 2)?;
    let n = y.len();
    let nf = n as f64;
    // Sums in sample order (the demo's Figure 10 numbers are these).
    let (mut sum_abs, mut sum_sq, mut max_abs, mut sum_e) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    for (a, b) in y.iter().zip(y_model) {
        let e = a - b;
        sum_abs += e.abs();
        sum_sq += e * e;
        sum_e += e;
        max_abs = max_abs.max(e.abs());
    }
    let mean_y = y.iter().sum::<f64>() / nf;
    let ss_y = y.iter().map(|v| (v - mean_y).powi(2)).sum::<f64>();
    if ss_y <= 0.0 {
        return Err(IdentError::ConstantSignal {
            signal: "y",
            value: y[0],
        });
    }
    let fit_percent = 100.0 * (1.0 - sum_sq.sqrt() / ss_y.sqrt());
    let mean_e = sum_e / nf;
    let e: Vec<f64> = y.iter().zip(y_model).map(|(a, b)| a - b - mean_e).collect();
    let ss_e: f64 = e.iter().map(|v| v * v).sum();
    let vaf_percent = 100.0 * (1.0 - ss_e / ss_y);
    let mean_u = u.iter().sum::<f64>() / nf;
    let uc: Vec<f64> = u.iter().map(|v| v - mean_u).collect();
    let ss_u: f64 = uc.iter().map(|v| v * v).sum();
    let lags = MAX_LAG.min(n - 1);
    let corr = |a: &[f64], b: &[f64], tau: usize| -> f64 {
        a[tau..].iter().zip(b).map(|(x, y)| x * y).sum::<f64>()
    };
    let residual_autocorr: Vec<f64> = (0..=lags)
        .map(|t| {
            if ss_e > 0.0 {
                corr(&e, &e, t) / ss_e
            } else {
                0.0
            }
        })
        .collect();
    let norm_eu = (ss_e * ss_u).sqrt();
    let cross_corr: Vec<f64> = (0..=lags)
        .map(|t| {
            if norm_eu > 0.0 {
                corr(&e, &uc, t) / norm_eu
            } else {
                0.0
            }
        })
        .collect();
    let band = BAND_Z_99 / nf.sqrt();
    let outside = |c: &[f64]| c.iter().filter(|v| v.abs() > band).count();
    Ok(DynamicsValidation {
        metrics: DynamicsMetrics {
            fit_percent,
            vaf_percent,
            max_abs_err: max_abs,
            residual_autocorr_outside: outside(&residual_autocorr[1..]),
            cross_corr_outside: outside(&cross_corr),
            n,
        },
        mean_abs_err: sum_abs / nf,
        rms_err: (sum_sq / nf).sqrt(),
        residual_autocorr,
        cross_corr,
        band,
        model_y: Vec::new(),
        initial_state: InitialState::Zero,
    })
}

/// The compensation error of a feedforward record (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CompensationError {
    /// Mean |y − r|, L/min.
    pub mean_abs_err_lpm: f64,
    /// RMS of y − r, L/min.
    pub rms_err_lpm: f64,
    /// Largest |y − r|, L/min.
    pub max_abs_err_lpm: f64,
    /// Largest |v − Φ̂⁻¹[r]|, V: 0 if the record was made with this
    /// inverse (and its range), larger if not.
    pub command_max_dev_v: f64,
}

/// What [`validate_hysteresis`] reports: the JSON of `ehvs validate
/// hysteresis`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HysteresisValidation {
    /// L of eq. (6) (scaled units, summed over the samples).
    pub objective: f64,
    /// Mean |v − Φ̂⁻¹[y]|, V.
    pub mean_abs_err_v: f64,
    /// Largest |v − Φ̂⁻¹[y]|, V.
    pub max_abs_err_v: f64,
    /// Samples.
    pub n: usize,
    /// Saturation counts of Φ̂⁻¹[y] on the record.
    pub stats: SeriesStats,
    /// The compensation error, for a record with r.
    pub compensation: Option<CompensationError>,
}

/// `model` on a record of voltages `v_v` and flows `y_lpm` (equal lengths):
/// what the eq. (6) fit and its validation both report.
pub(crate) struct Eq6Residual {
    /// Φ̂⁻¹[y](k) for every sample, V.
    pub model_v: Vec<f64>,
    /// Saturation counts of Φ̂⁻¹[y].
    pub stats: SeriesStats,
    /// L of eq. (6) ([`InversePi::sum_abs_error`]).
    pub objective: f64,
}

/// Evaluates `model` on the record (see [`Eq6Residual`]).
pub(crate) fn eq6_residual(
    model: &InversePi,
    v_v: &[f64],
    y_lpm: &[f64],
) -> Result<Eq6Residual, IdentError> {
    let mut model_v = vec![0.0; y_lpm.len()];
    let stats = model.eval_series(y_lpm, &mut model_v)?;
    let objective = model.sum_abs_error(y_lpm, v_v)?;
    Ok(Eq6Residual {
        model_v,
        stats,
        objective,
    })
}

/// Validates the inverse model `params` (output clamped to `range`) on a
/// record of valve voltages `v_v` (V) and flows `y_lpm` (L/min), and, with
/// `r_lpm`, the compensation it gives (module docs).
///
/// # Errors
/// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`] (fewer
/// than 1), [`IdentError::NotFinite`], [`IdentError::Inverse`] for bad
/// parameters.
pub fn validate_hysteresis(
    params: &InversePiParams,
    range: VoltRange,
    v_v: &[f64],
    y_lpm: &[f64],
    r_lpm: Option<&[f64]>,
) -> Result<HysteresisValidation, IdentError> {
    if v_v.len() != y_lpm.len() {
        return Err(IdentError::LengthMismatch {
            input: "v",
            input_len: v_v.len(),
            output: "y",
            output_len: y_lpm.len(),
        });
    }
    check_signal("v", v_v, 1)?;
    check_signal("y", y_lpm, 1)?;
    let model = InversePi::new(*params, range)?;
    let Eq6Residual {
        model_v,
        stats,
        objective,
    } = eq6_residual(&model, v_v, y_lpm)?;
    let n = y_lpm.len();
    let (sum, max) = abs_dev_sum_max(v_v.iter().copied().zip(model_v.iter().copied()));
    let compensation = match r_lpm {
        None => None,
        Some(r) => {
            if r.len() != y_lpm.len() {
                return Err(IdentError::LengthMismatch {
                    input: "r",
                    input_len: r.len(),
                    output: "y",
                    output_len: y_lpm.len(),
                });
            }
            check_signal("r", r, 1)?;
            let mut ff = vec![0.0; r.len()];
            model.eval_series(r, &mut ff)?;
            let (mut s_abs, mut s_sq, mut m_abs, mut m_cmd) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
            for ((yk, rk), (vk, fk)) in y_lpm.iter().zip(r).zip(v_v.iter().zip(&ff)) {
                let e = yk - rk;
                s_abs += e.abs();
                s_sq += e * e;
                m_abs = m_abs.max(e.abs());
                m_cmd = m_cmd.max((vk - fk).abs());
            }
            Some(CompensationError {
                mean_abs_err_lpm: s_abs / n as f64,
                rms_err_lpm: (s_sq / n as f64).sqrt(),
                max_abs_err_lpm: m_abs,
                command_max_dev_v: m_cmd,
            })
        }
    };
    Ok(HysteresisValidation {
        objective,
        mean_abs_err_v: sum / n as f64,
        max_abs_err_v: max,
        n,
        stats,
        compensation,
    })
}
