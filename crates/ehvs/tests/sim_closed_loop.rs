//! The closed-loop executor: sample timing, observers, the recorded run and
//! its `run.csv`, and finite output for any reference.

use ehvs::core::structure::{ControlOutput, Controller, StructureKind};
use ehvs::data::csv::{ColumnSpec, read_measurement};
use ehvs::rig::{RigConfig, VirtualRig};
use ehvs::sim::closed_loop::RUN_CSV_COLUMNS;
use ehvs::sim::{
    ControllerSpec, LoopSample, Metrics, MetricsConfig, open_loop, run_closed_loop, simulate,
};
use proptest::prelude::*;

/// Outputs v = 0.5·k and remembers every measurement it was given.
#[derive(Default)]
struct Probe {
    k: usize,
    seen: Vec<(f64, f64)>,
}

impl Controller for Probe {
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput {
        self.seen.push((y_d_lpm, y_meas_lpm));
        let v = 0.5 * self.k as f64;
        self.k += 1;
        ControlOutput {
            v,
            u_ff: v,
            u_fb: 0.0,
            branch: None,
            saturated: false,
            input_fault: false,
        }
    }

    fn reset(&mut self) {
        self.k = 0;
        self.seen.clear();
    }
}

#[test]
fn controller_reads_y_k_then_the_rig_holds_v_k() {
    let cfg = RigConfig::default();
    let y_d: Vec<f64> = (0..20).map(|k| f64::from(k) * 0.3).collect();
    let mut probe = Probe::default();
    let mut rig = VirtualRig::new(&cfg, 3).unwrap();
    let mut twin = VirtualRig::new(&cfg, 3).unwrap();
    let mut samples = Vec::new();
    let n = run_closed_loop(
        &mut probe,
        &mut rig,
        y_d.iter().copied(),
        &mut |s: &LoopSample| {
            samples.push(*s);
        },
    );
    assert_eq!(n, 20);
    // The same commands by hand on a twin rig: row k's measurement is the
    // one before command k, and `next` is the rig's answer to it.
    let mut meas = twin.output();
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(s.k, k);
        assert_eq!(s.rig, meas);
        assert_eq!(probe.seen[k], (y_d[k], meas.y_meas_lpm));
        assert!((s.t_s - k as f64 * 0.1).abs() < 1e-12);
        meas = twin.step(0.5 * k as f64);
        assert_eq!(s.next, meas);
    }
}

#[test]
fn recorded_run_matches_its_samples_and_metrics() {
    let cfg = RigConfig::default();
    let (mut c, _) = ControllerSpec::section5(StructureKind::Parallel)
        .build(cfg.ts_s, 10.0, &kv_ramp())
        .unwrap();
    let y_d: Vec<f64> = (0..300)
        .map(|k| 4.0 + 3.0 * (0.05 * f64::from(k)).sin())
        .collect();
    let run = simulate(&mut c, &mut VirtualRig::new(&cfg, 5).unwrap(), &y_d);
    assert_eq!(run.len(), 300);
    assert_eq!(run.y_d_lpm, y_d);
    let m = run.metrics(&MetricsConfig::default()).unwrap();
    assert_eq!(
        m,
        Metrics::compute(&run.series(), &MetricsConfig::default()).unwrap()
    );
    assert_eq!(m.samples, 300);
    assert!((m.duration_s - 29.9).abs() < 1e-12);
}

#[test]
fn run_csv_round_trips() {
    let cfg = RigConfig::default();
    let (mut c, _) = ControllerSpec::section5(StructureKind::Cascade)
        .build(cfg.ts_s, 10.0, &kv_ramp())
        .unwrap();
    let y_d: Vec<f64> = (0..200).map(|k| 0.048 * f64::from(k)).collect();
    let run = simulate(&mut c, &mut VirtualRig::new(&cfg, 11).unwrap(), &y_d);
    let path =
        std::env::temp_dir().join(format!("ehvs-sim-closed-loop-{}.csv", std::process::id()));
    run.write_csv(&path).unwrap();
    let mut spec = ColumnSpec::new();
    for name in &RUN_CSV_COLUMNS[1..] {
        spec = spec.require(name);
    }
    let back = read_measurement(&path, &spec).unwrap();
    std::fs::remove_file(&path).unwrap();
    assert_eq!(back.table().names(), RUN_CSV_COLUMNS);
    let same = |name: &str, want: &[f64]| {
        let got = back.column(name).unwrap();
        assert!(
            got.iter()
                .zip(want)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "{name}"
        );
    };
    same("t", &run.t_s);
    same("y", &run.y_lpm);
    same("u_ff", &run.u_ff_v);
    same("u_fb", &run.u_fb_lpm);
    same("v", &run.v_v);
    same("branch", &run.branch_codes());
    same("saturated", &run.saturated_codes());
    assert!(
        back.column("branch")
            .unwrap()
            .iter()
            .all(|b| [1.0, -1.0].contains(b))
    );
}

#[test]
fn open_loop_rows_hold_the_measurement_before_the_command() {
    let mut rig = VirtualRig::new(&RigConfig::default(), 1).unwrap();
    let v = [6.0; 30];
    let run = open_loop(&mut rig, &v);
    assert_eq!(run.v_v, v);
    assert!(run.y_true_lpm[0] == 0.0);
    assert!(run.y_true_lpm[1] > 0.0);
    assert!(run.branch.iter().all(Option::is_none));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any finite reference, any structure: every recorded value is finite
    /// and the command stays inside ±10 V.
    #[test]
    fn any_reference_gives_a_finite_run(
        y_d in prop::collection::vec(-50.0f64..50.0, 1..150),
        structure in prop::sample::select(StructureKind::ALL.to_vec()),
        seed in 0u64..100,
    ) {
        let cfg = RigConfig::default();
        let (mut c, _) = ControllerSpec::section5(structure).build(cfg.ts_s, 10.0, &kv_ramp()).unwrap();
        let run = simulate(&mut c, &mut VirtualRig::new(&cfg, seed).unwrap(), &y_d);
        for col in [&run.y_lpm, &run.y_true_lpm, &run.u_ff_v, &run.u_fb_lpm, &run.v_v] {
            prop_assert!(col.iter().all(|x| x.is_finite()));
        }
        prop_assert!(run.v_v.iter().all(|v| v.abs() <= 10.0));
        prop_assert!(run.metrics(&MetricsConfig::default()).is_ok());
    }
}

/// A 0–9.6 L/min up-and-down ramp: the reference k_v is measured along in
/// these tests (the controller under test runs other references).
fn kv_ramp() -> Vec<f64> {
    (0..=192)
        .map(|k| 9.6 - (0.1 * f64::from(k) - 9.6).abs())
        .collect()
}
