//! The four controller structures with simple feedforwards: the formulas
//! of Figure 14, limits and anti-windup, non-finite inputs, the k_v
//! estimate, and the cascade's noise-driven branch switching.

use ehvs_core::actuator::Actuator;
use ehvs_core::feedforward::Branch;
use ehvs_core::pid::{Pid, PidGains};
use ehvs_core::structure::{
    Cascade, ControlOutput, Controller, DEFAULT_CASCADE_U_LIMITS_LPM, FeedforwardOnly, Parallel,
    PidOnly, Structure, StructureError, StructureKind, UnknownStructure, feedforward_slope,
    trajectory_slope,
};

mod controller_support;
use controller_support::{
    AffineFf, BacklashInverse, BacklashValve, ConstFf, FirstOrder, Noise, SaturatingFf,
    triangle_9_6,
};

const SEED: u64 = 0x5EED_0014;
const TS: f64 = 0.1;

fn p_only(kp: f64) -> Pid {
    Pid::new(
        PidGains {
            kp,
            ki: 0.0,
            kd: 0.0,
        },
        TS,
    )
    .unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn feedforward_only_is_the_inverse_of_y_d() {
    let mut c = FeedforwardOnly::new(AffineFf::new(0.75, 0.5), Actuator::default());
    for (y_d, y) in [(0.0, 3.0), (4.0, -1.0), (2.0, 9.0)] {
        let o = c.step(y_d, y);
        assert!(close(o.v, 0.75 * y_d + 0.5));
        assert_eq!(o.u_fb.to_bits(), 0.0_f64.to_bits());
        assert!(!o.saturated);
    }
    // Branch from the input direction: up, down.
    c.reset();
    assert_eq!(c.step(1.0, 0.0).branch, Some(Branch::Left));
    assert_eq!(c.step(0.5, 0.0).branch, Some(Branch::Right));
}

#[test]
fn parallel_adds_kv_times_the_pid_output() {
    let (g, b, kp, kv) = (0.75, 0.5, 0.8, 0.75);
    let mut c = Parallel::new(AffineFf::new(g, b), p_only(kp), Actuator::default(), kv).unwrap();
    for (y_d, y) in [(2.0, 1.5), (4.0, 4.4), (6.0, 6.0)] {
        let o = c.step(y_d, y);
        assert!(close(o.u_ff, g * y_d + b));
        assert!(close(o.u_fb, kp * (y_d - y)));
        assert!(close(o.v, g * y_d + b + kv * kp * (y_d - y)), "{o:?}");
        assert_eq!(o.branch, Some(Branch::Left));
    }
    assert!(matches!(
        Parallel::new(AffineFf::new(g, b), p_only(kp), Actuator::default(), -1.0),
        Err(StructureError::InvalidKv { .. })
    ));
}

#[test]
fn pid_only_scales_to_volts() {
    let mut c = PidOnly::new(p_only(2.0), Actuator::default(), 0.5).unwrap();
    let o = c.step(3.0, 1.0);
    assert!(close(o.v, 0.5 * 2.0 * 2.0));
    assert_eq!((o.u_ff, o.branch), (0.0, None));
    // Limit in volts: 2 · 20 · 0.5 = 20 V > 10 V, and u_fb is the clamped
    // flow-unit output 10/0.5 = 20.
    let o = c.step(20.0, 0.0);
    assert_eq!(o.v.to_bits(), 10.0_f64.to_bits());
    assert!(close(o.u_fb, 20.0));
    assert!(o.saturated);
}

#[test]
fn cascade_feeds_the_pid_output_to_the_inverse() {
    let (g, b, kp) = (0.75, 0.5, 0.8);
    let mut c = Cascade::new(AffineFf::new(g, b), p_only(kp), Actuator::default());
    assert_eq!(c.u_limits_lpm(), DEFAULT_CASCADE_U_LIMITS_LPM);
    let o = c.step(5.0, 2.0);
    assert!(close(o.u_fb, kp * 3.0));
    assert!(close(o.v, g * kp * 3.0 + b));
    assert!(close(o.u_ff, o.v));
    // The branch follows u, not y_d: y_d rises, y rises faster, u falls.
    let o = c.step(5.5, 4.0);
    assert!(close(o.u_fb, kp * 1.5));
    assert_eq!(o.branch, Some(Branch::Right));
    // u clamped to the flow range.
    let o = c.step(100.0, 0.0);
    assert_eq!(o.u_fb.to_bits(), 10.0_f64.to_bits());
    assert!(o.saturated);
    assert!(matches!(
        Cascade::new(AffineFf::new(g, b), p_only(kp), Actuator::default())
            .with_u_limits_lpm(1.0, 1.0),
        Err(StructureError::InvalidFlowLimits { .. })
    ));
}

/// Closed loop on a backlash valve (half-width 0.5 V, gain 0.75 V per
/// L/min, offset 0.5 V, first-order lag τ = 0.3 s) that the feedforward
/// [`BacklashInverse`] compensates exactly, measurement noise of σ L/min,
/// Section 5's triangle reference.
/// Returns (branch switches, total variation of v in V, rms error in L/min).
fn run_closed_loop<C: Controller>(c: &mut C, sigma: f64, seed: u64) -> (u32, f64, f64) {
    let mut valve = BacklashValve::new(0.75, 0.5, 0.5, FirstOrder::new(1.0, 0.3, TS));
    let mut noise = Noise::new(seed);
    let (mut switches, mut tv, mut se) = (0_u32, 0.0, 0.0);
    let (mut prev_branch, mut prev_v): (Option<Branch>, Option<f64>) = (None, None);
    for k in 0..=1000 {
        let y_d = triangle_9_6(k);
        let y = valve.lag.y;
        let o = c.step(y_d, y + sigma * noise.gauss());
        assert!(o.v.is_finite() && (-10.0..=10.0).contains(&o.v));
        valve.step(o.v);
        if let (Some(p), Some(bn)) = (prev_branch, o.branch)
            && p != bn
        {
            switches += 1;
        }
        if let Some(pv) = prev_v {
            tv += (o.v - pv).abs();
        }
        prev_branch = o.branch;
        prev_v = Some(o.v);
        se += (y_d - y).powi(2);
    }
    (switches, tv, (se / 1001.0).sqrt())
}

fn backlash_inverse() -> BacklashInverse {
    BacklashInverse {
        affine: AffineFf::new(0.75, 0.5),
        half_width_v: 0.5,
    }
}

#[test]
fn cascade_chatters_with_noise_parallel_does_not() {
    // The paper's claim (Section 5.1), on a valve the feedforward inverts
    // exactly, so that only the structure differs: with measurement noise
    // (σ = 0.05 L/min) the cascade's u, and with it the branch, flips
    // sample after sample and v jumps by the 1 V branch gap each time; the
    // parallel structure's branch changes only where y_d turns (t = 50 s).
    let pid = Pid::new(PidGains::PAPER, TS).unwrap();
    let mut cascade = Cascade::new(backlash_inverse(), pid, Actuator::default());
    let mut parallel = Parallel::new(backlash_inverse(), pid, Actuator::default(), 0.75).unwrap();
    let (sw_c, tv_c, rms_c) = run_closed_loop(&mut cascade, 0.05, SEED);
    let (sw_p, tv_p, rms_p) = run_closed_loop(&mut parallel, 0.05, SEED);
    assert_eq!(sw_p, 1, "parallel switches");
    assert!(sw_c >= 100, "cascade switches {sw_c}");
    assert!(
        tv_c >= 5.0 * tv_p,
        "total variation: cascade {tv_c}, parallel {tv_p}"
    );
    assert!(rms_p <= rms_c, "rms: parallel {rms_p}, cascade {rms_c}");
    // Without noise the cascade's branch follows the reference (u rises
    // and falls with y_d): a handful of switches at most.
    cascade.reset();
    let (sw_c0, _, _) = run_closed_loop(&mut cascade, 0.0, SEED);
    assert!(sw_c0 <= 3, "noise-free cascade switches {sw_c0}");
}

#[test]
fn parallel_tracks_the_triangle() {
    // Exact compensation plus a first-order lag: the parallel structure
    // with the paper's (integral-dominated) PID tracks better than
    // feedforward alone, which lags by the valve's time constant.
    let pid = Pid::new(PidGains::PAPER, TS).unwrap();
    let mut parallel = Parallel::new(backlash_inverse(), pid, Actuator::default(), 0.75).unwrap();
    let mut ff_only = FeedforwardOnly::new(backlash_inverse(), Actuator::default());
    let (_, _, rms_p) = run_closed_loop(&mut parallel, 0.0, SEED);
    let (_, _, rms_f) = run_closed_loop(&mut ff_only, 0.0, SEED);
    assert!(rms_p < 0.5 * rms_f, "parallel {rms_p} vs ff {rms_f}");
}

#[test]
fn parallel_feedback_room_is_what_the_actuator_has_left() {
    // u_ff = 9.5 V: the feedback may add at most 0.5 V, i.e. 0.5/kv L/min.
    let kv = 0.5;
    let pid = Pid::new(
        PidGains {
            kp: 0.0,
            ki: 5.0,
            kd: 0.0,
        },
        TS,
    )
    .unwrap();
    let mut c = Parallel::new(ConstFf(9.5), pid, Actuator::default(), kv).unwrap();
    for _ in 0..500 {
        let o = c.step(1.0, 0.0);
        assert!(o.v <= 10.0);
        assert!(o.u_fb <= 0.5 / kv + 1e-12);
    }
    assert!(c.pid().integral() <= 0.5 / kv + 1e-12);
    // Error reverses: Tustin averages e(k) and e(k−1), so the increment of
    // the first reversed sample is 0 and the command leaves the limit on the
    // second; nothing was wound up.
    let o = c.step(0.0, 1.0);
    assert_eq!(o.v.to_bits(), 10.0_f64.to_bits());
    let o = c.step(0.0, 1.0);
    assert!(o.v < 10.0, "{o:?}");
}

#[test]
fn cascade_rejects_windup_inside_the_inverse_model() {
    // The inverse saturates at 5 V (u ≥ 6 L/min) but the reference asks
    // for more: the integral must stop near the saturation point instead of
    // running to the flow limit, so that u comes back at once.
    let ff = SaturatingFf {
        inner: AffineFf::new(0.75, 0.5),
        lo_v: 0.5,
        hi_v: 5.0,
    };
    let pid = Pid::new(
        PidGains {
            kp: 0.0,
            ki: 3.0,
            kd: 0.0,
        },
        TS,
    )
    .unwrap();
    let mut c = Cascade::new(ff, pid, Actuator::default());
    let mut last = None;
    for _ in 0..300 {
        last = Some(c.step(8.0, 5.0)); // y stuck below y_d
    }
    let o = last.unwrap();
    assert!(o.saturated);
    assert!((o.v - 5.0).abs() <= 1e-12);
    // The integral stopped within one increment (ki T e = 0.9) below the
    // saturation point u = 6 L/min.
    let i = c.pid().integral();
    assert!((6.0 - 0.9 - 1e-9..=6.0).contains(&i), "integral {i}");
    // Without rejection it would sit at the flow limit, 10 L/min.
    let o = c.step(8.0, 9.0);
    assert!(o.u_fb < 6.9, "{o:?}");
}

#[test]
fn cascade_rejects_windup_at_the_actuator_range() {
    // v = 2u reaches the 10 V limit at u = 5 L/min; y_d cannot be reached.
    // The side is known exactly (upper), so the integral stops below u = 5.
    let pid = Pid::new(
        PidGains {
            kp: 0.0,
            ki: 3.0,
            kd: 0.0,
        },
        TS,
    )
    .unwrap();
    let mut c = Cascade::new(AffineFf::new(2.0, 0.0), pid, Actuator::default());
    for _ in 0..300 {
        let o = c.step(8.0, 5.0);
        assert!(o.v <= 10.0);
    }
    let i = c.pid().integral();
    assert!((5.0 - 0.9 - 1e-9..=5.0).contains(&i), "integral {i}");
}

#[test]
fn non_finite_inputs_are_never_propagated() {
    let pid = Pid::new(PidGains::PAPER, TS).unwrap();
    let ff = || AffineFf::new(0.75, 0.5);
    let mut all: Vec<Structure<AffineFf>> = StructureKind::ALL
        .iter()
        .map(|&k| Structure::new(k, ff(), pid, Actuator::default(), 0.75).unwrap())
        .collect();
    for c in &mut all {
        let o1 = c.step(3.0, 1.0);
        assert!(!o1.input_fault);
        // Bad reference: the last finite one (3.0) is used.
        let mut twin = c.clone();
        let o2 = c.step(f64::NAN, 1.0);
        let t2 = twin.step(3.0, 1.0);
        assert!(o2.input_fault && !t2.input_fault);
        assert_eq!(
            (o2.v.to_bits(), o2.u_ff.to_bits(), o2.u_fb.to_bits()),
            (t2.v.to_bits(), t2.u_ff.to_bits(), t2.u_fb.to_bits()),
            "{:?}",
            c.kind()
        );
        // Bad measurement: feedback frozen (u_fb held).
        let o3 = c.step(3.0, f64::INFINITY);
        if c.kind() != StructureKind::FeedforwardOnly {
            assert!(o3.input_fault, "{:?}", c.kind());
            assert_eq!(o3.u_fb.to_bits(), o2.u_fb.to_bits(), "{:?}", c.kind());
        }
        for o in [o1, o2, o3] {
            assert_finite(&o);
        }
    }
}

fn assert_finite(o: &ControlOutput) {
    assert!(
        o.v.is_finite() && o.u_ff.is_finite() && o.u_fb.is_finite(),
        "{o:?}"
    );
    assert!((-10.0..=10.0).contains(&o.v), "{o:?}");
}

#[test]
fn broken_feedforward_output_is_contained() {
    for (bad, want) in [
        (f64::NAN, 0.0_f64),
        (f64::INFINITY, 10.0),
        (f64::NEG_INFINITY, -10.0),
    ] {
        let pid = Pid::new(PidGains::PAPER, TS).unwrap();
        let mut p = Parallel::new(ConstFf(bad), pid, Actuator::default(), 1.0).unwrap();
        let o = p.step(1.0, 1.0);
        assert_finite(&o);
        assert!(o.saturated);
        assert_eq!(o.v.to_bits(), want.to_bits(), "{bad}");
        let mut f = FeedforwardOnly::new(ConstFf(bad), Actuator::default());
        assert_eq!(f.step(1.0, 0.0).v.to_bits(), want.to_bits());
        let mut c = Cascade::new(ConstFf(bad), pid, Actuator::default());
        assert_finite(&c.step(1.0, 0.0));
    }
}

#[test]
fn structure_enum_matches_the_structs() {
    let pid = Pid::new(PidGains::PAPER, TS).unwrap();
    let ff = || AffineFf::new(0.75, 0.5);
    let act = Actuator::default();
    let mut direct: [Box<dyn Controller>; 4] = [
        Box::new(FeedforwardOnly::new(ff(), act)),
        Box::new(PidOnly::new(pid, act, 0.75).unwrap()),
        Box::new(Cascade::new(ff(), pid, act)),
        Box::new(Parallel::new(ff(), pid, act, 0.75).unwrap()),
    ];
    let mut noise = Noise::new(SEED);
    for (kind, d) in StructureKind::ALL.iter().zip(direct.iter_mut()) {
        let mut s = Structure::new(*kind, ff(), pid, act, 0.75).unwrap();
        assert_eq!(s.kind(), *kind);
        for k in 0..200 {
            let (y_d, y) = (triangle_9_6(k), triangle_9_6(k) + noise.gauss());
            assert_eq!(s.step(y_d, y), d.step(y_d, y));
        }
    }
}

#[test]
fn structure_kind_names() {
    for k in StructureKind::ALL {
        assert_eq!(k.as_str().parse::<StructureKind>(), Ok(k));
        assert_eq!(k.to_string(), k.as_str());
    }
    assert_eq!("Parallel".parse::<StructureKind>(), Err(UnknownStructure));
    assert_eq!(
        UnknownStructure.to_string(),
        "unknown structure: expected one of ff, fb, cascade, parallel"
    );
}

#[test]
fn slope_of_an_affine_inverse_is_its_gain() {
    let mut ff = AffineFf::new(0.8125, -0.3);
    let s = feedforward_slope(&mut ff, 2.0, 7.0, 50).unwrap();
    assert!(close(s.kv_v_per_lpm, 0.8125), "{s:?}");
    assert!(close(s.rising_v_per_lpm, 0.8125));
    assert!(close(s.falling_v_per_lpm, 0.8125));
    assert_eq!(s.saturated_samples, 0);
    let mut sat = SaturatingFf {
        inner: AffineFf::new(1.0, 0.0),
        lo_v: 0.0,
        hi_v: 5.0,
    };
    let s = feedforward_slope(&mut sat, 0.0, 10.0, 10).unwrap();
    assert!(s.saturated_samples > 0 && s.kv_v_per_lpm < 1.0);
    for (lo, hi, n) in [(1.0, 1.0, 10), (0.0, f64::NAN, 10), (0.0, 1.0, 1)] {
        assert!(matches!(
            feedforward_slope(&mut ff, lo, hi, n),
            Err(StructureError::InvalidSlopeRange { .. })
        ));
    }
    let mut decreasing = AffineFf::new(-1.0, 0.0);
    assert!(matches!(
        feedforward_slope(&mut decreasing, 0.0, 1.0, 10),
        Err(StructureError::NonPositiveSlope { .. })
    ));
}

#[test]
fn trajectory_slope_by_hand() {
    // Backlash inverse v = 0.5 r ± 0.2 (Left: +, the start branch) along the
    // triangle 0, 1, …, 4, 3, …, 0: the rising steps give 4 × 0.5 V, the
    // reversal 4 → 3 gives −0.5 − 0.4 V, the other falling steps −0.5 V
    // each, so k_v = (2.0 + 0.9 + 1.5) / 8 = 0.55 V per L/min.
    let mut ff = BacklashInverse {
        affine: AffineFf::new(0.5, 0.0),
        half_width_v: 0.2,
    };
    let r = [0.0, 1.0, 2.0, 3.0, 4.0, 3.0, 2.0, 1.0, 0.0];
    let s = trajectory_slope(&mut ff, &r).unwrap();
    assert!(close(s.kv_v_per_lpm, 0.55), "{s:?}");
    assert!(close(s.path_lpm, 8.0));
    assert_eq!((s.steps_used, s.saturated_steps), (8, 0));
    // Repeated samples and non-finite ones add nothing.
    let r = [0.0, 0.0, 1.0, f64::NAN, 1.0, 2.0, 2.0];
    let s = trajectory_slope(&mut AffineFf::new(0.8125, 1.0), &r).unwrap();
    assert!(
        close(s.kv_v_per_lpm, 0.8125) && close(s.path_lpm, 2.0),
        "{s:?}"
    );
}

#[test]
fn trajectory_slope_leaves_out_saturated_steps() {
    // v = r clamped to [0, 5] V along 1 … 9 L/min: the steps that reach the
    // clamp are left out, the others all have slope 1.
    let r: Vec<f64> = (0..=40).map(|k| 1.0 + 0.2 * f64::from(k)).collect();
    let mut ff = SaturatingFf {
        inner: AffineFf::new(1.0, 0.0),
        lo_v: 0.0,
        hi_v: 5.0,
    };
    let s = trajectory_slope(&mut ff, &r).unwrap();
    assert!(s.saturated_steps > 0, "{s:?}");
    assert!(close(s.kv_v_per_lpm, 1.0), "{s:?}");
    let mut still = AffineFf::new(1.0, 0.0);
    assert!(matches!(
        trajectory_slope(&mut still, &[2.0; 5]),
        Err(StructureError::StillReference { samples: 5 })
    ));
    assert!(matches!(
        trajectory_slope(&mut AffineFf::new(-1.0, 0.0), &r),
        Err(StructureError::NonPositiveTrajectorySlope { .. })
    ));
}
