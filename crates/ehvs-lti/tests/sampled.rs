//! Property tests (fixed seeds, deterministic) of the certified supremum of
//! a continuous weight times a discrete system (`ehvs_lti::sampled`) and of
//! the interval Schur–Cohn test.
//!
//! Invariants checked against what the code under test did not compute:
//! every gain `|W(jω)|·|F(e^{jωT})|` evaluated directly by
//! [`Tf::freq_response`] on a dense grid stays below the certified upper
//! bound, the reported peak attains the lower bound, and scaling the
//! numerator and denominator of either factor by the same constant does
//! not move the certified value beyond the tolerance. The Schur–Cohn
//! verdict agrees with the modulus of roots placed by construction.

use std::f64::consts::PI;

use ehvs_lti::{
    Complex64, Poly, SchurStability, SupOptions, SupStop, Tf, schur_stability, weighted_sampled_sup,
};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn config(seed: u64, cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        rng_seed: RngSeed::Fixed(seed),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Roots of modulus in `[rmin, rmax]`: real ones and complex pairs.
fn roots(rmin: f64, rmax: f64) -> impl Strategy<Value = Vec<Complex64>> {
    (
        prop::collection::vec((rmin..rmax, prop::bool::ANY), 0..3),
        prop::collection::vec((rmin..rmax, 0.05f64..3.1), 0..2),
    )
        .prop_map(move |(real, pairs)| {
            let mut r: Vec<Complex64> = real
                .iter()
                .map(|&(m, neg)| Complex64::new(if neg { -m } else { m }, 0.0))
                .collect();
            for (m, th) in pairs {
                r.push(Complex64::from_polar(m, th));
                r.push(Complex64::from_polar(m, -th));
            }
            if r.is_empty() {
                r.push(Complex64::new(0.5 * (rmin + rmax), 0.0));
            }
            r
        })
}

/// A stable discrete `F` (poles of modulus ≤ 0.97, zeros anywhere within
/// radius 1.5) with its sample time.
fn discrete() -> impl Strategy<Value = Tf> {
    (
        roots(0.05, 0.97),
        roots(0.0, 1.5),
        0.1f64..5.0,
        0.005f64..0.5,
    )
        .prop_map(|(p, z, k, ts)| {
            let den = Poly::from_roots(&p, 1.0).unwrap();
            let mut z: Vec<Complex64> = z.into_iter().take(den.degree()).collect();
            // Keep conjugate pairs whole (reals come first, pairs last).
            if z.iter().filter(|r| r.im > 0.0).count() != z.iter().filter(|r| r.im < 0.0).count() {
                z.pop();
            }
            let num = Poly::from_roots(&z, k).unwrap();
            Tf::discrete(num, den, ts).unwrap()
        })
}

/// A continuous weight of order 1–2 with real stable poles and zeros (the
/// shapes of eqs. (19)–(20)), biproper.
fn weight() -> impl Strategy<Value = Tf> {
    (
        prop::collection::vec((0.01f64..100.0, 0.01f64..100.0), 1..3),
        0.1f64..10.0,
    )
        .prop_map(|(pz, k)| {
            let (mut num, mut den) = (Poly::constant(k), Poly::constant(1.0));
            for (z, p) in pz {
                num = &num * &Poly::from([1.0, z]);
                den = &den * &Poly::from([1.0, p]);
            }
            Tf::new(num, den).unwrap()
        })
}

fn direct(w: &Tf, f: &Tf, om: f64) -> f64 {
    w.freq_response(om).norm() * f.freq_response(om).norm()
}

proptest! {
    #![proptest_config(config(0x5A_3D_14, 256))]

    /// `sup ≥ |W F|` at every frequency of a dense grid, and the peak
    /// attains the lower bound.
    #[test]
    fn the_bound_dominates_every_sampled_gain(w in weight(), f in discrete()) {
        let s = weighted_sampled_sup(&w, &f, &SupOptions::default()).unwrap();
        prop_assert!(
            matches!(s.stop, SupStop::Certified | SupStop::RoundingLimited),
            "{s:?}"
        );
        prop_assert!(s.value <= s.upper_bound);
        if s.stop == SupStop::Certified {
            prop_assert!(s.upper_bound / s.value - 1.0 <= 1e-9, "{s:?}");
        }
        let nyq = PI / f.dt().unwrap();
        // Direct evaluation rounds too: allow a few ulps of |W F|.
        for i in 0..=2000 {
            let om = nyq * f64::from(i) / 2000.0;
            let g = direct(&w, &f, om);
            prop_assert!(g <= s.upper_bound * (1.0 + 1e-12), "ω={om}: {g} > {s:?}");
        }
        let at_peak = direct(&w, &f, s.peak_rad_s);
        prop_assert!(at_peak >= s.value * (1.0 - 1e-12), "{at_peak} vs {s:?}");
    }

    /// Scaling numerator and denominator of either factor by the same
    /// constant leaves the supremum unchanged (up to the tolerance).
    #[test]
    fn coefficient_scaling_leaves_the_norm_unchanged(
        w in weight(),
        f in discrete(),
        kw in -3.0f64..3.0,
        kf in -3.0f64..3.0,
    ) {
        let (kw, kf) = (10f64.powf(kw), 10f64.powf(kf));
        let ws = Tf::new(w.num().scale(kw), w.den().scale(kw)).unwrap();
        let fs = Tf::discrete(f.num().scale(kf), f.den().scale(kf), f.dt().unwrap()).unwrap();
        let opts = SupOptions::default();
        let a = weighted_sampled_sup(&w, &f, &opts).unwrap();
        let b = weighted_sampled_sup(&ws, &fs, &opts).unwrap();
        // Both brackets hold the same supremum: they overlap, and their
        // values agree to the certified gap plus rounding.
        prop_assert!(a.value <= b.upper_bound && b.value <= a.upper_bound, "{a:?} {b:?}");
        prop_assert!((a.value - b.value).abs() <= 2e-9 * a.value, "{a:?} {b:?}");
    }
}

proptest! {
    #![proptest_config(config(0x5C_40_11, 256))]

    /// The Schur–Cohn verdict follows the largest root modulus, placed by
    /// construction at least 1e-6 away from the unit circle.
    #[test]
    fn schur_cohn_agrees_with_the_root_moduli(
        r in roots(0.01, 0.99),
        out in prop::option::of(1.000_001f64..2.0),
        k in 0.1f64..10.0,
    ) {
        let mut rr = r.clone();
        if let Some(m) = out {
            rr.push(Complex64::new(-m, 0.0));
        }
        let p = Poly::from_roots(&rr, k).unwrap();
        let want = if out.is_some() {
            SchurStability::Unstable
        } else {
            SchurStability::Stable
        };
        prop_assert_eq!(schur_stability(&p).unwrap(), want);
    }
}
