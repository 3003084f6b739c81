//! Section 5: the cascade (Figure 14a) and parallel (Figure 14b)
//! structures with the tuned PID on the Section 5.1 triangle (Figures 15
//! and 16), and the parallel structure's robustness to a 1 V step
//! disturbance and to white measurement noise from t = 10 s (Figure 17).
//!
//! Beyond the paper, the two structures are also run with the rig's
//! built-in inverse model ([`ehvs::rig::default_inverse`], fitted on
//! noise-free data): how hard the cascade chatters depends on how the
//! inverse model splits its loop width between the play operators and the
//! envelopes, and that contrast explains the size of the chatter here.

use ehvs::core::inverse::InversePiParams;
use ehvs::core::pid::{Integrator, PidGains};
use ehvs::core::structure::StructureKind;
use ehvs::lti::Tf;
use rayon::prelude::*;

use super::error::{DemoError, InStage};
use super::paper::TRACKED_MAX_LPM;
use ehvs::rig::{DisturbanceSpec, RigConfig, default_inverse};
use ehvs::sim::metrics::hf_power;
use ehvs::sim::{
    ControllerSpec, MetricsConfig, Scenario, ScenarioKind, ScenarioRun, recovery_time_s,
    run_scenario,
};

/// Start of the injected signals of Section 5.2, s.
pub const INJECTION_START_S: f64 = 10.0;
/// The error band of "disturbance removed": 2 % of the reference span.
pub const RECOVERY_BAND_SHARE: f64 = 0.02;

/// The Section 5 runs and their summary numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Section5 {
    /// The gains used (the tuned PID of Section 4).
    pub gains: PidGains,
    /// The cutoff of the design, Hz (the "high frequency" of the noise test).
    pub cutoff_hz: f64,
    /// Tracking, cascade.
    pub cascade: ScenarioRun,
    /// Tracking, parallel.
    pub parallel: ScenarioRun,
    /// Step disturbance d = 1 V from 10 s, parallel.
    pub step: ScenarioRun,
    /// White measurement noise from 10 s, parallel.
    pub noise: ScenarioRun,
    /// Tracking, cascade, with the rig's built-in inverse model.
    pub builtin_cascade: ScenarioRun,
    /// Tracking, parallel, with the rig's built-in inverse model.
    pub builtin_parallel: ScenarioRun,
    /// Tracking, cascade, with a backward-Euler integral in the PID.
    pub euler_cascade: ScenarioRun,
    /// Tracking, parallel, with a backward-Euler integral in the PID.
    pub euler_parallel: ScenarioRun,
    /// The step's d(t).
    pub step_spec: DisturbanceSpec,
    /// The noise's n(t).
    pub noise_spec: DisturbanceSpec,
    /// Chatter, recovery and noise figures.
    pub summary: Summary,
    /// The linear prediction of `summary.noise_share`: ‖T_d‖₂, the RMS gain
    /// from white measurement noise to the flow of the sampled loop (the
    /// discrete PID on the ZOH of the design plant), `None` if it is not
    /// stable.
    pub predicted_noise_share: Option<f64>,
}

/// Samples of `T_d`'s impulse response summed for ‖T_d‖₂ (the loop's
/// slowest pole, |z| ≈ 0.95 at 0.1 s, has decayed by 1e-40 by then).
pub const NOISE_PREDICTION_SAMPLES: usize = 2000;

/// ‖T_d‖₂ = (Σ h_k²)^½ of the sampled loop of `gains` on `plant` at `ts_s`:
/// white noise of RMS σ at the measurement reaches the flow with RMS
/// ‖T_d‖₂·σ in the linear loop (the design's model of the parallel
/// structure with k_v equal to the inverse model's slope).
///
/// # Errors
/// [`DemoError::Design`].
pub fn noise_gain(plant: &Tf, gains: &PidGains, ts_s: f64) -> Result<Option<f64>, DemoError> {
    use ehvs::design::sampled::{SampledLoop, SampledSpec};
    const STAGE: &str = "section 5 (noise prediction)";
    let lp = SampledLoop::new(plant, SampledSpec::new(ts_s)).in_stage(STAGE)?;
    if !lp.stability(gains).in_stage(STAGE)?.is_stable() {
        return Ok(None);
    }
    let t_d = lp.closed_loop(gains).in_stage(STAGE)?.t_d;
    let (num, den) = (t_d.num().coeffs(), t_d.den().coeffs());
    // y[k] = (Σ b_i u[k−i] − Σ_{i≥1} a_i y[k−i]) / a_0 in powers of z⁻¹.
    let n = den.len() - 1;
    let mut b = vec![0.0; n + 1 - num.len().min(n + 1)];
    b.extend_from_slice(&num[num.len().saturating_sub(n + 1)..]);
    let mut h = vec![0.0_f64; NOISE_PREDICTION_SAMPLES];
    for k in 0..h.len() {
        let mut acc = if k < b.len() { b[k] } else { 0.0 };
        for i in 1..=n.min(k) {
            acc -= den[i] * h[k - i];
        }
        h[k] = acc / den[0];
    }
    let sum: f64 = h.iter().map(|x| x * x).sum();
    Ok(sum.is_finite().then(|| sum.sqrt()))
}

/// Chatter figures of one cascade/parallel pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chatter {
    /// Envelope switches, cascade / parallel (parallel counted as at least 1).
    pub switch_ratio: f64,
    /// Control total variation, cascade / parallel.
    pub tv_ratio: f64,
    /// Command power above 1 Hz, cascade / parallel.
    pub hf_power_ratio: f64,
    /// Mean |v(k) − v(k−1)| over the cascade's samples where the branch
    /// changed, V.
    pub cascade_jump_v: f64,
    /// Mean |v(k) − v(k−1)| over the cascade's other samples, V.
    pub cascade_step_v: f64,
}

impl Chatter {
    fn new(cascade: &ScenarioRun, parallel: &ScenarioRun) -> Self {
        let (c, p) = (&cascade.metrics, &parallel.metrics);
        let (jump, step) = jumps(cascade);
        Self {
            switch_ratio: ratio(
                c.envelope_switches as f64,
                (p.envelope_switches as f64).max(1.0),
            ),
            tv_ratio: ratio(c.control_tv_v_per_s, p.control_tv_v_per_s),
            hf_power_ratio: ratio(c.control_hf_power_v2, p.control_hf_power_v2),
            cascade_jump_v: jump,
            cascade_step_v: step,
        }
    }
}

/// Derived figures of Section 5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// With the identified inverse model.
    pub chatter: Chatter,
    /// With the rig's built-in inverse model.
    pub builtin_chatter: Chatter,
    /// With the identified inverse model and a backward-Euler integral.
    pub euler_chatter: Chatter,
    /// Band of "disturbance removed", L/min (2 % of 9.6 L/min).
    pub recovery_band_lpm: f64,
    /// Time after the step until the step's own effect on the true flow,
    /// |y_true(step run) − y_true(undisturbed run)| (same seed, so the same
    /// sensor noise), stays inside the band, s (`None`: never within the
    /// run). Measured on the difference so that the tracking error of the
    /// undisturbed loop (at the triangle's turn, say) does not count.
    pub step_recovery_s: Option<f64>,
    /// Largest |y_true(step run) − y_true(undisturbed run)|, L/min.
    pub step_peak_err_lpm: f64,
    /// RMS of y_d − y_true over t ≥ 10 s in the noise run, L/min.
    pub noise_true_rms_after_lpm: f64,
    /// The same over t ≥ 10 s of the noise-free parallel tracking run, L/min.
    pub tracking_true_rms_after_lpm: f64,
    /// RMS of the injected n(t) over t ≥ 10 s, L/min.
    pub noise_rms_lpm: f64,
    /// RMS over t ≥ 10 s of the true-flow difference between the noise run
    /// and the noise-free run (same seed, so the same sensor noise): the
    /// part of n(t) that reaches the flow, L/min.
    pub noise_transmitted_rms_lpm: f64,
    /// `noise_transmitted_rms_lpm / noise_rms_lpm`.
    pub noise_share: f64,
    /// The same ratio for the content above the design cutoff only.
    pub noise_share_above_cutoff: f64,
}

/// Runs the Section 5 scenarios (in parallel) on `rig` with seed `seed`
/// (the same sensor noise in every run).
///
/// # Errors
/// [`DemoError::Sim`].
pub fn run(
    rig: &RigConfig,
    inverse: &InversePiParams,
    plant: &Tf,
    gains: &PidGains,
    cutoff_hz: f64,
    seed: u64,
) -> Result<Section5, DemoError> {
    let predicted_noise_share = noise_gain(plant, gains, rig.ts_s)?;
    let builtin = default_inverse();
    let spec = |structure, inverse: &InversePiParams, integrator| ControllerSpec {
        structure,
        inverse: *inverse,
        gains: *gains,
        integrator,
        ..ControllerSpec::section5(structure)
    };
    let (tracking, tustin, euler) = (
        ScenarioKind::Tracking,
        Integrator::Tustin,
        Integrator::BackwardEuler,
    );
    let jobs = [
        (tracking, StructureKind::Cascade, inverse, tustin),
        (tracking, StructureKind::Parallel, inverse, tustin),
        (
            ScenarioKind::StepDisturbance,
            StructureKind::Parallel,
            inverse,
            tustin,
        ),
        (
            ScenarioKind::WhiteNoise,
            StructureKind::Parallel,
            inverse,
            tustin,
        ),
        (tracking, StructureKind::Cascade, &builtin, tustin),
        (tracking, StructureKind::Parallel, &builtin, tustin),
        (tracking, StructureKind::Cascade, inverse, euler),
        (tracking, StructureKind::Parallel, inverse, euler),
    ];
    let runs = jobs
        .par_iter()
        .map(|&(kind, structure, inv, integrator)| {
            run_scenario(
                &Scenario::preset(kind),
                rig,
                &spec(structure, inv, integrator),
                seed,
                &MetricsConfig::default(),
            )
        })
        .collect::<Result<Vec<_>, _>>()
        .in_stage("section 5 (closed loop)")?;
    let Ok(
        [
            cascade,
            parallel,
            step,
            noise,
            builtin_cascade,
            builtin_parallel,
            euler_cascade,
            euler_parallel,
        ],
    ) = <[ScenarioRun; 8]>::try_from(runs)
    else {
        unreachable!("eight jobs give eight runs")
    };
    let step_spec = Scenario::preset(ScenarioKind::StepDisturbance).input_disturbance;
    let noise_spec = Scenario::preset(ScenarioKind::WhiteNoise).output_noise;
    let summary = summarise(&Runs {
        cascade: &cascade,
        parallel: &parallel,
        step: &step,
        noise: &noise,
        builtin_cascade: &builtin_cascade,
        builtin_parallel: &builtin_parallel,
        euler_cascade: &euler_cascade,
        euler_parallel: &euler_parallel,
        cutoff_hz,
    });
    Ok(Section5 {
        gains: *gains,
        cutoff_hz,
        cascade,
        parallel,
        step,
        noise,
        builtin_cascade,
        builtin_parallel,
        euler_cascade,
        euler_parallel,
        step_spec,
        noise_spec,
        summary,
        predicted_noise_share,
    })
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 { a / b } else { f64::INFINITY }
}

/// Mean |Δv| at branch changes and elsewhere.
fn jumps(run: &ScenarioRun) -> (f64, f64) {
    let r = &run.run;
    let (mut sj, mut nj, mut ss, mut ns) = (0.0, 0usize, 0.0, 0usize);
    for k in 1..r.v_v.len() {
        let dv = (r.v_v[k] - r.v_v[k - 1]).abs();
        let switched = matches!((r.branch[k - 1], r.branch[k]), (Some(a), Some(b)) if a != b);
        if switched {
            sj += dv;
            nj += 1;
        } else {
            ss += dv;
            ns += 1;
        }
    }
    let mean = |s: f64, n: usize| if n == 0 { 0.0 } else { s / n as f64 };
    (mean(sj, nj), mean(ss, ns))
}

/// The samples of `x` at or after `start_s`.
fn after<'a>(t: &[f64], x: &'a [f64], start_s: f64) -> &'a [f64] {
    let k0 = t
        .iter()
        .position(|&t| t >= start_s - 1e-9)
        .unwrap_or(t.len());
    &x[k0..]
}

fn rms(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
    }
}

/// RMS of y_d − y over the samples at or after `start_s`.
fn rms_err_after(run: &ScenarioRun, y: &[f64], start_s: f64) -> f64 {
    let r = &run.run;
    let e: Vec<f64> = r.y_d_lpm.iter().zip(y).map(|(a, b)| a - b).collect();
    rms(after(&r.t_s, &e, start_s))
}

/// RMS of the content of `x` at or above `f_hz` (√ of [`hf_power`], which
/// removes the mean).
fn rms_above(x: &[f64], ts_s: f64, f_hz: f64) -> f64 {
    hf_power(x, ts_s, f_hz).sqrt()
}

/// The runs a [`Summary`] is made from.
struct Runs<'a> {
    cascade: &'a ScenarioRun,
    parallel: &'a ScenarioRun,
    step: &'a ScenarioRun,
    noise: &'a ScenarioRun,
    builtin_cascade: &'a ScenarioRun,
    builtin_parallel: &'a ScenarioRun,
    euler_cascade: &'a ScenarioRun,
    euler_parallel: &'a ScenarioRun,
    cutoff_hz: f64,
}

fn summarise(s5: &Runs<'_>) -> Summary {
    let band = RECOVERY_BAND_SHARE * TRACKED_MAX_LPM;
    let (s, p) = (&s5.step.run, &s5.parallel.run);
    let step_recovery_s = recovery_time_s(
        s.ts_s,
        &p.y_true_lpm,
        &s.y_true_lpm,
        INJECTION_START_S,
        band,
    );
    let step_peak_err_lpm = after(&s.t_s, &p.y_true_lpm, INJECTION_START_S)
        .iter()
        .zip(after(&s.t_s, &s.y_true_lpm, INJECTION_START_S))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let n = &s5.noise.run;
    let noise = after(&n.t_s, &n.n_lpm, INJECTION_START_S);
    let dy: Vec<f64> = n
        .y_true_lpm
        .iter()
        .zip(&p.y_true_lpm)
        .map(|(a, b)| a - b)
        .collect();
    let dy = after(&n.t_s, &dy, INJECTION_START_S);
    let noise_rms_lpm = rms(noise);
    let noise_transmitted_rms_lpm = rms(dy);
    let hi_n = rms_above(noise, n.ts_s, s5.cutoff_hz);
    let hi_dy = rms_above(dy, n.ts_s, s5.cutoff_hz);
    Summary {
        chatter: Chatter::new(s5.cascade, s5.parallel),
        builtin_chatter: Chatter::new(s5.builtin_cascade, s5.builtin_parallel),
        euler_chatter: Chatter::new(s5.euler_cascade, s5.euler_parallel),
        recovery_band_lpm: band,
        step_recovery_s,
        step_peak_err_lpm,
        noise_true_rms_after_lpm: rms_err_after(s5.noise, &n.y_true_lpm, INJECTION_START_S),
        tracking_true_rms_after_lpm: rms_err_after(s5.parallel, &p.y_true_lpm, INJECTION_START_S),
        noise_rms_lpm,
        noise_transmitted_rms_lpm,
        noise_share: ratio(noise_transmitted_rms_lpm, noise_rms_lpm),
        noise_share_above_cutoff: ratio(hi_dy, hi_n),
    }
}
