//! The one error type of this crate.

use num_complex::Complex64;

/// Everything that can go wrong in `ehvs-lti`. Variants carry the data that
/// explains the failure, so callers can match on the cause instead of
/// parsing text.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LtiError {
    /// The denominator polynomial is empty or has only zero coefficients.
    #[error("denominator is empty or all zero")]
    ZeroDenominator,
    /// deg(num) > deg(den): the transfer function is not proper.
    #[error(
        "improper transfer function: numerator degree {num_degree} exceeds denominator degree {den_degree}"
    )]
    Improper {
        /// Degree of the numerator (leading zeros stripped).
        num_degree: usize,
        /// Degree of the denominator (leading zeros stripped).
        den_degree: usize,
    },
    /// A coefficient or matrix entry is NaN or infinite.
    #[error("non-finite value in {what}")]
    NonFinite {
        /// Which input held the value (`"numerator"`, `"A"`, ...).
        what: &'static str,
    },
    /// A sample time is not a finite positive number.
    #[error("invalid sample time {dt_s} s: must be finite and > 0")]
    InvalidSampleTime {
        /// The rejected sample time in seconds.
        dt_s: f64,
    },
    /// Two systems (or a system and a time grid) with different sample
    /// times were combined. `None` means continuous time.
    #[error("sample time mismatch: {left_s:?} s vs {right_s:?} s (None = continuous)")]
    SampleTimeMismatch {
        /// Sample time of the left operand (`None`: continuous).
        left_s: Option<f64>,
        /// Sample time of the right operand (`None`: continuous).
        right_s: Option<f64>,
    },
    /// A matrix has the wrong shape.
    #[error(
        "shape mismatch in {what}: expected {expected_rows}x{expected_cols}, got {rows}x{cols}"
    )]
    ShapeMismatch {
        /// Which matrix or operand.
        what: &'static str,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A single-input single-output system was required.
    #[error("system is not SISO: {outputs} outputs x {inputs} inputs")]
    NotSiso {
        /// Number of inputs.
        inputs: usize,
        /// Number of outputs.
        outputs: usize,
    },
    /// The capped Schur iteration and the faer fallback both failed.
    #[error("eigenvalue iteration did not converge on a {n}x{n} matrix")]
    EigenNoConvergence {
        /// Matrix dimension.
        n: usize,
    },
    /// The system has a pole in the closed right half plane (continuous)
    /// or on/outside the unit circle (discrete), so its H∞ norm is
    /// infinite. The first offending pole is reported.
    #[error("unstable system: pole {pole} is not strictly stable")]
    Unstable {
        /// The offending pole (s-plane or z-plane).
        pole: Complex64,
    },
    /// Whether every pole is strictly stable cannot be decided in double
    /// precision ([`crate::Stability::Undecided`]): a root lies within
    /// rounding of the stability boundary. The least stable computed pole
    /// is given for orientation only.
    #[error(
        "stability cannot be certified in double precision: a root lies within rounding of the stability boundary (least stable computed pole {pole})"
    )]
    StabilityUndecided {
        /// The least stable computed pole (s-plane or z-plane).
        pole: Complex64,
    },
    /// A pole lies on the imaginary axis (continuous) or the unit circle
    /// (discrete): the L∞ norm is infinite.
    #[error("pole {pole} lies on the stability boundary: the L-infinity norm is infinite")]
    PoleOnBoundary {
        /// The offending pole (s-plane or z-plane).
        pole: Complex64,
    },
    /// The level-set iteration hit `max_iter` before it could certify.
    #[error(
        "H-infinity level set did not converge in {iterations} iterations (lower bound {lower_bound})"
    )]
    NotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Best certified lower bound found so far.
        lower_bound: f64,
    },
    /// A matrix that must be inverted is singular (to working precision).
    #[error("singular matrix: {what}")]
    Singular {
        /// What was being inverted.
        what: &'static str,
    },
    /// Negative feedback whose algebraic loop `1 + D1·D2` (or `1 + G·H`) is
    /// singular: the closed loop is not well defined.
    #[error("ill-posed feedback: the algebraic loop I + D1*D2 is singular")]
    IllPosedFeedback,
    /// A numerical option is out of its domain.
    #[error("invalid {name} = {value}: must be {requirement}")]
    InvalidOption {
        /// The option, as its argument is named (`tol`, `w_rad_s`).
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must be, in words (`finite and >= 0`).
        requirement: &'static str,
    },
    /// The DC gain is infinite (a pole at s = 0, or at z = 1).
    #[error("infinite DC gain: pole at {pole}")]
    InfiniteDcGain {
        /// The pole at DC.
        pole: Complex64,
    },
    /// A continuous-time system was required but a discrete one given, or
    /// the reverse.
    #[error("expected a {expected} system")]
    WrongDomain {
        /// `"continuous-time"` or `"discrete-time"`.
        expected: &'static str,
    },
    /// A list of polynomial roots is not closed under complex conjugation,
    /// so no real polynomial has them.
    #[error("roots are not closed under complex conjugation")]
    NotConjugateClosed,
    /// An input sequence or state has the wrong length.
    #[error("length mismatch in {what}: expected {expected}, got {got}")]
    LengthMismatch {
        /// Which sequence.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
}
