//! The loop against the in-process virtual rig equals the naive reference
//! loop of `common` sample for sample: same controller, same rig and seed,
//! same order (read y(k), compute v(k), the rig answers y(k+1)), and the
//! values pass through the same register encoding as over Modbus. (That it
//! also equals `ehvs simulate` is `ehvs-conformance`'s test.)

mod common;

use ehvs_runtime::control_loop::{LoopConfig, Records, run_loop};
use ehvs_runtime::stop::StopFlag;
use ehvs_runtime::tracking::TrackingRecorder;
use ehvs_runtime::virtual_io::VirtualIo;

/// Keeps every record.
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
    let mut io = VirtualIo::new(common::rig());
    let mut records = Records::default();
    let report = run_loop(
        &mut common::controller(&reference),
        &mut io,
        &reference,
        &fast_config(),
        &mut records,
        &StopFlag::new(),
    )
    .unwrap();
    assert_eq!(report.cycles, 301);
    assert_eq!(records.0.len(), 301);
    assert_eq!(
        (
            report.io_error_cycles,
            report.safe_cycles,
            report.sample_slips
        ),
        (0, 0, 0)
    );
    assert!(report.final_safe_written);
    for (k, r) in records.0.iter().enumerate() {
        let y = r.reading.unwrap().y_lpm;
        // Bit for bit: the register scaling counts·(40/32767) reproduces
        // the sensor's counts·((10/32767)·4) here.
        assert_eq!(y.to_bits(), sim.y_lpm[k].to_bits(), "y at {k}");
        assert_eq!(r.v_v.to_bits(), sim.v_v[k].to_bits(), "v at {k}");
        assert_eq!(
            r.control.u_ff.to_bits(),
            sim.u_ff_v[k].to_bits(),
            "u_ff at {k}"
        );
        assert_eq!(r.reading.unwrap().sample, Some(k as u32));
        assert!(!r.safe && !r.slip && r.io_error.is_none());
        // The device confirms the command rounded to its 16-bit count.
        let q = ehvs_runtime::register_map::native_profile()
            .command
            .quantize(r.v_v)
            .unwrap();
        assert_eq!(r.confirmed_v.map(f64::to_bits), Some(q.to_bits()));
    }
}

#[test]
fn tracking_series_are_the_reference_loops() {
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
    assert_eq!(rec.len(), 201);
    assert_eq!(rec.y_d_lpm(), &reference[..]);
    for k in 0..201 {
        assert_eq!(rec.y_lpm()[k].to_bits(), sim.y_lpm[k].to_bits(), "y at {k}");
        assert_eq!(rec.v_v()[k].to_bits(), sim.v_v[k].to_bits(), "v at {k}");
    }
    assert!(rec.branch().iter().all(Option::is_some));
    assert_eq!(rec.saturated().len(), 201);
}

#[test]
fn stop_request_ends_the_run_with_the_safe_command() {
    let reference = common::reference(50);
    let stop = StopFlag::new();
    stop.request();
    let mut io = VirtualIo::new(common::rig());
    let mut config = fast_config();
    config.safe_v = 1.5;
    let report = run_loop(
        &mut common::controller(&reference),
        &mut io,
        &reference,
        &config,
        &mut Records::default(),
        &stop,
    )
    .unwrap();
    assert!(report.stopped);
    assert_eq!(report.cycles, 0);
    assert!(report.final_safe_written);
    // The final write held 1.5 V for one step: the rig applied its counts.
    assert_eq!(io.rig().output().v_counts, 4915);
}

#[test]
fn bad_configuration_is_refused_before_anything_runs() {
    let reference = common::reference(10);
    let run = |config: LoopConfig, reference: &[f64]| {
        run_loop(
            &mut common::controller(&common::reference(10)),
            &mut VirtualIo::new(common::rig()),
            reference,
            &config,
            &mut Records::default(),
            &StopFlag::new(),
        )
        .unwrap_err()
        .to_string()
    };
    let mut c = fast_config();
    c.safe_v = 12.0;
    assert_eq!(
        run(c, &reference),
        "safe_v = 12: must be finite and within the device's command range"
    );
    let mut c = fast_config();
    c.time_scale = 0.0;
    assert_eq!(run(c, &reference), "time_scale = 0: must be finite and > 0");
    let mut c = fast_config();
    c.time_scale = 1e6;
    assert!(run(c, &reference).starts_with("ts_s / time_scale = "));
    let mut bad = reference.clone();
    bad[3] = f64::NAN;
    assert_eq!(
        run(fast_config(), &bad),
        "reference sample 3 = NaN is not finite"
    );
}
