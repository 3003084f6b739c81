//! Schur stability of a real polynomial (every root strictly inside the
//! unit circle) decided by the Schur–Cohn recursion in interval arithmetic,
//! so that the verdict does not rest on computed roots.
//!
//! # Method
//! For `p(z) = a₀zⁿ + … + aₙ` (`a₀ ≠ 0`) let `k = aₙ/a₀` (the reflection
//! coefficient; `|k|` is the product of the root moduli). Schur–Cohn:
//! `p` is Schur stable iff `|k| < 1` and the degree-`n−1` polynomial
//! `(p(z) − k·p*(z))/z`, with `p*` the reversed polynomial, i.e. the
//! coefficients `a_j − k·a_{n−j}` for `j = 0 … n−1`, is Schur stable.
//! Every step is evaluated on intervals (`interval.rs`, outward-rounded) that enclose
//! the exact values for the given binary64 coefficients:
//! - every `|k|` certified `< 1`: [`SchurStability::Stable`];
//! - at the first `|k|` that is not, if it is certified `> 1`:
//!   [`SchurStability::Unstable`] (a root on or outside the unit circle);
//! - otherwise [`SchurStability::Undecided`]: a root lies within rounding
//!   of the unit circle, and no floating-point verdict would be honest.
//!
//! # References
//! E. I. Jury, *Theory and Application of the z-Transform Method*, Wiley
//! 1964, ch. 3; P. Henrici, *Applied and Computational Complex Analysis*,
//! vol. 1, Wiley 1974, §6.8 (the Schur–Cohn algorithm).

use crate::interval::Iv;
use crate::stability::Stability;
use crate::{LtiError, Poly};

/// The verdict of [`schur_stability`]: the crate's one stability verdict.
pub type SchurStability = Stability;

/// Decides whether every root of `p` lies strictly inside the unit circle
/// (see the module docs). Constants (degree 0, nonzero) are stable.
///
/// # Errors
/// [`LtiError::NonFinite`] for non-finite coefficients,
/// [`LtiError::ZeroDenominator`] for the zero polynomial.
///
/// # Example
/// ```
/// use ehvs_lti::{Poly, SchurStability, schur_stability};
/// // (z − 0.5)(z + 0.9): stable; (z − 0.5)(z − 1.1): not.
/// assert_eq!(schur_stability(&Poly::from([1.0, 0.4, -0.45]))?, SchurStability::Stable);
/// assert_eq!(schur_stability(&Poly::from([1.0, -1.6, 0.55]))?, SchurStability::Unstable);
/// // z − 1 lies on the circle: certified not stable.
/// assert_eq!(schur_stability(&Poly::from([1.0, -1.0]))?, SchurStability::Unstable);
/// # Ok::<(), ehvs_lti::LtiError>(())
/// ```
pub fn schur_stability(p: &Poly) -> Result<SchurStability, LtiError> {
    if !p.is_finite() {
        return Err(LtiError::NonFinite { what: "polynomial" });
    }
    if p.is_zero() {
        return Err(LtiError::ZeroDenominator);
    }
    Ok(schur_iv(p.coeffs().iter().map(|&c| Iv::point(c)).collect()))
}

/// The Schur–Cohn recursion on interval coefficients (highest power first,
/// the leading one nonzero).
pub(crate) fn schur_iv(mut a: Vec<Iv>) -> SchurStability {
    let mut b = Vec::with_capacity(a.len());
    while a.len() > 1 {
        let n = a.len() - 1;
        let k = a[n].div(a[0]);
        if k.lo > -1.0 && k.hi < 1.0 {
            b.clear();
            for j in 0..n {
                b.push(a[j] - k * a[n - j]);
            }
            std::mem::swap(&mut a, &mut b);
            // The leading coefficient a₀(1 − k²) is nonzero when |k| < 1;
            // an interval that still contains 0 cannot divide.
            if a[0].lo <= 0.0 && a[0].hi >= 0.0 {
                return SchurStability::Undecided;
            }
        } else if k.lo > 1.0 || k.hi < -1.0 || is_exact_unit(a[n], a[0]) {
            return SchurStability::Unstable;
        } else {
            return SchurStability::Undecided;
        }
    }
    SchurStability::Stable
}

/// `|x| = |y|` exactly for point intervals: the product of the root moduli
/// is exactly 1, so some root lies on or outside the unit circle.
fn is_exact_unit(x: Iv, y: Iv) -> bool {
    x.lo.to_bits() == x.hi.to_bits()
        && y.lo.to_bits() == y.hi.to_bits()
        && x.lo.abs().to_bits() == y.lo.abs().to_bits()
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    fn poly_from_roots(r: &[Complex64]) -> Poly {
        Poly::from_roots(r, 1.0).unwrap()
    }

    #[test]
    fn verdicts_follow_the_largest_root() {
        let c = |re: f64, im: f64| Complex64::new(re, im);
        let stable = poly_from_roots(&[c(0.9, 0.3), c(0.9, -0.3), c(-0.5, 0.0), c(0.1, 0.0)]);
        assert_eq!(schur_stability(&stable).unwrap(), SchurStability::Stable);
        // |0.8 ± 0.7j| = 1.063.
        let unstable = poly_from_roots(&[c(0.8, 0.7), c(0.8, -0.7), c(0.2, 0.0)]);
        assert_eq!(
            schur_stability(&unstable).unwrap(),
            SchurStability::Unstable
        );
        // A root just inside (1 − 1e-9) is still certified.
        let close = poly_from_roots(&[c(1.0 - 1e-9, 0.0), c(0.3, 0.0)]);
        assert_eq!(schur_stability(&close).unwrap(), SchurStability::Stable);
        let out = poly_from_roots(&[c(1.0 + 1e-9, 0.0), c(0.3, 0.0)]);
        assert_eq!(schur_stability(&out).unwrap(), SchurStability::Unstable);
        // Exactly on the circle: z² + 1.
        assert_eq!(
            schur_stability(&Poly::from([1.0, 0.0, 1.0])).unwrap(),
            SchurStability::Unstable
        );
        assert_eq!(
            schur_stability(&Poly::constant(2.0)).unwrap(),
            SchurStability::Stable
        );
        assert!(schur_stability(&Poly::zero()).is_err());
        assert!(schur_stability(&Poly::from([1.0, f64::NAN])).is_err());
    }
}
