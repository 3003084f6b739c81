//! The eq. (12) fit with the swarm on block sums
//! ([`ehvs::ident::SearchBlocks`]) against the fit on every sample, on
//! 25 s PRBS records (0.1 s bits) at 1 kHz.
//!
//! References: the paper's nominal model, eq. (13), which makes the
//! noise-free record (the fit must recover it); and, on a noisy record, the
//! full-rate fit's parameters and objective (the same eq. (12) on every
//! sample, computed without blocks).

use ehvs::ident::dynamics::simulate;
use ehvs::ident::{DynamicsFit, IdentError, InitialState, SearchBlocks};
use ehvs::lti::DiscreteSiso;

/// The paper's nominal model, eq. (13): X_nomi = (α₁, α₂, β₁, β₂).
const X_NOMI: [f64; 4] = [22.163734, 13.738445, 21.620760, 14.488049];

/// A PRBS of `bit_s` bits (a 16-bit LFSR) between 0.8 and 8.8 L/min, 25 s
/// at `rate_hz`, through eq. (13) from rest, plus σ·(sum of 12 uniforms − 6)
/// from a fixed xorshift.
fn record(rate_hz: f64, bit_s: f64, sigma: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let ts = 1.0 / rate_hz;
    let n = (25.0 * rate_hz) as usize + 1;
    let per_bit = ((bit_s * rate_hz).round() as usize).max(1);
    let mut lfsr: u16 = 0xACE1;
    let mut level = 0.8;
    let r: Vec<f64> = (0..n)
        .map(|k| {
            if k % per_bit == 0 {
                let bit = (lfsr ^ (lfsr >> 2) ^ (lfsr >> 3) ^ (lfsr >> 5)) & 1;
                lfsr = (lfsr >> 1) | (bit << 15);
                level = if bit == 1 { 8.8 } else { 0.8 };
            }
            level
        })
        .collect();
    let mut sys =
        DiscreteSiso::<2>::zoh_tf(&X_NOMI[2..], &[1.0, X_NOMI[0], X_NOMI[1]], ts).unwrap();
    let mut s = 0x9E37_79B9_7F4A_7C15_u64;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let y = r
        .iter()
        .map(|&x| sys.step(x) + sigma * ((0..12).map(|_| u()).sum::<f64>() - 6.0))
        .collect();
    (r, y, ts)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn blocks_recover_the_model_of_a_noise_free_record() {
    let (r, y, ts) = record(1000.0, 0.1, 0.0);
    let fit = DynamicsFit::new()
        .with_search_blocks(SearchBlocks::Auto)
        .unwrap()
        .run(&r, &y, ts)
        .unwrap();
    assert!(fit.search_block_samples > 1, "{}", fit.search_block_samples);
    for (got, want) in fit.x_model().iter().zip(X_NOMI) {
        assert!(rel(*got, want) < 1e-6, "{:?}", fit.x_model());
    }
}

#[test]
fn blocks_reach_the_full_rate_fit() {
    for bit_s in [0.1, 0.001] {
        let (r, y, ts) = record(1000.0, bit_s, 0.05);
        let full = DynamicsFit::new().run(&r, &y, ts).unwrap();
        let fast = DynamicsFit::new()
            .with_search_blocks(SearchBlocks::Auto)
            .unwrap()
            .run(&r, &y, ts)
            .unwrap();
        assert!(fast.search_block_samples > 1);
        eprintln!(
            "bit {bit_s} s: m = {}, full {:?} L = {} ({} evals, {:?}); blocks {:?} L = {} ({} evals, {:?})",
            fast.search_block_samples,
            full.x_model(),
            full.objective,
            full.evaluations,
            full.elapsed,
            fast.x_model(),
            fast.objective,
            fast.evaluations,
            fast.elapsed
        );
        // Both are local minima of eq. (12) on every sample, polished
        // from different swarm results.
        assert!(
            fast.objective <= full.objective * (1.0 + 1e-6),
            "{} vs {}",
            fast.objective,
            full.objective
        );
        for (a, b) in fast.x_model().iter().zip(full.x_model()) {
            assert!(
                rel(*a, b) < 1e-3,
                "{:?} vs {:?}",
                fast.x_model(),
                full.x_model()
            );
        }
        // The reported objective is eq. (12) of the returned model on
        // every sample.
        let yh = simulate(fast.alpha, fast.beta, &r, ts, InitialState::Zero).unwrap();
        let l: f64 = y.iter().zip(&yh).map(|(a, b)| (a - b).abs()).sum();
        assert!(rel(l, fast.objective) < 1e-12);
    }
}

#[test]
fn fixed_blocks_and_the_zero_block_is_refused() {
    assert!(matches!(
        DynamicsFit::new().with_search_blocks(SearchBlocks::Samples(0)),
        Err(IdentError::InvalidOption { .. })
    ));
    let (r, y, ts) = record(100.0, 0.1, 0.0);
    let fit = DynamicsFit::new()
        .with_search_blocks(SearchBlocks::Samples(5))
        .unwrap()
        .run(&r, &y, ts)
        .unwrap();
    assert_eq!(fit.search_block_samples, 5);
    for (got, want) in fit.x_model().iter().zip(X_NOMI) {
        assert!(rel(*got, want) < 1e-6, "{:?}", fit.x_model());
    }
}
