//! Frequency sweeps: the frequency range that matters for a plant and its
//! weights, and local peaks refined by golden-section search (the grids are
//! [`ehvs_lti::log_grid_per_decade`]). These guide the tuner's local model;
//! every norm the module reports is computed by [`ehvs_lti::hinf_norm_tf`],
//! never by a sweep.

use ehvs_lti::Tf;

use super::weights::Weights;

/// The frequency range, rad/s, in which the loop of `plant` with these
/// weights can have features: three decades beyond the smallest and the
/// largest nonzero corner frequency of the plant (its pole and zero
/// magnitudes) and of the weights (`N1·ωc`, `ωc`, `ωc/N2`).
#[must_use]
pub fn design_range(plant: &Tf, w: &Weights) -> (f64, f64) {
    let wc = w.cutoff_rad_s();
    let b = w.bounds();
    let mut corners = vec![b.n1 * wc, wc, wc / b.n2];
    for roots in [plant.poles(), plant.zeros()].into_iter().flatten() {
        corners.extend(
            roots
                .iter()
                .map(|r| r.norm())
                .filter(|m| *m > 0.0 && m.is_finite()),
        );
    }
    let lo = corners.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = corners.iter().copied().fold(0.0, f64::max);
    (lo * 1e-3, hi * 1e3)
}

/// Indices of the local maxima of `v` (plateaus count once, at their first
/// index; the ends count if they are not below their neighbour).
#[must_use]
pub fn local_maxima(v: &[f64]) -> Vec<usize> {
    let n = v.len();
    let mut out = Vec::new();
    for i in 0..n {
        let left_ok = i == 0 || v[i] > v[i - 1];
        let right_ok = i + 1 == n || v[i] >= v[i + 1];
        if left_ok && right_ok {
            out.push(i);
        }
    }
    out
}

/// Maximises `f` on `[a, b]` (rad/s, `0 < a <= b`) by golden-section search
/// in log ω, to a relative frequency tolerance of `rel_tol` or at most
/// `max_iter` steps; returns `(ω, f(ω))`, the best point evaluated.
pub fn golden_max(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    rel_tol: f64,
    max_iter: usize,
) -> (f64, f64) {
    let g = golden_section(|u| f(u.exp()), a.ln(), b.ln(), rel_tol, max_iter);
    (g.best.0.exp(), g.best.1)
}

/// Where [`golden_section`] stopped.
#[derive(Debug, Clone, Copy)]
pub(crate) struct GoldenSection {
    /// The last bracket, `(lo, hi)`.
    pub bracket: (f64, f64),
    /// The best point evaluated and its value, `(x, f(x))`.
    pub best: (f64, f64),
}

/// Golden-section search for a maximum of `f` on `[lo, hi]`: at most
/// `max_iter` steps, stopping early once the bracket is `<= tol` wide
/// (`tol = f64::NEG_INFINITY`: always `max_iter` steps). The one golden
/// section of the crate (the log-ω peaks of [`golden_max`], the cutoff's
/// sinusoid frequency).
pub(crate) fn golden_section(
    f: impl Fn(f64) -> f64,
    mut lo: f64,
    mut hi: f64,
    tol: f64,
    max_iter: usize,
) -> GoldenSection {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let mut c = hi - INV_PHI * (hi - lo);
    let mut d = lo + INV_PHI * (hi - lo);
    let (mut fc, mut fd) = (f(c), f(d));
    let mut best = if fc >= fd { (c, fc) } else { (d, fd) };
    for _ in 0..max_iter {
        if hi - lo <= tol {
            break;
        }
        if fc >= fd {
            hi = d;
            d = c;
            fd = fc;
            c = hi - INV_PHI * (hi - lo);
            fc = f(c);
            if fc > best.1 {
                best = (c, fc);
            }
        } else {
            lo = c;
            c = d;
            fc = fd;
            d = lo + INV_PHI * (hi - lo);
            fd = f(d);
            if fd > best.1 {
                best = (d, fd);
            }
        }
    }
    GoldenSection {
        bracket: (lo, hi),
        best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maxima_and_golden_search() {
        assert_eq!(
            local_maxima(&[1.0, 2.0, 1.0, 3.0, 3.0, 0.0, 5.0]),
            vec![1, 3, 6]
        );
        assert_eq!(local_maxima(&[3.0, 2.0, 1.0]), vec![0]);
        // |1/(s² + 2ζs + 1)| peaks at √(1 − 2ζ²).
        let z: f64 = 0.1;
        let f = |w: f64| 1.0 / ((1.0 - w * w).powi(2) + (2.0 * z * w).powi(2)).sqrt();
        let (w, v) = golden_max(f, 0.5, 2.0, 1e-12, 200);
        assert!((w - (1.0 - 2.0 * z * z).sqrt()).abs() < 1e-6);
        assert!((v - 1.0 / (2.0 * z * (1.0 - z * z).sqrt())).abs() < 1e-10);
    }

    #[test]
    fn range_of_the_paper_design() {
        let p = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445]).unwrap();
        let (lo, hi) = design_range(&p, &Weights::paper());
        // N1·ωc = 0.0628 is the lowest corner, ωc/N2 = 628 the highest.
        assert!((lo - 0.01 * 2.0 * std::f64::consts::PI * 1e-3).abs() < 1e-15);
        assert!((hi - 200.0 * std::f64::consts::PI * 1e3).abs() < 1e-6);
    }
}
