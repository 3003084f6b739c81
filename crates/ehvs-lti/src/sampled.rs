//! The certified supremum over the Nyquist band of a continuous weight
//! times a discrete transfer function,
//!
//! ```text
//! γ = sup_{0 < ω < π/T} |W(jω)·F(e^{jωT})|,
//! ```
//!
//! with `W` a continuous rational function and `F` a discrete one with
//! sample time `T` (`F` may be any proper rational function of `z`, e.g. a
//! sampled sensitivity with `K` samples of delay). This is how a weighted
//! constraint designed in continuous time (`‖W_S S‖∞ < 1`) is judged on the
//! loop that actually runs: the weight stays the continuous `W(jω)` at the
//! physical frequency, the loop is the sampled one.
//!
//! No one-variable polynomial describes `|W(jω)F(e^{jωT})|²` (it mixes `ω`
//! and `cos ωT`), so the level-set machinery of [`crate::hinf`] does not
//! apply; the supremum is certified by branch and bound instead.
//!
//! # Method
//! With `ν = ωT/π ∈ [0, 1]` write `g(ν) = |W F|² = A(ν)/B(ν)` with
//!
//! ```text
//! A = P_W(ν²)·P_F(y),   B = Q_W(ν²)·Q_F(y),   y = sin²(πν/2) ∈ [0, 1],
//! ```
//!
//! where `P_W(ν²) = |N_W(jΩν)|²`, `Q_W = |D_W|²` (`Ω = π/T`) are real
//! polynomials in `ν²`, and `P_F(y) = |N_F(e^{jπν})|²`, `Q_F = |D_F|²` are
//! real polynomials in `y`, built from the expansion of `N_F`, `D_F` about
//! `z = 1` (`abs2_discrete`; its coefficients `N^{(k)}(1)/k!` summed with
//! error-free transformations). The variable `y` (not `cos θ`) and the
//! expansion about `z = 1` keep the small values near DC accurate, where
//! the loops' integrators put their zeros (`|e^{jθ} − 1|² = 4y` exactly)
//! and their slow poles: a polynomial in `cos θ` from the autocorrelation
//! of the coefficients loses up to 8 digits there. For `ν > 1/2` the same
//! construction about `z = −1` (in `u = 1 − y`, from `N(−z)`) is used, so
//! poles or zeros near the Nyquist frequency keep theirs too.
//!
//! 1. **Lower bound.** `g` is evaluated on a grid (33 uniform points and a
//!    geometric sequence towards `ν = 0`), and the best grid maxima (and a
//!    maximum just inside either end) are refined to machine precision by
//!    Brent's root finder on the sign of `g' ∝ A'B − AB'`. The best value
//!    is `γ_lb`, at the peak `ν*`.
//! 2. **Certificate.** At the level `L = (γ_lb(1 + tol))²`, it is proved
//!    that `h = A − L·B ≤ 0` on `[0, 1]`, hence `g ≤ L` (as `B ≥ 0`), by
//!    branch and bound over boxes of `ν`. On a box `[a, b]` expanded about
//!    a point `m` (its midpoint, or `ν*`), Taylor's theorem gives for every
//!    `ν` in the box, `t = ν − m`, `ξ, ξ' ∈ [a, b]`:
//!    - `h(ν) = h(m) + h'(m)t + ½h''(ξ)t²`, so
//!      `sup h ≤ sup_t h(m) + h'(m)t + ½K₂t²` with `K₂ ≥ h''` on the box;
//!    - `h(ν) = h(m) + h'(m)t + ½h''(m)t² + ⅙h'''(ξ')t³`, and on `|t| ≤ τ`
//!      `⅙|h'''|·|t|³ ≤ ⅙K₃τ·t²`, so
//!      `sup h ≤ sup_t h(m) + h'(m)t + ½(h''(m) + K₃τ/3)t²`, `K₃ ≥ |h'''|`.
//!
//!    Both are quadratics in `t`, maximised in closed form (at the vertex
//!    when concave); the smaller bound is used, and a box whose bound is
//!    `≤ 0` is settled. Otherwise the box is split: in halves, or, if it
//!    holds `ν*`, into a central box of half its width expanded about `ν*`
//!    and the two sides. Expanded about the peak, `h'(m) ≈ 0` and
//!    `h''(m) < 0`, and the second bound settles the central box as soon
//!    as `τ < 3|h''|/K₃`, a width set by the curvature, independent of
//!    `tol` (the paper's loops: 15–55 boxes for any `tol ≤ 1e-6`).
//! 3. A point with `g > γ_lb(1 + tol)` (the midpoint, or the vertex of an
//!    unsettled box's quadratic model) is refined as in 1 and raises
//!    `γ_lb`, `ν*` and `L`; boxes settled before stay settled (`h`
//!    decreases in `L`).
//! 4. Where the point enclosure of `g` itself reaches `L` (the coefficients'
//!    conditioning, not the box width, limits the certificate), `L` is
//!    raised just above that enclosure and the search goes on:
//!    [`SupStop::RoundingLimited`], with the gap that was achievable.
//!
//! # What is exact, what is bounded, and why the bound holds
//! - `h(m)`, `h'(m)`, `h''(m)` and the enclosures of `h''`, `h'''` over the
//!   box are computed in interval arithmetic with outward rounding
//!   (`interval.rs`, outward-rounded): every coefficient of `P_W, Q_W, P_F, Q_F`, their
//!   Taylor coefficients about the box's point (the enclosures over the box
//!   are centered forms of these), the products and chain rules,
//!   `Ω = π/T` (π enclosed between two binary64 numbers) and the arguments
//!   `ν²`, `y`, `u`, `sin πν` are intervals containing the exact values for
//!   the **given binary64 coefficients** of `W` and `F`. The certificate is
//!   therefore a proof about those rational functions; errors made before
//!   (e.g. in a ZOH discretisation, 1e-15–1e-11 relative in the loops of
//!   the tests) are not part of it.
//! - The assumptions: the platform's `sin` is within 2 ulps of the true
//!   value (glibc documents ≤ 1 ulp on x86-64; results are widened by `4ε`
//!   relative plus the argument's own rounding), and `f64::mul_add` is a
//!   correctly rounded fused multiply-add (IEEE 754; used once per call for
//!   the error-free products).
//! - `upper_bound` is then a proven upper bound of `γ`: the maximum of the
//!   final level `√L` and of an interval bound `√(A/B)` over every box not
//!   settled by a Taylor bound (boxes left at [`SupStop::MaxIterations`],
//!   boxes too narrow to split at [`SupStop::RoundingLimited`]; possibly
//!   `+∞`); at [`SupStop::Certified`] it is `√L`. `value` is a proven lower
//!   bound: the interval enclosure of `|W F|` at `peak_rad_s`, rounded
//!   down. Certified means `upper_bound/value − 1 ≤ tol` plus the width of
//!   that point enclosure (1e-16–1e-13 in the tests).
//! - A pole of `F` on the unit circle, or of `W` on the imaginary axis
//!   inside the band, makes `γ` infinite: reported as
//!   [`SupStop::Unbounded`] (both bounds `+∞`) when the search reaches it.
//!
//! # Limits
//! At fast sampling the coefficients of a sampled loop in `z` crowd near
//! `z = 1`; with the accurate expansion above the paper's loop is still
//! certified at `T = 0.1 ms` (50–170 boxes), but the certificate is about
//! the given coefficients, whose own rounding (from the discretisation)
//! then moves the supremum by up to ~1e-11 relative. Degrees of `W` and
//! `F` are limited to 24.
//!
//! # Cost
//! For the paper's loops (`W_S·S_d`, `W_T·T_d`, `F` of degree 4) at
//! `T = 0.1 s` a call settles in 38 and 24 boxes; the criterion figures are in the `ehvs` crate's
//! `benches/design.rs` (`sampled/…`).
//!
//! # References
//! - R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval
//!   Analysis*, SIAM 2009, ch. 6–7 (Taylor / mean-value forms, branch and
//!   bound for global optimisation).
//! - E. Hansen, G. W. Walster, *Global Optimization Using Interval
//!   Analysis*, 2nd ed., Marcel Dekker 2004, ch. 12.

use std::f64::consts::{FRAC_PI_2, PI};

use crate::hinf::refine::zeroin;
use crate::interval::{Iv, down, ipoly, up};
use crate::{LtiError, Tf};

/// Options of [`weighted_sampled_sup`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupOptions {
    /// Relative gap of the certificate: stop when `sup ≤ γ_lb·(1 + tol)`
    /// is proved. Default `1e-10`. Must lie in `[1e-14, 0.1]`.
    pub tol: f64,
    /// Maximum number of boxes examined. Default `20_000` (the paper's
    /// loops need fewer than 100).
    pub max_iter: usize,
}

impl Default for SupOptions {
    /// `tol = 1e-10`, `max_iter = 20_000`.
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_iter: 20_000,
        }
    }
}

impl SupOptions {
    fn validate(&self) -> Result<(), LtiError> {
        if !(self.tol.is_finite() && (1e-14..=0.1).contains(&self.tol)) {
            return Err(LtiError::InvalidOption {
                name: "tol",
                value: self.tol,
                requirement: "in [1e-14, 0.1]",
            });
        }
        if self.max_iter == 0 {
            return Err(LtiError::InvalidOption {
                name: "max_iter",
                value: 0.0,
                requirement: "at least 1",
            });
        }
        Ok(())
    }
}

/// Why the branch and bound stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupStop {
    /// Every box was settled at the level `upper_bound`: the gap
    /// `upper_bound/value − 1` is `tol` plus the width of the point
    /// enclosure at the peak.
    Certified,
    /// `max_iter` boxes were examined; `upper_bound` also covers the boxes
    /// left, by a cruder interval bound.
    MaxIterations,
    /// Every box was settled, but somewhere the point enclosure of `|W F|`
    /// itself reached the level (the coefficients' conditioning, not the
    /// search, limits the certificate), so the level was raised above it,
    /// or a box too narrow to split was covered by the cruder interval
    /// bound: `upper_bound` is proven, the gap exceeds `tol`.
    RoundingLimited,
    /// The supremum is infinite (a pole on the stability boundary inside
    /// the band): both bounds are `+∞`.
    Unbounded,
}

/// A certified supremum with where it peaks and how it was certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupBound {
    /// Proven lower bound: `|W(jω)F(e^{jωT})|` at `ω = peak_rad_s` is at
    /// least this (interval evaluation, rounded down).
    pub value: f64,
    /// Proven upper bound of the supremum over `0 < ω < π/T`.
    pub upper_bound: f64,
    /// Frequency of the best point found, rad/s, in `[0, π/T]` (`π/T`
    /// when the supremum is approached at the Nyquist frequency, `0` when
    /// at DC).
    pub peak_rad_s: f64,
    /// Boxes examined.
    pub iterations: usize,
    /// Why the search stopped.
    pub stop: SupStop,
}

/// An uncertified estimate of the supremum ([`WeightedSampled::estimate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakEstimate {
    /// `|W(jω)F(e^{jωT})|` at `peak_rad_s` (binary64).
    pub value: f64,
    /// Where, rad/s, in `[0, π/T]`.
    pub peak_rad_s: f64,
}

/// `sup_{0 < ω < π/T} |W(jω)·F(e^{jωT})|` for a continuous `w` and a
/// discrete `f` (sample time `T`), certified (see the module docs).
///
/// # Errors
/// [`LtiError::WrongDomain`] unless `w` is continuous and `f` discrete,
/// [`LtiError::InvalidOption`] for options out of range or `f` of degree
/// above 24.
///
/// # Example
/// ```
/// use ehvs_lti::{SupOptions, SupStop, Tf, weighted_sampled_sup};
/// // W = 1 and F = 0.5/(z − 0.5): the peak 1 is at DC.
/// let w = Tf::gain(1.0)?;
/// let f = Tf::discrete([0.5], [1.0, -0.5], 0.1)?;
/// let s = weighted_sampled_sup(&w, &f, &SupOptions::default())?;
/// assert_eq!(s.stop, SupStop::Certified);
/// assert!(s.value <= 1.0 && 1.0 <= s.upper_bound && s.upper_bound - s.value < 1e-9);
/// // A rising weight (s + 1)/(0.01s + 1) on the same F: at the Nyquist
/// // frequency π/T = 31.4 rad/s, |W| = 30.1 and |F| = 1/3.
/// let w = Tf::new([1.0, 1.0], [0.01, 1.0])?;
/// let s = weighted_sampled_sup(&w, &f, &SupOptions::default())?;
/// let nyq = std::f64::consts::PI / 0.1;
/// assert!((s.peak_rad_s - nyq).abs() < 1e-12);
/// let want = w.freq_response(nyq).norm() / 3.0;
/// assert!(s.value <= want * (1.0 + 1e-15) && want <= s.upper_bound);
/// # Ok::<(), ehvs_lti::LtiError>(())
/// ```
pub fn weighted_sampled_sup(w: &Tf, f: &Tf, opts: &SupOptions) -> Result<SupBound, LtiError> {
    WeightedSampled::new(w, f)?.sup(opts)
}

/// `|P(x)|²`-type factor: a polynomial in its variable (`ν²` or `y`) as
/// intervals, with the midpoints of it and of its derivative for fast
/// evaluation. Highest power first.
#[derive(Debug, Clone)]
struct Factor {
    p: Vec<Iv>,
    pm: Vec<f64>,
    d1m: Vec<f64>,
}

impl Factor {
    fn new(p: Vec<Iv>) -> Self {
        Self {
            pm: ipoly::mids(&p),
            d1m: ipoly::mids(&ipoly::derivative(&p)),
            p,
        }
    }
}

/// The power of two nearest `1/max |coefficient|` (1 for the zero
/// polynomial): multiplying by it is exact.
fn pow2_scale(p: &[Iv]) -> f64 {
    let m = p.iter().fold(0.0_f64, |m, c| m.max(c.mag()));
    if m > 0.0 && m.is_finite() {
        2.0_f64.powi(-(m.log2().round() as i32))
    } else {
        1.0
    }
}

/// Horner on `f64` coefficients.
#[inline(always)]
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().fold(0.0, |acc, &k| acc * x + k)
}

/// `|N(jΩν)|²` as an interval polynomial in `X = ν²` (highest power
/// first), `N` highest power first, `Ω` an interval.
fn abs2_continuous(n_desc: &[f64], omega: Iv) -> Vec<Iv> {
    // e_k = n_k Ω^k, lowest power first.
    let mut e = Vec::with_capacity(n_desc.len());
    let mut pw = Iv::point(1.0);
    for &c in n_desc.iter().rev() {
        e.push(Iv::point(c) * pw);
        pw = pw.mul_nonneg(omega);
    }
    // N(jΩν) = E(X) + jν·O(X): E = Σ e_{2i}(−X)^i, O = Σ e_{2i+1}(−X)^i.
    let even: Vec<Iv> = e
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(i, &v)| if i % 2 == 0 { v } else { -v })
        .rev()
        .collect();
    let odd: Vec<Iv> = e
        .iter()
        .skip(1)
        .step_by(2)
        .enumerate()
        .map(|(i, &v)| if i % 2 == 0 { v } else { -v })
        .rev()
        .collect();
    let ee = ipoly::mul(&even, &even);
    if odd.is_empty() {
        return ee;
    }
    // X·O²: append a zero constant term.
    let mut xoo = ipoly::mul(&odd, &odd);
    xoo.push(Iv::point(0.0));
    ipoly::add(&ee, &xoo)
}

/// Largest degree of the discrete factor: the binomial and Chebyshev
/// coefficients of `abs2_discrete` stay exact integers in binary64 up to
/// here.
const MAX_DISCRETE_DEGREE: usize = 24;

/// `C(j, k)` for `j, k ≤ 24` (exact integers in binary64).
static BINOM: [[f64; MAX_COEFFS]; MAX_COEFFS] = binomials();

const fn binomials() -> [[f64; MAX_COEFFS]; MAX_COEFFS] {
    let mut t = [[0.0; MAX_COEFFS]; MAX_COEFFS];
    let mut j = 0;
    while j < MAX_COEFFS {
        t[j][0] = 1.0;
        t[j][j] = 1.0;
        let mut k = 1;
        while k < j {
            t[j][k] = t[j - 1][k - 1] + t[j - 1][k];
            k += 1;
        }
        j += 1;
    }
    t
}

/// Coefficients of the Chebyshev polynomials `T_m(s)`, lowest power first,
/// `m ≤ 24` (exact integers in binary64).
static CHEBYSHEV: [[f64; MAX_COEFFS]; MAX_COEFFS] = chebyshev();

const fn chebyshev() -> [[f64; MAX_COEFFS]; MAX_COEFFS] {
    let mut t = [[0.0; MAX_COEFFS]; MAX_COEFFS];
    t[0][0] = 1.0;
    t[1][1] = 1.0;
    let mut m = 2;
    while m < MAX_COEFFS {
        let mut i = 0;
        while i < MAX_COEFFS {
            let mut v = -t[m - 2][i];
            if i > 0 {
                v += 2.0 * t[m - 1][i - 1];
            }
            t[m][i] = v;
            i += 1;
        }
        m += 1;
    }
    t
}

/// `Σ_j w_j n_j` for small exact integer weights `w_j`, enclosed to about
/// one ulp of the result however much the terms cancel: every product is
/// split exactly (`w·n = p + e`, the error by a fused multiply-add) and the
/// parts summed by Ogita–Rump–Oishi's `Sum2` (TwoSum with the errors
/// accumulated), whose error is at most `u·|s| + γ²_{m−1}·Σ|x_i|` for `m`
/// summands `x_i` (`u = 2⁻⁵³`, `γ_k = ku/(1 − ku)`).
///
/// Reference: T. Ogita, S. M. Rump, S. Oishi, "Accurate sum and dot
/// product", SIAM J. Sci. Comput. 26 (2005) 1955–1988,
/// doi:10.1137/030601818 (Algorithm 4.4 and Proposition 4.5).
fn accurate_dot(terms: impl Iterator<Item = (f64, f64)>) -> Iv {
    let mut s = 0.0_f64;
    let mut c = 0.0_f64;
    let mut abs = 0.0_f64;
    let mut m = 0usize;
    let mut add = |x: f64, s: &mut f64, c: &mut f64| {
        let t = *s + x;
        let z = t - *s;
        *c += (*s - (t - z)) + (x - z);
        *s = t;
        abs += x.abs();
        m += 1;
    };
    for (w, n) in terms {
        let p = w * n;
        let e = w.mul_add(n, -p);
        add(p, &mut s, &mut c);
        add(e, &mut s, &mut c);
    }
    let r = s + c;
    if !(r.is_finite() && abs.is_finite()) {
        return Iv::new(f64::NEG_INFINITY, f64::INFINITY);
    }
    let u = f64::EPSILON / 2.0;
    let g = (m as f64) * u / (1.0 - (m as f64) * u);
    // Doubled for safety; subnormal products add at most m·η.
    let err = up(2.0 * (u * r.abs() + g * g * abs) + (m as f64) * f64::from_bits(1));
    Iv::new(down(r - err), up(r + err))
}

/// `|N(e^{jθ})|²` as an interval polynomial in `y = sin²(θ/2)` (highest
/// power first), `N` highest power first.
///
/// `N` is first expanded about `z = 1`, `N = Σ a_k w^k` with `w = z − 1`
/// (`a_k = Σ_j C(j, k) n_j`). On the circle `w = 2s·e^{jφ}`, `s = sin(θ/2)`,
/// `φ = (θ + π)/2`, `cos φ = −s`, so
/// `|N|² = Σ_{k,l} a_k a_l (2s)^{k+l} cos((k − l)φ)
///       = Σ_k 4^k a_k² y^k + 2 Σ_{k<l} a_k a_l 2^{k+l} (−1)^{l−k} s^{k+l} T_{l−k}(s)`,
/// an even polynomial in `s`. Its low-order coefficients come from the
/// low-order `a_k` directly (the constant term is `N(1)²`), so the small
/// values near DC (integrators, slow poles) keep their relative accuracy.
fn abs2_discrete(n_desc: &[f64]) -> Vec<Iv> {
    let n: Vec<f64> = n_desc.iter().rev().copied().collect();
    let deg = n.len() - 1;
    // a_k = N^{(k)}(1)/k! = Σ_j C(j, k) n_j: cancels heavily near a root
    // at z = 1, so summed accurately (the loops' integrators and slow
    // poles live there).
    let a: Vec<Iv> = (0..=deg)
        .map(|k| accurate_dot((k..=deg).map(|j| (BINOM[j][k], n[j]))))
        .collect();
    let mut out = vec![Iv::point(0.0); deg + 1];
    for k in 0..=deg {
        out[k] = out[k] + a[k].sqr().scale(4.0_f64.powi(k as i32));
        for l in (k + 1)..=deg {
            let m = l - k;
            let sign = if m % 2 == 0 { 1.0 } else { -1.0 };
            let coef = (a[k] * a[l]).scale(sign * 2.0_f64.powi((k + l + 1) as i32));
            for (i, &t) in CHEBYSHEV[m].iter().enumerate().take(m + 1) {
                if t != 0.0 {
                    // s^{k+l+i} with k + l + i even: y^{(k+l+i)/2}.
                    out[(k + l + i) / 2] = out[(k + l + i) / 2] + coef.scale(t);
                }
            }
        }
    }
    out.reverse();
    out
}

/// `[π/2]` and `[π]` enclosed.
const HALF_PI: Iv = Iv::new(FRAC_PI_2, 1.570_796_326_794_896_8);
const PI_IV: Iv = Iv::new(PI, 3.141_592_653_589_793_6);

/// Relative widening of a `sin` result (4ε ≥ 2 ulps).
const SIN_REL: f64 = 4.0 * f64::EPSILON;

/// `sin(π/2·ν)` for `ν ∈ [0, 1]`, enclosed: relative error from the
/// argument (`|arg| ≤ (π/2)·sin`) and from `sin` itself.
fn half_sine(nu: f64) -> Iv {
    let s = (FRAC_PI_2 * nu).sin();
    Iv::new(
        (s - SIN_REL * s).next_down().max(0.0),
        (s + SIN_REL * s).next_up().min(1.0),
    )
}

/// `sin(πν)` for `ν ∈ [0, 1]`, enclosed: the argument's absolute error
/// (≤ 4.5e-16 near π) plus `sin`'s relative one.
fn full_sine(nu: f64) -> Iv {
    let s = (PI * nu).sin();
    let d = SIN_REL * s.abs() + 1e-15;
    Iv::new((s - d).next_down().max(0.0), (s + d).next_up().min(1.0))
}

/// Largest number of coefficients of a factor (degree ≤ 24 in its
/// variable).
const MAX_COEFFS: usize = MAX_DISCRETE_DEGREE + 1;

/// Taylor coefficients `c_k = p^{(k)}(x₀)/k!` of a polynomial about a
/// point `x₀ ≥ 0` (an interval), by repeated synthetic division in a
/// caller's buffer: after the shifts `b[n − k]` holds `c_k`.
struct Taylor<'a> {
    b: &'a [Iv],
    n: usize,
}

impl<'a> Taylor<'a> {
    /// Expands `p` (highest power first, at most [`MAX_COEFFS`]
    /// coefficients) about `x₀`, in `buf`.
    #[inline]
    fn new(p: &[Iv], x0: Iv, buf: &'a mut [Iv; MAX_COEFFS]) -> Self {
        let n = p.len() - 1;
        let b = &mut buf[..=n];
        b.copy_from_slice(p);
        for k in 0..n {
            for i in 1..=(n - k) {
                b[i] = b[i] + b[i - 1].mul_nonneg(x0);
            }
        }
        Self { b, n }
    }

    /// `c_k` (0 above the degree).
    #[inline(always)]
    fn c(&self, k: usize) -> Iv {
        if k <= self.n {
            self.b[self.n - k]
        } else {
            Iv::point(0.0)
        }
    }

    /// `p, p', p''` at `x₀` (the last entry, `p'''`, is not needed there).
    #[inline]
    fn point(&self) -> [Iv; 4] {
        [self.c(0), self.c(1), self.c(2).scale(2.0), Iv::point(0.0)]
    }

    /// The enclosure of `p` alone at `x₀ + δ`, `|δ| ≤ ρ` (as [`Taylor::range`]).
    #[inline]
    fn range0(&self, rho: f64) -> Iv {
        let mut acc = 0.0_f64;
        for k in (1..=self.n).rev() {
            acc = up(up(acc * rho) + self.b[self.n - k].mag());
        }
        let tail = up(acc * rho);
        let c0 = self.b[self.n];
        Iv::new(down(c0.lo - tail), up(c0.hi + tail))
    }

    /// Enclosures of `p, p', p'', p'''` at `x₀ + δ` for every `|δ| ≤ ρ`,
    /// centered forms: `p^{(j)} ∈ j!·(c_j ± Σ_{k>j} C(k, j)|c_k|ρ^{k−j})`
    /// (the tails summed by Horner in `ρ`, every step rounded up).
    #[inline]
    fn range(&self, rho: f64) -> [Iv; 4] {
        let n = self.n;
        let mut tails = [0.0_f64; 4];
        // Horner from the top for the four tails at once.
        for k in (1..=n).rev() {
            let m = self.b[n - k].mag();
            for (j, t) in tails.iter_mut().enumerate().take(k.min(4)) {
                *t = up(up(*t * rho) + up(BINOM[k][j] * m));
            }
        }
        let mut out = [Iv::point(0.0); 4];
        for (j, o) in out.iter_mut().enumerate().take(n + 1) {
            let tail = up(tails[j] * rho);
            let cj = self.b[n - j];
            *o = Iv::new(down(cj.lo - tail), up(cj.hi + tail)).scale([1.0, 1.0, 2.0, 6.0][j]);
        }
        out
    }
}

/// An abscissa `ν` with its sines enclosed: `y = sin²(πν/2)`,
/// `u = 1 − y = sin²(π(1 − ν)/2)` and `S = sin(πν)` (computed once per
/// point; a box reuses its ends').
#[derive(Clone, Copy, Debug)]
struct Node {
    nu: f64,
    y: Iv,
    u: Iv,
    s: Iv,
}

impl Node {
    fn at(nu: f64) -> Self {
        let y = half_sine(nu).sqr();
        // 1 − ν is exact for ν ≥ 1/2 (Sterbenz), where u is small.
        let u = if nu >= 0.5 {
            half_sine(1.0 - nu).sqr()
        } else {
            (Iv::point(1.0) - y).clamp(0.0, 1.0)
        };
        Self {
            nu,
            y,
            u,
            s: full_sine(nu),
        }
    }

    /// Whether the discrete factors are taken about `z = −1` here.
    #[inline(always)]
    fn mirrored(&self) -> bool {
        self.nu > 0.5
    }

    /// The discrete factors' argument: `y`, or `u` when mirrored.
    #[inline(always)]
    fn arg(&self, mirrored: bool) -> Iv {
        if mirrored { self.u } else { self.y }
    }
}

/// A factor's value and first three derivatives in `ν` on an interval
/// (`d3` is only filled on boxes).
#[derive(Clone, Copy)]
struct Jet {
    v: Iv,
    d1: Iv,
    d2: Iv,
    d3: Iv,
}

/// The arguments `X = ν²` and `y = sin²(πν/2)` with the derivatives of
/// `y`: `y' = (π/2)S`, `y'' = (π²/2)C`, `y''' = −(π³/2)S`, `S = sin πν`,
/// `C = cos πν = 1 − 2y`.
#[derive(Clone, Copy)]
struct Args {
    nu: Iv,
    x: Iv,
    y1: Iv,
    y2: Iv,
    y3: Iv,
}

impl Args {
    /// `mirrored`: the discrete argument is `u = 1 − y`, whose
    /// derivatives are those of `y` negated.
    fn new(nu: Iv, y: Iv, s: Iv, mirrored: bool) -> Self {
        let c = Iv::point(1.0) - y.scale(2.0);
        let pi2 = PI_IV.sqr();
        let (y1, y2, y3) = (
            HALF_PI * s,
            (pi2 * c).scale(0.5),
            -((pi2 * PI_IV) * s).scale(0.5),
        );
        let (y1, y2, y3) = if mirrored {
            (-y1, -y2, -y3)
        } else {
            (y1, y2, y3)
        };
        Self {
            nu,
            x: nu.sqr(),
            y1,
            y2,
            y3,
        }
    }

    /// `u = p(ν²)`: `u' = 2νp'`, `u'' = 2p' + 4ν²p''`,
    /// `u''' = 12νp'' + 8ν³p'''`.
    #[inline]
    fn cont(&self, p: [Iv; 4]) -> Jet {
        Jet {
            v: p[0],
            d1: (p[1] * self.nu).scale(2.0),
            d2: p[1].scale(2.0) + (p[2] * self.x).scale(4.0),
            d3: (p[2] * self.nu).scale(12.0) + (p[3] * (self.x * self.nu)).scale(8.0),
        }
    }

    /// `v = q(y(ν))`: `v' = q'y'`, `v'' = q''y'² + q'y''`,
    /// `v''' = q'''y'³ + 3q''y'y'' + q'y'''`.
    #[inline]
    fn disc(&self, q: [Iv; 4]) -> Jet {
        let y1s = self.y1.sqr();
        Jet {
            v: q[0],
            d1: q[1] * self.y1,
            d2: q[2] * y1s + q[1] * self.y2,
            d3: q[3] * (y1s * self.y1) + (q[2] * (self.y1 * self.y2)).scale(3.0) + q[1] * self.y3,
        }
    }
}

/// Derivatives of a product `uv`: `(uv)' = u'v + uv'`,
/// `(uv)'' = u''v + 2u'v' + uv''`, `(uv)''' = u'''v + 3u''v' + 3u'v'' + uv'''`.
#[inline]
fn product(u: Jet, v: Jet) -> Jet {
    Jet {
        v: u.v * v.v,
        d1: u.d1 * v.v + u.v * v.d1,
        d2: u.d2 * v.v + (u.d1 * v.d1).scale(2.0) + u.v * v.d2,
        d3: u.d3 * v.v + (u.d2 * v.d1 + u.d1 * v.d2).scale(3.0) + u.v * v.d3,
    }
}

/// `sup_{τ ∈ [0, t]} slope·τ + ½kτ²` (upper bound, rounded up).
fn quadratic_sup(slope: f64, k: f64, t: f64) -> f64 {
    if k.is_nan() || slope.is_nan() {
        return f64::INFINITY;
    }
    let tt = Iv::point(t);
    let at_end = (Iv::point(slope) * tt + (Iv::point(k) * tt.sqr()).scale(0.5)).hi;
    if k >= 0.0 {
        return at_end.max(0.0);
    }
    if slope <= 0.0 {
        return 0.0;
    }
    // Concave: the vertex τ* = slope/|k| if it lies inside.
    let kk = Iv::point(-k);
    if Iv::point(slope).div(kk).lo >= t {
        at_end
    } else {
        Iv::point(slope).sqr().div(kk.scale(2.0)).hi.max(at_end)
    }
}

/// Splits the box `[a, b]` onto the stack: around the peak `p` if it
/// lies in the box (a central box of half the width expanded about `p`,
/// and what is left on either side), else in halves.
fn split(a: &Node, b: &Node, p: &Node, stack: &mut Vec<(Node, Node, Option<Node>)>) {
    let w = 0.25 * (b.nu - a.nu);
    if p.nu < a.nu || p.nu > b.nu {
        let m = Node::at(0.5 * (a.nu + b.nu));
        stack.push((m, *b, None));
        stack.push((*a, m, None));
        return;
    }
    let (l, r) = (p.nu - w, p.nu + w);
    let left = if l > a.nu { Node::at(l) } else { *a };
    let right = if r < b.nu { Node::at(r) } else { *b };
    if right.nu < b.nu {
        stack.push((right, *b, None));
    }
    if left.nu > a.nu {
        stack.push((*a, left, None));
    }
    stack.push((left, right, Some(*p)));
}

/// `g = |W F|²` prepared for evaluation and certification.
#[derive(Debug, Clone)]
pub struct WeightedSampled {
    /// `P_W, Q_W` in `X = ν²`.
    pw: Factor,
    qw: Factor,
    /// `P_F, Q_F` in `y = sin²(πν/2)`, expanded about `z = 1`.
    pf: Factor,
    qf: Factor,
    /// The same about `z = −1`, in `u = 1 − y` (used for `ν > 1/2`).
    pfm: Factor,
    qfm: Factor,
    /// `π/T`, rad/s (binary64).
    nyquist_rad_s: f64,
    zero: bool,
}

impl WeightedSampled {
    /// Prepares `|W(jω)F(e^{jωT})|²` for a continuous `w` and a discrete
    /// `f` (see the module docs).
    ///
    /// # Errors
    /// As [`weighted_sampled_sup`].
    pub fn new(w: &Tf, f: &Tf) -> Result<Self, LtiError> {
        if w.is_discrete() {
            return Err(LtiError::WrongDomain {
                expected: "continuous-time",
            });
        }
        let Some(ts) = f.dt() else {
            return Err(LtiError::WrongDomain {
                expected: "discrete-time",
            });
        };
        if w.order() > MAX_DISCRETE_DEGREE {
            return Err(LtiError::InvalidOption {
                name: "degree of W",
                value: w.order() as f64,
                requirement: "at most 24",
            });
        }
        if f.order() > MAX_DISCRETE_DEGREE {
            return Err(LtiError::InvalidOption {
                name: "degree of F",
                value: f.order() as f64,
                requirement: "at most 24",
            });
        }
        let omega = PI_IV.div(Iv::point(ts));
        let mut pw = abs2_continuous(w.num().coeffs(), omega);
        let mut qw = abs2_continuous(w.den().coeffs(), omega);
        let mut pf = abs2_discrete(f.num().coeffs());
        let mut qf = abs2_discrete(f.den().coeffs());
        // N(−z): |N(e^{jθ})| = |Ñ(e^{j(θ−π)})| and sin²((θ − π)/2) = u.
        let alternate = |c: &[f64]| -> Vec<f64> {
            let n = c.len() - 1;
            c.iter()
                .enumerate()
                .map(|(i, &v)| if (n - i) % 2 == 1 { -v } else { v })
                .collect()
        };
        let mut pfm = abs2_discrete(&alternate(f.num().coeffs()));
        let mut qfm = abs2_discrete(&alternate(f.den().coeffs()));
        // A common power of two per pair: g is unchanged (exactly), the
        // magnitudes are O(1).
        let kw = pow2_scale(&qw);
        let kf = pow2_scale(&qf);
        for c in pw.iter_mut().chain(qw.iter_mut()) {
            *c = Iv::new(c.lo * kw, c.hi * kw);
        }
        for c in pf.iter_mut().chain(qf.iter_mut()) {
            *c = Iv::new(c.lo * kf, c.hi * kf);
        }
        let kfm = pow2_scale(&qfm);
        for c in pfm.iter_mut().chain(qfm.iter_mut()) {
            *c = Iv::new(c.lo * kfm, c.hi * kfm);
        }
        Ok(Self {
            pw: Factor::new(pw),
            qw: Factor::new(qw),
            pf: Factor::new(pf),
            qf: Factor::new(qf),
            pfm: Factor::new(pfm),
            qfm: Factor::new(qfm),
            nyquist_rad_s: PI / ts,
            zero: w.num().is_zero() || f.num().is_zero(),
        })
    }

    /// The Nyquist frequency `π/T`, rad/s.
    #[must_use]
    pub fn nyquist_rad_s(&self) -> f64 {
        self.nyquist_rad_s
    }

    /// `|W(jω)F(e^{jωT})|` at `w_rad_s ∈ [0, π/T]` (binary64 evaluation,
    /// not a bound).
    #[must_use]
    pub fn gain(&self, w_rad_s: f64) -> f64 {
        self.g(w_rad_s / self.nyquist_rad_s).sqrt()
    }

    /// The discrete factors about `z = 1` or, mirrored, about `z = −1`.
    #[inline(always)]
    fn disc(&self, mirrored: bool) -> (&Factor, &Factor) {
        if mirrored {
            (&self.pfm, &self.qfm)
        } else {
            (&self.pf, &self.qf)
        }
    }

    /// The discrete argument in binary64: `y`, or `u` for `ν > 1/2`.
    fn arg_f64(nu: f64) -> f64 {
        let s = if nu > 0.5 {
            (FRAC_PI_2 * (1.0 - nu)).sin()
        } else {
            (FRAC_PI_2 * nu).sin()
        };
        s * s
    }

    /// `g(ν) = A/B`, binary64.
    fn g(&self, nu: f64) -> f64 {
        self.g_xy(nu * nu, Self::arg_f64(nu), nu > 0.5)
    }

    fn g_xy(&self, x: f64, y: f64, mirrored: bool) -> f64 {
        let (pf, qf) = self.disc(mirrored);
        let a = horner(&self.pw.pm, x) * horner(&pf.pm, y);
        let b = horner(&self.qw.pm, x) * horner(&qf.pm, y);
        if b == 0.0 {
            if a == 0.0 { 0.0 } else { f64::INFINITY }
        } else {
            (a / b).max(0.0)
        }
    }

    /// `A'B − AB'` (the sign of `g'`), binary64.
    fn dsign(&self, nu: f64) -> f64 {
        let x = nu * nu;
        let mirrored = nu > 0.5;
        let (pf, qf) = self.disc(mirrored);
        let y = Self::arg_f64(nu);
        // dy/dν = (π/2) sin πν; du/dν = −dy/dν.
        let ds = 0.5 * PI * (PI * nu).sin() * if mirrored { -1.0 } else { 1.0 };
        let (u, du) = (horner(&self.pw.pm, x), 2.0 * nu * horner(&self.pw.d1m, x));
        let (v, dv) = (horner(&pf.pm, y), ds * horner(&pf.d1m, y));
        let (p, dp) = (horner(&self.qw.pm, x), 2.0 * nu * horner(&self.qw.d1m, x));
        let (q, dq) = (horner(&qf.pm, y), ds * horner(&qf.d1m, y));
        let (a, da) = (u * v, du * v + u * dv);
        let (b, db) = (p * q, dp * q + p * dq);
        da * b - a * db
    }

    /// `A` and `B` with their first two derivatives at the midpoint `m`
    /// and their first three enclosed over the box between `a` and `b`.
    ///
    /// Every factor is expanded about its argument at `m` (Taylor
    /// coefficients by repeated synthetic division, [`Taylor`]); the point
    /// values are the first coefficients, and the box enclosures are the
    /// centered forms `Σ_k C(k, j) c_k δ^{k−j}`, `|δ| ≤ ρ`, whose overestimation
    /// shrinks with the square of the box width (interval Horner's only
    /// linearly). `Err(bound)` when the crude bound `A.hi − level·B.lo`
    /// over the box already settles it (`bound ≤ 0`), before the
    /// derivatives are formed.
    fn jets(
        &self,
        a: &Node,
        m: &Node,
        b: &Node,
        level: Iv,
        bufs: &mut [[Iv; MAX_COEFFS]; 4],
    ) -> Result<[Jet; 4], f64> {
        let x0 = Iv::point(m.nu).sqr();
        let xb = Iv::new(a.nu, b.nu).sqr();
        let mir = m.mirrored();
        let y0 = m.arg(mir);
        // y increases with ν, u decreases.
        let yb = if mir {
            Iv::new(b.u.lo, a.u.hi)
        } else {
            Iv::new(a.y.lo, b.y.hi)
        };
        let rx = up(xb.hi - x0.lo).max(up(x0.hi - xb.lo));
        let ry = up(yb.hi - y0.lo).max(up(y0.hi - yb.lo));
        let (fp, fq) = self.disc(mir);
        let [b0, b1, b2, b3] = bufs;
        let (pw, qw) = (
            Taylor::new(&self.pw.p, x0, b0),
            Taylor::new(&self.qw.p, x0, b1),
        );
        let (pf, qf) = (Taylor::new(&fp.p, y0, b2), Taylor::new(&fq.p, y0, b3));
        // h ≤ A.hi − L·B.lo on the box: enough far below the level.
        let crude = (pw.range0(rx) * pf.range0(ry) - level * (qw.range0(rx) * qf.range0(ry))).hi;
        if crude <= 0.0 {
            return Err(crude);
        }
        // sin πν over the box: it rises to 1 at ν = 1/2 and falls.
        let s = if b.nu <= 0.5 {
            Iv::new(a.s.lo, b.s.hi)
        } else if a.nu >= 0.5 {
            Iv::new(b.s.lo, a.s.hi)
        } else {
            Iv::new(a.s.lo.min(b.s.lo), 1.0)
        };
        let ybox = Iv::new(a.y.lo, b.y.hi);
        let pt = Args::new(Iv::point(m.nu), m.y, m.s, mir);
        let bx = Args::new(Iv::new(a.nu, b.nu), ybox, s, mir);
        Ok([
            product(pt.cont(pw.point()), pt.disc(pf.point())),
            product(pt.cont(qw.point()), pt.disc(qf.point())),
            product(bx.cont(pw.range(rx)), bx.disc(pf.range(ry))),
            product(bx.cont(qw.range(rx)), bx.disc(qf.range(ry))),
        ])
    }

    /// An upper bound of `sup h`, `h = A − level·B`, over the box between
    /// `a` and `b` with midpoint `m`: the smaller of the second-order
    /// Taylor bound (enclosure of `h''` over the box) and the third-order
    /// one (`h''(m)` at the point, enclosure of `h'''` over the box); with
    /// the vertex of the local quadratic model if it lies in the box.
    fn box_bound(
        &self,
        a: &Node,
        m: &Node,
        b: &Node,
        level: Iv,
        bufs: &mut [[Iv; MAX_COEFFS]; 4],
    ) -> (f64, Option<f64>) {
        let [pa, pb, ba, bb] = match self.jets(a, m, b, level, bufs) {
            Ok(j) => j,
            Err(crude) => return (crude, None),
        };
        let h0 = pa.v - level * pb.v;
        let h1 = pa.d1 - level * pb.d1;
        let h2 = pa.d2 - level * pb.d2;
        let k2 = (ba.d2 - level * bb.d2).hi;
        let k3 = (ba.d3 - level * bb.d3).mag();
        let tr = up(b.nu - m.nu);
        let tl = up(m.nu - a.nu);
        let second = quadratic_sup(h1.hi, k2, tr).max(quadratic_sup(-h1.lo, k2, tl));
        // On [0, t]: ½h''(m)τ² + (1/6)|h'''|τ³ ≤ ½(h''(m) + |h'''|t/3)τ², a
        // quadratic again, concave near a peak while t < 3|h''|/|h'''|.
        let keff = |t: f64| up(h2.hi + (Iv::point(k3) * Iv::point(t)).scale(1.0 / 3.0).hi);
        let third = quadratic_sup(h1.hi, keff(tr), tr).max(quadratic_sup(-h1.lo, keff(tl), tl));
        // NaN (from an overflow) never wins a min: fall back to the other.
        let t = if third.is_nan() {
            second
        } else if second.is_nan() {
            third
        } else {
            second.min(third)
        };
        // The vertex of the local quadratic model, where g may exceed the
        // level if the box is not settled: a point worth evaluating.
        let (d1, d2) = (h1.mid(), h2.mid());
        let vertex = (d2 < 0.0)
            .then(|| m.nu - d1 / d2)
            .filter(|v| *v > a.nu && *v < b.nu);
        (up(h0.hi + t), vertex)
    }

    /// A cruder bound of `g` over the box: `A(box).hi / B(box).lo`.
    fn box_upper_g(&self, a: &Node, b: &Node) -> f64 {
        let x = Iv::new(a.nu, b.nu).sqr();
        let mir = 0.5 * (a.nu + b.nu) > 0.5;
        let y = if mir {
            Iv::new(b.u.lo, a.u.hi)
        } else {
            Iv::new(a.y.lo, b.y.hi)
        };
        let (pf, qf) = self.disc(mir);
        let num = ipoly::eval_nonneg(&self.pw.p, x) * ipoly::eval_nonneg(&pf.p, y);
        let den = ipoly::eval_nonneg(&self.qw.p, x) * ipoly::eval_nonneg(&qf.p, y);
        if den.lo > 0.0 {
            num.div(den).hi.max(0.0)
        } else {
            f64::INFINITY
        }
    }

    /// The enclosure of `g` at a node.
    fn g_point(&self, n: &Node) -> Iv {
        let x = Iv::point(n.nu).sqr();
        let mir = n.mirrored();
        let (pf, qf) = self.disc(mir);
        let y = n.arg(mir);
        let num = ipoly::eval_nonneg(&self.pw.p, x) * ipoly::eval_nonneg(&pf.p, y);
        let den = ipoly::eval_nonneg(&self.qw.p, x) * ipoly::eval_nonneg(&qf.p, y);
        if den.lo > 0.0 {
            num.div(den)
        } else {
            Iv::new(0.0, f64::INFINITY)
        }
    }

    /// Refines a local maximum bracketed by `lo < mid < hi` (the signs of
    /// `g'` at the three points decide the bracket); returns the best
    /// `(ν, g)` seen, starting from `(mid, g_mid)`.
    fn refine(&self, lo: f64, mid: f64, hi: f64, g_mid: f64) -> (f64, f64) {
        let dm = self.dsign(mid);
        let bracket = if dm > 0.0 {
            let dh = self.dsign(hi);
            (dh < 0.0).then_some((mid, hi, dm, dh))
        } else if dm < 0.0 {
            let dl = self.dsign(lo);
            (dl > 0.0).then_some((lo, mid, dl, dm))
        } else {
            None
        };
        let mut best = (mid, g_mid);
        if let Some((a, b, fa, fb)) = bracket {
            let r = zeroin(|x| self.dsign(x), a, b, fa, fb, 0.0);
            let gr = self.g(r);
            if gr > best.1 {
                best = (r, gr);
            }
        }
        best
    }

    /// The best of the grid and its refined local maxima, `(ν, g)` (step 1
    /// of the module docs).
    fn grid_peak(&self) -> (f64, f64) {
        const N: usize = 33 + 15;
        let mut grid = [0.0_f64; N];
        for (i, v) in grid.iter_mut().take(33).enumerate() {
            *v = i as f64 / 32.0;
        }
        for (k, v) in grid.iter_mut().skip(33).enumerate() {
            *v = 0.5_f64.powi(k as i32 + 6);
        }
        grid.sort_by(f64::total_cmp);
        let mut vals = [0.0_f64; N];
        for (v, &nu) in vals.iter_mut().zip(&grid) {
            *v = self.g(nu);
        }
        let mut best = (0.0_f64, -1.0_f64);
        let mut maxima: Vec<usize> = Vec::with_capacity(8);
        for i in 0..N {
            if vals[i] > best.1 {
                best = (grid[i], vals[i]);
            }
            if i > 0 && i + 1 < N && vals[i] >= vals[i - 1] && vals[i] >= vals[i + 1] {
                maxima.push(i);
            }
        }
        maxima.sort_by(|&i, &j| vals[j].total_cmp(&vals[i]));
        for &i in maxima.iter().take(3) {
            let r = self.refine(grid[i - 1], grid[i], grid[i + 1], vals[i]);
            if r.1 > best.1 {
                best = r;
            }
        }
        // A maximum at an end of the grid may still lie just inside it
        // (g' of the wrong sign there).
        for (end, next) in [(0, 1), (N - 1, N - 2)] {
            if vals[end] >= vals[next] {
                let (lo, hi) = if end == 0 { (0, 1) } else { (N - 2, N - 1) };
                let (dl, dh) = (self.dsign(grid[lo]), self.dsign(grid[hi]));
                if dl > 0.0 && dh < 0.0 {
                    let r = zeroin(|x| self.dsign(x), grid[lo], grid[hi], dl, dh, 0.0);
                    let gr = self.g(r);
                    if gr > best.1 {
                        best = (r, gr);
                    }
                }
            }
        }
        best
    }

    /// The supremum's lower estimate without a certificate: step 1 of the
    /// module docs alone (a 48-point grid and Brent refinement of its best
    /// maxima), about a tenth of the cost of [`WeightedSampled::sup`]. It
    /// is a binary64 evaluation of `|W F|` at the returned frequency, so a
    /// lower bound up to rounding, and equals the supremum whenever the
    /// grid sees the peak; a narrow peak between grid points can be
    /// missed. For the inner loop of a search; certify the result with
    /// [`WeightedSampled::sup`].
    #[must_use]
    pub fn estimate(&self) -> PeakEstimate {
        if self.zero {
            return PeakEstimate {
                value: 0.0,
                peak_rad_s: 0.0,
            };
        }
        let (nu, g) = self.grid_peak();
        PeakEstimate {
            value: g.sqrt(),
            peak_rad_s: nu * self.nyquist_rad_s,
        }
    }

    /// The certified supremum (see the module docs).
    ///
    /// # Errors
    /// [`LtiError::InvalidOption`] for options out of range.
    pub fn sup(&self, opts: &SupOptions) -> Result<SupBound, LtiError> {
        opts.validate()?;
        if self.zero {
            return Ok(SupBound {
                value: 0.0,
                upper_bound: 0.0,
                peak_rad_s: 0.0,
                iterations: 0,
                stop: SupStop::Certified,
            });
        }
        // 1. Grid and refinement of its best local maxima.
        let mut best = self.grid_peak();
        let nyq = self.nyquist_rad_s;
        let unbounded = |nu: f64, iterations| SupBound {
            value: f64::INFINITY,
            upper_bound: f64::INFINITY,
            peak_rad_s: nu * nyq,
            iterations,
            stop: SupStop::Unbounded,
        };
        let tol2 = (1.0 + opts.tol) * (1.0 + opts.tol);
        let mut level = best.1 * tol2;
        if !level.is_finite() {
            return Ok(unbounded(best.0, 0));
        }
        // 2. Branch and bound, depth first. A box is expanded about its
        // midpoint, or about the best peak when it was cut around it:
        // centred on the peak (h' ≈ 0, h'' < 0) a box settles at a width
        // set by the curvature, not by tol^{1/3}.
        let mut stack: Vec<(Node, Node, Option<Node>)> = Vec::with_capacity(64);
        let mut bufs = [[Iv::point(0.0); MAX_COEFFS]; 4];
        let mut peak = Node::at(best.0);
        stack.push((Node::at(0.0), Node::at(1.0), Some(peak)));
        let mut iterations = 0;
        let mut residual = 0.0_f64;
        let mut rounding = false;
        while let Some((a, b, c)) = stack.pop() {
            if iterations >= opts.max_iter {
                stack.push((a, b, c));
                break;
            }
            iterations += 1;
            let m = c.unwrap_or_else(|| Node::at(0.5 * (a.nu + b.nu)));
            // Only an improvement beyond tol moves the peak: below that,
            // rounding noise on a flat top would re-centre the boxes.
            let gm = self.g_xy(m.nu * m.nu, m.arg(m.mirrored()).mid(), m.mirrored());
            if gm > best.1 * (1.0 + opts.tol) {
                best = self.refine(a.nu, m.nu, b.nu, gm);
                peak = Node::at(best.0);
                level = best.1 * tol2;
                if !level.is_finite() {
                    return Ok(unbounded(best.0, iterations));
                }
            }
            let (bound, vertex) = self.box_bound(&a, &m, &b, Iv::point(level), &mut bufs);
            if bound <= 0.0 {
                continue;
            }
            if let Some(v) = vertex {
                let gv = self.g(v);
                if gv > best.1 * (1.0 + opts.tol) {
                    best = self.refine(a.nu, v, b.nu, gv);
                    peak = Node::at(best.0);
                    level = best.1 * tol2;
                    if !level.is_finite() {
                        return Ok(unbounded(best.0, iterations));
                    }
                    stack.push((a, b, c));
                    continue;
                }
            }
            // The point enclosure of g itself reaches the level: the
            // conditioning of the coefficients, not the box width, limits
            // the certificate here. Raise the level just above it (every
            // box settled so far stays settled).
            let gp = self.g_point(&m).hi;
            if gp.is_finite() && gp >= level {
                level = gp * tol2;
                rounding = true;
                stack.push((a, b, c));
                continue;
            }
            let mid = 0.5 * (a.nu + b.nu);
            if mid <= a.nu || mid >= b.nu {
                residual = residual.max(self.box_upper_g(&a, &b));
                rounding = true;
                continue;
            }
            split(&a, &b, &peak, &mut stack);
        }
        let capped = !stack.is_empty();
        for (a, b, _) in &stack {
            residual = residual.max(self.box_upper_g(a, b));
        }
        let upper2 = level.max(residual);
        let stop = if capped {
            SupStop::MaxIterations
        } else if rounding {
            SupStop::RoundingLimited
        } else {
            SupStop::Certified
        };
        let lower = self.g_point(&Node::at(best.0)).lo.max(0.0);
        Ok(SupBound {
            value: lower.sqrt().next_down().max(0.0),
            upper_bound: upper2.sqrt().next_up(),
            peak_rad_s: best.0 * nyq,
            iterations,
            stop,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    fn direct(w: &Tf, f: &Tf, om: f64) -> f64 {
        (w.freq_response(om) * f.freq_response(om)).norm()
    }

    #[test]
    fn factors_match_direct_evaluation() {
        let w = Tf::new([0.6, 3.7699], [1.0, 0.0628]).unwrap();
        let f = Tf::discrete([0.3, -0.1, 0.02, 0.5], [1.0, -0.9, 0.2, -0.01], 0.1).unwrap();
        let p = WeightedSampled::new(&w, &f).unwrap();
        for &om in &[0.0, 0.01, 1.0, 5.0, 17.0, 31.0, PI / 0.1] {
            let want = direct(&w, &f, om);
            let got = p.gain(om);
            // The expansion about z = 1 costs a few digits towards Nyquist.
            assert!(
                (got - want).abs() <= 1e-12 * want,
                "ω={om}: {got} vs {want}"
            );
        }
    }

    #[test]
    fn abs2_discrete_of_an_integrator_zero_is_4y() {
        // |e^{jθ} − 1|² = 4 sin²(θ/2).
        let p = abs2_discrete(&[1.0, -1.0]);
        assert_eq!(p.len(), 2, "{p:?}");
        assert!(p[0].lo <= 4.0 && 4.0 <= p[0].hi && p[0].hi - p[0].lo < 1e-13);
        // The constant term is N(1)² = 0 up to rounding of a tiny interval.
        assert!(p[1].lo <= 0.0 && 0.0 <= p[1].hi && p[1].hi - p[1].lo < 1e-30);
    }

    #[test]
    fn certifies_a_resonance_and_an_endpoint_peak() {
        // F = 0.05/(z² − 1.8z + 0.85): resonance near θ = 0.32 rad.
        let f = Tf::discrete([0.05], [1.0, -1.8, 0.85], 0.01).unwrap();
        let w = Tf::new([1.0, 2.0], [1.0, 20.0]).unwrap();
        let s = weighted_sampled_sup(&w, &f, &SupOptions::default()).unwrap();
        assert_eq!(s.stop, SupStop::Certified, "{s:?}");
        // The gap is tol plus the width of the point enclosure of |W F|.
        assert!(s.upper_bound / s.value - 1.0 <= 1.1e-10, "{s:?}");
        // A dense grid never exceeds the certified bound.
        for i in 0..=20_000 {
            let om = PI / 0.01 * f64::from(i) / 20_000.0;
            assert!(
                direct(&w, &f, om) <= s.upper_bound * (1.0 + 1e-14),
                "ω={om}"
            );
        }
        // Increasing weight times a high-pass F: the peak is at Nyquist.
        let f = Tf::discrete([1.0, -1.0], [1.0, 0.2], 0.1).unwrap();
        let w = Tf::new([1.0, 1.0], [1.0, 100.0]).unwrap();
        let s = weighted_sampled_sup(&w, &f, &SupOptions::default()).unwrap();
        assert_eq!(s.stop, SupStop::Certified, "{s:?}");
        assert!((s.peak_rad_s - PI / 0.1).abs() < 1e-12, "{s:?}");
        let want = direct(&w, &f, PI / 0.1);
        assert!(s.value <= want * (1.0 + 1e-15) && want <= s.upper_bound);
    }

    #[test]
    fn a_pole_on_the_circle_is_unbounded_and_bad_input_is_rejected() {
        let f = Tf::discrete([1.0], [1.0, 0.0, 1.0], 0.1).unwrap(); // z = ±j
        let w = Tf::gain(1.0).unwrap();
        let s = weighted_sampled_sup(&w, &f, &SupOptions::default()).unwrap();
        assert!(s.upper_bound.is_infinite(), "{s:?}");
        assert!(matches!(
            weighted_sampled_sup(&f, &f, &SupOptions::default()),
            Err(LtiError::WrongDomain { .. })
        ));
        assert!(matches!(
            weighted_sampled_sup(&w, &w, &SupOptions::default()),
            Err(LtiError::WrongDomain { .. })
        ));
        let bad = SupOptions {
            tol: 0.0,
            ..SupOptions::default()
        };
        assert!(matches!(
            weighted_sampled_sup(&w, &Tf::discrete([1.0], [1.0, 0.5], 0.1).unwrap(), &bad),
            Err(LtiError::InvalidOption { name: "tol", .. })
        ));
        let zero = Tf::discrete([0.0], [1.0, 0.5], 0.1).unwrap();
        let s = weighted_sampled_sup(&w, &zero, &SupOptions::default()).unwrap();
        assert_eq!((s.value, s.upper_bound), (0.0, 0.0));
    }

    #[test]
    fn max_iter_still_gives_a_valid_upper_bound() {
        let f = Tf::discrete([0.05], [1.0, -1.8, 0.85], 0.01).unwrap();
        let w = Tf::new([1.0, 2.0], [1.0, 20.0]).unwrap();
        let full = weighted_sampled_sup(&w, &f, &SupOptions::default()).unwrap();
        let short = weighted_sampled_sup(
            &w,
            &f,
            &SupOptions {
                max_iter: 3,
                ..SupOptions::default()
            },
        )
        .unwrap();
        assert_eq!(short.stop, SupStop::MaxIterations);
        assert!(short.upper_bound >= full.value, "{short:?} vs {full:?}");
        assert_eq!(short.iterations, 3);
    }
}
