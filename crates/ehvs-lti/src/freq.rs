//! Bode data: magnitude in dB and unwrapped phase in degrees on a
//! frequency grid ([`bode`]), and the logarithmic frequency grid
//! ([`log_grid`]).

use num_complex::Complex64;

use crate::tf::freq_point;
use crate::{LtiError, Tf};

/// A Bode diagram's data. All vectors have the length of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeData {
    /// Frequencies in rad/s (the grid given).
    pub w_rad_s: Vec<f64>,
    /// `20·log10|G|` in dB (`−∞` at an exact zero on the axis, `+∞` at an
    /// exact pole).
    pub mag_db: Vec<f64>,
    /// Phase in degrees, unwrapped (see [`bode`]).
    pub phase_deg: Vec<f64>,
}

/// `points` frequencies from `lo` to `hi` (rad/s, `0 < lo ≤ hi`, finite),
/// equally spaced in `log10 ω`, both ends included: the `i`-th is
/// `10^(a + (b − a)·i/(points − 1))` with `a = log10 lo`, `b = log10 hi`
/// (MATLAB's `logspace(a, b, points)`). `points = 1` gives `[lo]`, `0` an
/// empty grid. Outside the domain the entries are NaN or infinite.
#[must_use]
pub fn log_grid(lo: f64, hi: f64, points: usize) -> Vec<f64> {
    let (a, b) = (lo.log10(), hi.log10());
    match points {
        0 => Vec::new(),
        1 => vec![lo],
        n => (0..n)
            .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
            .collect(),
    }
}

/// Most points [`log_grid_per_decade`] returns: a caller's `per_decade`
/// never turns into an unbounded allocation.
pub const MAX_GRID_POINTS: usize = 1 << 20;

/// The [`log_grid`] from `lo` to `hi` with at least `per_decade` points per
/// decade: `⌈decades·per_decade⌉ + 1` points (at least 2, at most
/// [`MAX_GRID_POINTS`], thinned evenly if the range asks for more).
/// Outside the domain (`lo` or `hi` not finite and `> 0`, or `lo > hi`)
/// the grid is empty: callers must treat an empty grid as "no range".
#[must_use]
pub fn log_grid_per_decade(lo: f64, hi: f64, per_decade: usize) -> Vec<f64> {
    let in_domain = lo > 0.0 && lo.is_finite() && hi.is_finite() && lo <= hi;
    if !in_domain {
        return Vec::new();
    }
    let decades = hi.log10() - lo.log10();
    // The float-to-int cast saturates; the cap keeps `+ 1` and the
    // allocation bounded.
    let wanted = (decades * per_decade as f64).ceil() as usize;
    let intervals = wanted.clamp(1, MAX_GRID_POINTS - 1);
    log_grid(lo, hi, intervals + 1)
}

/// Bode data of `sys` on the grid `w_rad_s` (any order, `≥ 0`).
///
/// The magnitude and the principal phase come from the direct evaluation
/// [`Tf::freq_response`]. The branch of the phase is taken from the
/// factored form `arg k + Σ arg(x − zᵢ) − Σ arg(x − pᵢ)` (`x = jω` or
/// `e^{jω·dt}`, `k` the ratio of leading coefficients, `arg k = 180°` if
/// negative), which is continuous in ω between poles and zeros on the axis,
/// so the result does not depend on how fine the grid is (unlike
/// sample-to-sample unwrapping). An integrator thus reads −90°, `1/s³`
/// −270°.
///
/// # Errors
/// [`LtiError::InvalidOption`] for a negative or non-finite frequency,
/// [`LtiError::EigenNoConvergence`] from the pole/zero computation.
pub fn bode(sys: &Tf, w_rad_s: &[f64]) -> Result<BodeData, LtiError> {
    if let Some(&w) = w_rad_s.iter().find(|w| !(w.is_finite() && **w >= 0.0)) {
        return Err(LtiError::InvalidOption {
            name: "w_rad_s",
            value: w,
            requirement: "finite and >= 0",
        });
    }
    let zeros = sys.zeros()?;
    let poles = sys.poles()?;
    let k = sys.num().leading() / sys.den().leading();
    let mut mag_db = Vec::with_capacity(w_rad_s.len());
    let mut phase_deg = Vec::with_capacity(w_rad_s.len());
    for &w in w_rad_s {
        let x = freq_point(w, sys.dt());
        let g = sys.freq_response(w);
        mag_db.push(20.0 * g.norm().log10());
        let principal = if g.re.is_finite() && g.im.is_finite() {
            g.im.atan2(g.re).to_degrees()
        } else {
            0.0
        };
        if sys.num().is_zero() {
            phase_deg.push(0.0);
            continue;
        }
        let mut factored = if k < 0.0 { 180.0 } else { 0.0 };
        for z in &zeros {
            factored += arg_deg(x - z);
        }
        for p in &poles {
            factored -= arg_deg(x - p);
        }
        let turns = ((factored - principal) / 360.0).round();
        phase_deg.push(principal + 360.0 * turns);
    }
    Ok(BodeData {
        w_rad_s: w_rad_s.to_vec(),
        mag_db,
        phase_deg,
    })
}

fn arg_deg(z: Complex64) -> f64 {
    z.im.atan2(z.re).to_degrees()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_grid_per_decade_is_bounded_and_empty_outside_its_domain() {
        // An infinite end (a plant corner at 1e308 times 1e3) used to ask
        // for usize::MAX + 1 points.
        for (lo, hi) in [
            (1e-3, f64::INFINITY),
            (0.0, 1.0),
            (f64::NAN, 1.0),
            (2.0, 1.0),
        ] {
            assert!(log_grid_per_decade(lo, hi, 20).is_empty(), "{lo} {hi}");
        }
        let w = log_grid_per_decade(f64::MIN_POSITIVE, f64::MAX, usize::MAX);
        assert_eq!(w.len(), MAX_GRID_POINTS);
        assert_eq!(log_grid_per_decade(1.0, 100.0, 3).len(), 7);
    }

    #[test]
    fn log_grid_endpoints() {
        let w = log_grid(1e-2, 1e3, 6);
        for (a, b) in w.iter().zip([1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3]) {
            assert!((a - b).abs() <= 1e-15 * b, "{a} vs {b}");
        }
        assert!(log_grid(1.0, 10.0, 0).is_empty());
        assert_eq!(log_grid(3.0, 10.0, 1), vec![3.0]);
    }

    #[test]
    fn per_decade_density() {
        // 5 decades at 10 per decade: 50 intervals.
        let g = log_grid_per_decade(1e-2, 1e3, 10);
        assert_eq!(g.len(), 51);
        assert!((g[0] - 1e-2).abs() < 1e-16 && (g[50] - 1e3).abs() < 1e-10);
        assert!((g[10] - 0.1).abs() < 1e-15);
        assert_eq!(g, log_grid(1e-2, 1e3, 51));
        // A fraction of a decade rounds up; an empty range keeps both ends.
        assert_eq!(log_grid_per_decade(1.0, 1.5, 10).len(), 3);
        assert_eq!(log_grid_per_decade(2.0, 2.0, 10), vec![2.0, 2.0]);
    }

    #[test]
    fn bode_of_a_lag() {
        // 1/(s + 1): −3.01 dB and −45° at the corner, −90° far above it.
        let g = Tf::new([1.0], [1.0, 1.0]).unwrap();
        let b = bode(&g, &[1.0, 1e3]).unwrap();
        assert!((b.mag_db[0] + 10.0 * 2f64.log10()).abs() < 1e-12);
        assert!((b.phase_deg[0] + 45.0).abs() < 1e-12);
        assert!((b.phase_deg[1] + 90.0).abs() < 0.1);
    }

    #[test]
    fn triple_integrator_and_lag_phases() {
        let g = Tf::new([1.0], [1.0, 0.0, 0.0, 0.0]).unwrap();
        let b = bode(&g, &[0.1, 1.0, 10.0]).unwrap();
        for (p, m, w) in b
            .phase_deg
            .iter()
            .zip(&b.mag_db)
            .zip(&b.w_rad_s)
            .map(|((p, m), w)| (p, m, w))
        {
            assert!((p + 270.0).abs() < 1e-12);
            assert!((m + 60.0 * w.log10()).abs() < 1e-12);
        }
        // Three decades apart, a coarse grid: 1/(s+1)^4 goes from 0 to −360°.
        let g = Tf::new([1.0], [1.0, 4.0, 6.0, 4.0, 1.0]).unwrap();
        let b = bode(&g, &[1e-3, 1e3]).unwrap();
        assert!(b.phase_deg[0].abs() < 0.3);
        assert!((b.phase_deg[1] + 360.0).abs() < 0.3);
        // −1/(s+1) starts at 180° and tends to 90°.
        let g = Tf::new([-1.0], [1.0, 1.0]).unwrap();
        let b = bode(&g, &[1e-6, 1e6]).unwrap();
        assert!((b.phase_deg[0] - 180.0).abs() < 1e-3);
        assert!((b.phase_deg[1] - 90.0).abs() < 1e-3);
    }

    #[test]
    fn discrete_delay_phase_is_linear() {
        // z⁻² = 1/z²: phase −2ωT, unwrapped past −180°.
        let g = Tf::discrete([1.0], [1.0, 0.0, 0.0], 0.1).unwrap();
        let w = [1.0, 10.0, 20.0, 30.0];
        let b = bode(&g, &w).unwrap();
        for (p, w) in b.phase_deg.iter().zip(w) {
            assert!((p + (2.0 * w * 0.1_f64).to_degrees()).abs() < 1e-10, "{p}");
        }
    }
}
