//! `results.json`: every number of the report, machine-readable, with the
//! master seed and every stage seed.
//!
//! Everything is a pure function of the master seed and `--quick`, except
//! the one field `nonreproducible_wall_clock_s` (stage wall-clock times),
//! which a reproducibility check must drop. Non-finite numbers (an
//! infinite H∞ norm, a peak at ω → ∞) are written as `null`.

use std::collections::BTreeMap;

use ehvs::core::inverse::{InversePiParams, SeriesStats};
use ehvs::core::pid::PidGains;
use serde::Serialize;

use super::comparison::Row;
use super::section2::PaperPresetCheck;
use super::{Budget, DemoRun, StageSeeds};
use ehvs::design::check::{DesignCheck, NormAt};
use ehvs::design::cutoff::Harmonic;
use ehvs::design::sampled::SampledCheck;
use ehvs::design::tuning::TuningResult;
use ehvs::design::weights::Weights;
use ehvs::optim::StopReason;
use ehvs::rig::{DisturbanceSpec, RigConfig};
use ehvs::sim::Metrics;

/// A finite number, or `None` (JSON `null`).
fn fin(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The document written as `results.json`: every number of the run, and
/// the paper-vs-run table.
#[derive(Debug, Clone, Serialize)]
pub struct Results<'a> {
    /// `"ehvs demo"`.
    pub tool: &'static str,
    /// Crate version.
    pub version: &'static str,
    /// The master seed.
    pub seed: u64,
    /// Whether the smaller `--quick` budgets were used.
    pub quick: bool,
    /// Experiment and optimiser sizes.
    pub budget: Budget,
    /// Every stage's seed (see `crate::seeds`).
    pub stage_seeds: &'a StageSeeds,
    /// The virtual rig (as in rig.toml).
    pub rig: &'a RigConfig,
    /// Section 2: the triangle experiment and the inverse-model fit (6).
    pub section2: Section2Out,
    /// Section 3: the PRBS fits (12), the nominal model and its validation.
    pub section3: Section3Out,
    /// Section 4: the cutoff, the weights and the PID tuning (23)–(25).
    pub section4: Section4Out,
    /// Section 5: cascade vs parallel, disturbance and noise runs.
    pub section5: Section5Out,
    /// The identification chain on the realistic rig.
    pub model_mismatch: super::mismatch::MismatchOut,
    /// The paper-vs-run table.
    pub paper_vs_run: &'a [Row],
    /// Wall-clock seconds per stage and in total: machine-dependent, the
    /// only non-reproducible field.
    pub nonreproducible_wall_clock_s: BTreeMap<&'static str, f64>,
}

/// Section 2 numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Section2Out {
    /// Samples of the triangle record the fit ran on.
    pub triangle_samples: usize,
    /// Seed of the rig's noise in the triangle experiment.
    pub triangle_rig_seed: u64,
    /// The identified inverse model (inverse.toml).
    pub inverse: InversePiParams,
    /// Eq. (6) at the result.
    pub objective: f64,
    /// Mean |v − Φ̂⁻¹\[y\]|, V.
    pub mean_abs_err_v: f64,
    /// Bound on |a₂z − a₃| over the data.
    pub max_abs_arg: f64,
    /// Clamp counts of the fitted model on the data.
    pub stats: SeriesStats,
    /// Master seed of the fit's swarm runs.
    pub fit_seed: u64,
    /// Evaluations of eq. (6), all runs and the polish together.
    pub evaluations: u64,
    /// Swarm runs: (seed, swarm objective, polished objective, iterations, stop).
    pub swarm_runs: Vec<SwarmRunOut>,
    /// The paper's printed inverse (7)–(10).
    pub paper_preset: PaperPresetOut,
    /// Eq. (6) on this record of the rig's built-in inverse model.
    pub builtin_objective: f64,
    /// Tracking metrics of the feedforward-only run of Figure 6.
    pub compensation: Metrics,
    /// Seed of the rig's noise in the Figure 6 run.
    pub compensation_rig_seed: u64,
}

/// One swarm run of the eq. (6) fit.
#[derive(Debug, Clone, Serialize)]
pub struct SwarmRunOut {
    /// Seed of this run's swarm.
    pub seed: u64,
    /// Objective after the swarm.
    pub swarm_objective: f64,
    /// Objective after the polish.
    pub objective: f64,
    /// Swarm iterations of this run.
    pub iterations: u64,
    /// Why the swarm stopped.
    pub stop_reason: StopReason,
}

/// The paper's preset check.
#[derive(Debug, Clone, Serialize)]
pub struct PaperPresetOut {
    /// Rising: atanh domain left at, L/min.
    pub domain_exit_rising_lpm: Option<f64>,
    /// Rising: +10 V reached at, L/min.
    pub range_exit_rising_lpm: Option<f64>,
    /// Falling: back in the domain below, L/min.
    pub domain_reentry_falling_lpm: Option<f64>,
    /// Clamped samples of the 0–9.6 L/min triangle.
    pub triangle_saturated_samples: u64,
    /// Samples of that triangle.
    pub triangle_samples: u64,
    /// Clamp counts on the Section 2.2 record.
    pub on_triangle_record: SeriesStats,
}

impl PaperPresetOut {
    fn new(c: &PaperPresetCheck, on_record: SeriesStats) -> Self {
        Self {
            domain_exit_rising_lpm: c.domain_exit_rising_lpm,
            range_exit_rising_lpm: c.range_exit_rising_lpm,
            domain_reentry_falling_lpm: c.domain_reentry_falling_lpm,
            triangle_saturated_samples: c.triangle_saturated_samples,
            triangle_samples: c.triangle_samples,
            on_triangle_record: on_record,
        }
    }
}

/// Section 3 numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Section3Out {
    /// PRBS offset, L/min.
    pub prbs_offset_lpm: f64,
    /// PRBS amplitude, L/min.
    pub prbs_amplitude_lpm: f64,
    /// PRBS register length, bits.
    pub prbs_register_bits: u32,
    /// Samples per record.
    pub samples: usize,
    /// Rig seed per repetition.
    pub rig_seeds: Vec<u64>,
    /// One fit per repetition.
    pub candidates: Vec<CandidateOut>,
    /// Index of the nominal model.
    pub nominal_index: usize,
    /// Frequency band over which the nominal model is selected, rad/s.
    pub selection_band_rad_s: (f64, f64),
    /// Worst relative distance with each candidate as nominal.
    pub worst_distance: Vec<Option<f64>>,
    /// The nominal model against a fresh PRBS record (Figure 10).
    pub validation: ValidationOut,
}

/// One identified model.
#[derive(Debug, Clone, Serialize)]
pub struct CandidateOut {
    /// (α₁, α₂, β₁, β₂).
    pub x_model: [f64; 4],
    /// Eq. (12) objective.
    pub objective: f64,
    /// Mean |y − y_model|, L/min.
    pub mean_abs_err_lpm: f64,
    /// Poles (re, im), rad/s.
    pub poles: Vec<[f64; 2]>,
    /// Static gain β₂/α₂.
    pub dc_gain: f64,
    /// Seed of this repetition's fit.
    pub seed: u64,
    /// Initial state of the model simulation (`zero` or `steady`).
    pub initial_state: &'static str,
    /// Swarm iterations of the fit.
    pub iterations: u64,
    /// Evaluations of eq. (12) in the fit.
    pub evaluations: u64,
}

/// Figure 10 numbers.
#[derive(Debug, Clone, Serialize)]
pub struct ValidationOut {
    /// Mean |y − y_nomi|, L/min.
    pub mean_abs_err_lpm: f64,
    /// RMS of y − y_nomi, L/min.
    pub rms_err_lpm: f64,
    /// Largest |y − y_nomi|, L/min.
    pub max_abs_err_lpm: f64,
    /// Normalised fit 100·(1 − ‖y − y_nomi‖/‖y − mean y‖), %.
    pub fit_percent: f64,
    /// Initial state of the nominal model's simulation (`zero` or `steady`).
    pub initial_state: &'static str,
    /// Seed of the rig's noise in the validation record.
    pub rig_seed: u64,
}

/// Section 4 numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Section4Out {
    /// Sine experiment rig seed.
    pub sine_rig_seed: u64,
    /// The cutoff rule's result.
    pub cutoff: CutoffOut,
    /// The error amplitude at the fundamental that the rig's linear part
    /// alone leaves, L/min.
    pub linear_fundamental_lpm: f64,
    /// Every cutoff tried for the design, in order.
    pub cutoff_attempts: Vec<AttemptOut>,
    /// The cutoff used for the weights and the PID, Hz.
    pub cutoff_used_hz: f64,
    /// W_S and W_T of the cutoff used.
    pub weights: WeightsOut,
    /// The tuned PID on the identified nominal (pid.toml, used in §5).
    pub pid: TuningOut,
    /// The paper's case on P_n (13).
    pub paper_case: PaperCaseOut,
    /// The §5 PID on every identified model, continuous and sampled.
    pub model_set: ModelSetOut,
}

/// The §5 PID on every identified model.
#[derive(Debug, Clone, Serialize)]
pub struct ModelSetOut {
    /// Sample time of the sampled checks, s.
    pub ts_s: f64,
    /// Every model certified, continuous and sampled.
    pub feasible: bool,
    /// Worst certified W_S upper bound (`None`: a loop is unstable).
    pub worst_ws_upper_bound: Option<f64>,
    /// Worst certified W_T upper bound.
    pub worst_wt_upper_bound: Option<f64>,
    /// Per model: label (0 nominal, i + 1 repetition i), worst W_S and W_T
    /// upper bounds over the continuous and the sampled loop.
    pub models: Vec<(usize, Option<f64>, Option<f64>)>,
    /// If not feasible: the min-max γ* upper bound on the set.
    pub min_max_gamma_upper_bound: Option<f64>,
    /// If not feasible: the largest sample time tried that is feasible, s.
    pub feasible_ts_s: Option<f64>,
    /// If not feasible: the W_S (M1) factor that makes the spec feasible.
    pub ws_scale_factor: Option<f64>,
}

/// The cutoff rule's result.
#[derive(Debug, Clone, Serialize)]
pub struct CutoffOut {
    /// f_c, Hz.
    pub cutoff_hz: f64,
    /// ωc, rad/s.
    pub cutoff_rad_s: f64,
    /// Fundamental of the error spectrum (the sine's frequency), Hz.
    pub fundamental_hz: f64,
    /// Number of dominant harmonics (those holding the rule's power share).
    pub dominant: usize,
    /// Their share of the harmonic power.
    pub dominant_share: f64,
    /// The interval f_c was picked from, Hz.
    pub interval_hz: (f64, f64),
    /// The share of the harmonic power the rule asks the dominant
    /// harmonics to hold.
    pub power_share: f64,
    /// Half-width of the window around each harmonic's bin, bins.
    pub window_bins: usize,
    /// Every harmonic below the Nyquist frequency, in order.
    pub harmonics: Vec<HarmonicOut>,
}

/// One cutoff tried for the design.
#[derive(Debug, Clone, Serialize)]
pub struct AttemptOut {
    /// The cutoff tried, Hz.
    pub cutoff_hz: f64,
    /// Whether the best gains meet both constraints (24)–(25).
    pub feasible: bool,
    /// Violation of the best gains (0 if feasible).
    pub violation: Option<f64>,
    /// Their max Re λ, rad/s.
    pub max_pole_re: f64,
    /// Their certified ‖W_S S‖∞ upper bound.
    pub ws_s_upper: Option<f64>,
    /// Their certified ‖W_T T‖∞ upper bound.
    pub wt_t_upper: Option<f64>,
}

/// One harmonic.
#[derive(Debug, Clone, Serialize)]
pub struct HarmonicOut {
    /// Harmonic number k (1: the fundamental).
    pub order: usize,
    /// Frequency, Hz.
    pub freq_hz: f64,
    /// Amplitude, L/min.
    pub amplitude: f64,
    /// Power, (L/min)².
    pub power: f64,
    /// Share of the harmonic power held by this and the stronger
    /// harmonics.
    pub cumulative_share: f64,
}

impl From<&Harmonic> for HarmonicOut {
    fn from(h: &Harmonic) -> Self {
        Self {
            order: h.order,
            freq_hz: h.freq_hz,
            amplitude: h.amplitude,
            power: h.power,
            cumulative_share: h.cumulative_share,
        }
    }
}

/// Weighting functions, coefficients highest power first.
#[derive(Debug, Clone, Serialize)]
pub struct WeightsOut {
    /// The cutoff the weights are built on, Hz.
    pub cutoff_hz: f64,
    /// W_S numerator.
    pub ws_num: Vec<f64>,
    /// W_S denominator.
    pub ws_den: Vec<f64>,
    /// W_T numerator.
    pub wt_num: Vec<f64>,
    /// W_T denominator.
    pub wt_den: Vec<f64>,
}

impl From<&Weights> for WeightsOut {
    fn from(w: &Weights) -> Self {
        Self {
            cutoff_hz: w.cutoff_hz(),
            ws_num: w.ws().num().coeffs().to_vec(),
            ws_den: w.ws().den().coeffs().to_vec(),
            wt_num: w.wt().num().coeffs().to_vec(),
            wt_den: w.wt().den().coeffs().to_vec(),
        }
    }
}

/// A norm and its peak.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct NormOut {
    /// The norm: the certified lower bound (`null` if infinite).
    pub value: Option<f64>,
    /// Certified upper bound.
    pub upper_bound: Option<f64>,
    /// Peak frequency, rad/s (`null`: ω → ∞).
    pub peak_rad_s: Option<f64>,
}

impl From<NormAt> for NormOut {
    fn from(n: NormAt) -> Self {
        Self {
            value: fin(n.value),
            upper_bound: fin(n.upper_bound),
            peak_rad_s: fin(n.peak_rad_s),
        }
    }
}

/// One design's figures of merit.
#[derive(Debug, Clone, Serialize)]
pub struct CheckOut {
    /// The PID gains checked.
    pub gains: PidGains,
    /// max Re λ, rad/s.
    pub max_pole_re: f64,
    /// Closed-loop poles (re, im), rad/s.
    pub poles: Vec<[f64; 2]>,
    /// Whether every closed-loop pole has Re λ < 0.
    pub stable: bool,
    /// ‖W_S S‖∞ (`null` if unstable).
    pub ws_s: Option<NormOut>,
    /// ‖W_T T‖∞ (`null` if unstable).
    pub wt_t: Option<NormOut>,
    /// The level both must not exceed.
    pub limit: f64,
    /// Whether the loop is stable and both norms are at most `limit`.
    pub feasible: bool,
}

impl From<&DesignCheck> for CheckOut {
    fn from(c: &DesignCheck) -> Self {
        Self {
            gains: c.gains,
            max_pole_re: c.max_pole_re,
            poles: c.poles.iter().map(|p| [p.re, p.im]).collect(),
            stable: c.stable,
            ws_s: c.ws_s.map(NormOut::from),
            wt_t: c.wt_t.map(NormOut::from),
            limit: c.limit,
            feasible: c.feasible,
        }
    }
}

/// A tuning.
#[derive(Debug, Clone, Serialize)]
pub struct TuningOut {
    /// Seed of the tuning's swarm.
    pub seed: u64,
    /// The certificate of the result.
    pub check: CheckOut,
    /// Evaluations of the design problem, in total.
    pub evaluations: u64,
    /// Iterations of the swarm.
    pub swarm_iterations: u64,
    /// Why the swarm stopped.
    pub swarm_stop_reason: StopReason,
    /// max Re λ after the swarm, before the refinement.
    pub swarm_best_max_pole_re: f64,
}

impl From<&TuningResult> for TuningOut {
    fn from(t: &TuningResult) -> Self {
        Self {
            seed: t.seed,
            check: CheckOut::from(&t.check),
            evaluations: t.evaluations,
            swarm_iterations: t.swarm.iterations,
            swarm_stop_reason: t.swarm.stop_reason,
            swarm_best_max_pole_re: t.swarm.best_max_pole_re,
        }
    }
}

/// The paper's case.
#[derive(Debug, Clone, Serialize)]
pub struct PaperCaseOut {
    /// W_S, W_T at 1 Hz.
    pub weights: WeightsOut,
    /// The printed X_PID, checked.
    pub paper_gains: CheckOut,
    /// (23)–(25) on P_n.
    pub tuned: TuningOut,
    /// The printed X_PID on the sampled loop at 0.1 s (issue 14).
    pub paper_gains_sampled: SampledOut,
    /// The tuned gains on the sampled loop at 0.1 s.
    pub tuned_sampled: SampledOut,
}

/// Constraints (24)–(25) certified on the sampled loop.
#[derive(Debug, Clone, Serialize)]
pub struct SampledOut {
    /// Sample time, s.
    pub ts_s: f64,
    /// ‖W_S S_d‖ (certified lower bound; `None`: not stable).
    pub ws_s_hinf: Option<f64>,
    /// Its certified upper bound.
    pub ws_s_upper_bound: Option<f64>,
    /// Its peak, rad/s.
    pub ws_s_peak_rad_s: Option<f64>,
    /// ‖W_T T_d‖.
    pub wt_t_hinf: Option<f64>,
    /// Its certified upper bound.
    pub wt_t_upper_bound: Option<f64>,
    /// `|z|max`.
    pub max_pole_abs: f64,
    /// `ln|z|max / T`, 1/s.
    pub max_pole_ln_over_ts: f64,
    /// Certified stable, both upper bounds `<= 1 − margin`.
    pub feasible: bool,
}

impl From<&SampledCheck> for SampledOut {
    fn from(c: &SampledCheck) -> Self {
        Self {
            ts_s: c.spec.ts_s,
            ws_s_hinf: c.ws_s.map(|n| n.value),
            ws_s_upper_bound: c.ws_s.map(|n| n.upper_bound),
            ws_s_peak_rad_s: c.ws_s_peak_rad_s(),
            wt_t_hinf: c.wt_t.map(|n| n.value),
            wt_t_upper_bound: c.wt_t.map(|n| n.upper_bound),
            max_pole_abs: c.stability.max_pole_abs,
            max_pole_ln_over_ts: c.stability.max_pole_ln_over_ts,
            feasible: c.feasible,
        }
    }
}

/// Section 5 numbers.
#[derive(Debug, Clone, Serialize)]
pub struct Section5Out {
    /// Rig seed of all four runs.
    pub rig_seed: u64,
    /// The PID gains.
    pub gains: PidGains,
    /// k_v of the parallel structure, V per L/min.
    pub kv_v_per_lpm: Option<f64>,
    /// Tracking, cascade.
    pub cascade: Metrics,
    /// Tracking, parallel.
    pub parallel: Metrics,
    /// Step disturbance, parallel.
    pub step_disturbance: Metrics,
    /// White noise, parallel.
    pub white_noise: Metrics,
    /// d(t) of the step run.
    pub step_spec: DisturbanceSpec,
    /// n(t) of the noise run.
    pub noise_spec: DisturbanceSpec,
    /// Chatter ratios with the identified inverse.
    pub chatter: ChatterOut,
    /// Tracking, cascade, with the rig's built-in inverse.
    pub builtin_cascade: Metrics,
    /// Tracking, parallel, with the rig's built-in inverse.
    pub builtin_parallel: Metrics,
    /// Chatter ratios with the rig's built-in inverse.
    pub builtin_chatter: ChatterOut,
    /// Tracking, cascade, backward-Euler integral.
    pub euler_cascade: Metrics,
    /// Tracking, parallel, backward-Euler integral.
    pub euler_parallel: Metrics,
    /// Chatter ratios with a backward-Euler integral.
    pub euler_chatter: ChatterOut,
    /// RMS of the part of n(t) reaching the true flow, L/min.
    pub noise_transmitted_rms_lpm: f64,
    /// Its share of the RMS of n(t).
    pub noise_share: Option<f64>,
    /// The linear prediction of that share, ‖T_d‖₂ of the sampled loop on
    /// the design plant.
    pub predicted_noise_share: Option<f64>,
    /// The same share above the design cutoff.
    pub noise_share_above_cutoff: Option<f64>,
    /// Recovery band, L/min.
    pub recovery_band_lpm: f64,
    /// Recovery time after the step, s.
    pub step_recovery_s: Option<f64>,
    /// Peak true-flow error after the step, L/min.
    pub step_peak_err_lpm: f64,
    /// True-flow RMS error after 10 s with noise, L/min.
    pub noise_true_rms_after_lpm: f64,
    /// The same without the injected noise, L/min.
    pub tracking_true_rms_after_lpm: f64,
    /// RMS of n(t) after 10 s, L/min.
    pub noise_rms_lpm: f64,
}

/// Chatter ratios of a cascade/parallel pair.
#[derive(Debug, Clone, Serialize)]
pub struct ChatterOut {
    /// Envelope switches, cascade / parallel.
    pub switch_ratio: Option<f64>,
    /// Total variation of v, cascade / parallel.
    pub tv_ratio: Option<f64>,
    /// Power of v above 1 Hz, cascade / parallel.
    pub hf_power_ratio: Option<f64>,
    /// Mean |Δv| at the cascade's envelope switches, V.
    pub cascade_jump_v: f64,
    /// Mean |Δv| at its other samples, V.
    pub cascade_step_v: f64,
}

impl From<&super::section5::Chatter> for ChatterOut {
    fn from(c: &super::section5::Chatter) -> Self {
        Self {
            switch_ratio: fin(c.switch_ratio),
            tv_ratio: fin(c.tv_ratio),
            hf_power_ratio: fin(c.hf_power_ratio),
            cascade_jump_v: c.cascade_jump_v,
            cascade_step_v: c.cascade_step_v,
        }
    }
}

impl<'a> Results<'a> {
    /// The results of `run` with its comparison `rows`.
    #[must_use]
    pub fn new(run: &'a DemoRun, rows: &'a [Row]) -> Self {
        let s2 = &run.section2;
        let s3 = &run.section3;
        let id = &s3.ident;
        let v = &run.validation;
        let sp = &run.spectrum;
        let c = &sp.cutoff;
        let s5 = &run.section5;
        let sm = &s5.summary;
        let mut wall: BTreeMap<&'static str, f64> = run
            .timings
            .iter()
            .map(|t| (t.stage.key(), t.elapsed.as_secs_f64()))
            .collect();
        wall.insert("total", run.total.as_secs_f64());
        Self {
            tool: "ehvs demo",
            version: env!("CARGO_PKG_VERSION"),
            seed: run.options.seed,
            quick: run.options.quick,
            budget: run.budget,
            stage_seeds: &run.seeds,
            rig: &run.rig,
            section2: Section2Out {
                triangle_samples: s2.v_v.len(),
                triangle_rig_seed: s2.rig_seed,
                inverse: s2.fit.params,
                objective: s2.fit.objective,
                mean_abs_err_v: s2.fit.mean_abs_err_v,
                max_abs_arg: s2.fit.max_abs_arg,
                stats: s2.fit.stats,
                fit_seed: s2.fit.seed,
                evaluations: s2.fit.evaluations,
                swarm_runs: s2
                    .fit
                    .runs
                    .iter()
                    .map(|r| SwarmRunOut {
                        seed: r.seed,
                        swarm_objective: r.swarm_objective,
                        objective: r.objective,
                        iterations: r.iterations,
                        stop_reason: r.stop_reason,
                    })
                    .collect(),
                paper_preset: PaperPresetOut::new(&s2.paper_preset, s2.paper_model_stats),
                builtin_objective: s2.builtin_objective,
                compensation: run.compensation.run.metrics,
                compensation_rig_seed: run.compensation.rig_seed,
            },
            section3: Section3Out {
                prbs_offset_lpm: s3.prbs_offset_lpm,
                prbs_amplitude_lpm: s3.prbs_amplitude_lpm,
                prbs_register_bits: s3.prbs_register_bits,
                samples: s3.r_lpm.len(),
                rig_seeds: s3.rig_seeds.clone(),
                candidates: id
                    .candidates
                    .iter()
                    .map(|c| CandidateOut {
                        x_model: c.x_model(),
                        objective: c.objective,
                        mean_abs_err_lpm: c.mean_abs_err_lpm,
                        poles: c
                            .plant
                            .poles()
                            .map(|p| p.iter().map(|z| [z.re, z.im]).collect())
                            .unwrap_or_default(),
                        dc_gain: c.beta[1] / c.alpha[1],
                        seed: c.seed,
                        initial_state: c.initial_state.name(),
                        iterations: c.iterations,
                        evaluations: c.evaluations,
                    })
                    .collect(),
                nominal_index: id.nominal_index(),
                selection_band_rad_s: id.selection.band_rad_s,
                worst_distance: id
                    .selection
                    .worst_distance
                    .iter()
                    .map(|&d| fin(d))
                    .collect(),
                validation: ValidationOut {
                    mean_abs_err_lpm: v.mean_abs_err_lpm,
                    rms_err_lpm: v.rms_err_lpm,
                    max_abs_err_lpm: v.metrics.max_abs_err,
                    fit_percent: v.metrics.fit_percent,
                    initial_state: v.initial_state.name(),
                    rig_seed: v.rig_seed,
                },
            },
            section4: Section4Out {
                sine_rig_seed: sp.rig_seed,
                cutoff: CutoffOut {
                    cutoff_hz: c.cutoff_hz,
                    cutoff_rad_s: c.cutoff_rad_s,
                    fundamental_hz: c.fundamental_hz,
                    dominant: c.dominant,
                    dominant_share: c.dominant_share,
                    interval_hz: c.interval_hz,
                    power_share: c.power_share,
                    window_bins: c.window_bins,
                    harmonics: c.harmonics.iter().map(HarmonicOut::from).collect(),
                },
                linear_fundamental_lpm: sp.linear_fundamental_lpm,
                cutoff_attempts: run
                    .design
                    .attempts
                    .iter()
                    .map(|a| AttemptOut {
                        cutoff_hz: a.cutoff_hz,
                        feasible: a.feasible,
                        violation: fin(a.violation),
                        max_pole_re: a.max_pole_re,
                        ws_s_upper: fin(a.ws_s_upper),
                        wt_t_upper: fin(a.wt_t_upper),
                    })
                    .collect(),
                cutoff_used_hz: run.design.cutoff_hz(),
                weights: WeightsOut::from(&run.design.weights),
                pid: TuningOut::from(&run.design.tuning),
                paper_case: PaperCaseOut {
                    weights: WeightsOut::from(&run.paper_case.weights),
                    paper_gains: CheckOut::from(&run.paper_case.paper_gains),
                    tuned: TuningOut::from(&run.paper_case.tuning),
                    paper_gains_sampled: SampledOut::from(&run.paper_case.paper_gains_sampled),
                    tuned_sampled: SampledOut::from(&run.paper_case.tuning_sampled),
                },
                model_set: {
                    let m = &run.model_set;
                    let c = &m.certificate;
                    let d = m.diagnosis.as_ref();
                    ModelSetOut {
                        ts_s: m.ts_s,
                        feasible: c.feasible,
                        worst_ws_upper_bound: fin(c.worst_ws_upper_bound),
                        worst_wt_upper_bound: fin(c.worst_wt_upper_bound),
                        models: c
                            .models
                            .iter()
                            .map(|x| (x.index, fin(x.ws_upper_bound), fin(x.wt_upper_bound)))
                            .collect(),
                        min_max_gamma_upper_bound: d
                            .and_then(|d| fin(d.min_max.certificate.gamma_upper_bound)),
                        feasible_ts_s: d.and_then(|d| d.sample_time.as_ref()?.ts_s),
                        ws_scale_factor: d.and_then(|d| d.ws_scale.as_ref().map(|w| w.factor)),
                    }
                },
            },
            model_mismatch: (&run.mismatch).into(),
            section5: Section5Out {
                rig_seed: s5.cascade.seed,
                gains: s5.gains,
                kv_v_per_lpm: s5.parallel.kv_v_per_lpm,
                cascade: s5.cascade.metrics,
                parallel: s5.parallel.metrics,
                step_disturbance: s5.step.metrics,
                white_noise: s5.noise.metrics,
                step_spec: s5.step_spec,
                noise_spec: s5.noise_spec,
                chatter: ChatterOut::from(&sm.chatter),
                builtin_cascade: s5.builtin_cascade.metrics,
                builtin_parallel: s5.builtin_parallel.metrics,
                builtin_chatter: ChatterOut::from(&sm.builtin_chatter),
                euler_cascade: s5.euler_cascade.metrics,
                euler_parallel: s5.euler_parallel.metrics,
                euler_chatter: ChatterOut::from(&sm.euler_chatter),
                noise_transmitted_rms_lpm: sm.noise_transmitted_rms_lpm,
                noise_share: fin(sm.noise_share),
                predicted_noise_share: s5.predicted_noise_share,
                noise_share_above_cutoff: fin(sm.noise_share_above_cutoff),
                recovery_band_lpm: sm.recovery_band_lpm,
                step_recovery_s: sm.step_recovery_s,
                step_peak_err_lpm: sm.step_peak_err_lpm,
                noise_true_rms_after_lpm: sm.noise_true_rms_after_lpm,
                tracking_true_rms_after_lpm: sm.tracking_true_rms_after_lpm,
                noise_rms_lpm: sm.noise_rms_lpm,
            },
            paper_vs_run: rows,
            nonreproducible_wall_clock_s: wall,
        }
    }
}

/// The JSON bytes (pretty, with a final newline).
///
/// # Errors
/// [`serde_json::Error`] (not expected: every field serialises).
pub fn to_json(results: &Results<'_>) -> Result<Vec<u8>, serde_json::Error> {
    let mut v = serde_json::to_vec_pretty(results)?;
    v.push(b'\n');
    Ok(v)
}
