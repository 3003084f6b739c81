//! # ehvs-lti
//!
//! Linear time-invariant systems for ehvs: polynomials, SISO transfer
//! functions, MIMO state space, frequency response, Bode data and margins,
//! a certified H∞ / L∞ norm, discretisation and time responses.
//!
//! # Conventions
//! - Polynomial coefficients are **highest power first** (MATLAB /
//!   python-control): `[1, 3, 2]` is `s² + 3s + 2`.
//! - Time domains: `dt: Option<f64>` in seconds, `None` = continuous time.
//!   Operands of an interconnection must share it
//!   ([`LtiError::SampleTimeMismatch`]).
//! - Frequencies are in rad/s (`_rad_s`); the frequency response of a
//!   discrete system at `ω` is `G(e^{jω·dt})`, so its Nyquist frequency is
//!   `π/dt`.
//! - Signals for simulation are `channels × samples` matrices (one row per
//!   input or output, python-control's layout); inputs are held over each
//!   sample (ZOH).
//! - Stability is strict: `Re p < 0`, or `|p| < 1`.
//! - Errors are [`LtiError`] values carrying data; nothing here panics on
//!   bad input, prints, or loops without a cap.
//!
//! # Modules
//! | concept | module | main items |
//! |---|---|---|
//! | eigenvalues (balanced, capped, faer fallback) | [`eig`], [`balance`] | [`eigenvalues`] |
//! | polynomials | [`poly`] | [`Poly`] |
//! | transfer functions | [`tf`] | [`Tf`] |
//! | state space | [`ss`] | [`Ss`] |
//! | frequency response | [`freq`], [`margins`](mod@margins) | [`bode`], [`log_grid`], [`log_grid_per_decade`], [`margins()`] |
//! | H∞ / L∞ norm | [`hinf`] | [`hinf_norm`], [`hinf_norm_tf`], [`linf_norm`], [`HinfOptions`] |
//! | continuous weight × discrete system over the Nyquist band (certified) | [`sampled`] | [`weighted_sampled_sup`], [`WeightedSampled`], [`SupOptions`] |
//! | Schur stability (interval Schur–Cohn) | [`schur_cohn`] | [`schur_stability`], [`SchurStability`] |
//! | stability without roots (Routh, Schur–Cohn) | [`stability`] | [`hurwitz_stability`], [`Stability`], [`Tf::stability`] |
//! | discretisation | [`c2d`](mod@c2d), [`expm`] | [`c2d()`], [`C2dMethod`] |
//! | simulation | [`sim`], [`stepper`] | [`lsim`], [`step`], [`impulse`], [`DiscreteSiso`] |
//! | small dense linear systems | [`dense`] | [`dense::solve_in_place`] |
//! | time domains, stability region | [`domain`] | |
//! | the error type | [`error`] | [`LtiError`] |
//!
//! # Example
//! ```
//! use ehvs_lti::{HinfOptions, Tf};
//! // L = 1/(s(s + 0.2)) closes to T = L/(1 + L) = 1/(s² + 0.2s + 1):
//! // ζ = 0.1, resonant peak 1/(2ζ√(1 − ζ²)) at √(1 − 2ζ²) rad/s.
//! let l = Tf::new([1.0], [1.0, 0.2, 0.0]).unwrap();
//! let t = l.feedback_unity().unwrap();
//! let n = t.hinf_norm(&HinfOptions::default()).unwrap();
//! let z = 0.1_f64;
//! assert!((n.value - 1.0 / (2.0 * z * (1.0 - z * z).sqrt())).abs() < 1e-13);
//! assert!((n.peak_rad_s - (1.0 - 2.0 * z * z).sqrt()).abs() < 1e-13);
//! ```

pub mod balance;
pub mod c2d;
pub mod dense;
pub mod domain;
pub mod eig;
pub mod error;
pub mod expm;
pub mod freq;
pub mod hinf;
mod interval;
pub mod margins;
pub mod poly;
pub mod sampled;
pub mod schur_cohn;
pub mod sim;
pub mod ss;
pub mod stability;
pub mod stepper;
pub mod tf;

pub use c2d::{C2dMethod, Discretize, c2d};
pub use eig::{EigSolver, Eigenvalues, eigenvalues, eigenvalues_detailed};
pub use error::LtiError;
pub use freq::{BodeData, MAX_GRID_POINTS, bode, log_grid, log_grid_per_decade};
pub use hinf::{HinfNorm, HinfOptions, HinfStop, hinf_norm, hinf_norm_tf, linf_norm, linf_norm_tf};
pub use margins::{Margins, margins};
pub use nalgebra::DMatrix;
pub use num_complex::Complex64;
pub use poly::Poly;
pub use sampled::{
    PeakEstimate, SupBound, SupOptions, SupStop, WeightedSampled, weighted_sampled_sup,
};
pub use schur_cohn::{SchurStability, schur_stability};
pub use sim::{TimeResponse, impulse, lsim, lsim_siso, step};
pub use ss::{Ss, SsParts};
pub use stability::{Stability, hurwitz_stability};
pub use stepper::DiscreteSiso;
pub use tf::{DEFAULT_MINREAL_TOL, Tf, freq_point};
