//! SISO transfer functions `G = num/den`, continuous (`s`) or discrete
//! (`z`, with a sample time in seconds).

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::domain::{check_dt, merge_dt};
use crate::poly::{Poly, add_coeffs, horner_complex, mul_coeffs};
use crate::{LtiError, Ss};

/// Default relative tolerance of [`Tf::to_ss`]'s pole–zero cancellation:
/// √ε ≈ 1.49e-8 (python-control's `minreal` default).
pub const DEFAULT_MINREAL_TOL: f64 = 1.490_116_119_384_765_6e-8;

/// A proper SISO transfer function `num(x)/den(x)` in `x = s` (continuous)
/// or `x = z` (discrete, sample time `dt` seconds).
///
/// Coefficients are highest power first and are kept as given (the
/// denominator is not made monic; see [`Tf::normalized`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Tf {
    num: Poly,
    den: Poly,
    dt: Option<f64>,
}

impl Tf {
    /// A continuous-time transfer function.
    ///
    /// # Errors
    /// [`LtiError::ZeroDenominator`] (empty or all-zero denominator),
    /// [`LtiError::Improper`] (deg num > deg den), [`LtiError::NonFinite`].
    ///
    /// # Example
    /// ```
    /// use ehvs_lti::Tf;
    /// let g = Tf::new([1.0, 2.0], [1.0, 3.0, 2.0]).unwrap(); // (s+2)/((s+1)(s+2))
    /// assert!((g.dc_gain().unwrap() - 1.0).abs() < 1e-15);
    /// assert!(Tf::new([1.0, 0.0, 0.0], [1.0, 1.0]).is_err()); // improper
    /// ```
    pub fn new(num: impl Into<Poly>, den: impl Into<Poly>) -> Result<Self, LtiError> {
        Self::build(num.into(), den.into(), None)
    }

    /// A discrete-time transfer function in `z` with sample time `dt_s`.
    ///
    /// # Errors
    /// As [`Tf::new`], plus [`LtiError::InvalidSampleTime`].
    pub fn discrete(
        num: impl Into<Poly>,
        den: impl Into<Poly>,
        dt_s: f64,
    ) -> Result<Self, LtiError> {
        Self::build(num.into(), den.into(), Some(dt_s))
    }

    /// A transfer function in the domain given by `dt_s` (`None`:
    /// continuous).
    ///
    /// # Errors
    /// As [`Tf::discrete`].
    pub fn with_dt(
        num: impl Into<Poly>,
        den: impl Into<Poly>,
        dt_s: Option<f64>,
    ) -> Result<Self, LtiError> {
        Self::build(num.into(), den.into(), dt_s)
    }

    /// The static gain `k` (continuous time).
    ///
    /// # Errors
    /// [`LtiError::NonFinite`] if `k` is not finite.
    pub fn gain(k: f64) -> Result<Self, LtiError> {
        Self::new([k], [1.0])
    }

    fn build(num: Poly, den: Poly, dt: Option<f64>) -> Result<Self, LtiError> {
        let dt = check_dt(dt)?;
        if !num.is_finite() {
            return Err(LtiError::NonFinite { what: "numerator" });
        }
        if !den.is_finite() {
            return Err(LtiError::NonFinite {
                what: "denominator",
            });
        }
        if den.is_zero() {
            return Err(LtiError::ZeroDenominator);
        }
        if !num.is_zero() && num.degree() > den.degree() {
            return Err(LtiError::Improper {
                num_degree: num.degree(),
                den_degree: den.degree(),
            });
        }
        Ok(Self { num, den, dt })
    }

    /// Numerator polynomial.
    #[must_use]
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// Denominator polynomial.
    #[must_use]
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Sample time in seconds (`None`: continuous time).
    #[must_use]
    pub fn dt(&self) -> Option<f64> {
        self.dt
    }

    /// Whether this is a discrete-time system.
    #[must_use]
    pub fn is_discrete(&self) -> bool {
        self.dt.is_some()
    }

    /// Order: the degree of the denominator.
    #[must_use]
    pub fn order(&self) -> usize {
        self.den.degree()
    }

    /// The same system with a monic denominator.
    #[must_use]
    pub fn normalized(&self) -> Self {
        let k = 1.0 / self.den.leading();
        Self {
            num: self.num.scale(k),
            den: self.den.scale(k),
            dt: self.dt,
        }
    }

    /// `G(x)` at a complex point `x` (`s` or `z`).
    ///
    /// Evaluated by Horner in `x` when `|x| ≤ 1` and in `1/x` (on the
    /// reversed coefficients) when `|x| > 1`, so neither large nor small
    /// `|x|` overflows or loses the leading terms. At an exact pole
    /// (denominator exactly zero) the result is `(+∞, 0)`.
    #[must_use]
    pub fn eval(&self, x: Complex64) -> Complex64 {
        eval_rational(self.num.coeffs(), self.den.coeffs(), x)
    }

    /// Frequency response at `w_rad_s`: `G(jω)` in continuous time,
    /// `G(e^{jω·dt})` in discrete time.
    #[must_use]
    pub fn freq_response(&self, w_rad_s: f64) -> Complex64 {
        self.eval(freq_point(w_rad_s, self.dt))
    }

    /// Poles: roots of the denominator (no particular order).
    ///
    /// # Errors
    /// [`LtiError::EigenNoConvergence`].
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        self.den.roots()
    }

    /// Zeros: roots of the numerator (none for the zero function).
    ///
    /// # Errors
    /// [`LtiError::EigenNoConvergence`].
    pub fn zeros(&self) -> Result<Vec<Complex64>, LtiError> {
        self.num.roots()
    }

    /// Steady-state gain: `G(0)` in continuous time, `G(1)` in discrete
    /// time. Exactly common factors `s` (continuous) or `z − 1` (discrete)
    /// are cancelled first.
    ///
    /// # Errors
    /// [`LtiError::InfiniteDcGain`] if a pole remains at DC.
    pub fn dc_gain(&self) -> Result<f64, LtiError> {
        match self.dt {
            None => {
                let kn = self.num.zero_root_multiplicity();
                let kd = self.den.zero_root_multiplicity();
                if self.num.is_zero() || kn > kd {
                    return Ok(0.0);
                }
                if kd > kn {
                    return Err(LtiError::InfiniteDcGain {
                        pole: Complex64::new(0.0, 0.0),
                    });
                }
                let n = self.num.coeffs();
                let d = self.den.coeffs();
                Ok(n[n.len() - 1 - kn] / d[d.len() - 1 - kd])
            }
            Some(_) => {
                let mut n = self.num.coeffs().to_vec();
                let mut d = self.den.coeffs().to_vec();
                for _ in 0..=d.len() {
                    let nv: f64 = n.iter().sum();
                    let dv: f64 = d.iter().sum();
                    if nv == 0.0 && n.len() > 1 && dv == 0.0 && d.len() > 1 {
                        n = deflate_real(&n, 1.0);
                        d = deflate_real(&d, 1.0);
                        continue;
                    }
                    if dv == 0.0 {
                        if nv == 0.0 {
                            return Ok(0.0);
                        }
                        return Err(LtiError::InfiniteDcGain {
                            pole: Complex64::new(1.0, 0.0),
                        });
                    }
                    return Ok(nv / dv);
                }
                Ok(0.0)
            }
        }
    }

    /// Whether every pole is certified strictly stable (`Re p < 0`, or
    /// `|p| < 1`): [`Tf::stability`] is [`crate::Stability::Stable`]. No
    /// roots are computed; `false` also when rounding leaves it undecided.
    ///
    /// # Errors
    /// As [`Tf::stability`].
    pub fn is_stable(&self) -> Result<bool, LtiError> {
        Ok(self.stability()? == crate::Stability::Stable)
    }

    /// Series connection `self · other` (SISO, so the order is irrelevant).
    ///
    /// # Errors
    /// [`LtiError::SampleTimeMismatch`].
    pub fn series(&self, other: &Tf) -> Result<Tf, LtiError> {
        let dt = merge_dt(self.dt, other.dt)?;
        Self::build(&self.num * &other.num, &self.den * &other.den, dt)
    }

    /// Parallel connection `self + other`.
    ///
    /// # Errors
    /// [`LtiError::SampleTimeMismatch`].
    pub fn parallel(&self, other: &Tf) -> Result<Tf, LtiError> {
        let dt = merge_dt(self.dt, other.dt)?;
        let num = Poly::new(add_coeffs(
            &mul_coeffs(self.num.coeffs(), other.den.coeffs()),
            &mul_coeffs(other.num.coeffs(), self.den.coeffs()),
        ));
        Self::build(num, &self.den * &other.den, dt)
    }

    /// Negative feedback `G / (1 + G·H)` with `self = G` in the forward path
    /// and `h = H` in the return path, as one rational function
    /// `N_G·D_H / (D_G·D_H + N_G·N_H)` (no cancellation).
    ///
    /// # Errors
    /// [`LtiError::SampleTimeMismatch`]; [`LtiError::IllPosedFeedback`] if
    /// `1 + G·H` vanishes identically or at infinity (improper closed loop).
    pub fn feedback(&self, h: &Tf) -> Result<Tf, LtiError> {
        let dt = merge_dt(self.dt, h.dt)?;
        let num = &self.num * &h.den;
        let den = Poly::new(add_coeffs(
            &mul_coeffs(self.den.coeffs(), h.den.coeffs()),
            &mul_coeffs(self.num.coeffs(), h.num.coeffs()),
        ));
        Self::build(num, den, dt).map_err(|e| match e {
            LtiError::ZeroDenominator | LtiError::Improper { .. } => LtiError::IllPosedFeedback,
            other => other,
        })
    }

    /// Unity negative feedback `G / (1 + G)`.
    ///
    /// # Errors
    /// As [`Tf::feedback`].
    pub fn feedback_unity(&self) -> Result<Tf, LtiError> {
        let one = Self {
            num: Poly::constant(1.0),
            den: Poly::constant(1.0),
            dt: self.dt,
        };
        self.feedback(&one)
    }

    /// Cancels pole–zero pairs closer than `tol · max(1, |p|)`.
    ///
    /// Each zero is paired with the nearest not yet used pole of the same
    /// kind (real with real, a complex pair with a complex pair); both
    /// polynomials are then divided by the common factor `(x − r)` or
    /// `(x² − 2·Re(r)·x + |r|²)`, with `r` the midpoint of the pair, and the
    /// (tiny) remainders dropped. Returns an unchanged copy if nothing
    /// cancels.
    ///
    /// # Errors
    /// [`LtiError::InvalidOption`] if `tol` is negative or not finite;
    /// [`LtiError::EigenNoConvergence`].
    pub fn minreal(&self, tol: f64) -> Result<Tf, LtiError> {
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(LtiError::InvalidOption {
                name: "tol",
                value: tol,
                requirement: "finite and >= 0",
            });
        }
        if self.num.is_zero() {
            return Self::build(Poly::zero(), Poly::constant(1.0), self.dt);
        }
        let zeros = self.zeros()?;
        let poles = self.poles()?;
        let mut used = vec![false; poles.len()];
        let mut n = self.num.coeffs().to_vec();
        let mut d = self.den.coeffs().to_vec();
        let mut changed = false;
        for z in zeros.iter().filter(|z| z.im >= 0.0) {
            let complex = z.im > 0.0;
            let best = poles
                .iter()
                .enumerate()
                .filter(|(i, p)| !used[*i] && (p.im > 0.0) == complex && p.im >= 0.0)
                .map(|(i, p)| (i, (p - z).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((i, dist)) = best else { continue };
            let p = poles[i];
            if dist > tol * p.norm().max(1.0) {
                continue;
            }
            used[i] = true;
            let r = (p + z) * 0.5;
            if complex {
                // Mark the conjugate pole used too.
                if let Some(j) = poles
                    .iter()
                    .enumerate()
                    .filter(|(j, q)| !used[*j] && q.im < 0.0)
                    .map(|(j, q)| (j, (q - p.conj()).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(j, _)| j)
                {
                    used[j] = true;
                }
                let f = [1.0, -2.0 * r.re, r.norm_sqr()];
                n = deflate_quadratic(&n, &f);
                d = deflate_quadratic(&d, &f);
            } else {
                n = deflate_real(&n, r.re);
                d = deflate_real(&d, r.re);
            }
            changed = true;
        }
        if !changed {
            return Ok(self.clone());
        }
        Self::build(Poly::new(n), Poly::new(d), self.dt)
    }

    /// A minimal state-space realization: [`Tf::minreal`] with
    /// [`DEFAULT_MINREAL_TOL`], then [`Tf::controllable_canonical`].
    ///
    /// # Errors
    /// As [`Tf::minreal`].
    pub fn to_ss(&self) -> Result<Ss, LtiError> {
        self.minreal(DEFAULT_MINREAL_TOL)?.controllable_canonical()
    }

    /// The controllable canonical form of this transfer function as given
    /// (no cancellation; minimal iff num and den are coprime). With the
    /// denominator made monic, `s^n + a₁s^{n−1} + … + aₙ`:
    /// `A` has first row `[−a₁ … −aₙ]` and ones on the subdiagonal,
    /// `B = e₁`, `C` holds the strictly proper numerator, `D = G(∞)`
    /// (MATLAB's `tf2ss` layout).
    ///
    /// # Errors
    /// Never in practice (shapes are consistent by construction); kept as a
    /// `Result` to pass through [`Ss::with_dt`]'s validation.
    pub fn controllable_canonical(&self) -> Result<Ss, LtiError> {
        let k = 1.0 / self.den.leading();
        let a: Vec<f64> = self.den.coeffs().iter().map(|c| c * k).collect();
        let n = a.len() - 1;
        let mut b_full = vec![0.0; n + 1];
        let nc = self.num.coeffs();
        for (i, &c) in nc.iter().enumerate() {
            b_full[n + 1 - nc.len() + i] = c * k;
        }
        let d0 = b_full[0];
        let mut am = DMatrix::zeros(n, n);
        let mut bm = DMatrix::zeros(n, 1);
        let mut cm = DMatrix::zeros(1, n);
        if n > 0 {
            for j in 0..n {
                am[(0, j)] = -a[j + 1];
                cm[(0, j)] = b_full[j + 1] - d0 * a[j + 1];
            }
            for i in 1..n {
                am[(i, i - 1)] = 1.0;
            }
            bm[(0, 0)] = 1.0;
        }
        let dm = DMatrix::from_element(1, 1, d0);
        Ss::with_dt(am, bm, cm, dm, self.dt)
    }
}

/// The complex frequency point of `w_rad_s`: `jω`, or `e^{jω·dt}`.
#[must_use]
pub fn freq_point(w_rad_s: f64, dt_s: Option<f64>) -> Complex64 {
    match dt_s {
        None => Complex64::new(0.0, w_rad_s),
        Some(t) => Complex64::from_polar(1.0, w_rad_s * t),
    }
}

/// `num(x)/den(x)` with the scaled Horner evaluation described at
/// [`Tf::eval`].
pub(crate) fn eval_rational(num: &[f64], den: &[f64], x: Complex64) -> Complex64 {
    let (nv, dv) = if x.norm() <= 1.0 {
        (horner_complex(num, x), horner_complex(den, x))
    } else {
        // num(x)/den(x) = x^{m-n} · rev_num(1/x) / rev_den(1/x)
        let w = cdiv(Complex64::new(1.0, 0.0), x);
        let mut nv = horner_rev(num, w);
        let dv = horner_rev(den, w);
        let gap = (den.len() - 1) as i32 - (num.len() - 1) as i32;
        if gap != 0 {
            nv *= w.powi(gap);
        }
        (nv, dv)
    };
    if dv.re == 0.0 && dv.im == 0.0 {
        return Complex64::new(f64::INFINITY, 0.0);
    }
    cdiv(nv, dv)
}

/// Complex division `p / q` by Smith's algorithm (no overflow in `|q|²`).
pub(crate) fn cdiv(p: Complex64, q: Complex64) -> Complex64 {
    if q.re.abs() >= q.im.abs() {
        let r = q.im / q.re;
        let den = q.re + q.im * r;
        Complex64::new((p.re + p.im * r) / den, (p.im - p.re * r) / den)
    } else {
        let r = q.re / q.im;
        let den = q.re * r + q.im;
        Complex64::new((p.re * r + p.im) / den, (p.im * r - p.re) / den)
    }
}

/// Horner in `w` on the coefficients read lowest power first.
fn horner_rev(c: &[f64], w: Complex64) -> Complex64 {
    let (wr, wi) = (w.re, w.im);
    let mut re = 0.0_f64;
    let mut im = 0.0_f64;
    for &ck in c.iter().rev() {
        let nre = re * wr - im * wi + ck;
        im = re * wi + im * wr;
        re = nre;
    }
    Complex64::new(re, im)
}

/// Quotient of `c(x) / (x − r)` (remainder dropped).
fn deflate_real(c: &[f64], r: f64) -> Vec<f64> {
    if c.len() < 2 {
        return c.to_vec();
    }
    let mut q = Vec::with_capacity(c.len() - 1);
    let mut acc = 0.0;
    for &ck in &c[..c.len() - 1] {
        acc = acc * r + ck;
        q.push(acc);
    }
    q
}

/// Quotient of `c(x) / (x² + f₁x + f₂)` for `f = [1, f₁, f₂]`
/// (remainder dropped).
fn deflate_quadratic(c: &[f64], f: &[f64; 3]) -> Vec<f64> {
    if c.len() < 3 {
        return c.to_vec();
    }
    let mut rem = c.to_vec();
    let nq = c.len() - 2;
    let mut q = vec![0.0; nq];
    for i in 0..nq {
        let qi = rem[i];
        q[i] = qi;
        rem[i + 1] -= qi * f[1];
        rem[i + 2] -= qi * f[2];
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn construction_rejects_bad_input() {
        assert_eq!(
            Tf::new([1.0], Vec::<f64>::new()),
            Err(LtiError::ZeroDenominator)
        );
        assert_eq!(Tf::new([1.0], [0.0, 0.0]), Err(LtiError::ZeroDenominator));
        assert_eq!(
            Tf::new([1.0, 0.0, 0.0], [1.0, 1.0]),
            Err(LtiError::Improper {
                num_degree: 2,
                den_degree: 1
            })
        );
        assert!(matches!(
            Tf::new([f64::NAN], [1.0]),
            Err(LtiError::NonFinite { .. })
        ));
        assert!(matches!(
            Tf::discrete([1.0], [1.0, 0.5], 0.0),
            Err(LtiError::InvalidSampleTime { .. })
        ));
        // Leading zeros do not count towards the degree.
        assert!(Tf::new([0.0, 0.0, 1.0], [1.0, 1.0]).is_ok());
    }

    #[test]
    fn eval_small_and_large_points_agree_with_direct() {
        let g = Tf::new([2.0, 3.0, 1.0], [1.0, 0.4, 4.0, 1.0]).unwrap();
        for &w in &[1e-3, 0.5, 1.0, 2.0, 1e3] {
            let s = Complex64::new(0.0, w);
            let direct = (2.0 * s * s + 3.0 * s + 1.0) / (s * s * s + 0.4 * s * s + 4.0 * s + 1.0);
            let got = g.freq_response(w);
            assert!((got - direct).norm() <= 1e-14 * direct.norm(), "w={w}");
        }
        // 1e200 rad/s does not overflow.
        let big = g.freq_response(1e200);
        assert!(big.norm() > 0.0 && big.norm().is_finite());
        assert!((big.norm() - 2e-200).abs() < 1e-214);
    }

    #[test]
    fn exact_pole_gives_infinity_not_nan() {
        let g = Tf::new([1.0], [1.0, 0.0]).unwrap();
        let v = g.freq_response(0.0);
        assert!(v.re.is_infinite() && !v.im.is_nan());
    }

    #[test]
    fn dc_gain_cases() {
        let g = Tf::new([3.0, 0.0], [1.0, 2.0, 0.0]).unwrap(); // 3s/(s(s+2))
        assert!((g.dc_gain().unwrap() - 1.5).abs() < 1e-15);
        let i = Tf::new([1.0], [1.0, 0.0]).unwrap();
        assert!(matches!(i.dc_gain(), Err(LtiError::InfiniteDcGain { .. })));
        let gd = Tf::discrete([0.5], [1.0, -0.5], 0.1).unwrap();
        assert!((gd.dc_gain().unwrap() - 1.0).abs() < 1e-15);
        // (z-1)/((z-1)(z-0.5)) -> 1/(0.5)
        let gd2 = Tf::discrete([1.0, -1.0], [1.0, -1.5, 0.5], 0.1).unwrap();
        assert!((gd2.dc_gain().unwrap() - 2.0).abs() < 1e-15);
    }

    #[test]
    fn interconnections() {
        let g = Tf::new([1.0], [1.0, 1.0]).unwrap();
        let h = Tf::new([2.0], [1.0, 3.0]).unwrap();
        let s = g.series(&h).unwrap();
        assert_eq!(s.den().coeffs(), &[1.0, 4.0, 3.0]);
        let p = g.parallel(&h).unwrap();
        assert_eq!(p.num().coeffs(), &[3.0, 5.0]);
        // G/(1+GH) = (s+3)/((s+1)(s+3)+2)
        let f = g.feedback(&h).unwrap();
        assert_eq!(f.num().coeffs(), &[1.0, 3.0]);
        assert_eq!(f.den().coeffs(), &[1.0, 4.0, 5.0]);
        let u = g.feedback_unity().unwrap();
        assert_eq!(u.den().coeffs(), &[1.0, 2.0]);
        // 1 + G vanishes identically for G = -1.
        assert_eq!(
            Tf::gain(-1.0).unwrap().feedback_unity(),
            Err(LtiError::IllPosedFeedback)
        );
        let gd = Tf::discrete([1.0], [1.0, 0.5], 0.1).unwrap();
        assert!(matches!(
            g.series(&gd),
            Err(LtiError::SampleTimeMismatch { .. })
        ));
    }

    #[test]
    fn minreal_cancels_real_and_complex_pairs() {
        // (s+1)(s²+2s+5)(s+3) / ((s+1)(s²+2s+5)(s+2)(s+4))
        let num = Poly::from_roots(
            &[
                Complex64::new(-1.0, 0.0),
                Complex64::new(-1.0, 2.0),
                Complex64::new(-1.0, -2.0),
                Complex64::new(-3.0, 0.0),
            ],
            2.0,
        )
        .unwrap();
        let den = Poly::from_roots(
            &[
                Complex64::new(-1.0, 0.0),
                Complex64::new(-1.0, 2.0),
                Complex64::new(-1.0, -2.0),
                Complex64::new(-2.0, 0.0),
                Complex64::new(-4.0, 0.0),
            ],
            1.0,
        )
        .unwrap();
        let g = Tf::new(num, den).unwrap();
        let m = g.minreal(1e-8).unwrap();
        assert_eq!(m.order(), 2);
        assert_eq!(m.num().degree(), 1);
        let want = [2.0, 6.0];
        for (a, b) in m.num().coeffs().iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
        let want = [1.0, 6.0, 8.0];
        for (a, b) in m.den().coeffs().iter().zip(want) {
            assert!((a - b).abs() < 1e-12);
        }
        // Nothing to cancel: unchanged.
        let h = Tf::new([1.0, 2.0], [1.0, 3.0, 5.0]).unwrap();
        assert_eq!(h.minreal(1e-8).unwrap(), h);
    }

    #[test]
    fn controllable_canonical_reproduces_the_response() {
        let g = Tf::new([2.0, 3.0, 1.0, 4.0], [2.0, 1.0, 4.0, 1.0]).unwrap();
        let ss = g.controllable_canonical().unwrap();
        for &w in &[0.0, 0.1, 1.0, 10.0] {
            let a = g.freq_response(w);
            let b = ss.freq_response(w)[(0, 0)];
            assert!((a - b).norm() < 1e-13 * a.norm().max(1.0), "w={w}");
        }
    }
}
