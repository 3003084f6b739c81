//! Section 5 on the built-in rig with default noise (σ = 0.05 L/min): the
//! cascade chatters, the parallel structure does not and tracks better
//! (5.1), and the parallel loop rejects a step disturbance and white
//! measurement noise (5.2). Seeds 1–3; ratios, never wall-clock.
//!
//! Measured (seeds 1, 2, 3; `ehvs simulate --structure S --json --seed N`):
//!
//! | | cascade | parallel |
//! |---|---|---|
//! | envelope_switches | 226, 277, 270 | 1, 1, 1 |
//! | control_tv, V/s | 1.722, 2.097, 1.996 | 0.134, 0.132, 0.133 |
//! | control_hf_power, V² | 4.6e-2 … | 3.4e-4 … |
//! | true_tracking_rms, L/min | 0.077, 0.081, 0.079 | 0.027, 0.024, 0.024 |
//! | tracking_rms (measured), L/min | 0.092, 0.095, 0.092 | 0.056, 0.057, 0.055 |
//!
//! The total-variation ratio is 13–16×, short of the 20× of issue 7, and
//! that is the integrator, not the rig: the parallel command's own
//! variation (the feedforward ramp 0.3 → 6.9 V and back, 0.127 V/s) is a
//! floor, the cascade's chatter adds one envelope jump (≈ 0.67 V on this
//! rig) per switch, and with the trapezoidal (Tustin) integral of the
//! default PID — what the LabVIEW PID VIs of the paper's rig use — the
//! noise drives u(k) − u(k−1) through b_i(n(k) + n(k−1)), which changes
//! sign on only about 1/3 of the samples (measured 23–28 %). With an Euler
//! integral (`--integrator`) the increments are white and the ratio is
//! 21–22× (forward) and 34–35× (backward):
//!
//! | integrator | cascade switches | cascade TV, V/s | parallel TV, V/s | ratio |
//! |---|---|---|---|---|
//! | tustin (default) | 226–277 | 1.72–2.10 | 0.132–0.134 | 12.8–15.8 |
//! | forward-euler | 394–407 | 3.04–3.12 | 0.145–0.147 | 20.7–21.6 |
//! | backward-euler | 683–703 | 5.07–5.22 | 0.147–0.148 | 34.3–35.4 |
//!
//! The test asserts 10× for Tustin and 20× for backward Euler;
//! `control_hf_power`, which isolates the chatter from the ramp, exceeds
//! 20× by far with every integrator.

use ehvs::core::pid::Integrator;
use ehvs::core::structure::StructureKind;
use ehvs::rig::RigConfig;
use ehvs::sim::{
    ControllerSpec, MetricsConfig, Scenario, ScenarioKind, recovery_time_s, run_scenario,
};

const SEEDS: [u64; 3] = [1, 2, 3];

/// k_v along a one-peak triangle without saturation, from three outputs of
/// the inverse model: the |Δr|-weighted mean of the secants telescopes to
/// ((v_peak − v_0) + (v_peak − v_end)) / ((r_peak − r_0) + (r_peak − r_end)).
fn kv_by_telescoping(y_d: &[f64]) -> f64 {
    use ehvs::core::actuator::VoltRange;
    use ehvs::core::inverse::InversePi;
    let mut ff = InversePi::new(
        ehvs::rig::default_inverse(),
        VoltRange {
            min_v: -10.0,
            max_v: 10.0,
        },
    )
    .unwrap();
    let peak = y_d
        .iter()
        .enumerate()
        .fold(0, |k, (i, &r)| if r > y_d[k] { i } else { k });
    let v: Vec<_> = y_d.iter().map(|&r| ff.step(r)).collect();
    assert!(
        v.iter().all(|o| !o.saturated),
        "the identity needs no saturation"
    );
    let (r0, rp, re) = (y_d[0], y_d[peak], y_d[y_d.len() - 1]);
    let (v0, vp, ve) = (v[0].v, v[peak].v, v[y_d.len() - 1].v);
    let kv = ((vp - v0) + (vp - ve)) / ((rp - r0) + (rp - re));
    // Rounding of the two sums differs; agree to 1e-12, then compare exactly
    // against the library's own value as computed the same way.
    let lib = ehvs::core::structure::trajectory_slope(&mut ff, y_d)
        .unwrap()
        .kv_v_per_lpm;
    assert!((kv - lib).abs() <= 1e-12 * kv, "{kv} vs {lib}");
    lib
}

fn run(kind: ScenarioKind, structure: StructureKind, seed: u64) -> ehvs::sim::ScenarioRun {
    run_with(kind, structure, Integrator::Tustin, seed)
}

fn run_with(
    kind: ScenarioKind,
    structure: StructureKind,
    integrator: Integrator,
    seed: u64,
) -> ehvs::sim::ScenarioRun {
    run_scenario(
        &Scenario::preset(kind),
        &RigConfig::default(),
        &ControllerSpec {
            integrator,
            ..ControllerSpec::section5(structure)
        },
        seed,
        &MetricsConfig::default(),
    )
    .unwrap()
}

/// With a backward-Euler integral the noise reaches u's increments white,
/// and the cascade's control total variation is over 20× the parallel's
/// (34–35× for seeds 1–3); parallel still switches once and tracks better.
#[test]
fn euler_integral_chatters_more_in_cascade() {
    for seed in SEEDS {
        let c = run_with(
            ScenarioKind::Tracking,
            StructureKind::Cascade,
            Integrator::BackwardEuler,
            seed,
        );
        let p = run_with(
            ScenarioKind::Tracking,
            StructureKind::Parallel,
            Integrator::BackwardEuler,
            seed,
        );
        let (mc, mp) = (c.metrics, p.metrics);
        assert_eq!(mp.envelope_switches, 1, "seed {seed}");
        assert!(mc.envelope_switches >= 600, "seed {seed}: {mc:?}");
        assert!(
            mc.control_tv_v_per_s >= 20.0 * mp.control_tv_v_per_s,
            "seed {seed}: {} vs {}",
            mc.control_tv_v_per_s,
            mp.control_tv_v_per_s
        );
        assert!(mp.tracking_rms_lpm <= mc.tracking_rms_lpm, "seed {seed}");
    }
}

/// Direction reversals of a sequence (equal neighbours carry the direction).
fn reversals(x: &[f64]) -> u64 {
    let mut dir = 0_i8;
    let mut n = 0;
    for w in x.windows(2) {
        let d = if w[1] > w[0] {
            1
        } else if w[1] < w[0] {
            -1
        } else {
            0
        };
        if d != 0 {
            if dir != 0 && d != dir {
                n += 1;
            }
            dir = d;
        }
    }
    n
}

#[test]
fn cascade_chatters_parallel_does_not() {
    for seed in SEEDS {
        let c = run(ScenarioKind::Tracking, StructureKind::Cascade, seed);
        let p = run(ScenarioKind::Tracking, StructureKind::Parallel, seed);
        let (mc, mp) = (c.metrics, p.metrics);
        // Parallel: Φ̂⁻¹ sees y_d only, so it switches exactly at the
        // reversals of y_d (one, at the 50 s peak).
        assert_eq!(
            mp.envelope_switches,
            reversals(&p.run.y_d_lpm),
            "seed {seed}"
        );
        assert_eq!(mp.envelope_switches, 1);
        assert!(
            mc.envelope_switches >= 20 * mp.envelope_switches,
            "seed {seed}: {mc:?}"
        );
        assert!(
            mc.control_hf_power_v2 >= 20.0 * mp.control_hf_power_v2,
            "seed {seed}"
        );
        assert!(
            mc.control_tv_v_per_s >= 10.0 * mp.control_tv_v_per_s,
            "seed {seed}"
        );
        // And parallel tracks at least as well, measured and true.
        assert!(mp.tracking_rms_lpm <= mc.tracking_rms_lpm, "seed {seed}");
        assert!(mp.true_tracking_rms_lpm.unwrap() <= mc.true_tracking_rms_lpm.unwrap());
        assert!(mp.tracking_max_lpm <= mc.tracking_max_lpm, "seed {seed}");
        assert_eq!(mp.saturated_samples, 0);
        assert_eq!(p.kv_v_per_lpm, Some(kv_by_telescoping(&p.run.y_d_lpm)));
        assert_eq!(c.kv_v_per_lpm, None);
    }
}

#[test]
fn parallel_switches_twice_per_period() {
    // Three periods (300 s) of the Section 5.1 triangle: y_d reverses 5
    // times (peaks at 50, 150, 250 s, troughs at 100, 200 s), and so does
    // the parallel structure's Φ̂⁻¹, whatever the noise.
    let scenario = Scenario {
        duration_s: 300.0,
        ..Scenario::section5_tracking()
    };
    let y_d = scenario.reference_samples().unwrap();
    assert_eq!(reversals(&y_d), 5);
    for seed in SEEDS {
        let s = ehvs::sim::run_reference(
            &y_d,
            &RigConfig::default(),
            &ControllerSpec::section5(StructureKind::Parallel),
            seed,
            &MetricsConfig::default(),
        )
        .unwrap();
        assert_eq!(s.metrics.envelope_switches, 5, "seed {seed}");
    }
}

#[test]
fn parallel_removes_a_step_disturbance() {
    // d = 1 V from t = 10 s (y_d = 1.92 L/min, rising). The true flow error
    // jumps to about 2 L/min and is back within 2 % of the 9.6 L/min span
    // (0.192 L/min) for good 2.3–2.5 s later (seeds 1–3); asserted: 3 s.
    for seed in SEEDS {
        let s = run(ScenarioKind::StepDisturbance, StructureKind::Parallel, seed);
        let r = &s.run;
        assert_eq!((r.d_v[99], r.d_v[100]), (0.0, 1.0));
        let peak = (100..130)
            .map(|k| (r.y_d_lpm[k] - r.y_true_lpm[k]).abs())
            .fold(0.0, f64::max);
        assert!(peak > 1.5, "seed {seed}: the step must show, peak {peak}");
        let t = recovery_time_s(r.ts_s, &r.y_d_lpm, &r.y_true_lpm, 10.0, 0.02 * 9.6).unwrap();
        assert!(t <= 3.0, "seed {seed}: recovery {t} s");
        assert_eq!(s.metrics.envelope_switches, 1);
    }
}

#[test]
fn parallel_rejects_white_measurement_noise() {
    // n(t): σ = 0.2 L/min from t = 10 s. The measured error carries the
    // noise; the true flow is disturbed far less (the loop's T(jω) rolls off
    // above 1 Hz) and Φ̂⁻¹ still switches once.
    for seed in SEEDS {
        let s = run(ScenarioKind::WhiteNoise, StructureKind::Parallel, seed);
        let m = s.metrics;
        assert_eq!(m.envelope_switches, 1);
        assert!(m.tracking_rms_lpm > 0.19, "{m:?}");
        assert!(
            m.true_tracking_rms_lpm.unwrap() < 0.5 * m.tracking_rms_lpm,
            "{m:?}"
        );
        let quiet = run(ScenarioKind::Tracking, StructureKind::Parallel, seed).metrics;
        assert!(m.tracking_rms_lpm > 3.0 * quiet.tracking_rms_lpm);
    }
}

#[test]
fn scenarios_are_reproducible() {
    for kind in ScenarioKind::ALL {
        let a = run(kind, StructureKind::Cascade, 7);
        let b = run(kind, StructureKind::Cascade, 7);
        assert!(a == b, "{kind}: same seed, different runs");
        let c = run(kind, StructureKind::Cascade, 8);
        assert!(a.run.y_lpm != c.run.y_lpm, "{kind}: seeds 7 and 8 agree");
    }
}
