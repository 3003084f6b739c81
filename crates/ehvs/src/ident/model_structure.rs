//! Linear models of any order up to four, with an input delay, for the
//! compensated valve: the structure (poles N, zeros M, delay K), its
//! parameter vector for the optimiser, the exact ZOH simulation from a
//! record's r, and the choice of (N, M, K) by cross-validation across
//! repetitions.
//!
//! # Model
//! ```text
//!            b₀ s^M + … + b_M
//! P(s) = ───────────────────── · e^{−sKT},    1 ≤ N ≤ 4,  M < N,  K ≥ 0 whole samples,
//!          s^N + a₁ s^{N−1} + … + a_N
//! ```
//!
//! simulated as in [`super::dynamics`] (eq. 12): P's rational part in
//! controllable canonical form, discretised exactly under ZOH
//! ([`DiscreteSiso::zoh_tf`]), stepped sample by sample, driven by
//! r(k − K). ŷ(k) = C x(k) + D r(k − K); D = 0 since M < N, so ŷ(k)
//! depends on r up to k − K − 1. The paper's eq. (11) is N = 2, M = 1,
//! K = 0, and then [`LinearModel::simulate`] equals
//! [`super::dynamics::simulate`] (tested to the bit).
//!
//! **Initial state**, [`InitialState`] (the rule of `identify dynamics`,
//! resolved by [`InitialState::resolve`]): `Zero` starts at x = 0 with r = 0
//! before the record; `SteadyState` starts at the steady state of r(0),
//! x = −A⁻¹B r(0) (canonical form: x = (0, …, 0, r(0)/a_N)), with r = r(0)
//! before the record, so the delay line is filled with r(0) as well and
//! ŷ(0) = P(0)·r(0). `Auto` left unresolved simulates from zero, as
//! [`super::dynamics::simulate`] does.
//!
//! # Parameter vector θ (stable by construction)
//! The denominator is a product of ⌊N/2⌋ quadratic factors and, for odd N,
//! one linear factor, each with positive coefficients given by their
//! base-10 logarithms:
//!
//! ```text
//! den(s) = Π_{i<⌊N/2⌋} (s² + 10^{θ_{2i}} s + 10^{θ_{2i+1}}) · (s + 10^{θ_{N−1}})   [N odd]
//! θ = (θ_0, …, θ_{N−1},  b₀, …, b_M)             (N + M + 1 entries)
//! ```
//!
//! A quadratic with positive coefficients has both roots in the open left
//! half-plane, so every finite θ is a stable model, and every stable
//! monic denominator has such a factorisation (pair complex roots as they
//! come and real roots two by two; [`ModelStructure::theta_from_den`]). The
//! factorisation is not unique (factors permute; real pairs regroup), which
//! does not matter to a minimiser. The numerator enters linearly: for
//! fixed θ_den, ŷ = Σ_i b_i φ_i with the regressors φ_i of
//! [`ModelStructure::regressors`], so a fit can be separable as eq. (12)'s
//! (variable projection: search θ_den, solve for b). A quadratic with
//! natural frequency ω_n and damping ζ has θ = (log₁₀ 2ζω_n, log₁₀ ω_n²);
//! [`ModelStructure::den_bounds`] turns a pole band [ω_min, ω_max] into a
//! box, as [`super::dynamics`] does for N = 2.
//!
//! # Choosing N, M and K: cross-validation
//! [`cross_validate`] fits every candidate structure to every record with
//! a caller's `fit` (the fit driver plugs in here) and validates each fit
//! on every *other* record by the NRMSE fit of [`super::validate`], started
//! by the same initial-state rule. A candidate's score is its mean
//! validation fit over all ordered pairs (fit on i, validate on j ≠ i).
//! The choice is the candidate with the fewest parameters N + M + 1 whose
//! score is within `margin_percent` of the best score (ties: the higher
//! score, then the smaller delay): a more complex model must earn its
//! parameters on data it was not fitted to.

use ehvs_lti::{DiscreteSiso, Poly, Tf};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::dynamics::InitialState;
use super::validate::{DynamicsMetrics, dynamics_metrics};
use super::{IdentError, check_signal};

/// Highest number of poles.
pub const MAX_POLES: usize = 4;

/// Relative tolerance under which a delay in seconds counts as whole samples.
const WHOLE_SAMPLES_TOL: f64 = 1e-9;

/// The structure of a model: N poles, M zeros, K samples of input delay.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ModelStructure {
    /// N, 1..=[`MAX_POLES`].
    pub poles: usize,
    /// M < N.
    pub zeros: usize,
    /// K ≥ 0, whole samples.
    pub delay_samples: usize,
}

/// Checks a pole band [ω_min, ω_max], rad/s: 0 < ω_min < ω_max, both finite.
///
/// # Errors
/// [`IdentError::InvalidOption`] naming the edge that is wrong.
pub(crate) fn check_pole_band(w_min_rad_s: f64, w_max_rad_s: f64) -> Result<(), IdentError> {
    if !(w_min_rad_s.is_finite() && w_min_rad_s > 0.0) {
        return Err(IdentError::InvalidOption {
            name: "pole band lower edge (rad/s)",
            value: w_min_rad_s,
            requirement: "finite and > 0",
        });
    }
    if !(w_max_rad_s.is_finite() && w_max_rad_s > w_min_rad_s) {
        return Err(IdentError::InvalidOption {
            name: "pole band upper edge (rad/s)",
            value: w_max_rad_s,
            requirement: "finite and above the lower edge",
        });
    }
    Ok(())
}

impl ModelStructure {
    /// N poles, M zeros, K samples of delay.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless 1 ≤ N ≤ 4 and M < N.
    pub fn new(poles: usize, zeros: usize, delay_samples: usize) -> Result<Self, IdentError> {
        if !(1..=MAX_POLES).contains(&poles) {
            return Err(IdentError::InvalidOption {
                name: "poles",
                value: poles as f64,
                requirement: "between 1 and 4",
            });
        }
        if zeros >= poles {
            return Err(IdentError::InvalidOption {
                name: "zeros",
                value: zeros as f64,
                requirement: "below the number of poles (strictly proper)",
            });
        }
        Ok(Self {
            poles,
            zeros,
            delay_samples,
        })
    }

    /// The paper's eq. (11): N = 2, M = 1, K = 0.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            poles: 2,
            zeros: 1,
            delay_samples: 0,
        }
    }

    /// Every structure with 1 ≤ N ≤ `max_poles`, M < N and
    /// 0 ≤ K ≤ `max_delay_samples`, by N, then M, then K.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] if `max_poles` is 0 or above 4.
    pub fn all_up_to(max_poles: usize, max_delay_samples: usize) -> Result<Vec<Self>, IdentError> {
        Self::new(max_poles, 0, 0)?;
        let mut out = Vec::new();
        for n in 1..=max_poles {
            for m in 0..n {
                for k in 0..=max_delay_samples {
                    out.push(Self {
                        poles: n,
                        zeros: m,
                        delay_samples: k,
                    });
                }
            }
        }
        Ok(out)
    }

    /// Entries of θ: N + M + 1.
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.poles + self.zeros + 1
    }

    /// Entries of θ's denominator part: N.
    #[must_use]
    pub fn n_den_params(&self) -> usize {
        self.poles
    }

    /// The monic denominator (highest power first) of θ's first N entries
    /// (module docs); always stable.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] if `theta_den` has not N entries or a
    /// coefficient is not finite and > 0 (|θ| beyond ~308).
    pub fn den_from_theta(&self, theta_den: &[f64]) -> Result<Vec<f64>, IdentError> {
        if theta_den.len() != self.poles {
            return Err(IdentError::InvalidOption {
                name: "denominator parameters",
                value: theta_den.len() as f64,
                requirement: "one per pole",
            });
        }
        let mut den = Poly::constant(1.0);
        let mut i = 0;
        while i + 1 < self.poles {
            let (a1, a2) = (10f64.powf(theta_den[i]), 10f64.powf(theta_den[i + 1]));
            den = &den * &Poly::new(vec![1.0, a1, a2]);
            i += 2;
        }
        if self.poles % 2 == 1 {
            den = &den * &Poly::new(vec![1.0, 10f64.powf(theta_den[self.poles - 1])]);
        }
        let c = den.coeffs().to_vec();
        if c.len() != self.poles + 1 || c.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(IdentError::InvalidOption {
                name: "denominator parameter (log10 of a factor coefficient)",
                value: theta_den.iter().fold(0.0f64, |m, t| m.max(t.abs())),
                requirement: "small enough that every coefficient is finite and > 0",
            });
        }
        Ok(c)
    }

    /// θ's denominator part for a denominator of degree N (any leading
    /// coefficient), or `None` if it is not asymptotically stable (or its
    /// roots cannot be computed).
    #[must_use]
    pub fn theta_from_den(&self, den: &[f64]) -> Option<Vec<f64>> {
        let p = Poly::new(den.to_vec());
        if p.degree() != self.poles || p.is_zero() {
            return None;
        }
        let roots = p.roots().ok()?;
        if roots.iter().any(|z| z.re >= 0.0) {
            return None;
        }
        let mut real: Vec<f64> = Vec::new();
        let mut quads: Vec<(f64, f64)> = Vec::new();
        let mut complex: Vec<_> = roots
            .iter()
            .filter(|z| z.im.abs() > 1e-12 * z.norm())
            .collect();
        complex.sort_by(|a, b| a.im.total_cmp(&b.im));
        for z in roots.iter().filter(|z| z.im.abs() <= 1e-12 * z.norm()) {
            real.push(z.re);
        }
        // Conjugate pairs: the upper halves, each s² − 2Re(z)s + |z|².
        for z in complex.iter().filter(|z| z.im > 0.0) {
            quads.push((-2.0 * z.re, z.norm_sqr()));
        }
        if 2 * quads.len() != complex.len() {
            return None;
        }
        real.sort_by(f64::total_cmp);
        let mut it = real.chunks_exact(2);
        for pair in &mut it {
            quads.push((-(pair[0] + pair[1]), pair[0] * pair[1]));
        }
        let lone = it.remainder().first().copied();
        let mut theta = Vec::with_capacity(self.poles);
        for (a1, a2) in quads {
            theta.push(a1.log10());
            theta.push(a2.log10());
        }
        if let Some(p) = lone {
            theta.push((-p).log10());
        }
        (theta.len() == self.poles && theta.iter().all(|t| t.is_finite())).then_some(theta)
    }

    /// Box bounds on θ's denominator part for poles in [ω_min, ω_max]
    /// (rad/s): each quadratic's (a₁, a₂) in [ω_min, 2ω_max] × [ω_min²,
    /// ω_max²] and the linear factor's root in [ω_min, ω_max], as log₁₀.
    /// Returns (lower, upper).
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless 0 < ω_min < ω_max, finite.
    pub fn den_bounds(
        &self,
        w_min_rad_s: f64,
        w_max_rad_s: f64,
    ) -> Result<(Vec<f64>, Vec<f64>), IdentError> {
        check_pole_band(w_min_rad_s, w_max_rad_s)?;
        let (lo, hi) = (w_min_rad_s.log10(), w_max_rad_s.log10());
        let mut lower = Vec::with_capacity(self.poles);
        let mut upper = Vec::with_capacity(self.poles);
        for _ in 0..self.poles / 2 {
            lower.extend([lo, 2.0 * lo]);
            upper.extend([(2.0 * w_max_rad_s).log10(), 2.0 * hi]);
        }
        if self.poles % 2 == 1 {
            lower.push(lo);
            upper.push(hi);
        }
        Ok((lower, upper))
    }

    /// The model of θ = (θ_den, b) (module docs).
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] for a θ of the wrong length or with
    /// non-finite entries.
    pub fn model(&self, theta: &[f64]) -> Result<LinearModel, IdentError> {
        if theta.len() != self.n_params() {
            return Err(IdentError::InvalidOption {
                name: "parameter vector length",
                value: theta.len() as f64,
                requirement: "poles + zeros + 1",
            });
        }
        let den = self.den_from_theta(&theta[..self.poles])?;
        LinearModel::new(theta[self.poles..].to_vec(), den, self.delay_samples)
    }

    /// The regressors φ_0..φ_M of θ_den for the input `r`: ŷ(k) = Σ_i b_i
    /// φ_i(k) for every numerator b (φ_i is the response of
    /// s^{M−i}/den(s), delayed K samples, from `x0`). Returned as M + 1
    /// columns of r's length.
    ///
    /// # Errors
    /// As [`den_from_theta`](Self::den_from_theta), and
    /// [`IdentError::Lti`] if the discretisation fails.
    pub fn regressors(
        &self,
        theta_den: &[f64],
        r: &[f64],
        ts_s: f64,
        x0: InitialState,
    ) -> Result<Vec<Vec<f64>>, IdentError> {
        let den = self.den_from_theta(theta_den)?;
        let states = state_trajectory(&den, self.delay_samples, r, ts_s, x0)?;
        let n = self.poles;
        let m = self.zeros;
        // b_i multiplies s^{M−i}: state index N − 1 − (M − i).
        Ok((0..=m)
            .map(|i| states.iter().map(|x| x[n - 1 - m + i]).collect())
            .collect())
    }
}

/// A linear model P(s)·e^{−sKT} ready to simulate (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Numerator, highest power first.
    pub num: Vec<f64>,
    /// Denominator, highest power first (degree 1..=4).
    pub den: Vec<f64>,
    /// Input delay K, samples.
    pub delay_samples: usize,
}

impl LinearModel {
    /// num/den (highest power first) with K samples of input delay.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless `den` has degree 1..=4 with a
    /// nonzero leading coefficient, `num` is non-empty with degree ≤ deg
    /// den (proper), and every coefficient is finite.
    pub fn new(num: Vec<f64>, den: Vec<f64>, delay_samples: usize) -> Result<Self, IdentError> {
        let bad = |name, value: f64, requirement| IdentError::InvalidOption {
            name,
            value,
            requirement,
        };
        if let Some(&x) = num.iter().chain(&den).find(|x| !x.is_finite()) {
            return Err(bad("model coefficient", x, "finite"));
        }
        let order = den.len().saturating_sub(1);
        if den.first().is_none_or(|&d| d == 0.0) || !(1..=MAX_POLES).contains(&order) {
            return Err(bad(
                "denominator degree",
                order as f64,
                "between 1 and 4 with a nonzero leading coefficient",
            ));
        }
        if num.is_empty() || num.len() > den.len() {
            return Err(bad(
                "numerator length",
                num.len() as f64,
                "1 to deg den + 1 (a proper model)",
            ));
        }
        Ok(Self {
            num,
            den,
            delay_samples,
        })
    }

    /// A transfer function with a delay of `delay_s` seconds, which must be
    /// a whole number of samples of `ts_s` (to a relative 10⁻⁹).
    ///
    /// # Errors
    /// As [`new`](Self::new); [`IdentError::InvalidOption`] for a negative
    /// or fractional delay or a bad `ts_s`.
    pub fn from_tf(plant: &Tf, delay_s: f64, ts_s: f64) -> Result<Self, IdentError> {
        check_ts(ts_s)?;
        let k = delay_s / ts_s;
        let whole = k.round();
        if !(delay_s >= 0.0 && delay_s.is_finite())
            || (k - whole).abs() > WHOLE_SAMPLES_TOL * whole.max(1.0)
        {
            return Err(IdentError::InvalidOption {
                name: "delay (s)",
                value: delay_s,
                requirement: "finite, >= 0 and a whole number of samples",
            });
        }
        Self::new(
            plant.num().coeffs().to_vec(),
            plant.den().coeffs().to_vec(),
            whole as usize,
        )
    }

    /// The rational part P(s) (without the delay).
    ///
    /// # Errors
    /// [`IdentError::Lti`] (cannot happen for a validated model).
    pub fn tf(&self) -> Result<Tf, IdentError> {
        Ok(Tf::new(self.num.clone(), self.den.clone())?)
    }

    /// The order N.
    #[must_use]
    pub fn order(&self) -> usize {
        self.den.len() - 1
    }

    /// The delay in seconds at sample time `ts_s`.
    #[must_use]
    pub fn delay_s(&self, ts_s: f64) -> f64 {
        self.delay_samples as f64 * ts_s
    }

    /// ŷ for the input `r` sampled every `ts_s` seconds, from `x0`
    /// (module docs; `Auto` unresolved starts from zero).
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] for a bad `ts_s` or a steady state
    /// asked of a model with a pole at s = 0; [`IdentError::Lti`] if the
    /// discretisation fails.
    pub fn simulate(&self, r: &[f64], ts_s: f64, x0: InitialState) -> Result<Vec<f64>, IdentError> {
        check_ts(ts_s)?;
        match self.order() {
            1 => run::<1>(self, r, ts_s, x0),
            2 => run::<2>(self, r, ts_s, x0),
            3 => run::<3>(self, r, ts_s, x0),
            _ => run::<4>(self, r, ts_s, x0),
        }
    }
}

fn check_ts(ts_s: f64) -> Result<(), IdentError> {
    if ts_s.is_finite() && ts_s > 0.0 {
        Ok(())
    } else {
        Err(IdentError::InvalidOption {
            name: "sample time (s)",
            value: ts_s,
            requirement: "finite and > 0",
        })
    }
}

/// The initial state of the canonical form of `den` and the input held
/// before the record.
fn start<const N: usize>(
    den: &[f64],
    r: &[f64],
    x0: InitialState,
) -> Result<([f64; N], f64), IdentError> {
    let mut x = [0.0; N];
    if x0 != InitialState::SteadyState {
        return Ok((x, 0.0));
    }
    let r0 = r.first().copied().unwrap_or(0.0);
    let last = den[N];
    if last == 0.0 {
        return Err(IdentError::InvalidOption {
            name: "initial state",
            value: 0.0,
            requirement: "a model without a pole at s = 0 to start from a steady state",
        });
    }
    x[N - 1] = r0 * den[0] / last;
    Ok((x, r0))
}

/// The delayed input of sample k: r(k − K), or the value held before the
/// record.
#[inline]
fn delayed(r: &[f64], k: usize, delay: usize, before: f64) -> f64 {
    if k >= delay { r[k - delay] } else { before }
}

fn run<const N: usize>(
    m: &LinearModel,
    r: &[f64],
    ts_s: f64,
    x0: InitialState,
) -> Result<Vec<f64>, IdentError> {
    let mut sys = DiscreteSiso::<N>::zoh_tf(&m.num, &m.den, ts_s)?;
    let (x, before) = start::<N>(&m.den, r, x0)?;
    sys.set_state(x);
    Ok((0..r.len())
        .map(|k| sys.step(delayed(r, k, m.delay_samples, before)))
        .collect())
}

/// States x(k) (padded to 4) of the canonical form of `den` driven by
/// r(k − K), from `x0`.
fn state_trajectory(
    den: &[f64],
    delay: usize,
    r: &[f64],
    ts_s: f64,
    x0: InitialState,
) -> Result<Vec<[f64; MAX_POLES]>, IdentError> {
    fn go<const N: usize>(
        den: &[f64],
        delay: usize,
        r: &[f64],
        ts_s: f64,
        x0: InitialState,
    ) -> Result<Vec<[f64; MAX_POLES]>, IdentError> {
        let mut sys = DiscreteSiso::<N>::zoh_tf(&[1.0], den, ts_s)?;
        let (x, before) = start::<N>(den, r, x0)?;
        sys.set_state(x);
        Ok((0..r.len())
            .map(|k| {
                let mut out = [0.0; MAX_POLES];
                out[..N].copy_from_slice(sys.state());
                sys.step(delayed(r, k, delay, before));
                out
            })
            .collect())
    }
    check_ts(ts_s)?;
    match den.len() - 1 {
        1 => go::<1>(den, delay, r, ts_s, x0),
        2 => go::<2>(den, delay, r, ts_s, x0),
        3 => go::<3>(den, delay, r, ts_s, x0),
        _ => go::<4>(den, delay, r, ts_s, x0),
    }
}

/// One record of a cross-validation: excitation r and output y (L/min),
/// sampled every `ts_s` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IoRecord<'a> {
    /// Excitation r(k).
    pub r: &'a [f64],
    /// Measured output y(k).
    pub y: &'a [f64],
    /// Sample time, s.
    pub ts_s: f64,
}

/// One candidate's row of the cross-validation table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateScore {
    /// The structure.
    pub structure: ModelStructure,
    /// Mean validation fit (%) over every pair (fit on i, validate on
    /// j ≠ i) whose fit succeeded; `None` if none did.
    pub mean_fit_percent: Option<f64>,
    /// The worst validation fit of those pairs, %.
    pub min_fit_percent: Option<f64>,
    /// `fit_percent[i][j]`: the model fitted on record i, validated on
    /// record j (`None` on the diagonal and where the fit on i failed).
    pub fit_percent: Vec<Vec<Option<f64>>>,
    /// Records whose fit failed (with the error's message), by index.
    pub failures: Vec<(usize, String)>,
}

/// The outcome of [`cross_validate`]: the table and the choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StructureSelection {
    /// Every candidate, in the order given.
    pub table: Vec<CandidateScore>,
    /// Index (into `table`) of the best score.
    pub best: usize,
    /// Index of the chosen candidate: the fewest parameters within
    /// `margin_percent` of the best.
    pub chosen: usize,
    /// The parsimony margin used, percentage points of fit.
    pub margin_percent: f64,
}

impl StructureSelection {
    /// The chosen structure.
    #[must_use]
    pub fn chosen_structure(&self) -> ModelStructure {
        self.table[self.chosen].structure
    }
}

/// Default parsimony margin of [`cross_validate`], percentage points of
/// NRMSE fit: a model with more parameters is preferred only if its mean
/// validation fit is higher by more than this.
pub const DEFAULT_MARGIN_PERCENT: f64 = 0.5;

/// Chooses a structure by cross-validation (module docs): `fit(s, rec)`
/// fits structure `s` to one record (the fit driver's job); each fit is
/// validated on every other record from the initial state
/// [`InitialState::Auto`] resolves for it. Fits run in parallel (rayon),
/// the table is in the order of `candidates` whatever the thread count.
///
/// # Errors
/// [`IdentError::TooFewSamples`] for fewer than 2 records (signal
/// `"records"`), [`IdentError::NoExperiments`] for no candidates,
/// [`IdentError::InvalidOption`] for a negative or non-finite margin,
/// [`IdentError::LengthMismatch`], [`IdentError::NotFinite`] or
/// [`IdentError::TooFewSamples`] for a record's r or y, and
/// [`IdentError::InvalidOption`] (name `"fit"`) if no candidate could be
/// fitted to any record.
pub fn cross_validate<F>(
    records: &[IoRecord<'_>],
    candidates: &[ModelStructure],
    margin_percent: f64,
    fit: F,
) -> Result<StructureSelection, IdentError>
where
    F: Fn(&ModelStructure, &IoRecord<'_>) -> Result<LinearModel, IdentError> + Sync,
{
    if records.len() < 2 {
        return Err(IdentError::TooFewSamples {
            signal: "records",
            found: records.len(),
            needed: 2,
        });
    }
    if candidates.is_empty() {
        return Err(IdentError::NoExperiments);
    }
    if !(margin_percent.is_finite() && margin_percent >= 0.0) {
        return Err(IdentError::InvalidOption {
            name: "margin (%)",
            value: margin_percent,
            requirement: "finite and >= 0",
        });
    }
    for rec in records {
        if rec.r.len() != rec.y.len() {
            return Err(IdentError::LengthMismatch {
                input: "r",
                input_len: rec.r.len(),
                output: "y",
                output_len: rec.y.len(),
            });
        }
        check_signal("r", rec.r, 2)?;
        check_signal("y", rec.y, 2)?;
        check_ts(rec.ts_s)?;
    }
    let pairs: Vec<(usize, usize)> = (0..candidates.len())
        .flat_map(|c| (0..records.len()).map(move |i| (c, i)))
        .collect();
    // One fit per (candidate, record), validated on every other record.
    let rows: Vec<Result<Vec<Option<f64>>, String>> = pairs
        .par_iter()
        .map(|&(c, i)| {
            let model = fit(&candidates[c], &records[i]).map_err(|e| e.to_string())?;
            Ok(records
                .iter()
                .enumerate()
                .map(|(j, rec)| (j != i).then(|| validation_fit(&model, rec)).flatten())
                .collect())
        })
        .collect();
    let mut table = Vec::with_capacity(candidates.len());
    for (c, chunk) in rows.chunks(records.len()).enumerate() {
        let mut fit_percent = Vec::with_capacity(records.len());
        let mut failures = Vec::new();
        for (i, row) in chunk.iter().enumerate() {
            match row {
                Ok(v) => fit_percent.push(v.clone()),
                Err(msg) => {
                    failures.push((i, msg.clone()));
                    fit_percent.push(vec![None; records.len()]);
                }
            }
        }
        let values: Vec<f64> = fit_percent.iter().flatten().flatten().copied().collect();
        let mean_fit_percent =
            (!values.is_empty()).then(|| values.iter().sum::<f64>() / values.len() as f64);
        let min_fit_percent = values.iter().copied().reduce(f64::min);
        table.push(CandidateScore {
            structure: candidates[c],
            mean_fit_percent,
            min_fit_percent,
            fit_percent,
            failures,
        });
    }
    let scored = || {
        table
            .iter()
            .enumerate()
            .filter_map(|(i, row)| row.mean_fit_percent.map(|s| (i, s)))
    };
    let (best, best_score) = scored()
        .reduce(|a, b| if b.1 > a.1 { b } else { a })
        .ok_or(IdentError::InvalidOption {
            name: "fit",
            value: 0.0,
            requirement: "to succeed for at least one candidate and record",
        })?;
    let (chosen, _) = scored()
        .filter(|&(_, s)| s >= best_score - margin_percent)
        .reduce(|a, b| {
            let (sa, sb) = (&table[a.0].structure, &table[b.0].structure);
            let key = |s: &ModelStructure| s.n_params();
            let better = key(sb) < key(sa)
                || (key(sb) == key(sa)
                    && match b.1.total_cmp(&a.1) {
                        std::cmp::Ordering::Greater => true,
                        std::cmp::Ordering::Equal => sb.delay_samples < sa.delay_samples,
                        std::cmp::Ordering::Less => false,
                    });
            if better { b } else { a }
        })
        .unwrap_or((best, best_score));
    Ok(StructureSelection {
        table,
        best,
        chosen,
        margin_percent,
    })
}

/// The NRMSE fit (%) of `model` on `rec`, `None` if the simulation or the
/// metric fails (a constant y, say).
fn validation_fit(model: &LinearModel, rec: &IoRecord<'_>) -> Option<f64> {
    let x0 = InitialState::Auto.resolve(rec.r, rec.y);
    let y_model = model.simulate(rec.r, rec.ts_s, x0).ok()?;
    let m: DynamicsMetrics = dynamics_metrics(rec.y, &y_model, rec.r).ok()?;
    Some(m.fit_percent)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn theta_round_trips_through_the_denominator() {
        // (s + 1)(s² + 4s + 8)(s + 3): two real roots pair into one
        // quadratic (s² + 4s + 3), the complex pair is the other.
        let s = ModelStructure::new(4, 1, 0).unwrap();
        let den = Poly::new(vec![1.0, 1.0]);
        let den = &(&den * &Poly::new(vec![1.0, 4.0, 8.0])) * &Poly::new(vec![1.0, 3.0]);
        let theta = s.theta_from_den(den.coeffs()).unwrap();
        let back = s.den_from_theta(&theta).unwrap();
        for (a, b) in back.iter().zip(den.coeffs()) {
            assert!(
                (a - b).abs() < 1e-12 * b.abs().max(1.0),
                "{back:?} vs {den:?}"
            );
        }
        // Odd order keeps one real root alone.
        let s3 = ModelStructure::new(3, 0, 0).unwrap();
        let den3 = &Poly::new(vec![1.0, 2.0]) * &Poly::new(vec![1.0, 1.0, 5.0]);
        let t3 = s3.theta_from_den(den3.coeffs()).unwrap();
        assert!((t3[2] - 2f64.log10()).abs() < 1e-12, "{t3:?}");
        assert!(s3.theta_from_den(&[1.0, -1.0, 1.0, 1.0]).is_none());
    }

    #[test]
    fn every_theta_is_stable() {
        let s = ModelStructure::new(4, 2, 0).unwrap();
        let mut state = 0x5EED_u64;
        for _ in 0..200 {
            let theta: Vec<f64> = (0..4)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 8.0
                })
                .collect();
            let den = s.den_from_theta(&theta).unwrap();
            let tf = Tf::new([1.0], den).unwrap();
            assert!(tf.is_stable().unwrap(), "{theta:?}");
        }
    }

    #[test]
    fn rejects_bad_structures() {
        assert!(ModelStructure::new(0, 0, 0).is_err());
        assert!(ModelStructure::new(5, 0, 0).is_err());
        assert!(ModelStructure::new(2, 2, 0).is_err());
        assert_eq!(ModelStructure::all_up_to(4, 2).unwrap().len(), 30);
        assert!(LinearModel::new(vec![1.0, 0.0, 0.0], vec![1.0, 1.0], 0).is_err());
        assert!(LinearModel::new(vec![1.0], vec![0.0, 1.0], 0).is_err());
        let p = Tf::new([1.0], [1.0, 1.0]).unwrap();
        assert_eq!(LinearModel::from_tf(&p, 0.3, 0.1).unwrap().delay_samples, 3);
        assert!(LinearModel::from_tf(&p, 0.25, 0.1).is_err());
    }
}
