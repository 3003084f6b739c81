//! Reading a measurement of 10⁶ rows (issue 15: ≤ 1 s).
//!
//! File: `t,v,y` as `ehvs experiment` writes it (`write_csv`: shortest
//! round-trip floats), t = k·1 ms, v a 0.01 Hz triangle 0–7.5 V, y a
//! smooth function of v with decimal noise; about 40 MB.
//!
//! - `read_measurement_1e6`: [`read_measurement`] of the file (parse,
//!   column selection, the uniform-time check), the file in the page cache.
//!
//! `cargo bench -p ehvs --bench csv_read -- --warm-up-time 1 --measurement-time 3`
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ehvs::data::csv::{ColumnSpec, read_measurement, write_csv};

fn bench(c: &mut Criterion) {
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.001).collect();
    let v: Vec<f64> = t
        .iter()
        .map(|&t| {
            let phase = (t * 0.01).fract();
            7.5 * if phase < 0.5 {
                2.0 * phase
            } else {
                2.0 - 2.0 * phase
            }
        })
        .collect();
    let y: Vec<f64> = v
        .iter()
        .enumerate()
        .map(|(k, &v)| 1.7 * v + 0.03 * v * v + 1e-3 * ((k * 7919) % 101) as f64)
        .collect();
    let dir = std::env::temp_dir().join(format!("ehvs-bench-csv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run_1e6.csv");
    write_csv(&path, &[("t", &t), ("v", &v), ("y", &y)]).unwrap();
    let spec = ColumnSpec::new().require("v").require("y");
    let m = read_measurement(&path, &spec).unwrap();
    assert_eq!(m.len(), n);

    let mut g = c.benchmark_group("csv");
    g.sample_size(10);
    g.bench_function("read_measurement_1e6", |b| {
        b.iter(|| black_box(read_measurement(black_box(&path), &spec).unwrap()))
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
