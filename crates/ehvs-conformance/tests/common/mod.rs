//! The Section 5 parallel controller and a short reference, built by the
//! `ehvs` library as `ehvs simulate` builds them.

#![allow(dead_code)]

use ehvs::rig::{RigConfig, VirtualRig};
use ehvs::signal::{Sampling, Signal, SignalSpec};
use ehvs::sim::{ControllerSpec, Run, simulate};
use ehvs_core::inverse::InversePi;
use ehvs_core::structure::{Structure, StructureKind};

/// Seed of every test rig.
pub const SEED: u64 = 7;
/// Sample time, s.
pub const TS: f64 = 0.1;

/// A triangle 0.02 Hz, 0–9.6 L/min (both branches in 50 s), `samples` long.
pub fn reference(samples: usize) -> Vec<f64> {
    SignalSpec::Triangle {
        freq_hz: 0.02,
        amplitude: 9.6,
        offset: 0.0,
    }
    .build(Sampling::new(TS, (samples - 1) as f64 * TS).unwrap())
    .unwrap()
    .samples()
}

/// The parallel controller `ehvs simulate` builds for `reference`.
pub fn controller(reference: &[f64]) -> Structure<InversePi> {
    ControllerSpec::section5(StructureKind::Parallel)
        .build(TS, 10.0, reference)
        .unwrap()
        .0
}

/// The default rig with [`SEED`].
pub fn rig() -> VirtualRig {
    VirtualRig::new(&RigConfig::default(), SEED).unwrap()
}

/// The in-process simulation of the same scenario.
pub fn simulation(reference: &[f64]) -> Run {
    simulate(&mut controller(reference), &mut rig(), reference)
}
