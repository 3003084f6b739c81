//! Issue 18: nothing panics, hangs or returns NaN on transfer functions with
//! extreme finite coefficients (magnitudes 1e-300 to 1e300, any signs).

use ehvs_lti::{HinfOptions, Tf, bode, hinf_norm_tf, linf_norm_tf, log_grid_per_decade, margins};
use proptest::prelude::*;

fn extreme_coeffs(max_len: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec((-300.0f64..300.0, any::<bool>(), 0u8..8), 1..=max_len).prop_map(|v| {
        v.into_iter()
            // One in eight coefficients exactly zero.
            .map(|(e, neg, z)| {
                if z == 0 {
                    0.0
                } else if neg {
                    -(10f64.powf(e))
                } else {
                    10f64.powf(e)
                }
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, rng_seed: proptest::test_runner::RngSeed::Fixed(0xE45C_1801), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn extreme_coefficients_never_panic(num in extreme_coeffs(4), den in extreme_coeffs(5), discrete in any::<bool>()) {
        let g = if discrete { Tf::discrete(num, den, 0.01) } else { Tf::new(num, den) };
        let Ok(g) = g else { return Ok(()) };
        let opts = HinfOptions::default();
        let _ = g.poles();
        let _ = g.stability();
        let _ = g.is_stable();
        let _ = g.dc_gain();
        for r in [hinf_norm_tf(&g, &opts), linf_norm_tf(&g, &opts)].into_iter().flatten() {
            prop_assert!(!r.value.is_nan() && !r.peak_rad_s.is_nan(), "{r:?}");
        }
        let _ = margins(&g);
        let _ = bode(&g, &log_grid_per_decade(1e-3, 1e3, 5));
    }
}
