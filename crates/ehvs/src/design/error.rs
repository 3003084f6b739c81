//! The one error type of the design module.

use ehvs_lti::LtiError;
use ehvs_optim::OptimError;

/// Everything that can go wrong in [`crate::design`]. Variants carry the
/// offending values so that the CLI can print one precise line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// A numerical parameter is outside its domain.
    #[error("invalid {name} = {value}: must be {requirement}")]
    InvalidParameter {
        /// Parameter name as the user knows it (`"m1"`, `"cutoff_hz"`, …).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must be, in words (`finite and > 0`).
        requirement: &'static str,
    },
    /// A signal is too short for what was asked of it.
    #[error("{what}: {found} samples, at least {needed} needed")]
    TooFewSamples {
        /// What the samples are for.
        what: &'static str,
        /// Samples given.
        found: usize,
        /// Samples needed.
        needed: usize,
    },
    /// A signal contains a NaN or an infinity.
    #[error("{what}: sample {index} is not finite ({value})")]
    NonFiniteSample {
        /// Which signal.
        what: &'static str,
        /// 0-based index of the sample.
        index: usize,
        /// The rejected sample (NaN or ±inf).
        value: f64,
    },
    /// The record is too short to resolve the fundamental: the cutoff rule
    /// needs at least [`crate::design::cutoff::MIN_PERIODS`] periods.
    #[error(
        "fundamental {fundamental_hz} Hz is only {periods:.2} periods long in this record; at least {needed} needed (record longer or sine faster)"
    )]
    RecordTooShort {
        /// Fundamental frequency, Hz.
        fundamental_hz: f64,
        /// Periods of it in the record.
        periods: f64,
        /// Periods needed.
        needed: usize,
    },
    /// The fundamental lies at or above half the Nyquist frequency: no
    /// second harmonic can be seen.
    #[error(
        "fundamental {fundamental_hz} Hz leaves no room for harmonics below the Nyquist frequency {nyquist_hz} Hz"
    )]
    FundamentalTooHigh {
        /// Fundamental frequency, Hz.
        fundamental_hz: f64,
        /// Nyquist frequency, Hz.
        nyquist_hz: f64,
    },
    /// The error signal has no power at the fundamental or its harmonics
    /// (constant, or exactly zero).
    #[error("the compensation error has no harmonic content (it is constant)")]
    NoHarmonicContent,
    /// The plant is not usable for PID design.
    #[error("plant unusable for PID design: {reason}")]
    InvalidPlant {
        /// What makes it unusable (not proper, not strictly proper, …).
        reason: &'static str,
    },
    /// The weights do not bound the PID gains, so no search box can be
    /// derived from them (|W_T(jω)| never exceeds 1): give bounds explicitly.
    #[error(
        "|W_T(jw)| never exceeds 1 (max {max_wt_abs}), so the constraints do not bound the PID gains: give gain bounds explicitly"
    )]
    UnboundedGains {
        /// The largest |W_T(jω)| seen.
        max_wt_abs: f64,
    },
    /// The plant's corner frequencies (with the weights' and the design
    /// range's three decades either side) leave the finite doubles, so the
    /// frequency grid of the gain bounds cannot be built.
    #[error(
        "plant num = {num:?}, den = {den:?}: its poles and zeros put the design range at [{lo_rad_s:e}, {hi_rad_s:e}] rad/s, outside double precision, so the PID gain bounds cannot be derived (rescale the plant's units)"
    )]
    PlantOutOfRange {
        /// Plant numerator, highest power first.
        num: Vec<f64>,
        /// Plant denominator, highest power first.
        den: Vec<f64>,
        /// Lower end of the design range, rad/s.
        lo_rad_s: f64,
        /// Upper end of the design range, rad/s.
        hi_rad_s: f64,
    },
    /// User-given gain bounds are unusable.
    #[error("gain bounds for {name} are [{lower}, {upper}]: need finite lower <= upper")]
    InvalidGainBounds {
        /// `"kp"`, `"ki"` or `"kd"`.
        name: &'static str,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// An error from the LTI layer.
    #[error(transparent)]
    Lti(#[from] LtiError),
    /// An error from the optimiser's configuration.
    #[error(transparent)]
    Optim(#[from] OptimError),
}
