//! The H∞ norm `‖G‖∞ = sup_ω σ_max(G(jω))` of stable systems and the L∞
//! norm (the same supremum without the stability requirement), by a
//! level-set method with local refinement, not a frequency grid.
//!
//! # Method
//! The engine (`level_set`) is the Bruinsma–Steinbuch iteration with
//! a refinement of every interval it finds:
//!
//! 1. Lower bound `γ_lb` from `ω = 0`, `ω = ∞` and the pole frequencies
//!    `|p|`, `|Im p|` (Bruinsma–Steinbuch's initial guess), improved by a
//!    local refinement around every resonant pole (`ζ < 1/√2`), above the
//!    largest pole if the supremum so far is at `ω = ∞`, and (SISO, where a
//!    gain costs ~30 ns) around the best finite candidate. These only raise
//!    the lower bound; the certificate is the level set below. They matter
//!    where the Hamiltonian is ill-conditioned: slow modes of realizations
//!    whose poles span many decades, and levels just above `σ_max(D)`.
//! 2. At the level `γ = γ_lb·(1 + 2·tol)` find every frequency where a
//!    singular value of `G(jω)` equals `γ`: these are the imaginary-axis
//!    eigenvalues `jω` of the Hamiltonian `H(γ)`.
//! 3. None: `γ` is an upper bound, stop ([`HinfStop::NoCrossing`]).
//!    Otherwise evaluate the gain at every crossing and between
//!    consecutive crossings; every point above `γ` lies in an interval of
//!    the super-level set, which contains a local maximum: refine it to
//!    machine precision (SISO: Brent's root finder on `d/dω log|G(jω)|`;
//!    MIMO: Brent's minimiser on `−σ_max`). `γ_lb` becomes the largest
//!    refined peak; go to 2. If no test point exceeds `γ` the crossings are
//!    rounding artefacts of a double root at the current peak: stop
//!    ([`HinfStop::RoundingLimited`]).
//!
//! Every reported value is an evaluated gain `σ_max(G(jω*))` at the
//! reported frequency, so it is a lower bound up to the rounding of one
//! frequency-response evaluation; the refinement makes it agree with the
//! true norm to a few ulps in practice, independently of `tol`.
//!
//! Each iteration ends with a strictly larger `γ_lb` (by at least the
//! factor `1 + 2·tol`) or stops; `max_iter` caps it
//! ([`LtiError::NotConverged`]). Convergence is quadratic (Boyd–
//! Balakrishnan); with the refinements it takes 1–2 level sets in practice.
//!
//! **SISO transfer functions** use the equivalent scalar level set: with
//! `G = N/D` and `x = ω²`, `|N(jω)|² = P(x)` and `|D(jω)|² = Q(x)` are real
//! polynomials and the crossings at level `γ` are the nonnegative real
//! roots of `R(x) = P(x) − γ²·Q(x)`. These are exactly the imaginary-axis
//! eigenvalues `±j√x` of the Hamiltonian of any minimal realization
//! (`det(sI − H(γ))` is proportional to `N(s)N(−s) − γ²D(s)D(−s)`, an even
//! polynomial in `s` whose value at `s = jω` is `R(ω²)`), found from an
//! `n×n` companion matrix instead of a `2n×2n` Hamiltonian.
//!
//! **Discrete time** is mapped to continuous time by the bilinear map
//! `z = (1 + s)/(1 − s)`, which takes the unit circle onto the imaginary
//! axis (`e^{jθ} ↔ jν`, `ν = tan(θ/2)`) and preserves the norm; the gain is
//! always evaluated on the original system, at `z = e^{jω·dt}`.
//!
//! Frequencies are scaled by the geometric mean of the pole magnitudes
//! before the polynomial or Hamiltonian is formed; eigenvalue problems go
//! through [`crate::eigenvalues`] (balanced, capped, never hangs).
//!
//! # References
//! - N. A. Bruinsma, M. Steinbuch, "A fast algorithm to compute the H∞-norm
//!   of a transfer function matrix", Systems & Control Letters 14 (1990)
//!   287–293.
//! - S. Boyd, V. Balakrishnan, "A regularity result for the singular values
//!   of a transfer matrix and a quadratically convergent algorithm for
//!   computing its L∞-norm", Systems & Control Letters 15 (1990) 1–7.

mod hamiltonian;
pub(crate) mod refine;
mod siso;

use num_complex::Complex64;

use crate::domain::{boundary_margin, least_stable};
use crate::poly::bilinear_coeffs;
use crate::stability::Stability;
use crate::{LtiError, Ss, Tf};

/// Options of [`hinf_norm`] and [`linf_norm`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfOptions {
    /// Relative tolerance of the level-set certificate: the iteration stops
    /// when the level `γ_lb·(1 + 2·tol)` has no crossing. Default `1e-12`.
    /// Must lie in `[ε, 0.1]`. It bounds the certified gap; the reported
    /// value itself is refined to machine precision regardless.
    pub tol: f64,
    /// Maximum number of level sets. Default `50`; 2–3 are typical.
    pub max_iter: usize,
    /// Relative width of the stability boundary: a continuous pole with
    /// `|Re p| ≤ boundary_tol·|p|` (or `p = 0`), or a discrete pole with
    /// `||p| − 1| ≤ boundary_tol`, counts as *on* the boundary. Default
    /// `1e-12`. Must lie in `[0, 1e-3]`.
    pub boundary_tol: f64,
}

impl Default for HinfOptions {
    /// `tol = 1e-12`, `max_iter = 50`, `boundary_tol = 1e-12`.
    fn default() -> Self {
        Self {
            tol: 1e-12,
            max_iter: 50,
            boundary_tol: 1e-12,
        }
    }
}

impl HinfOptions {
    fn validate(&self) -> Result<(), LtiError> {
        if !(self.tol.is_finite() && (f64::EPSILON..=0.1).contains(&self.tol)) {
            return Err(LtiError::InvalidOption {
                name: "tol",
                value: self.tol,
                requirement: "in [2.2e-16, 0.1]",
            });
        }
        if self.max_iter == 0 {
            return Err(LtiError::InvalidOption {
                name: "max_iter",
                value: 0.0,
                requirement: "at least 1",
            });
        }
        if !(self.boundary_tol.is_finite() && (0.0..=1e-3).contains(&self.boundary_tol)) {
            return Err(LtiError::InvalidOption {
                name: "boundary_tol",
                value: self.boundary_tol,
                requirement: "in [0, 1e-3]",
            });
        }
        Ok(())
    }
}

/// Why the level-set iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HinfStop {
    /// The level `upper_bound` has no crossing: certified.
    NoCrossing,
    /// Crossings were found at `upper_bound` but the gain exceeds it at
    /// none of them nor between them: they are rounding artefacts of the
    /// double root at the current peak, which is within rounding of the
    /// norm.
    RoundingLimited,
}

/// An H∞ or L∞ norm with where it peaks and how it was certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// The norm: `σ_max(G)` evaluated at `peak_rad_s`.
    pub value: f64,
    /// Frequency of the peak in rad/s. `f64::INFINITY` in continuous time
    /// when the supremum is approached as ω → ∞ (then `value = σ_max(D)`);
    /// in `[0, π/dt]` in discrete time.
    pub peak_rad_s: f64,
    /// The last level tested, `value ≤ norm ≤ upper_bound` (see
    /// [`HinfStop`]); `upper_bound / value − 1 ≤ 2·tol`.
    pub upper_bound: f64,
    /// Number of level sets (Hamiltonian or polynomial eigenvalue
    /// problems) solved.
    pub iterations: usize,
    /// Why the iteration stopped.
    pub stop: HinfStop,
}

/// The H∞ norm of a stable state-space system (continuous or discrete,
/// SISO or MIMO).
///
/// # Errors
/// [`LtiError::Unstable`] or [`LtiError::PoleOnBoundary`] (with the least
/// stable pole) if the system is not strictly stable,
/// [`LtiError::InvalidOption`], [`LtiError::NotConverged`],
/// [`LtiError::EigenNoConvergence`].
///
/// # Example
/// ```
/// use ehvs_lti::{hinf_norm, DMatrix, HinfOptions, Ss};
/// // 1/(s + 1): ‖G‖∞ = 1 at ω = 0 (MATLAB, python-control tests).
/// let g = Ss::new(
///     DMatrix::from_element(1, 1, -1.0),
///     DMatrix::from_element(1, 1, 1.0),
///     DMatrix::from_element(1, 1, 1.0),
///     DMatrix::from_element(1, 1, 0.0),
/// ).unwrap();
/// let n = hinf_norm(&g, &HinfOptions::default()).unwrap();
/// assert!((n.value - 1.0).abs() < 1e-15);
/// assert_eq!(n.peak_rad_s, 0.0);
/// ```
pub fn hinf_norm(sys: &Ss, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
    opts.validate()?;
    let poles = sys.poles()?;
    check_poles(&poles, sys.dt(), opts.boundary_tol, true)?;
    hamiltonian::norm(sys, &poles, opts)
}

/// The L∞ norm `sup_ω σ_max(G(jω))` of a state-space system without a
/// stability requirement (the H∞ norm when the system is stable).
///
/// # Errors
/// [`LtiError::PoleOnBoundary`] if a pole lies on the imaginary axis (unit
/// circle): the norm is infinite; otherwise as [`hinf_norm`].
pub fn linf_norm(sys: &Ss, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
    opts.validate()?;
    let poles = sys.poles()?;
    check_poles(&poles, sys.dt(), opts.boundary_tol, false)?;
    hamiltonian::norm(sys, &poles, opts)
}

/// The H∞ norm of a stable SISO transfer function (continuous or
/// discrete), through the scalar level set (see the module docs).
/// Stability is decided by [`Tf::stability`] (Routh or Schur–Cohn in
/// interval arithmetic), not by the computed poles.
///
/// # Errors
/// [`LtiError::StabilityUndecided`] when rounding leaves stability open;
/// otherwise as [`hinf_norm`].
///
/// # Example
/// ```
/// use ehvs_lti::{hinf_norm_tf, HinfOptions, Tf};
/// // ω_n²/(s² + 2ζω_n s + ω_n²) with ζ = 0.1: peak 1/(2ζ√(1−ζ²)).
/// let z = 0.1_f64;
/// let g = Tf::new([1.0], [1.0, 2.0 * z, 1.0]).unwrap();
/// let n = hinf_norm_tf(&g, &HinfOptions::default()).unwrap();
/// let want = 1.0 / (2.0 * z * (1.0 - z * z).sqrt());
/// assert!((n.value - want).abs() < 1e-14 * want);
/// assert!((n.peak_rad_s - (1.0 - 2.0 * z * z).sqrt()).abs() < 1e-14);
/// ```
pub fn hinf_norm_tf(sys: &Tf, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
    opts.validate()?;
    let poles = sys.poles()?;
    match sys.stability()? {
        Stability::Stable => {}
        // The computed poles only name the offender (and tell the boundary
        // from the outside); they do not decide.
        Stability::Unstable => {
            check_poles(&poles, sys.dt(), opts.boundary_tol, true)?;
            return Err(LtiError::Unstable {
                pole: least_stable(&poles, sys.dt()).unwrap_or_default(),
            });
        }
        Stability::Undecided => {
            return Err(LtiError::StabilityUndecided {
                pole: least_stable(&poles, sys.dt()).unwrap_or_default(),
            });
        }
    }
    siso::norm(sys, &poles, opts)
}

/// The L∞ norm of a SISO transfer function without a stability
/// requirement.
///
/// # Errors
/// As [`linf_norm`].
pub fn linf_norm_tf(sys: &Tf, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
    opts.validate()?;
    let poles = sys.poles()?;
    // Certified stable: no pole on the boundary, whatever the computed
    // poles say.
    if sys.stability()? != Stability::Stable {
        check_poles(&poles, sys.dt(), opts.boundary_tol, false)?;
    }
    siso::norm(sys, &poles, opts)
}

impl Tf {
    /// [`hinf_norm_tf`] as a method.
    ///
    /// # Errors
    /// As [`hinf_norm_tf`].
    pub fn hinf_norm(&self, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
        hinf_norm_tf(self, opts)
    }

    /// [`linf_norm_tf`] as a method.
    ///
    /// # Errors
    /// As [`linf_norm_tf`].
    pub fn linf_norm(&self, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
        linf_norm_tf(self, opts)
    }
}

impl Ss {
    /// [`hinf_norm`] as a method.
    ///
    /// # Errors
    /// As [`hinf_norm`].
    pub fn hinf_norm(&self, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
        hinf_norm(self, opts)
    }

    /// [`linf_norm`] as a method.
    ///
    /// # Errors
    /// As [`linf_norm`].
    pub fn linf_norm(&self, opts: &HinfOptions) -> Result<HinfNorm, LtiError> {
        linf_norm(self, opts)
    }
}

/// Where a pole lies relative to the stability boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Region {
    Stable,
    Boundary,
    Unstable,
}

fn region(p: Complex64, dt: Option<f64>, btol: f64) -> Region {
    let m = boundary_margin(p, dt);
    // The boundary's width: relative to |p| in continuous time, absolute
    // on the unit circle.
    let width = match dt {
        None => btol * p.norm(),
        Some(_) => btol,
    };
    if m.abs() <= width {
        Region::Boundary
    } else if m < 0.0 {
        Region::Stable
    } else {
        Region::Unstable
    }
}

/// `Err` for boundary poles always and for unstable poles if
/// `need_stable`. For H∞ the least stable offender is reported.
fn check_poles(
    poles: &[Complex64],
    dt: Option<f64>,
    btol: f64,
    need_stable: bool,
) -> Result<(), LtiError> {
    if !need_stable {
        return match poles
            .iter()
            .find(|&&p| region(p, dt, btol) == Region::Boundary)
        {
            Some(&pole) => Err(LtiError::PoleOnBoundary { pole }),
            None => Ok(()),
        };
    }
    let worst = poles
        .iter()
        .filter(|&&p| region(p, dt, btol) != Region::Stable)
        .max_by(|a, b| boundary_margin(**a, dt).total_cmp(&boundary_margin(**b, dt)));
    match worst {
        None => Ok(()),
        Some(&pole) if region(pole, dt, btol) == Region::Boundary => {
            Err(LtiError::PoleOnBoundary { pole })
        }
        Some(&pole) => Err(LtiError::Unstable { pole }),
    }
}

/// One level-set problem: the engine sees frequencies `ν ≥ 0` (scaled,
/// continuous-equivalent; `∞` allowed) and gains.
pub(crate) trait LevelSetProblem {
    /// Gain `σ_max` at `ν` (evaluated on the original system).
    fn gain(&mut self, nu: f64) -> Result<f64, LtiError>;
    /// Appends the frequencies `ν ≥ 0` where some singular value equals
    /// `gamma` (near-real candidates included; order irrelevant).
    fn crossings(&mut self, gamma: f64, out: &mut Vec<f64>) -> Result<(), LtiError>;
    /// Maximises the gain on `[lo, hi]` from the interior point `nu0` with
    /// gain `g0`; returns the best `(ν, gain)` found.
    fn refine(&mut self, lo: f64, hi: f64, nu0: f64, g0: f64) -> Result<(f64, f64), LtiError>;
    /// Initial candidate frequencies (`0`, `∞`, pole frequencies).
    fn initial_candidates(&self, out: &mut Vec<f64>);
    /// Brackets `(lo, ν₀, hi)` around resonant poles to refine before the
    /// first level set.
    fn initial_brackets(&self, out: &mut Vec<(f64, f64, f64)>);
    /// Whether gain evaluations are cheap enough (compared with one
    /// eigenvalue problem) to also refine the best finite nonzero initial
    /// candidate on `[ν/4, 4ν]` before the first level set.
    fn cheap_gain(&self) -> bool;
    /// `ν` in rad/s of the original system.
    fn to_rad_s(&self, nu: f64) -> f64;
}

/// The best point so far.
#[derive(Debug, Clone, Copy)]
struct Best {
    nu: f64,
    g: f64,
}

impl Best {
    fn offer(&mut self, nu: f64, g: f64) {
        if g > self.g {
            self.nu = nu;
            self.g = g;
        }
    }
}

/// A frequency where the engine compares the gain with the level (step 3
/// of the module docs), given by its place among the sorted crossings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TestPoint {
    /// Crossing `j` itself.
    Crossing(usize),
    /// The midpoint of crossings `j` and `j + 1`.
    Between(usize),
}

impl TestPoint {
    /// The test points of `k` sorted crossings in ascending order: crossing
    /// 0, between 0 and 1, crossing 1, …, crossing `k − 1`.
    fn all(k: usize) -> impl Iterator<Item = Self> {
        (0..k).flat_map(move |j| {
            std::iter::once(Self::Crossing(j)).chain((j + 1 < k).then_some(Self::Between(j)))
        })
    }

    /// `(ν, lo, hi)`: the point and the bracket a refinement from it
    /// searches. A crossing is bracketed by its neighbours (below the first:
    /// half of it; above the last: twice it, or 1 if it is 0); a midpoint
    /// (geometric, arithmetic from 0) by its two crossings.
    fn bracket(self, cross: &[f64]) -> (f64, f64, f64) {
        match self {
            Self::Crossing(j) => {
                let c = cross[j];
                let lo = if j > 0 { cross[j - 1] } else { 0.5 * c };
                let hi = if j + 1 < cross.len() {
                    cross[j + 1]
                } else if c > 0.0 {
                    2.0 * c
                } else {
                    1.0
                };
                (c, lo, hi)
            }
            Self::Between(j) => {
                let (a, b) = (cross[j], cross[j + 1]);
                let mid = if a > 0.0 {
                    (a * b).sqrt()
                } else {
                    0.5 * (a + b)
                };
                (mid, a, b)
            }
        }
    }
}

/// The level-set engine (see the module docs).
pub(crate) fn level_set<P: LevelSetProblem>(
    p: &mut P,
    opts: &HinfOptions,
) -> Result<HinfNorm, LtiError> {
    let mut cand = Vec::with_capacity(16);
    p.initial_candidates(&mut cand);
    let mut best = Best { nu: 0.0, g: -1.0 };
    // The best candidate strictly inside (0, ∞), for the optional
    // pre-refinement.
    let mut inner = Best { nu: 0.0, g: -1.0 };
    for &nu in &cand {
        let g = p.gain(nu)?;
        best.offer(nu, g);
        if nu > 0.0 && nu.is_finite() {
            inner.offer(nu, g);
        }
    }
    let mut brackets = Vec::with_capacity(8);
    p.initial_brackets(&mut brackets);
    for &(lo, nu0, hi) in &brackets {
        let g0 = p.gain(nu0)?;
        best.offer(nu0, g0);
        if g0 > 0.0 {
            let (nu, g) = p.refine(lo, hi, nu0, g0)?;
            best.offer(nu, g);
        }
    }
    // Supremum so far at ν = ∞ (σ_max(D)): a level just above it makes
    // R = DᵀD − γ²I nearly singular and the Hamiltonian useless for
    // crossings there, so look above the largest pole frequency directly
    // (the gain can exceed σ_max(D) far above the poles and decay to it).
    if best.nu.is_infinite() && best.g > 0.0 {
        let top = cand
            .iter()
            .copied()
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold(1.0_f64, f64::max);
        let nu0 = 8.0 * top;
        let g0 = p.gain(nu0)?;
        best.offer(nu0, g0);
        let (nu, g) = p.refine(top, 1e8 * top, nu0, g0)?;
        best.offer(nu, g);
    }
    if p.cheap_gain() && inner.g > 0.0 {
        let (nu, g) = p.refine(0.25 * inner.nu, 4.0 * inner.nu, inner.nu, inner.g)?;
        best.offer(nu, g);
    }
    if best.g <= 0.0 {
        // The zero system.
        return Ok(HinfNorm {
            value: 0.0,
            peak_rad_s: 0.0,
            upper_bound: 0.0,
            iterations: 0,
            stop: HinfStop::NoCrossing,
        });
    }
    let mut cross: Vec<f64> = Vec::with_capacity(16);
    for it in 1..=opts.max_iter {
        let level = best.g * (1.0 + 2.0 * opts.tol);
        cross.clear();
        p.crossings(level, &mut cross)?;
        cross.retain(|v| v.is_finite());
        cross.sort_by(f64::total_cmp);
        cross.dedup_by(|a, b| a.to_bits() == b.to_bits());
        let finish = |p: &P, best: &Best, stop| HinfNorm {
            value: best.g,
            peak_rad_s: p.to_rad_s(best.nu),
            upper_bound: level,
            iterations: it,
            stop,
        };
        if cross.is_empty() {
            return Ok(finish(p, &best, HinfStop::NoCrossing));
        }
        let mut improved = false;
        for point in TestPoint::all(cross.len()) {
            let (t, lo, hi) = point.bracket(&cross);
            let g = p.gain(t)?;
            best.offer(t, g);
            if g > level {
                let (nu, gr) = p.refine(lo, hi, t, g)?;
                best.offer(nu, gr);
                improved = true;
            }
        }
        if !improved {
            return Ok(finish(p, &best, HinfStop::RoundingLimited));
        }
    }
    Err(LtiError::NotConverged {
        iterations: opts.max_iter,
        lower_bound: best.g,
    })
}

/// Geometric mean of the nonzero pole magnitudes (1 if there are none):
/// the frequency scale of the level-set problems.
pub(crate) fn frequency_scale(poles: &[Complex64]) -> f64 {
    let mut s = 0.0;
    let mut k = 0usize;
    for p in poles {
        let m = p.norm();
        if m > 0.0 && m.is_finite() {
            s += m.ln();
            k += 1;
        }
    }
    if k == 0 { 1.0 } else { (s / k as f64).exp() }
}

/// `⌊log2 |x|⌋` of a finite nonzero `x` (subnormals included).
pub(crate) fn exponent2(x: f64) -> i64 {
    let bits = x.abs().to_bits();
    let e = ((bits >> 52) & 0x7ff) as i64;
    if e == 0 {
        // Subnormal: 2^-1074 · mantissa.
        let m = bits & ((1 << 52) - 1);
        -1074 + (63 - i64::from(m.leading_zeros()))
    } else {
        e - 1023
    }
}

/// `x·2^e`, exact unless the result over- or underflows: the factor is
/// applied in steps that each stay inside the doubles, moving
/// monotonically towards the result.
pub(crate) fn scale2(mut x: f64, mut e: i64) -> f64 {
    const STEP: i64 = 1000;
    let big = f64::from_bits(((1023 + STEP) as u64) << 52);
    let small = f64::from_bits(((1023 - STEP) as u64) << 52);
    while e > STEP && x.is_finite() && x != 0.0 {
        x *= big;
        e -= STEP;
    }
    while e < -STEP && x != 0.0 {
        x *= small;
        e += STEP;
    }
    if e == 0 {
        x
    } else {
        // |e| <= 1000: one exact power of two.
        x * f64::from_bits(((1023 + e) as u64) << 52)
    }
}

/// `c_i·σ^i·2^(−E)` with `σ = m·2^k` (`c` lowest power first; `m = 1`,
/// `k = 0` for no frequency scaling) and `E`, the largest
/// `⌊log2 |c_i·σ^i|⌋`, so that the result's largest magnitude lies in
/// `[1, 2)`. `σ^i` is formed as `m^i` (repeated products) times `2^(k·i)`,
/// so no intermediate over- or underflows and, where `c_i·σ^i` is a normal
/// double, the result is exactly a power of two times it. An all-zero `c`
/// gives itself and `E = 0`.
pub(crate) fn normalise2(c: &[f64], m: f64, k: i64) -> (Vec<f64>, i64) {
    let mut f = 1.0;
    let cm: Vec<f64> = c
        .iter()
        .map(|&v| {
            let r = v * f;
            f *= m;
            r
        })
        .collect();
    let top = cm
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0 && v.is_finite())
        .map(|(i, v)| exponent2(*v) + k * i as i64)
        .max();
    match top {
        None => (cm, 0),
        Some(e) => (
            cm.iter()
                .enumerate()
                .map(|(i, &v)| scale2(v, k * i as i64 - e))
                .collect(),
            e,
        ),
    }
}

/// A SISO transfer function as both level-set engines see it: its
/// continuous equivalent (itself, or the bilinear image s = (z − 1)/(z + 1)
/// of a discrete one), with the frequency scaled by `1/σ` and numerator and
/// denominator each scaled to a largest coefficient in `[1, 2)`:
/// `G_c(jσν) = 2^gain_log2 · ns(jν)/ds(jν)`. The powers of `σ` are formed
/// without over- or underflow ([`normalise2`]), so neither the
/// coefficients' magnitudes nor the frequency scale reach the squares
/// `|N|²`, `|D|²` of the level set (which overflowed near 1e160 and
/// underflowed below 1e-81 rad/s); in the ordinary range the polynomials
/// are exactly powers of two times the unnormalised ones.
pub(crate) struct ScaledSiso {
    /// Numerator in the scaled variable, lowest power first, normalised.
    pub ns: Vec<f64>,
    /// Denominator in the scaled variable, lowest power first, normalised.
    pub ds: Vec<f64>,
    /// `log2` of the gain the normalisation took out.
    pub gain_log2: i64,
    /// Poles of the continuous equivalent (unscaled).
    pub poles_c: Vec<Complex64>,
    /// The frequency scale σ ([`frequency_scale`] of `poles_c`).
    pub sigma: f64,
    /// `round(log2 σ)`.
    pub sigma_log2: i64,
}

impl ScaledSiso {
    /// Numerator and denominator (highest power first, as stored), the
    /// system's sample time and its poles.
    pub(crate) fn new(num: &[f64], den: &[f64], dt: Option<f64>, poles: &[Complex64]) -> Self {
        let n = den.len() - 1;
        let (num0, a0) = normalise2(num, 1.0, 0);
        let (den0, b0) = normalise2(den, 1.0, 0);
        // Continuous-equivalent polynomials, lowest power first.
        let (nc, dc, poles_c): (Vec<f64>, Vec<f64>, Vec<Complex64>) = match dt {
            None => (
                num0.iter().rev().copied().collect(),
                den0.iter().rev().copied().collect(),
                poles.to_vec(),
            ),
            Some(_) => (
                bilinear_coeffs(&num0, n),
                bilinear_coeffs(&den0, n),
                poles.iter().map(|&z| bilinear_pole(z)).collect(),
            ),
        };
        let sigma = frequency_scale(&poles_c);
        let k = sigma.log2().round() as i64;
        let m = scale2(sigma, -k);
        let (ns, en) = normalise2(&nc, m, k);
        let (ds, ed) = normalise2(&dc, m, k);
        Self {
            ns,
            ds,
            gain_log2: a0 - b0 + en - ed,
            poles_c,
            sigma,
            sigma_log2: k,
        }
    }
}

/// The natural frequency `u` (ω in rad/s, or θ = ω·dt) of the scaled
/// frequency `ν`: `σν` in continuous time, `2·atan(σν)` in discrete time
/// (`dt = Some(_)`).
pub(crate) fn u_of_nu(sigma: f64, dt: Option<f64>, nu: f64) -> f64 {
    match dt {
        None => sigma * nu,
        Some(_) => 2.0 * (sigma * nu).atan(),
    }
}

/// The inverse of [`u_of_nu`].
pub(crate) fn nu_of_u(sigma: f64, dt: Option<f64>, u: f64) -> f64 {
    match dt {
        None => u / sigma,
        Some(_) => (0.5 * u).tan() / sigma,
    }
}

/// `ν` in rad/s of the original system (`ν = ∞` is the Nyquist frequency
/// in discrete time).
pub(crate) fn nu_to_rad_s(sigma: f64, dt: Option<f64>, nu: f64) -> f64 {
    match dt {
        None => sigma * nu,
        Some(dt) => {
            if nu.is_infinite() {
                std::f64::consts::PI / dt
            } else {
                2.0 * (sigma * nu).atan() / dt
            }
        }
    }
}

/// Refinement brackets `(lo, ν₀, hi)` (scaled by `1/σ`) around the
/// continuous-equivalent poles with damping `ζ = −Re p/|p| < 1/√2` (those
/// whose second-order section has a resonant peak): `ν₀ = |p|`,
/// `[|p|·(1 − 4ζ)⁺, |p|·(1 + 4ζ)]`. Refining them first starts the level set
/// at (or above) every resonant peak, so that no crossing has to be seen
/// on an ill-conditioned Hamiltonian at a slow mode.
pub(crate) fn resonance_brackets(
    poles_c: &[Complex64],
    sigma: f64,
    out: &mut Vec<(f64, f64, f64)>,
) {
    for p in poles_c {
        let m = p.norm();
        if p.im <= 0.0 || !(m > 0.0 && m.is_finite()) {
            continue;
        }
        let z = (-p.re / m).max(0.0);
        if z >= std::f64::consts::FRAC_1_SQRT_2 {
            continue;
        }
        let w = m / sigma;
        out.push((w * (1.0 - 4.0 * z).max(0.0), w, w * (1.0 + 4.0 * z)));
    }
}

/// The continuous-equivalent pole of a discrete pole under
/// `z = (1 + s)/(1 − s)`: `s = (z − 1)/(z + 1)`.
pub(crate) fn bilinear_pole(z: Complex64) -> Complex64 {
    crate::tf::cdiv(z - 1.0, z + 1.0)
}
