//! The eq. (6) fit on the compressed record (`HysteresisFit::with_compression`)
//! against the fit on every sample: the triangle of Section 2.2 through the
//! virtual valve (noise free) with two minor loops, at 1 kHz (10⁵ samples). The
//! reference is the full fit's objective on the full record, computed by
//! the same model code on every sample; the compressed fit's parameters
//! must reach it within 0.5 % (the goal), with far fewer points.

use ehvs::ident::HysteresisFit;
use ehvs::ident::compress::CompressOptions;
use ehvs::rig::hysteresis::{ValveConfig, ValveModel};

/// 0 → 7.5 V → 0 over 100 s with two minor loops, at `rate_hz`, through
/// the forward valve.
fn record(rate_hz: f64) -> (Vec<f64>, Vec<f64>) {
    let n = (100.0 * rate_hz) as usize + 1;
    let v: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 / rate_hz;
            let tri = 7.5 * (1.0 - (t - 50.0).abs() / 50.0);
            // A minor loop: 0.6 V dips at t = 25 s and t = 75 s.
            let dip = 0.6 * (1.0 - ((t - 25.0).abs().min((t - 75.0).abs()) / 3.0)).max(0.0);
            tri - dip
        })
        .collect();
    let mut valve = ValveModel::new(ValveConfig::default()).unwrap();
    let y = v.iter().map(|&x| valve.step(x)).collect();
    (v, y)
}

#[test]
fn compressed_fit_reaches_the_full_fit_objective() {
    let (v, y) = record(1000.0);
    let fit = HysteresisFit::new()
        .with_seed(3)
        .with_runs(1)
        .unwrap()
        .with_max_iterations(100)
        .unwrap();
    let full = fit.run(&v, &y).unwrap();
    let fast = fit
        .clone()
        .with_compression(Some(CompressOptions::new()))
        .run(&v, &y)
        .unwrap();
    let points = fast.compressed_points.unwrap();
    assert!(points * 20 < y.len(), "{points} of {}", y.len());
    // δ = 0: the trend is the record.
    assert_eq!(fast.trend_objective, Some(fast.objective));
    assert!(
        fast.objective <= 1.005 * full.objective,
        "compressed fit L = {} vs full fit L = {} ({} points of {})",
        fast.objective,
        full.objective,
        points,
        y.len()
    );
}
