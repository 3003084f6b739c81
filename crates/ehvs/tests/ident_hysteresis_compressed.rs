//! The eq. (6) fit on the compressed record (`HysteresisFit::with_compression`)
//! against the fit on every sample: the triangle of Section 2.2 through the
//! virtual valve (noise free) with two minor loops, at 1 kHz (10⁵ samples). The
//! reference is the full fit's objective on the full record, computed by
//! the same model code on every sample; the compressed fit's parameters
//! must reach it within 0.5 % (the goal), with far fewer points.

use ehvs::ident::HysteresisFit;
use ehvs::ident::compress::{CompressOptions, auto_resolution, estimate_noise_std};
use ehvs::rig::hysteresis::{ValveConfig, ValveModel};
use ehvs::rig::{RigConfig, VirtualRig};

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

/// One period of the Section 2.2 triangle on the default virtual rig at
/// 1 kHz (sensor noise σ = 0.05 L/min), as `ehvs experiment` records it.
fn noisy_record() -> (Vec<f64>, Vec<f64>) {
    let ts = 0.001;
    let cfg = RigConfig {
        ts_s: ts,
        ..RigConfig::default()
    };
    let mut rig = VirtualRig::new(&cfg, 7).unwrap();
    let (mut v, mut y) = (Vec::new(), Vec::new());
    for k in 0..100_000 {
        let phase = (f64::from(k) * ts * 0.01).fract();
        let x = 7.5 * (1.0 - (2.0 * phase - 1.0).abs());
        y.push(rig.output().y_meas_lpm);
        rig.step(x);
        v.push(x);
    }
    (v, y)
}

/// With a deadband the fit minimises L(ŷ), the objective of the trend
/// (compress module docs). The reference: the fit on every sample of the
/// trend (resolutions 0 pool nothing but repeated samples); the auto
/// resolution's fit must reach its L(ŷ) within 0.5 %.
#[test]
fn auto_resolution_fit_reaches_the_full_trend_fit() {
    let (v, y) = noisy_record();
    let delta = 10.0 * estimate_noise_std(&y);
    let fit = HysteresisFit::new()
        .with_seed(3)
        .with_runs(1)
        .unwrap()
        .with_max_iterations(60)
        .unwrap()
        .with_polish(1, 500);
    let every = CompressOptions::new()
        .with_deadband_lpm(delta)
        .unwrap()
        .with_resolution(0.0, 0.0)
        .unwrap();
    let full = fit
        .clone()
        .with_compression(Some(every))
        .run(&v, &y)
        .unwrap();
    assert!(full.compressed_points.unwrap() * 2 > y.len());
    let (res_lpm, res_v) = auto_resolution(delta, &v, &y);
    let auto = every.with_resolution(res_lpm, res_v).unwrap();
    let fast = fit.with_compression(Some(auto)).run(&v, &y).unwrap();
    let points = fast.compressed_points.unwrap();
    let (lf, lc) = (full.trend_objective.unwrap(), fast.trend_objective.unwrap());
    eprintln!(
        "full trend: L(yhat) = {lf} ({} points); auto {res_lpm} L/min, {res_v} V: L(yhat) = {lc} ({points} points)",
        full.compressed_points.unwrap()
    );
    assert!(points * 100 < y.len(), "{points} of {}", y.len());
    assert!(lc <= 1.005 * lf, "{lc} vs {lf}");
}
