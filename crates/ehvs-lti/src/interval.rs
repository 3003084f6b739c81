//! Closed intervals of `f64` with outward rounding, for the rigorous
//! enclosures of [`crate::sampled`] and [`crate::schur_cohn`].
//!
//! Every operation computes its bounds in round-to-nearest and then moves
//! them outwards by at least one ulp, with the branch-free successor of
//! Rump et al.: `up(c) = c + (|c|·2⁻⁵² + η)` (`η` the smallest subnormal),
//! which is `≥ succ(c)` for every finite `c`, and `down(c) = −up(−c)`. A
//! round-to-nearest result lies within half an ulp of the exact one, so the
//! widened interval contains the exact result of the operation on any
//! points of the operands: the enclosure property, without changing the
//! processor's rounding mode. Overflow gives infinite bounds (still an
//! enclosure); a NaN bound (only from `∞ − ∞` or `0·∞`) makes every test
//! on the interval fail, so nothing is certified from it.
//!
//! # References
//! - R. E. Moore, R. B. Kearfott, M. J. Cloud, *Introduction to Interval
//!   Analysis*, SIAM 2009, ch. 2–3 (interval arithmetic, enclosures of
//!   ranges).
//! - S. M. Rump, P. Zimmermann, S. Boldo, G. Melquiond, "Computing
//!   predecessor and successor in rounding to nearest", BIT Numerical
//!   Mathematics 49 (2009) 419–431, doi:10.1007/s10543-009-0218-z (their
//!   φ = 2⁻⁵³(1 + 2⁻⁵²); the larger 2⁻⁵² used here only widens).

use std::ops::{Add, Mul, Neg, Sub};

/// `≥ succ(c)` for finite `c` (module docs); `±∞` stay infinite or become
/// NaN, which no test on an interval accepts.
#[inline(always)]
pub(crate) fn up(c: f64) -> f64 {
    c + (c.abs() * f64::EPSILON + f64::from_bits(1))
}

/// `≤ pred(c)` for finite `c`.
#[inline(always)]
pub(crate) fn down(c: f64) -> f64 {
    c - (c.abs() * f64::EPSILON + f64::from_bits(1))
}

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Iv {
    pub lo: f64,
    pub hi: f64,
}

impl Iv {
    /// The point interval `[x, x]` (exact: `x` is a binary64 number).
    #[inline(always)]
    pub const fn point(x: f64) -> Self {
        Self { lo: x, hi: x }
    }

    /// `[lo, hi]` as given (the caller guarantees `lo <= hi`).
    #[inline(always)]
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }

    /// The intersection with `[lo, hi]`: `[max(self.lo, lo), min(self.hi, hi)]`.
    #[inline(always)]
    pub fn clamp(self, lo: f64, hi: f64) -> Self {
        Self {
            lo: self.lo.max(lo),
            hi: self.hi.min(hi),
        }
    }

    /// The midpoint (not rounded outwards: a representative, not a bound).
    #[inline(always)]
    pub fn mid(self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// `max |x|` over the interval.
    #[inline(always)]
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The product with a scalar `k` (exact binary64).
    #[inline(always)]
    pub fn scale(self, k: f64) -> Self {
        let (a, b) = (self.lo * k, self.hi * k);
        if k >= 0.0 {
            Self::new(down(a), up(b))
        } else {
            Self::new(down(b), up(a))
        }
    }

    /// The product with an interval known to be nonnegative (`x.lo >= 0`):
    /// two products instead of four.
    #[inline(always)]
    pub fn mul_nonneg(self, x: Iv) -> Self {
        if self.lo >= 0.0 {
            Self::new(down(self.lo * x.lo), up(self.hi * x.hi))
        } else if self.hi <= 0.0 {
            Self::new(down(self.lo * x.hi), up(self.hi * x.lo))
        } else {
            Self::new(down(self.lo * x.hi), up(self.hi * x.hi))
        }
    }

    /// `self²` (tighter than `self·self`: never negative).
    #[inline(always)]
    pub fn sqr(self) -> Self {
        if self.lo >= 0.0 {
            Self::new(down(self.lo * self.lo).max(0.0), up(self.hi * self.hi))
        } else if self.hi <= 0.0 {
            Self::new(down(self.hi * self.hi).max(0.0), up(self.lo * self.lo))
        } else {
            let m = self.mag();
            Self::new(0.0, up(m * m))
        }
    }

    /// `self / d` for `d` not containing 0 (otherwise `[−∞, ∞]`).
    #[inline]
    pub fn div(self, d: Iv) -> Self {
        if d.lo > 0.0 || d.hi < 0.0 {
            let q = [
                self.lo / d.lo,
                self.lo / d.hi,
                self.hi / d.lo,
                self.hi / d.hi,
            ];
            let lo = q[0].min(q[1]).min(q[2]).min(q[3]);
            let hi = q[0].max(q[1]).max(q[2]).max(q[3]);
            Self::new(down(lo), up(hi))
        } else {
            Self::new(f64::NEG_INFINITY, f64::INFINITY)
        }
    }
}

impl Add for Iv {
    type Output = Iv;
    #[inline(always)]
    fn add(self, b: Iv) -> Iv {
        Iv::new(down(self.lo + b.lo), up(self.hi + b.hi))
    }
}

impl Sub for Iv {
    type Output = Iv;
    #[inline(always)]
    fn sub(self, b: Iv) -> Iv {
        Iv::new(down(self.lo - b.hi), up(self.hi - b.lo))
    }
}

impl Neg for Iv {
    type Output = Iv;
    #[inline(always)]
    fn neg(self) -> Iv {
        Iv::new(-self.hi, -self.lo)
    }
}

impl Mul for Iv {
    type Output = Iv;
    #[inline(always)]
    fn mul(self, b: Iv) -> Iv {
        if b.lo >= 0.0 {
            return self.mul_nonneg(b);
        }
        if self.lo >= 0.0 {
            return b.mul_nonneg(self);
        }
        let p = [
            self.lo * b.lo,
            self.lo * b.hi,
            self.hi * b.lo,
            self.hi * b.hi,
        ];
        let lo = p[0].min(p[1]).min(p[2]).min(p[3]);
        let hi = p[0].max(p[1]).max(p[2]).max(p[3]);
        Iv::new(down(lo), up(hi))
    }
}

/// Interval polynomials, coefficients highest power first.
pub(crate) mod ipoly {
    use super::Iv;

    /// `Σ a_k x^k` for the point coefficients `a` (highest power first),
    /// as intervals.
    #[cfg(test)]
    pub fn from_f64(a: &[f64]) -> Vec<Iv> {
        a.iter().map(|&v| Iv::point(v)).collect()
    }

    /// Product of two interval polynomials.
    pub fn mul(a: &[Iv], b: &[Iv]) -> Vec<Iv> {
        let mut out = vec![Iv::point(0.0); a.len() + b.len() - 1];
        for (i, &x) in a.iter().enumerate() {
            for (j, &y) in b.iter().enumerate() {
                out[i + j] = out[i + j] + x * y;
            }
        }
        out
    }

    /// Sum, aligned at the constant term.
    pub fn add(a: &[Iv], b: &[Iv]) -> Vec<Iv> {
        let n = a.len().max(b.len());
        let mut out = vec![Iv::point(0.0); n];
        for (k, &v) in a.iter().rev().enumerate() {
            out[n - 1 - k] = out[n - 1 - k] + v;
        }
        for (k, &v) in b.iter().rev().enumerate() {
            out[n - 1 - k] = out[n - 1 - k] + v;
        }
        out
    }

    /// First derivative (`[0]` for constants).
    pub fn derivative(a: &[Iv]) -> Vec<Iv> {
        let n = a.len() - 1;
        if n == 0 {
            return vec![Iv::point(0.0)];
        }
        a[..n]
            .iter()
            .enumerate()
            .map(|(i, &c)| c.scale((n - i) as f64))
            .collect()
    }

    /// Value at an interval argument known to be nonnegative (Horner).
    #[inline]
    pub fn eval_nonneg(a: &[Iv], x: Iv) -> Iv {
        let mut acc = a[0];
        for &c in &a[1..] {
            acc = acc.mul_nonneg(x) + c;
        }
        acc
    }

    /// Midpoints of the coefficients, for fast (non-rigorous) evaluation.
    pub fn mids(a: &[Iv]) -> Vec<f64> {
        a.iter().map(|c| c.mid()).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn operations_enclose_the_exact_results() {
        // The exact sum of binary64 0.1 and 0.2 is 0.3000000000000000166…,
        // which rounds to 0.30000000000000004; the enclosure holds it.
        let s = Iv::point(0.1) + Iv::point(0.2);
        assert!(s.lo < 0.1 + 0.2 && 0.1 + 0.2 < s.hi && s.lo >= 0.3);
        let a = Iv::new(-1.0, 2.0);
        let b = Iv::new(-3.0, 0.5);
        let p = a * b;
        assert!(p.lo <= -6.0 && p.hi >= 3.0 && p.lo > -6.0 - 1e-14 && p.hi < 3.0 + 1e-14);
        assert!(a.sqr().lo == 0.0 && a.sqr().hi >= 4.0);
        let q = Iv::point(1.0).div(Iv::point(3.0));
        assert!(q.lo < 1.0 / 3.0 && q.hi > 1.0 / 3.0);
        assert!(Iv::point(1.0).div(a).lo.is_infinite());
        let n = Iv::new(-2.0, -1.0).mul_nonneg(Iv::new(0.5, 4.0));
        assert!(n.lo <= -8.0 && n.hi >= -0.5);
        assert!(Iv::new(1.0, 2.0).scale(-2.0).lo <= -4.0);
    }

    #[test]
    fn horner_encloses_the_range() {
        // p(x) = x² − x on [0, 1] has range [−1/4, 0].
        let p = ipoly::from_f64(&[1.0, -1.0, 0.0]);
        let r = ipoly::eval_nonneg(&p, Iv::new(0.0, 1.0));
        assert!(r.lo <= -0.25 && r.hi >= 0.0);
        let d = ipoly::derivative(&p);
        assert_eq!(d.len(), 2);
        let v = ipoly::eval_nonneg(&d, Iv::point(0.5));
        assert!(v.lo <= 0.0 && v.hi >= 0.0 && v.hi - v.lo < 1e-14);
        let close = |a: &[Iv], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, &y)| x.lo <= y && y <= x.hi && x.hi - x.lo < 1e-14)
        };
        let m = ipoly::mul(&p, &ipoly::from_f64(&[1.0, 1.0]));
        assert!(close(&m, &[1.0, 0.0, -1.0, 0.0]), "{m:?}");
        let s = ipoly::add(&p, &ipoly::from_f64(&[2.0]));
        assert!(close(&s, &[1.0, -1.0, 2.0]), "{s:?}");
    }
}
