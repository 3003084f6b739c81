//! Gain and phase margins of a SISO loop transfer function `L`.
//!
//! Crossovers are found as roots of polynomials, not on a grid: with
//! `L = N/D`, `x = ω²`, `N(jω) = E_N(x) + jω·O_N(x)` (same for `D`):
//! - gain crossovers `|L| = 1`: nonnegative real roots of
//!   `|N|²(x) − |D|²(x)`;
//! - phase crossovers `L` real and negative: roots of
//!   `Im(N·D̄)/ω = O_N·E_D − E_N·O_D` where `Re(N·D̄) = E_N·E_D + x·O_N·O_D < 0`,
//!   and `ω = 0` itself if `L(0)` is finite and negative.
//!
//! Discrete loops go through the bilinear map `z = (1 + s)/(1 − s)`, which
//! preserves gains and phases and maps `ν` to `ω = 2·atan(ν)/dt`. Frequencies
//! are scaled by the geometric mean of the pole magnitudes first, as in the
//! H∞ norm.

use crate::hinf::{ScaledSiso, nu_to_rad_s, scale2};
use crate::poly::{Poly, abs2_in_x, even_odd_in_x, mul_coeffs};
use crate::{LtiError, Tf};

/// Stability margins of a loop. `None` where the crossover does not exist
/// (an infinite margin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain margin as a factor (not dB): `1/|L(jω_pc)|` at the phase
    /// crossover whose margin is closest to 1 (smallest `|log GM|`; a value
    /// below 1 means a gain *reduction* destabilises).
    pub gain_margin: Option<f64>,
    /// Phase margin in degrees, `180° + ∠L(jω_gc)` wrapped to `(−180, 180]`,
    /// at the gain crossover with the smallest `|PM|`.
    pub phase_margin_deg: Option<f64>,
    /// Gain-crossover frequency (`|L| = 1`) of `phase_margin_deg`, rad/s.
    pub w_gc_rad_s: Option<f64>,
    /// Phase-crossover frequency (`∠L = −180°`) of `gain_margin`, rad/s.
    pub w_pc_rad_s: Option<f64>,
}

/// A root `x` counts as real if `|Im x| ≤ REAL_TOL·|x|`.
const REAL_TOL: f64 = 1e-8;

fn nonneg_real_roots(asc: &[f64]) -> Result<Vec<f64>, LtiError> {
    let desc: Vec<f64> = asc.iter().rev().copied().collect();
    let p = Poly::new(desc);
    if p.is_zero() {
        return Ok(Vec::new());
    }
    Ok(p.roots()?
        .into_iter()
        .filter(|x| x.im >= 0.0 && x.im <= REAL_TOL * x.norm() && x.re >= -REAL_TOL * x.norm())
        .map(|x| x.re.max(0.0))
        .collect())
}

/// Gain and phase margins of the loop `l` (continuous or discrete).
///
/// # Errors
/// [`LtiError::EigenNoConvergence`] from the root computations.
///
/// # Example
/// ```
/// use ehvs_lti::{margins, Tf};
/// // L = 1/(s(s+1)(s+2)): GM = 6 at ω = √2.
/// let l = Tf::new([1.0], [1.0, 3.0, 2.0, 0.0]).unwrap();
/// let m = margins(&l).unwrap();
/// assert!((m.gain_margin.unwrap() - 6.0).abs() < 1e-12);
/// assert!((m.w_pc_rad_s.unwrap() - 2f64.sqrt()).abs() < 1e-12);
/// ```
pub fn margins(l: &Tf) -> Result<Margins, LtiError> {
    let num = l.num().coeffs();
    let den = l.den().coeffs();
    let ScaledSiso {
        ns,
        ds,
        sigma,
        gain_log2,
        ..
    } = ScaledSiso::new(num, den, l.dt(), &l.poles()?);
    // |L| = 1 needs the gain the normalisation took out.
    let ns: Vec<f64> = ns.iter().map(|&v| scale2(v, gain_log2)).collect();
    let to_rad_s = |nu: f64| nu_to_rad_s(sigma, l.dt(), nu);

    // Gain crossovers.
    let (p, q) = (abs2_in_x(&ns), abs2_in_x(&ds));
    let mut r = vec![0.0; p.len().max(q.len())];
    for (i, v) in p.iter().enumerate() {
        r[i] += v;
    }
    for (i, v) in q.iter().enumerate() {
        r[i] -= v;
    }
    let mut best_pm: Option<(f64, f64)> = None;
    for x in nonneg_real_roots(&r)? {
        let w = to_rad_s(x.sqrt());
        let g = l.freq_response(w);
        let mut pm = 180.0 + g.im.atan2(g.re).to_degrees();
        if pm > 180.0 {
            pm -= 360.0;
        }
        if best_pm.is_none_or(|(b, _)| pm.abs() < b.abs()) {
            best_pm = Some((pm, w));
        }
    }

    // Phase crossovers.
    let (en, on) = even_odd_in_x(&ns);
    let (ed, od) = (even_odd_in_x(&ds).0, even_odd_in_x(&ds).1);
    let sub = |a: Vec<f64>, b: Vec<f64>| -> Vec<f64> {
        let mut out = vec![0.0; a.len().max(b.len())];
        for (i, v) in a.iter().enumerate() {
            out[i] += v;
        }
        for (i, v) in b.iter().enumerate() {
            out[i] -= v;
        }
        out
    };
    let prod = |a: &[f64], b: &[f64]| -> Vec<f64> {
        if a.is_empty() || b.is_empty() {
            vec![0.0]
        } else {
            mul_coeffs(a, b)
        }
    };
    let h = sub(prod(&on, &ed), prod(&en, &od));
    let mut cands = nonneg_real_roots(&h)?;
    cands.push(0.0);
    let mut best_gm: Option<(f64, f64)> = None;
    for x in cands {
        let w = to_rad_s(x.sqrt());
        let g = l.freq_response(w);
        if !(g.re.is_finite() && g.im.is_finite()) || g.re >= 0.0 || g.norm() == 0.0 {
            continue;
        }
        // A real negative value (the roots above only make Im vanish).
        if g.im.abs() > 1e-6 * g.norm() {
            continue;
        }
        let gm = 1.0 / g.norm();
        if best_gm.is_none_or(|(b, _)| gm.ln().abs() < b.ln().abs()) {
            best_gm = Some((gm, w));
        }
    }
    Ok(Margins {
        gain_margin: best_gm.map(|(g, _)| g),
        phase_margin_deg: best_pm.map(|(p, _)| p),
        w_gc_rad_s: best_pm.map(|(_, w)| w),
        w_pc_rad_s: best_gm.map(|(_, w)| w),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::c2d::{C2dMethod, Discretize};

    #[test]
    fn third_order_loop() {
        // L = 1/(s(s+1)(s+2)). Gain crossover: ω²(ω²+1)(ω²+4) = 1, i.e.
        // x³ + 5x² + 4x − 1 = 0 (Newton here, independently of the library);
        // PM = 180 − 90 − atan ω − atan(ω/2).
        let l = Tf::new([1.0], [1.0, 3.0, 2.0, 0.0]).unwrap();
        let m = margins(&l).unwrap();
        let mut x = 0.2_f64;
        for _ in 0..50 {
            x -= (x * x * x + 5.0 * x * x + 4.0 * x - 1.0) / (3.0 * x * x + 10.0 * x + 4.0);
        }
        let wg = x.sqrt();
        let pm = 90.0 - wg.atan().to_degrees() - (wg / 2.0).atan().to_degrees();
        assert!((m.w_gc_rad_s.unwrap() - wg).abs() < 1e-13);
        assert!((m.phase_margin_deg.unwrap() - pm).abs() < 1e-11);
        assert!((m.gain_margin.unwrap() - 6.0).abs() < 1e-12);
        // Tustin keeps values at warped frequencies: GM 6 at (2/T)atan(√2·T/2).
        let t = 0.01;
        let ld = l.c2d(t, C2dMethod::Tustin).unwrap();
        let md = margins(&ld).unwrap();
        assert!((md.gain_margin.unwrap() - 6.0).abs() < 1e-9);
        let wpc = 2.0 / t * (2f64.sqrt() * t / 2.0).atan();
        assert!((md.w_pc_rad_s.unwrap() - wpc).abs() < 1e-9);
        assert!((md.phase_margin_deg.unwrap() - pm).abs() < 1e-7);
    }

    #[test]
    fn no_crossovers() {
        // L = 0.5/(s+1): |L| < 1 and the phase never reaches −180°.
        let m = margins(&Tf::new([0.5], [1.0, 1.0]).unwrap()).unwrap();
        assert_eq!(
            m,
            Margins {
                gain_margin: None,
                phase_margin_deg: None,
                w_gc_rad_s: None,
                w_pc_rad_s: None
            }
        );
        // L = −2: phase −180° at ω = 0, GM = 1/2.
        let m = margins(&Tf::new([-2.0], [1.0]).unwrap()).unwrap();
        assert!((m.gain_margin.unwrap() - 0.5).abs() < 1e-15);
    }
}
