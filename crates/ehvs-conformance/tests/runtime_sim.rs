//! The runtime's loop against the in-process virtual rig equals
//! `ehvs::sim::simulate`, the code behind `ehvs simulate`: same controller
//! (built by the library), same rig and seed, bit for bit in y, v and u_ff,
//! and the tracking metrics computed from the runtime's recorder equal the
//! simulation's.

mod common;

use ehvs::sim::{Metrics, MetricsConfig, Series};
use ehvs_runtime::control_loop::{LoopConfig, Records, run_loop};
use ehvs_runtime::stop::StopFlag;
use ehvs_runtime::tracking::TrackingRecorder;
use ehvs_runtime::virtual_io::VirtualIo;

fn fast_config() -> LoopConfig {
    // 0.5 ms per cycle; lockstep results do not depend on the timing.
    let mut c = LoopConfig::new(common::TS, 200.0, 0.0);
    c.realtime_priority = None;
    c
}

#[test]
fn lockstep_run_is_the_simulation() {
    let reference = common::reference(301);
    let sim = common::simulation(&reference);
    let mut records = Records::default();
    let report = run_loop(
        &mut common::controller(&reference),
        &mut VirtualIo::new(common::rig()),
        &reference,
        &fast_config(),
        &mut records,
        &StopFlag::new(),
    )
    .unwrap();
    assert_eq!(report.cycles, 301);
    assert_eq!(records.0.len(), 301);
    for (k, r) in records.0.iter().enumerate() {
        let y = r.reading.unwrap().y_lpm;
        assert_eq!(y.to_bits(), sim.y_lpm[k].to_bits(), "y at {k}");
        assert_eq!(r.v_v.to_bits(), sim.v_v[k].to_bits(), "v at {k}");
        assert_eq!(
            r.control.u_ff.to_bits(),
            sim.u_ff_v[k].to_bits(),
            "u_ff at {k}"
        );
    }
}

#[test]
fn tracking_metrics_are_the_simulations() {
    let reference = common::reference(201);
    let sim = common::simulation(&reference);
    let mut rec = TrackingRecorder::with_capacity(201);
    run_loop(
        &mut common::controller(&reference),
        &mut VirtualIo::new(common::rig()),
        &reference,
        &fast_config(),
        &mut rec,
        &StopFlag::new(),
    )
    .unwrap();
    let series = Series {
        ts_s: common::TS,
        y_d_lpm: rec.y_d_lpm(),
        y_lpm: rec.y_lpm(),
        v_v: rec.v_v(),
        branch: rec.branch(),
        saturated: rec.saturated(),
        y_true_lpm: None,
    };
    let cfg = MetricsConfig::default();
    let m = Metrics::compute(&series, &cfg).unwrap();
    let ms = sim.metrics(&cfg).unwrap();
    assert_eq!(m.tracking_rms_lpm.to_bits(), ms.tracking_rms_lpm.to_bits());
    assert_eq!(m.envelope_switches, ms.envelope_switches);
    assert_eq!(
        m.control_tv_v_per_s.to_bits(),
        ms.control_tv_v_per_s.to_bits()
    );
    assert_eq!(
        m.control_hf_power_v2.to_bits(),
        ms.control_hf_power_v2.to_bits()
    );
}
