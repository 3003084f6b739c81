//! The scalar level set of a SISO transfer function: crossings are the
//! nonnegative real roots of `R(x) = P(x) − γ²Q(x)` in `x = ν²` (see the
//! parent module for the equivalence with the Hamiltonian).

use num_complex::Complex64;

use super::refine::{localmin, zeroin};
use super::{
    HinfNorm, HinfOptions, LevelSetProblem, ScaledSiso, level_set, normalise2, nu_of_u,
    nu_to_rad_s, resonance_brackets, scale2, u_of_nu,
};
use crate::eig::eigenvalues_detailed;
use crate::poly::{abs2_in_x, companion, horner_complex};
use crate::tf::eval_rational;
use crate::{LtiError, Tf};

/// A root `x` of `R` counts as a (possibly double) real crossing if
/// `|Im x| ≤ NEAR_REAL·|x|`: near-double real roots come out of the
/// eigenvalue solver as complex pairs with tiny imaginary parts. False
/// positives only cost one gain evaluation each.
const NEAR_REAL: f64 = 1e-4;

pub(super) fn norm(
    sys: &Tf,
    poles: &[Complex64],
    opts: &HinfOptions,
) -> Result<HinfNorm, LtiError> {
    let mut prob = SisoProblem::new(sys, poles);
    level_set(&mut prob, opts)
}

/// Largest `degree·|log2 σ|` for which the gain is evaluated on the
/// original polynomials at `jω` (the powers `ω^i` stay far inside the
/// doubles); beyond it, on the frequency-scaled ones at `jν`.
const NATURAL_LOG2_SPAN: i64 = 600;

/// The problem in working units: the gain is evaluated on `wnum/wden`
/// (highest power first), times `2^wgain_log2`, at the working frequency
/// `u`: `jω` on the original polynomials normalised (continuous, ordinary
/// frequency scale), `jν` on the frequency-scaled normalised ones
/// (continuous, extreme scale: `scaled`), or `z = e^{jθ}` on the original
/// normalised ones (discrete).
struct SisoProblem {
    scaled: bool,
    wnum: Vec<f64>,
    wden: Vec<f64>,
    dnum: Vec<f64>,
    dden: Vec<f64>,
    wgain_log2: i64,
    dt: Option<f64>,
    /// Frequency scale: ω = σ·ν (continuous), tan(θ/2) = σ·ν (discrete).
    sigma: f64,
    /// `|ns(jν)|²` and `|ds(jν)|²` as polynomials in `x = ν²`, lowest power
    /// first, continuous-equivalent, and the `log2` gain that relates them
    /// to the original system.
    p: Vec<f64>,
    q: Vec<f64>,
    pq_gain_log2: i64,
    r: Vec<f64>,
    init: Vec<f64>,
    poles_c: Vec<Complex64>,
    gain_inf: f64,
}

fn derivative_desc(c: &[f64]) -> Vec<f64> {
    let n = c.len() - 1;
    if n == 0 {
        return vec![0.0];
    }
    c[..n]
        .iter()
        .enumerate()
        .map(|(i, &v)| v * (n - i) as f64)
        .collect()
}

impl SisoProblem {
    fn new(sys: &Tf, poles: &[Complex64]) -> Self {
        let num = sys.num().coeffs();
        let den = sys.den().coeffs();
        let dt = sys.dt();
        let ScaledSiso {
            ns,
            ds,
            gain_log2,
            poles_c,
            sigma,
            sigma_log2,
        } = ScaledSiso::new(num, den, dt, poles);
        let deg = (den.len() - 1) as i64;
        let scaled = dt.is_none() && deg * sigma_log2.abs() > NATURAL_LOG2_SPAN;
        let mut p = abs2_in_x(&ns);
        let mut q = abs2_in_x(&ds);
        // Normalise so that max |q_i| = 1 (R's coefficients stay O(1)).
        let qmax = q.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if qmax > 0.0 && qmax.is_finite() {
            for v in p.iter_mut().chain(q.iter_mut()) {
                *v /= qmax;
            }
        }
        let mut init = vec![0.0, f64::INFINITY];
        for pc in &poles_c {
            let m = pc.norm() / sigma;
            if m > 0.0 && m.is_finite() {
                init.push(m);
            }
            let im = pc.im.abs() / sigma;
            if im > 0.0 && im.is_finite() {
                init.push(im);
            }
        }
        let (wnum, wden, wgain_log2) = if scaled {
            (
                ns.iter().rev().copied().collect(),
                ds.iter().rev().copied().collect(),
                gain_log2,
            )
        } else {
            let (wn, a) = normalise2(num, 1.0, 0);
            let (wd, b) = normalise2(den, 1.0, 0);
            (wn, wd, a - b)
        };
        let gain_inf = match dt {
            None => {
                if wnum.len() == wden.len() {
                    scale2((wnum[0] / wden[0]).abs(), wgain_log2)
                } else {
                    0.0
                }
            }
            Some(_) => scale2(
                eval_rational(&wnum, &wden, Complex64::new(-1.0, 0.0)).norm(),
                wgain_log2,
            ),
        };
        Self {
            scaled,
            dnum: derivative_desc(&wnum),
            dden: derivative_desc(&wden),
            wnum,
            wden,
            wgain_log2,
            dt,
            sigma,
            p,
            q,
            pq_gain_log2: gain_log2,
            r: Vec::new(),
            init,
            poles_c,
            gain_inf,
        }
    }

    /// The working frequency variable: ν (scaled), ω (continuous) or
    /// θ = ω·dt.
    fn u_of(&self, nu: f64) -> f64 {
        if self.scaled {
            nu
        } else {
            u_of_nu(self.sigma, self.dt, nu)
        }
    }

    fn nu_of(&self, u: f64) -> f64 {
        if self.scaled {
            u
        } else {
            nu_of_u(self.sigma, self.dt, u)
        }
    }

    fn point(&self, u: f64) -> Complex64 {
        match self.dt {
            None => Complex64::new(0.0, u),
            Some(_) => Complex64::from_polar(1.0, u),
        }
    }

    fn gain_nat(&self, u: f64) -> f64 {
        scale2(
            eval_rational(&self.wnum, &self.wden, self.point(u)).norm(),
            self.wgain_log2,
        )
    }

    /// `d/du log|G|` at the working frequency `u`:
    /// `−Im L(ju)` (continuous) or `−Im(z·L(z))`, `z = e^{ju}` (discrete),
    /// with the logarithmic derivative `L = N'/N − D'/D`.
    fn dlog(&self, u: f64) -> f64 {
        let x = self.point(u);
        let l = horner_complex(&self.dnum, x) / horner_complex(&self.wnum, x)
            - horner_complex(&self.dden, x) / horner_complex(&self.wden, x);
        match self.dt {
            None => -l.im,
            Some(_) => -(x * l).im,
        }
    }
}

impl LevelSetProblem for SisoProblem {
    fn gain(&mut self, nu: f64) -> Result<f64, LtiError> {
        if nu.is_infinite() {
            return Ok(self.gain_inf);
        }
        Ok(self.gain_nat(self.u_of(nu)))
    }

    fn crossings(&mut self, gamma: f64, out: &mut Vec<f64>) -> Result<(), LtiError> {
        let gw = scale2(gamma, -self.pq_gain_log2);
        let g2 = gw * gw;
        let len = self.p.len().max(self.q.len());
        self.r.clear();
        self.r.resize(len, 0.0);
        for (i, v) in self.p.iter().enumerate() {
            self.r[i] += v;
        }
        for (i, v) in self.q.iter().enumerate() {
            self.r[i] -= g2 * v;
        }
        while self.r.len() > 1 && self.r[self.r.len() - 1] == 0.0 {
            self.r.pop();
        }
        let mut lo = 0;
        while lo + 1 < self.r.len() && self.r[lo] == 0.0 {
            lo += 1;
        }
        if lo > 0 {
            out.push(0.0);
        }
        let r = &self.r[lo..];
        let deg = r.len() - 1;
        match deg {
            0 => {}
            1 => {
                let x = -r[0] / r[1];
                if x >= 0.0 {
                    out.push(x.sqrt());
                }
            }
            _ => {
                let desc: Vec<f64> = r.iter().rev().copied().collect();
                let ev = eigenvalues_detailed(companion(&desc))?.values;
                for x in ev {
                    if x.im < 0.0 {
                        continue;
                    }
                    let m = x.norm();
                    if x.im <= NEAR_REAL * m && x.re >= -NEAR_REAL * m {
                        out.push(x.re.max(0.0).sqrt());
                    }
                }
            }
        }
        Ok(())
    }

    fn refine(&mut self, lo: f64, hi: f64, nu0: f64, g0: f64) -> Result<(f64, f64), LtiError> {
        let (a, b, u0) = (self.u_of(lo), self.u_of(hi), self.u_of(nu0));
        let d0 = self.dlog(u0);
        let xtol = 0.0;
        let mut root = None;
        if d0 > 0.0 {
            let db = self.dlog(b);
            if db < 0.0 {
                root = Some(zeroin(|u| self.dlog(u), u0, b, d0, db, xtol));
            }
        } else if d0 < 0.0 {
            let da = self.dlog(a);
            if da > 0.0 {
                root = Some(zeroin(|u| self.dlog(u), a, u0, da, d0, xtol));
            }
        } else {
            return Ok((nu0, g0));
        }
        let (u, g) = match root {
            Some(u) => (u, self.gain_nat(u)),
            None => {
                let (u, mg) = localmin(|u| -self.gain_nat(u), a, b, u0, -g0);
                (u, -mg)
            }
        };
        if g > g0 {
            Ok((self.nu_of(u), g))
        } else {
            Ok((nu0, g0))
        }
    }

    fn initial_candidates(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.init);
    }

    fn cheap_gain(&self) -> bool {
        true
    }

    fn initial_brackets(&self, out: &mut Vec<(f64, f64, f64)>) {
        resonance_brackets(&self.poles_c, self.sigma, out);
    }

    fn to_rad_s(&self, nu: f64) -> f64 {
        nu_to_rad_s(self.sigma, self.dt, nu)
    }
}
