//! Stability of a polynomial decided without computed roots: the Routh
//! array (every root in the open left half-plane, [`hurwitz_stability`])
//! and Schur–Cohn ([`crate::schur_stability`]), both in outward-rounded
//! interval arithmetic, and [`Tf::stability`], which applies them to a
//! transfer function's denominator widened by the rounding of its
//! coefficients.
//!
//! Computed roots cannot decide stability near the boundary: a root of
//! multiplicity `m` moves by about `ε^(1/m)` under rounding, so the poles
//! of `(s + 1)²⁰⁰` come out in the right half-plane and those of
//! `s² + 10⁻¹²s + 1` on the boundary. The tests here do not compute roots.
//!
//! # Method (Routh)
//! For `p(s) = a₀sⁿ + … + aₙ` with `a₀ > 0`, every coefficient must be
//! positive, and the first column of the Routh array (rows `a₀ a₂ a₄ …`,
//! `a₁ a₃ …`, then `r_{k}[i] = r_{k−2}[i+1] − (r_{k−2}[0]/r_{k−1}[0])·
//! r_{k−1}[i+1]`) must be positive in all `n + 1` rows. On intervals:
//! every entry certified `> 0`: [`Stability::Stable`]; a coefficient
//! certified `≤ 0`, or a first-column entry certified `< 0` after entries
//! all certified `> 0`: [`Stability::Unstable`] (every polynomial the
//! intervals enclose has a root on or right of the axis); otherwise
//! [`Stability::Undecided`].
//!
//! # References
//! E. J. Routh, *A Treatise on the Stability of a Given State of Motion*,
//! Macmillan 1877; F. R. Gantmacher, *The Theory of Matrices*, vol. 2,
//! Chelsea 1959, ch. XV (the Routh–Hurwitz criterion).

use crate::interval::{Iv, down, up};
use crate::schur_cohn::schur_iv;
use crate::{LtiError, Poly, Tf};

/// A stability verdict that does not rest on computed roots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Every root is strictly inside the stability region (certified).
    Stable,
    /// A root lies on the boundary or outside (certified).
    Unstable,
    /// Rounding leaves the question open: a root lies within rounding of
    /// the boundary, and no double-precision verdict would be honest.
    Undecided,
}

/// Decides whether every root of `p` lies in the open left half-plane
/// (Routh, module docs), for the coefficients exactly as given.
/// Constants (degree 0, nonzero) are stable.
///
/// # Errors
/// [`LtiError::NonFinite`] for non-finite coefficients,
/// [`LtiError::ZeroDenominator`] for the zero polynomial.
///
/// # Example
/// ```
/// use ehvs_lti::{Poly, Stability, hurwitz_stability};
/// // s² + 1e-12 s + 1: stable, however close to the axis its roots are.
/// assert_eq!(hurwitz_stability(&Poly::from([1.0, 1e-12, 1.0]))?, Stability::Stable);
/// // s³ + s² + s + 2: two roots in the right half-plane.
/// assert_eq!(hurwitz_stability(&Poly::from([1.0, 1.0, 1.0, 2.0]))?, Stability::Unstable);
/// # Ok::<(), ehvs_lti::LtiError>(())
/// ```
pub fn hurwitz_stability(p: &Poly) -> Result<Stability, LtiError> {
    check(p)?;
    let a: Vec<Iv> = p.coeffs().iter().map(|&c| Iv::point(c)).collect();
    Ok(hurwitz_iv(&a))
}

fn check(p: &Poly) -> Result<(), LtiError> {
    if !p.is_finite() {
        return Err(LtiError::NonFinite { what: "polynomial" });
    }
    if p.is_zero() {
        return Err(LtiError::ZeroDenominator);
    }
    Ok(())
}

/// The Routh test on interval coefficients (highest power first, the
/// leading one nonzero).
pub(crate) fn hurwitz_iv(a: &[Iv]) -> Stability {
    let n = a.len() - 1;
    if n == 0 {
        return Stability::Stable;
    }
    let a: Vec<Iv> = if a[0].lo > 0.0 {
        a.to_vec()
    } else if a[0].hi < 0.0 {
        a.iter().map(|&c| -c).collect()
    } else {
        return Stability::Undecided;
    };
    // Necessary: every coefficient positive.
    if a.iter().any(|c| c.hi <= 0.0) {
        return Stability::Unstable;
    }
    if a.iter().any(|c| c.lo <= 0.0) {
        return Stability::Undecided;
    }
    let mut r0: Vec<Iv> = a.iter().step_by(2).copied().collect();
    let mut r1: Vec<Iv> = a.iter().skip(1).step_by(2).copied().collect();
    // Rows 0 and 1 have positive first entries; rows 2 ..= n follow.
    for _ in 2..=n {
        let m = r0[0].div(r1[0]);
        let zero = Iv::point(0.0);
        let next: Vec<Iv> = (0..r0.len().saturating_sub(1))
            .map(|i| r0[i + 1] - m * r1.get(i + 1).copied().unwrap_or(zero))
            .collect();
        let Some(first) = next.first() else {
            return Stability::Undecided;
        };
        if first.hi < 0.0 {
            return Stability::Unstable;
        }
        if first.lo <= 0.0 {
            return Stability::Undecided;
        }
        r0 = std::mem::replace(&mut r1, next);
    }
    Stability::Stable
}

impl Tf {
    /// Whether every pole is strictly stable (`Re p < 0`, or `|p| < 1`),
    /// decided on the denominator without computing roots (Routh in
    /// continuous time, Schur–Cohn in discrete time, both in interval
    /// arithmetic) for every polynomial within one ulp of each nonzero
    /// coefficient (zeros stay exact):
    /// a decimal coefficient read into a double is only known to that
    /// precision. [`Stability::Undecided`] says that this is not enough to
    /// decide, e.g. for `(z − 0.9)²⁰` or `(s + 1)²⁰⁰` written out as
    /// coefficients (their doubles have roots at `|z| = 1.2`
    /// and in the right half-plane: `tests/refs/stability_refs.py`).
    ///
    /// # Errors
    /// None in practice (the denominator is finite and nonzero); the
    /// `Result` is that of the polynomial tests.
    pub fn stability(&self) -> Result<Stability, LtiError> {
        check(self.den())?;
        let a: Vec<Iv> = self
            .den()
            .coeffs()
            .iter()
            // An exact zero (a typed 0) stays exact.
            .map(|&c| {
                if c == 0.0 {
                    Iv::point(0.0)
                } else {
                    Iv::new(down(c), up(c))
                }
            })
            .collect();
        Ok(match self.dt() {
            None => hurwitz_iv(&a),
            Some(_) => schur_iv(a),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn routh_verdicts() {
        let h = |c: &[f64]| hurwitz_stability(&Poly::from(c.to_vec())).unwrap();
        // (s + 1)(s + 2)(s + 3).
        assert_eq!(h(&[1.0, 6.0, 11.0, 6.0]), Stability::Stable);
        // A negative leading coefficient is the same polynomial's sign.
        assert_eq!(h(&[-1.0, -6.0, -11.0, -6.0]), Stability::Stable);
        // (s − 1)(s + 2), s² + 1 (on the axis), s (a root at 0).
        assert_eq!(h(&[1.0, 1.0, -2.0]), Stability::Unstable);
        assert_eq!(h(&[1.0, 0.0, 1.0]), Stability::Unstable);
        assert_eq!(h(&[1.0, 0.0]), Stability::Unstable);
        // s⁴ + s³ + 2s² + s + 3: positive coefficients, yet Routh's row 3
        // is 1 − 3 < 0 (two roots in the right half-plane).
        assert_eq!(h(&[1.0, 1.0, 2.0, 1.0, 3.0]), Stability::Unstable);
        assert_eq!(h(&[5.0]), Stability::Stable);
        assert!(hurwitz_stability(&Poly::zero()).is_err());
    }

    #[test]
    fn binomials_exactly_representable_are_certified() {
        // (s + 1)^n has integer coefficients, exact in binary64 up to n = 55.
        for n in [1u32, 5, 20, 40] {
            let mut c = vec![1.0_f64];
            for _ in 0..n {
                let mut next = c.clone();
                next.push(0.0);
                for i in 1..next.len() {
                    next[i] += c[i - 1];
                }
                c = next;
            }
            let v = hurwitz_stability(&Poly::from(c)).unwrap();
            assert_ne!(v, Stability::Unstable, "n = {n}");
            if n <= 20 {
                assert_eq!(v, Stability::Stable, "n = {n}");
            }
        }
    }
}
