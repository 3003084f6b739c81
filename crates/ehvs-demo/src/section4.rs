//! Section 4: the compensation-error spectrum of a sine experiment and the
//! cutoff it gives (Figure 12), the weights (19)–(22), the PID tuning
//! (23)–(25) on the identified nominal model and its loop shapes
//! (Figure 13), and the paper case: the paper's printed gains checked, and
//! the same tuning on the paper's own P_n (13).

use ehvs::core::inverse::InversePiParams;
use ehvs::core::pid::PidGains;
use ehvs::lti::{Tf, log_grid};

use super::StageSeeds;
use super::error::{DemoError, InStage};
use super::section2::feedforward_run;
use ehvs::design::DesignError;
use ehvs::design::check::{DEFAULT_MARGIN, DesignCheck, check_design};
use ehvs::design::closed_loop::{complementary_sensitivity, sensitivity};
use ehvs::design::cutoff::{CutoffChoice, CutoffRule, select_cutoff, simplest_in};
use ehvs::design::sampled::{SampledCheck, SampledSpec, sampled_check};
use ehvs::design::spectrum::{AmplitudeSpectrum, amplitude_spectrum};
use ehvs::design::tuning::{TuningOptions, TuningResult, tune_pid};
use ehvs::design::weights::{WeightBounds, Weights};
use ehvs::rig::RigConfig;
use ehvs::signal::{Signal, Sine};

/// Frequencies of the loop-shape data (Figure 13), rad/s.
pub const LOOP_SHAPE_BAND_RAD_S: (f64, f64) = (1e-3, 1e5);
/// Points of the loop-shape data.
pub const LOOP_SHAPE_POINTS: usize = 400;

/// The sine experiment and the cutoff.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrum {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// r(k) = 4.8 + 4.8 sin(0.8πk·T − π/2), L/min.
    pub r_lpm: Vec<f64>,
    /// Measured y(k), L/min.
    pub y_lpm: Vec<f64>,
    /// The compensation error r − y, L/min.
    pub e_lpm: Vec<f64>,
    /// Its amplitude spectrum.
    pub spectrum: AmplitudeSpectrum,
    /// The cutoff rule's result (fundamental given: the sine's 0.4 Hz).
    pub cutoff: CutoffChoice,
    /// The error amplitude at the fundamental that the rig's linear part
    /// alone explains, L/min: A·|1 − e^{−jωT/2}·G(jω)| with A the sine's
    /// amplitude, G the rig's flow dynamics and e^{−jωT/2} the delay of
    /// the sample-and-hold (an exactly compensated valve would leave this).
    pub linear_fundamental_lpm: f64,
    /// The rig's seed.
    pub rig_seed: u64,
}

/// Runs the sine experiment through Φ̂⁻¹ on the rig and picks the cutoff.
///
/// # Errors
/// [`DemoError`] from the rig run, the spectrum or the rule.
pub fn run_spectrum(
    rig: &RigConfig,
    inverse: &InversePiParams,
    seed: u64,
) -> Result<Spectrum, DemoError> {
    const STAGE: &str = "section 4 (cutoff)";
    let sine = Sine::section4_cutoff();
    let r = sine.samples();
    let run = feedforward_run(&r, rig, inverse, seed).in_stage(STAGE)?;
    let y = run.run.y_lpm;
    let e: Vec<f64> = r.iter().zip(&y).map(|(r, y)| r - y).collect();
    let ts_s = sine.sampling().ts_s();
    let spectrum = amplitude_spectrum(&e, ts_s).in_stage(STAGE)?;
    let rule = CutoffRule {
        fundamental_hz: Some(sine.freq_hz()),
        ..CutoffRule::default()
    };
    let cutoff = select_cutoff(&spectrum, &rule).in_stage(STAGE)?;
    let g = Tf::new(rig.dynamics.num.clone(), rig.dynamics.den.clone())
        .map_err(DesignError::from)
        .in_stage(STAGE)?;
    let w = 2.0 * std::f64::consts::PI * sine.freq_hz();
    let hold = ehvs::lti::Complex64::from_polar(1.0, -w * ts_s / 2.0);
    let linear_fundamental_lpm =
        sine.amplitude() * (ehvs::lti::Complex64::new(1.0, 0.0) - hold * g.freq_response(w)).norm();
    Ok(Spectrum {
        linear_fundamental_lpm,
        t_s: sine.times_s(),
        r_lpm: r,
        y_lpm: y,
        e_lpm: e,
        spectrum,
        cutoff,
        rig_seed: seed,
    })
}

/// |S|, |T| of a design and the bounds 1/|W_S|, 1/|W_T| (Figure 13).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopShapes {
    /// Frequencies, rad/s.
    pub w_rad_s: Vec<f64>,
    /// |S(jω)|.
    pub s_abs: Vec<f64>,
    /// |T(jω)|.
    pub t_abs: Vec<f64>,
    /// 1/|W_S(jω)|.
    pub inv_ws_abs: Vec<f64>,
    /// 1/|W_T(jω)|.
    pub inv_wt_abs: Vec<f64>,
}

impl LoopShapes {
    /// The loop shapes of `plant` with `gains` under `weights`.
    ///
    /// # Errors
    /// [`DesignError`] for an ill-posed loop.
    pub fn new(plant: &Tf, gains: &PidGains, weights: &Weights) -> Result<Self, DesignError> {
        let s = sensitivity(plant, gains)?;
        let t = complementary_sensitivity(plant, gains)?;
        let w = log_grid(
            LOOP_SHAPE_BAND_RAD_S.0,
            LOOP_SHAPE_BAND_RAD_S.1,
            LOOP_SHAPE_POINTS,
        );
        let abs = |f: &Tf| -> Vec<f64> { w.iter().map(|&w| f.freq_response(w).norm()).collect() };
        let inv =
            |f: &Tf| -> Vec<f64> { w.iter().map(|&w| 1.0 / f.freq_response(w).norm()).collect() };
        Ok(Self {
            s_abs: abs(&s),
            t_abs: abs(&t),
            inv_ws_abs: inv(weights.ws()),
            inv_wt_abs: inv(weights.wt()),
            w_rad_s: w,
        })
    }
}

/// One cutoff tried for the design.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutoffAttempt {
    /// The cutoff, Hz.
    pub cutoff_hz: f64,
    /// Whether (24)–(25) were met (certified).
    pub feasible: bool,
    /// Total violation of the best gains found (0 when feasible).
    pub violation: f64,
    /// Their max Re λ, rad/s.
    pub max_pole_re: f64,
    /// Their certified ‖W_S S‖∞ upper bound (∞ if unstable).
    pub ws_s_upper: f64,
    /// Their certified ‖W_T T‖∞ upper bound (∞ if unstable).
    pub wt_t_upper: f64,
}

/// The feedback design on the identified nominal model.
///
/// # The cutoff used
/// The cutoff rule's f_c ([`Spectrum::cutoff`]) is tried first. If no PID
/// meets (24)–(25) there, the next candidates of the same rule are tried in
/// turn: the simplest number between harmonics h and h + 1 for h = h* + 1,
/// h* + 2, … (up to [`MAX_CUTOFF_ATTEMPTS`] in all). Each still has every
/// dominant harmonic below it, which is what the paper asks of the cutoff
/// ("low-frequency disturbances under 1 Hz ... can be rejected"); the
/// first feasible one is used. If none is, the rule's own f_c is kept with
/// the least-violating gains, and the design is reported infeasible.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// The plant designed on (the nominal model of Section 3).
    pub plant: Tf,
    /// The cutoff the rule picked, Hz.
    pub rule_cutoff_hz: f64,
    /// Every cutoff tried, in order (the last feasible one is used).
    pub attempts: Vec<CutoffAttempt>,
    /// W_S, W_T of the cutoff used and the paper's bounds.
    pub weights: Weights,
    /// The tuning (gains, certificate, history).
    pub tuning: TuningResult,
    /// Figure 13's data.
    pub shapes: LoopShapes,
}

impl Design {
    /// The cutoff used, Hz.
    #[must_use]
    pub fn cutoff_hz(&self) -> f64 {
        self.weights.cutoff_hz()
    }
}

/// Most cutoffs [`design`] tries.
pub const MAX_CUTOFF_ATTEMPTS: usize = 4;

/// The tuning options: the library defaults with the stage's seed.
fn options(seed: u64) -> TuningOptions {
    TuningOptions {
        seed,
        ..TuningOptions::default()
    }
}

/// Tunes the PID for `plant` under the weights of the cutoff `cutoff`
/// picked (see [`Design`] for the cutoff used).
///
/// # Errors
/// [`DemoError::Design`].
pub fn design(plant: &Tf, cutoff: &CutoffChoice, seeds: &StageSeeds) -> Result<Design, DemoError> {
    const STAGE: &str = "section 4 (PID tuning)";
    let f0 = cutoff.fundamental_hz;
    let candidates = std::iter::once(cutoff.cutoff_hz).chain(
        (cutoff.dominant + 1..cutoff.harmonics.len())
            .map(|h| simplest_in(h as f64 * f0, (h + 1) as f64 * f0)),
    );
    let mut attempts = Vec::new();
    let mut first: Option<(Weights, TuningResult)> = None;
    let mut chosen: Option<(Weights, TuningResult)> = None;
    for fc in candidates.take(MAX_CUTOFF_ATTEMPTS) {
        let weights = Weights::from_hz(fc, WeightBounds::PAPER).in_stage(STAGE)?;
        let tuning = tune_pid(plant, &weights, &options(seeds.pid_tuning)).in_stage(STAGE)?;
        attempts.push(CutoffAttempt {
            cutoff_hz: fc,
            feasible: tuning.feasible,
            violation: tuning.check.violation(),
            max_pole_re: tuning.check.max_pole_re,
            ws_s_upper: tuning.check.ws_s.map_or(f64::INFINITY, |n| n.upper_bound),
            wt_t_upper: tuning.check.wt_t.map_or(f64::INFINITY, |n| n.upper_bound),
        });
        if tuning.feasible {
            chosen = Some((weights, tuning));
            break;
        }
        if first.is_none() {
            first = Some((weights, tuning));
        }
    }
    let Some((weights, tuning)) = chosen.or(first) else {
        unreachable!("at least the rule's cutoff is tried")
    };
    let shapes = LoopShapes::new(plant, &tuning.gains, &weights).in_stage(STAGE)?;
    Ok(Design {
        plant: plant.clone(),
        rule_cutoff_hz: cutoff.cutoff_hz,
        attempts,
        weights,
        tuning,
        shapes,
    })
}

/// The paper's own case: P_n (13), weights (21)–(22) from eqs. (19)–(20)
/// at 1 Hz.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperCase {
    /// P_n(s) of eq. (13).
    pub plant: Tf,
    /// The weights at ωc = 2π rad/s and the paper's bounds.
    pub weights: Weights,
    /// The paper's printed gains X_PID, checked.
    pub paper_gains: DesignCheck,
    /// (23)–(25) solved on P_n.
    pub tuning: TuningResult,
    /// The paper's gains on the sampled loop that runs at
    /// [`SAMPLED_TS_S`] (issue 14: (24) is violated, ‖W_S S_d‖ ≈ 1.105).
    pub paper_gains_sampled: SampledCheck,
    /// The tuned gains on the sampled loop at [`SAMPLED_TS_S`].
    pub tuning_sampled: SampledCheck,
}

/// The sample time the paper's rig and the demo's runs use, s: the loop
/// (24)–(25) are checked on ([`ehvs::design::sampled`]).
pub const SAMPLED_TS_S: f64 = 0.1;

/// P_n(s) of eq. (13).
#[must_use]
pub fn paper_plant() -> Tf {
    let Ok(p) = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445]) else {
        unreachable!("valid constants")
    };
    p
}

/// Checks the paper's gains on P_n and tunes the PID on P_n.
///
/// # Errors
/// [`DemoError::Design`].
pub fn paper_case(seeds: &StageSeeds) -> Result<PaperCase, DemoError> {
    const STAGE: &str = "section 4 (paper case)";
    let plant = paper_plant();
    let weights = Weights::paper();
    let paper_gains =
        check_design(&plant, &PidGains::PAPER, &weights, DEFAULT_MARGIN).in_stage(STAGE)?;
    let tuning = tune_pid(&plant, &weights, &options(seeds.pid_tuning_paper)).in_stage(STAGE)?;
    let spec = SampledSpec::new(SAMPLED_TS_S);
    let paper_gains_sampled =
        sampled_check(&plant, &PidGains::PAPER, &weights, spec, DEFAULT_MARGIN).in_stage(STAGE)?;
    let tuning_sampled =
        sampled_check(&plant, &tuning.gains, &weights, spec, DEFAULT_MARGIN).in_stage(STAGE)?;
    Ok(PaperCase {
        plant,
        weights,
        paper_gains,
        tuning,
        paper_gains_sampled,
        tuning_sampled,
    })
}

/// The §5 controller (the gains tuned on the nominal model) checked on the
/// loop that runs: every identified model, continuous and sampled at
/// [`SAMPLED_TS_S`], certified; if that fails, what would make the spec
/// feasible ([`ehvs::design::infeasible::diagnose`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSetCheck {
    /// The sample time, s.
    pub ts_s: f64,
    /// The certificate of the tuned gains on every model (label 0: the
    /// nominal; i + 1: repetition i's model, duplicates of the nominal
    /// dropped).
    pub certificate: ehvs::design::robust::RobustCertificate,
    /// The diagnosis of the spec on the whole set, when the tuned gains do
    /// not certify (`None`: they do).
    pub diagnosis: Option<ehvs::design::infeasible::Infeasibility>,
}

/// Certifies `design`'s gains on the nominal and the `candidates` models,
/// continuous and sampled at [`SAMPLED_TS_S`], and diagnoses the spec if
/// they do not certify (seeded by `seed`).
///
/// # Errors
/// [`DemoError::Design`].
pub fn model_set_check(
    design: &Design,
    candidates: &[Tf],
    seed: u64,
) -> Result<ModelSetCheck, DemoError> {
    use ehvs::design::infeasible::diagnose;
    use ehvs::design::robust::{ModelSet, RobustOptions, certify};
    const STAGE: &str = "section 4 (model set)";
    let set = ModelSet::with_candidates(design.plant.clone(), candidates)
        .with_sampled(Some(SampledSpec::new(SAMPLED_TS_S)));
    let certificate =
        certify(&set, &design.tuning.gains, &design.weights, DEFAULT_MARGIN).in_stage(STAGE)?;
    let diagnosis = if certificate.feasible {
        None
    } else {
        let opts = RobustOptions {
            seed,
            margin: DEFAULT_MARGIN,
            ..RobustOptions::default()
        };
        Some(diagnose(&set, &design.weights, &opts).in_stage(STAGE)?)
    };
    Ok(ModelSetCheck {
        ts_s: SAMPLED_TS_S,
        certificate,
        diagnosis,
    })
}
