//! Closed-loop simulation throughput on the virtual rig (issue 7: at least
//! 5 million closed-loop samples per second on one core).
//!
//! Every benchmark runs the default rig (generalized P–I valve with
//! N = 10 play operators and two tanh envelopes, dead zone, smooth
//! saturation; second-order flow dynamics; Gaussian sensor noise
//! σ = default; 16-bit DAC and ADC) for `SAMPLES` samples of the
//! Section 5.1 triangle, repeated:
//!
//! - `closed_loop_parallel`: parallel structure (inverse P–I model with
//!   N = 10, PID with the paper's gains, actuator) against the rig, the
//!   observer a no-op sum (the loop cost alone);
//! - `closed_loop_cascade`: the same with the cascade structure;
//! - `closed_loop_parallel_recorded`: parallel, recording every sample into
//!   a [`Run`] (the `ehvs simulate` path; the columns are reserved once);
//! - `rig_step`: the rig alone under a fixed command sequence.
//!
//! Throughput is reported in samples per second (criterion's elements/s).
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ehvs::core::structure::StructureKind;
use ehvs::rig::{RigConfig, VirtualRig};
use ehvs::signal::{Signal, Triangle};
use ehvs::sim::{ControllerSpec, LoopSample, Run, run_closed_loop};

const SAMPLES: usize = 100_000;

fn reference() -> Vec<f64> {
    let tri = Triangle::section5_reference();
    (0..SAMPLES).map(|k| tri.value_at(k)).collect()
}

fn bench(c: &mut Criterion) {
    let y_d = reference();
    let config = RigConfig::default();
    let mut group = c.benchmark_group("sim");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for (name, kind) in [
        ("closed_loop_parallel", StructureKind::Parallel),
        ("closed_loop_cascade", StructureKind::Cascade),
    ] {
        let (mut controller, _) = ControllerSpec::section5(kind)
            .build(config.ts_s, config.actuator.full_scale_v, &y_d)
            .expect("valid controller");
        let mut rig = VirtualRig::new(&config, 1).expect("valid rig");
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sum = 0.0;
                let mut obs = |s: &LoopSample| sum += s.control.v;
                run_closed_loop(&mut controller, &mut rig, y_d.iter().copied(), &mut obs);
                black_box(sum)
            });
        });
    }
    let (mut controller, _) = ControllerSpec::section5(StructureKind::Parallel)
        .build(config.ts_s, config.actuator.full_scale_v, &y_d)
        .expect("valid controller");
    let mut rig = VirtualRig::new(&config, 1).expect("valid rig");
    group.bench_function("closed_loop_parallel_recorded", |b| {
        b.iter(|| {
            let mut run = Run::with_capacity(config.ts_s, SAMPLES);
            run_closed_loop(&mut controller, &mut rig, y_d.iter().copied(), &mut run);
            black_box(run.len())
        });
    });
    let v: Vec<f64> = y_d.iter().map(|y| 0.6 * y + 0.5).collect();
    let mut rig = VirtualRig::new(&config, 1).expect("valid rig");
    group.bench_function("rig_step", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &vk in &v {
                sum += rig.step(vk).y_meas_lpm;
            }
            black_box(sum)
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
