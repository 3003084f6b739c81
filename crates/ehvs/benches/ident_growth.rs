//! How identification cost grows with record length and sampling rate
//! (issue 15's growth table).
//!
//! - `hyst_objective/{full,compressed}/<rate>Hz_<periods>p`: the eq. (6)
//!   objective of one candidate model on the virtual rig's triangle record
//!   (0–7.5 V at 0.01 Hz, default sensor σ = 0.05 L/min), full
//!   (`InversePi::sum_abs_error`) and compressed (δ = 10σ̂, default
//!   resolutions 0.005 L/min and 0.005 V; the kept points are in the name).
//!   Rates 100 Hz, 1 kHz, 10 kHz over one period (10⁴ to 10⁶ samples) and
//!   1, 4 periods at 1 kHz.
//! - `dyn_fit/<rate>Hz`: one `DynamicsFit` (default search: 3 runs of 20
//!   particles, at most 200 iterations, polish) on a 25 s PRBS record of
//!   the paper's P_n (eq. 13) with σ = 0.05 L/min noise, at 10 Hz, 100 Hz
//!   and 1 kHz (251 to 25 001 samples).
//! - `dyn_fit_blocks/<rate>Hz_<seconds>s`: the same fit with the swarm on
//!   block sums (`SearchBlocks::Auto`, `ehvs identify dynamics`'s default):
//!   25 s at 100 Hz, 1 kHz and 10 kHz, and 100 s at 1 kHz (the growth with
//!   rate and with record length).
//! - `hyst_objective/compressed_auto/...`: the compressed objective with the
//!   CLI's auto resolution for that deadband (`compress::auto_resolution`).
//!
//! `cargo bench -p ehvs --bench ident_growth -- --warm-up-time 1 --measurement-time 3`
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ehvs::core::actuator::VoltRange;
use ehvs::core::inverse::InversePi;
use ehvs::ident::compress::{CompressOptions, auto_resolution, compress, estimate_noise_std};
use ehvs::ident::{DynamicsFit, SearchBlocks};
use ehvs::lti::DiscreteSiso;
use ehvs::rig::{RigConfig, VirtualRig, default_inverse};

fn triangle(rate_hz: f64, periods: usize) -> (Vec<f64>, Vec<f64>) {
    let ts = 1.0 / rate_hz;
    let n = (100.0 * rate_hz) as usize * periods;
    let cfg = RigConfig {
        ts_s: ts,
        ..RigConfig::default()
    };
    let mut rig = VirtualRig::new(&cfg, 7).unwrap();
    let (mut v, mut y) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for k in 0..n {
        let phase = (k as f64 * ts * 0.01).fract();
        let x = 7.5 * (1.0 - (2.0 * phase - 1.0).abs());
        y.push(rig.output().y_meas_lpm);
        rig.step(x);
        v.push(x);
    }
    (v, y)
}

/// A PRBS of 0.1 s bits (a 16-bit LFSR) between 0.8 and 8.8 L/min, 25 s at
/// `rate_hz`, through P_n with white noise from a fixed xorshift.
fn prbs_record(rate_hz: f64) -> (Vec<f64>, Vec<f64>, f64) {
    prbs_record_of(rate_hz, 25.0)
}

/// [`prbs_record`] of `seconds`.
fn prbs_record_of(rate_hz: f64, seconds: f64) -> (Vec<f64>, Vec<f64>, f64) {
    let ts = 1.0 / rate_hz;
    let n = (seconds * rate_hz) as usize + 1;
    let per_bit = (0.1 * rate_hz).round() as usize;
    let mut lfsr: u16 = 0xACE1;
    let mut r = Vec::with_capacity(n);
    let mut level = 0.8;
    for k in 0..n {
        if k % per_bit == 0 {
            let bit = (lfsr ^ (lfsr >> 2) ^ (lfsr >> 3) ^ (lfsr >> 5)) & 1;
            lfsr = (lfsr >> 1) | (bit << 15);
            level = if bit == 1 { 8.8 } else { 0.8 };
        }
        r.push(level);
    }
    let mut sys =
        DiscreteSiso::<2>::zoh_tf(&[21.620760, 14.488049], &[1.0, 22.163734, 13.738445], ts)
            .unwrap();
    let mut s = 0x9E37_79B9_7F4A_7C15_u64;
    let mut u = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let y = r
        .iter()
        .map(|&x| sys.step(x) + 0.05 * ((0..12).map(|_| u()).sum::<f64>() - 6.0))
        .collect();
    (r, y, ts)
}

fn bench(c: &mut Criterion) {
    let params = default_inverse();
    let range = VoltRange::default();
    let mut g = c.benchmark_group("hyst_objective");
    g.sample_size(10);
    for (rate, periods) in [(100.0, 1), (1000.0, 1), (10_000.0, 1), (1000.0, 4)] {
        let (v, y) = triangle(rate, periods);
        let tag = format!("{rate}Hz_{periods}p");
        g.bench_function(format!("full/{tag}_n{}", y.len()), |b| {
            b.iter(|| {
                let m = InversePi::new(black_box(params), range).unwrap();
                black_box(m.sum_abs_error(&y, &v).unwrap())
            })
        });
        let delta = 10.0 * estimate_noise_std(&y);
        let o = CompressOptions::new().with_deadband_lpm(delta).unwrap();
        let cr = compress(&v, &y, &o).unwrap();
        let mut buf = Vec::new();
        g.bench_function(format!("compressed/{tag}_points{}", cr.len()), |b| {
            b.iter(|| {
                let m = InversePi::new(black_box(params), range).unwrap();
                black_box(cr.objective_with(&m, &mut buf).unwrap())
            })
        });
        let (res_lpm, res_v) = auto_resolution(delta, &v, &y);
        let cr = compress(&v, &y, &o.with_resolution(res_lpm, res_v).unwrap()).unwrap();
        g.bench_function(format!("compressed_auto/{tag}_points{}", cr.len()), |b| {
            b.iter(|| {
                let m = InversePi::new(black_box(params), range).unwrap();
                black_box(cr.objective_with(&m, &mut buf).unwrap())
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("dyn_fit");
    g.sample_size(10);
    for rate in [10.0, 100.0, 1000.0] {
        let (r, y, ts) = prbs_record(rate);
        let fit = DynamicsFit::new();
        g.bench_function(format!("{rate}Hz_n{}", r.len()), |b| {
            b.iter(|| black_box(fit.run(&r, &y, ts).unwrap().objective))
        });
    }
    g.finish();

    let mut g = c.benchmark_group("dyn_fit_blocks");
    g.sample_size(10);
    let fit = DynamicsFit::new()
        .with_search_blocks(SearchBlocks::Auto)
        .unwrap();
    for (rate, seconds) in [
        (100.0, 25.0),
        (1000.0, 25.0),
        (10_000.0, 25.0),
        (1000.0, 100.0),
    ] {
        let (r, y, ts) = prbs_record_of(rate, seconds);
        let m = fit.run(&r, &y, ts).unwrap().search_block_samples;
        g.bench_function(format!("{rate}Hz_{seconds}s_n{}_m{m}", r.len()), |b| {
            b.iter(|| black_box(fit.run(&r, &y, ts).unwrap().objective))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
