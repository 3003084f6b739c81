//! Shared set-up of the runtime tests: the Section 5 parallel controller,
//! a short reference, and the reference loop the runtime must reproduce.
//!
//! Built from ehvs-core and ehvs-rig only (the runtime's own dependencies);
//! that the runtime also equals `ehvs::sim` is `ehvs-conformance`'s test.

#![allow(dead_code)]

use ehvs_core::actuator::Actuator;
use ehvs_core::actuator::VoltRange;
use ehvs_core::inverse::InversePi;
use ehvs_core::pid::{Integrator, Pid, PidGains};
use ehvs_core::structure::{Controller, Structure, StructureKind};
use ehvs_rig::{RigConfig, VirtualRig, default_inverse};

/// Seed of every test rig.
pub const SEED: u64 = 7;
/// Sample time, s.
pub const TS: f64 = 0.1;
/// k_v of the test controller, V per L/min (any positive value will do:
/// the runtime and the reference loop use the same controller).
pub const KV_V_PER_LPM: f64 = 0.5;

/// A triangle 0.02 Hz, 0–9.6 L/min (both branches in 50 s), `samples` long.
pub fn reference(samples: usize) -> Vec<f64> {
    (0..samples)
        .map(|k| {
            let phase = (0.02 * k as f64 * TS).fract();
            9.6 * (1.0 - (1.0 - 2.0 * phase).abs())
        })
        .collect()
}

/// The parallel controller of Section 5: the rig's inverse model, the
/// paper's gains (Tustin integral), ±10 V.
pub fn controller(_reference: &[f64]) -> Structure<InversePi> {
    let ff = InversePi::new(default_inverse(), VoltRange::default()).unwrap();
    let pid = Pid::new(PidGains::PAPER, TS)
        .unwrap()
        .with_integrator(Integrator::Tustin)
        .unwrap();
    let actuator = Actuator::new(-10.0, 10.0).unwrap();
    Structure::new(StructureKind::Parallel, ff, pid, actuator, KV_V_PER_LPM).unwrap()
}

/// The default rig with [`SEED`].
pub fn rig() -> VirtualRig {
    VirtualRig::new(&RigConfig::default(), SEED).unwrap()
}

/// What the reference loop recorded, one entry per sample.
#[derive(Debug, Default)]
pub struct Simulation {
    /// Measured flow y(k), L/min.
    pub y_lpm: Vec<f64>,
    /// Command v(k), V.
    pub v_v: Vec<f64>,
    /// Feedforward part u_ff(k), V.
    pub u_ff_v: Vec<f64>,
}

impl Simulation {
    /// Samples recorded.
    pub fn len(&self) -> usize {
        self.y_lpm.len()
    }
}

/// The naive reference loop: read y(k), compute v(k), the rig answers
/// y(k+1).
pub fn simulation(reference: &[f64]) -> Simulation {
    let mut controller = controller(reference);
    let mut rig = rig();
    let mut meas = rig.output();
    let mut sim = Simulation::default();
    for &y_d in reference {
        let c = controller.step(y_d, meas.y_meas_lpm);
        sim.y_lpm.push(meas.y_meas_lpm);
        sim.v_v.push(c.v);
        sim.u_ff_v.push(c.u_ff);
        meas = rig.step(c.v);
    }
    sim
}

/// RMS of y_d − y, L/min.
pub fn tracking_rms(y_d: &[f64], y: &[f64]) -> f64 {
    let n = y_d.len().min(y.len()).max(1) as f64;
    (y_d.iter()
        .zip(y)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        / n)
        .sqrt()
}

mod profile_set;
#[allow(unused_imports)]
pub use profile_set::*;

/// The profile of `spec` at `address`.
pub fn profile(address: &str, spec: &Spec) -> ehvs_runtime::profile::DeviceProfile {
    let text = profile_text(address, spec);
    ehvs_runtime::profile::DeviceProfile::parse("test.toml", &text)
        .unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Events a server reported, kept for a test to look at.
#[derive(Debug, Clone, Default)]
pub struct Events(
    pub std::sync::Arc<std::sync::Mutex<Vec<ehvs_runtime::server_event::ServerEvent>>>,
);

impl Events {
    /// A callback that stores each event.
    pub fn sink(&self) -> impl Fn(ehvs_runtime::server_event::ServerEvent) + Send + Sync + 'static {
        let v = std::sync::Arc::clone(&self.0);
        move |e| v.lock().unwrap().push(e)
    }

    /// Every event so far, as its one-line text.
    pub fn lines(&self) -> Vec<String> {
        self.0
            .lock()
            .unwrap()
            .iter()
            .map(ToString::to_string)
            .collect()
    }

    /// Waits up to 5 s for an event whose text contains `needle`.
    pub fn wait_for(&self, needle: &str) -> String {
        let t0 = std::time::Instant::now();
        loop {
            if let Some(l) = self.lines().into_iter().find(|l| l.contains(needle)) {
                return l;
            }
            assert!(
                t0.elapsed() < std::time::Duration::from_secs(5),
                "no event with `{needle}` in {:#?}",
                self.lines()
            );
            std::thread::sleep(std::time::Duration::from_millis(2));
        }
    }
}
