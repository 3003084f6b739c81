//! The search box of the PID gains, derived from the constraints so that it
//! contains every feasible gain (the box never cuts off the optimum) and
//! scales with the plant and the weights.
//!
//! # Derivation
//!
//! Let `γ = 1 − margin` be the level both norms must stay below.
//!
//! 1. **Finite frequencies** (necessary conditions from `‖W_T T‖∞ <= γ`).
//!    At every frequency where `|W_T(jω)| > γ`, `t(ω) = γ/|W_T(jω)| < 1`
//!    and `|T(jω)| <= t`; since `L = T/(1 − T)`, `|L| <= t/(1 − t)`, so
//!    `|K(jω)| <= κ(ω) = t/((1 − t)|P(jω)|)`. With
//!    `K(jω) = kp + j(kd·ω − ki/ω)`:
//!    * `|kp| <= κ(ω)` for each such ω, hence `|kp| <= min κ`;
//!    * `|kd·ω − ki/ω| <= κ(ω)`: at two frequencies `ω1 < ω2` this
//!      confines `(kd, ki)` to a parallelogram, whence
//!      `|kd| <= (ω1κ1 + ω2κ2)/(ω2² − ω1²)` and
//!      `|ki| <= ω1ω2(ω2κ1 + ω1κ2)/(ω2² − ω1²)`; the smallest bound over
//!      all pairs of a log grid ([`GRID_PER_DECADE`] points per decade over
//!      [`design_range`]) is taken.
//! 2. **Sign of ki.** The closed-loop characteristic polynomial
//!    `c(s) = s·D + N·(kd s² + kp s + ki)` has constant term `N(0)·ki`.
//!    Stability needs every coefficient of `c` to have the sign of its
//!    leading one (Routh), and under the `W_T` bound at high frequency the
//!    leading coefficient has the sign of `D`'s (for relative degree ≥ 2 it
//!    is `D`'s; for relative degree 1 it is `D_lead + N_lead·kd` with
//!    `|N_lead kd/(D_lead + N_lead kd)| < 1`, which forces
//!    `1 + N_lead kd/D_lead > 0`). So `ki` has the sign of `N(0)/D_lead`,
//!    and a plant with `N(0) = 0` cannot be stabilised with integral action
//!    (the closed loop keeps a pole at `s = 0`).
//! 3. **ω → ∞** (exact). With `x = N_lead·k/D_lead`:
//!    * relative degree 1, `k = kd`: `T(∞) = x/(1 + x)`, `S(∞) = 1/(1 + x)`,
//!      so `|W_T(∞)T(∞)| <= γ` and `|W_S(∞)S(∞)| <= γ` hold exactly for
//!      `x ∈ [max(−a/(1 + a), M1/γ − 1), a/(1 − a)]`, `a = γ/W_T(∞)`;
//!    * relative degree 0 (biproper plant): `kd ≠ 0` makes `T(∞) = 1`, so
//!      `kd = 0` whenever `W_T(∞) > γ`, and the same interval then holds for
//!      `x` with `k = kp`;
//!    * relative degree ≥ 2: `T(∞) = 0`, `S(∞) = 1`: nothing to bound
//!      (the specification is infeasible at ∞ if `M1 > γ`).
//!
//!    These are the tuner's only bounds that can be active at the optimum
//!    (the paper's optimum has `kd` on its upper bound).
//!
//! If the `W_T` bound never exceeds `γ` the gains are not bounded by the
//! constraints and [`DesignError::UnboundedGains`] asks for explicit bounds.
//! If the exact interval of step 3 is empty the specification cannot be
//! met; the box is then left as step 1 gives it so that the tuner can
//! still report the least-violating gains.

use ehvs_core::pid::PidGains;
use ehvs_lti::{Tf, log_grid_per_decade};

use super::DesignError;
use super::closed_loop::relative_degree;
use super::sweep::design_range;
use super::weights::Weights;

/// Points per decade of the grid of step 1.
pub const GRID_PER_DECADE: usize = 20;

/// Most points of the grid of step 1 (its pair loop is quadratic). A wider
/// range gets fewer points per decade: any set of frequencies gives valid
/// necessary conditions, only less tight ones.
pub const MAX_GRID_POINTS: usize = 2000;

/// Box bounds `[lower, upper]` of `kp`, `ki`, `kd`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GainBounds {
    /// Bounds of `kp` (dimensionless).
    pub kp: [f64; 2],
    /// Bounds of `ki`, 1/s.
    pub ki: [f64; 2],
    /// Bounds of `kd`, s.
    pub kd: [f64; 2],
}

impl GainBounds {
    /// The bounds as `(lower, upper)` vectors in the order `kp, ki, kd`.
    #[must_use]
    pub fn to_vecs(&self) -> (Vec<f64>, Vec<f64>) {
        (
            vec![self.kp[0], self.ki[0], self.kd[0]],
            vec![self.kp[1], self.ki[1], self.kd[1]],
        )
    }

    /// Whether `g` lies inside (bounds included).
    #[must_use]
    pub fn contains(&self, g: &PidGains) -> bool {
        let inside = |v: f64, b: [f64; 2]| b[0] <= v && v <= b[1];
        inside(g.kp, self.kp) && inside(g.ki, self.ki) && inside(g.kd, self.kd)
    }

    /// Checks that every bound is finite with `lower <= upper`.
    ///
    /// # Errors
    /// [`DesignError::InvalidGainBounds`].
    pub fn validate(&self) -> Result<(), DesignError> {
        for (name, [lower, upper]) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            if !(lower.is_finite() && upper.is_finite() && lower <= upper) {
                return Err(DesignError::InvalidGainBounds { name, lower, upper });
            }
        }
        Ok(())
    }
}

/// The search box of the [module docs](self) for `plant`, the weights and
/// the level `gamma = 1 − margin`.
///
/// # Errors
/// [`DesignError::InvalidPlant`] for a plant with a zero at `s = 0`;
/// [`DesignError::PlantOutOfRange`] if the plant's corner frequencies put
/// the design range outside the finite doubles;
/// [`DesignError::UnboundedGains`] if `|W_T(jω)| <= gamma` everywhere;
/// [`DesignError::Lti`] if the plant's poles cannot be computed.
pub fn derive_gain_bounds(plant: &Tf, w: &Weights, gamma: f64) -> Result<GainBounds, DesignError> {
    let n = plant.num().coeffs();
    let d = plant.den().coeffs();
    let n0 = n[n.len() - 1];
    if n0 == 0.0 {
        return Err(DesignError::InvalidPlant {
            reason: "the plant has a zero at s = 0: with integral action the closed loop keeps a pole at s = 0",
        });
    }
    let (lo, hi) = design_range(plant, w);
    let out_of_range = || DesignError::PlantOutOfRange {
        num: n.to_vec(),
        den: d.to_vec(),
        lo_rad_s: lo,
        hi_rad_s: hi,
    };
    if !(lo > 0.0 && hi.is_finite() && lo < hi) {
        return Err(out_of_range());
    }
    let decades = (hi / lo).log10();
    let per_decade = GRID_PER_DECADE.min(((MAX_GRID_POINTS - 1) as f64 / decades).floor() as usize);
    if per_decade == 0 {
        return Err(out_of_range());
    }
    let grid = log_grid_per_decade(lo, hi, per_decade);
    // (ω, κ(ω)) where |W_T| exceeds γ and P(jω) ≠ 0.
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut max_wt: f64 = 0.0;
    for &om in &grid {
        let wt = w.wt().freq_response(om).norm();
        max_wt = max_wt.max(wt);
        let p = plant.freq_response(om).norm();
        if wt > gamma && p > 0.0 && p.is_finite() {
            let t = gamma / wt;
            pts.push((om, t / ((1.0 - t) * p)));
        }
    }
    max_wt = max_wt.max(w.wt_high_frequency_gain());
    if pts.len() < 2 {
        return Err(DesignError::UnboundedGains { max_wt_abs: max_wt });
    }
    let kp_max = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
    let (mut kd_max, mut ki_max) = (f64::INFINITY, f64::INFINITY);
    for (i, &(w1, k1)) in pts.iter().enumerate() {
        for &(w2, k2) in &pts[i + 1..] {
            let den = w2 * w2 - w1 * w1;
            kd_max = kd_max.min((w1 * k1 + w2 * k2) / den);
            ki_max = ki_max.min(w1 * w2 * (w2 * k1 + w1 * k2) / den);
        }
    }
    let ki = if n0 / d[0] > 0.0 {
        [0.0, ki_max]
    } else {
        [-ki_max, 0.0]
    };
    let mut b = GainBounds {
        kp: [-kp_max, kp_max],
        ki,
        kd: [-kd_max, kd_max],
    };
    // Step 3: the exact conditions at ω → ∞.
    let a = gamma / w.wt_high_frequency_gain();
    let m1 = w.bounds().m1;
    let x_interval = if a < 1.0 {
        let x_lo = (-a / (1.0 + a)).max(m1 / gamma - 1.0);
        let x_hi = a / (1.0 - a);
        (x_lo <= x_hi).then_some((x_lo, x_hi))
    } else {
        None
    };
    let k_interval = |x: (f64, f64)| {
        let r = d[0] / n[0];
        let (u, v) = (x.0 * r, x.1 * r);
        [u.min(v), u.max(v)]
    };
    match relative_degree(plant) {
        1 => {
            if let Some(x) = x_interval {
                let k = k_interval(x);
                b.kd = [b.kd[0].max(k[0]), b.kd[1].min(k[1])];
            }
        }
        0 if a < 1.0 => {
            b.kd = [0.0, 0.0];
            if let Some(x) = x_interval {
                let k = k_interval(x);
                b.kp = [b.kp[0].max(k[0]), b.kp[1].min(k[1])];
            }
        }
        _ => {}
    }
    // An empty intersection only arises from an infeasible specification;
    // keep a valid (degenerate) box.
    for r in [&mut b.kp, &mut b.kd] {
        if r[0] > r[1] {
            let m = 0.5 * (r[0] + r[1]);
            *r = [m, m];
        }
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_box_contains_the_paper_gains_and_is_tight_in_kd() {
        let p = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445]).unwrap();
        let gamma = 1.0 - 1e-9;
        let b = derive_gain_bounds(&p, &Weights::paper(), gamma).unwrap();
        assert!(b.contains(&PidGains::PAPER), "{b:?}");
        // kd upper bound: 5000·x/(1 + x) = γ  ⇒  kd = γ/((5000 − γ)·21.62076).
        let kd_hi = gamma / ((5000.0 - gamma) * 21.620760);
        assert!((b.kd[1] - kd_hi).abs() < 1e-20, "{} vs {kd_hi}", b.kd[1]);
        assert!(b.ki[0] == 0.0 && b.ki[1] > 3.7 && b.ki[1] < 100.0, "{b:?}");
        assert!(b.kp[1] > 0.0116 && b.kp[1] < 0.02, "{b:?}");
    }

    #[test]
    fn sign_of_ki_follows_the_dc_gain() {
        let w = Weights::paper();
        let p = Tf::new([-2.0], [1.0, 3.0]).unwrap();
        let b = derive_gain_bounds(&p, &w, 1.0).unwrap();
        assert!(b.ki[1] == 0.0 && b.ki[0] < 0.0);
        let z = Tf::new([1.0, 0.0], [1.0, 3.0, 2.0]).unwrap();
        assert!(matches!(
            derive_gain_bounds(&z, &w, 1.0),
            Err(DesignError::InvalidPlant { .. })
        ));
    }

    #[test]
    fn biproper_plant_fixes_kd_at_zero() {
        let p = Tf::new([1.0, 2.0], [1.0, 1.0]).unwrap();
        let b = derive_gain_bounds(&p, &Weights::paper(), 1.0).unwrap();
        assert!(b.kd[0] == 0.0 && b.kd[1] == 0.0);
    }

    #[test]
    fn unbounded_when_wt_is_small() {
        let w = Weights::new(
            1.0,
            super::super::weights::WeightBounds {
                m2: 0.5,
                n2: 1.0,
                ..Default::default()
            },
        )
        .unwrap();
        let p = Tf::new([1.0], [1.0, 1.0]).unwrap();
        assert!(matches!(
            derive_gain_bounds(&p, &w, 1.0),
            Err(DesignError::UnboundedGains { .. })
        ));
    }

    #[test]
    fn extreme_plants_give_an_error_naming_the_plant() {
        // The examples: a corner at 1e308 rad/s puts the design
        // range's upper end (three decades above) at infinity.
        let w = Weights::paper();
        for (num, den) in [
            (vec![1.0, 1e308], vec![1.0, 1.0]),
            (vec![1.0], vec![1.0, 1e308]),
            (vec![20.97, 1e308], vec![1.0, 22.16, 13.74]),
        ] {
            let p = Tf::new(num.clone(), den).unwrap();
            let e = derive_gain_bounds(&p, &w, 1.0).unwrap_err();
            assert!(
                matches!(e, DesignError::PlantOutOfRange { .. }),
                "{num:?}: {e}"
            );
            assert!(e.to_string().contains("1e308"), "{e}");
        }
    }

    #[test]
    fn a_wide_but_finite_plant_gets_a_bounded_grid() {
        // Corners from 1e-150 to 1e150 rad/s: 306 decades, thinned to
        // MAX_GRID_POINTS; the box stays valid.
        let p = Tf::new([1.0, 1e150], [1e150, 1.0]).unwrap();
        let b = derive_gain_bounds(&p, &Weights::paper(), 1.0).unwrap();
        b.validate().unwrap();
    }

    #[test]
    fn validation() {
        let b = GainBounds {
            kp: [0.0, 1.0],
            ki: [1.0, 0.0],
            kd: [0.0, 0.0],
        };
        assert_eq!(
            b.validate().unwrap_err().to_string(),
            "gain bounds for ki are [1, 0]: need finite lower <= upper"
        );
    }
}
