//! The paper's Section 5 experiments as presets, and the one call that runs
//! a scenario with a controller on the virtual rig.
//!
//! | preset ([`ScenarioKind`]) | paper | reference | injected |
//! |---|---|---|---|
//! | `tracking` | §5.1, Figures 15–16 | triangle 0.01 Hz, 0–9.6 L/min, 100 s, T = 0.1 s | – |
//! | `step-disturbance` | §5.2, Figure 17a | the same | d(t) = 1 V from t = 10 s |
//! | `white-noise` | §5.2, Figure 17b | the same | n(t) Gaussian white, σ = 0.2 L/min, from t = 10 s |
//!
//! The paper shows Figure 17 for the parallel structure only; the presets
//! run whichever structure the [`ControllerSpec`] names. The sensor's own
//! noise (`sensor.noise_std_lpm`) is present in every scenario; the
//! presets add to it.
//!
//! # The controller
//! [`ControllerSpec`] holds the inverse model, the PID gains and the
//! structure; [`ControllerSpec::section5`] is the default of
//! `ehvs simulate`: [`crate::rig::default_inverse`] (an inverse that fits
//! the built-in rig) and the paper's gains (k_p, k_i, k_d) =
//! (0.01153700, 3.67703857, 0.00000918). The PID uses the core crate's
//! discretisation (Tustin integral, filtered backward-Euler derivative with
//! τ_f = T/10, clamping anti-windup, bumpless start) at the rig's sample
//! time, and the valve command is limited to the rig's analog output range.
//!
//! # k_v, the parallel structure's PID scaling (V per L/min)
//! Unless given, k_v is the inverse model's own mean slope along the
//! reference that will run ([`ehvs_core::structure::trajectory_slope`]):
//! Φ̂⁻¹ is driven through the reference from reset, and k_v is the
//! |Δr|-weighted mean of its secant slopes Δv/Δr, steps where it saturates
//! left out. Then a correction of u_fb L/min at the PID's output moves the
//! valve, on average over the run, as a change of u_fb in the inverse
//! model's input would, and the loop the PID sees is on average the
//! compensated plant it was designed on. A reference that does not move
//! (a constant) has no trajectory; k_v is then the mean secant slope over a
//! 1 L/min band centred on it ([`ehvs_core::structure::feedforward_slope`],
//! [`KV_BAND`] of that band).

use std::fmt;
use std::str::FromStr;

use ehvs_core::actuator::{Actuator, ActuatorError, VoltRange};
use ehvs_core::inverse::{InverseError, InversePi, InversePiParams};
use ehvs_core::pid::{AntiWindup, Integrator, Pid, PidError, PidGains};
use ehvs_core::structure::{
    Cascade, FeedforwardOnly, Parallel, PidOnly, Structure, StructureError, StructureKind,
    feedforward_slope, trajectory_slope,
};

use super::closed_loop::{Run, simulate};
use super::metrics::{Metrics, MetricsConfig, MetricsError};
use crate::data::controller_file::ControllerFile;
use crate::rig::{DisturbanceSpec, RigConfig, RigError, VirtualRig, default_inverse};
use crate::signal::{Sampling, Signal, SignalError, SignalSpec};

/// The band over which k_v is measured for a reference that does not move:
/// from 40 % to 60 % of a 1 L/min band centred on it.
pub const KV_BAND: (f64, f64) = (0.4, 0.6);

/// Steps per ramp of the default k_v measurement.
pub const KV_STEPS: u32 = 100;

/// Everything that can stop a scenario. Each message holds its cause
/// (`rig: …`), so none is also returned as `source()`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The rig configuration.
    #[error("rig: {0}")]
    Rig(RigError),
    /// The inverse model's parameters.
    #[error("inverse model: {0}")]
    Inverse(InverseError),
    /// The PID gains, sample time or limits.
    #[error("pid: {0}")]
    Pid(PidError),
    /// The structure (k_v, limits) or the k_v measurement.
    #[error("structure: {0}")]
    Structure(StructureError),
    /// The actuator limits.
    #[error("actuator: {0}")]
    Actuator(ActuatorError),
    /// The reference signal.
    #[error("reference: {0}")]
    Signal(SignalError),
    /// The reference samples.
    #[error("reference: {0}")]
    Reference(String),
    /// A valve command of an open-loop experiment beyond the actuator range.
    #[error("sample {sample}: v = {v_v} V is outside the actuator range ±{full_scale_v} V")]
    CommandOutOfRange {
        /// Sample index.
        sample: usize,
        /// The command, V.
        v_v: f64,
        /// The actuator's full scale, V.
        full_scale_v: f64,
    },
    /// A series the metrics cannot judge.
    #[error(transparent)]
    Metrics(#[from] MetricsError),
    /// A controller setting the structures cannot apply.
    #[error("{0}")]
    Unsupported(&'static str),
}

/// `From` for the variants that print their cause (`#[from]` would also
/// make it the `source()`).
macro_rules! sim_error_from {
    ($($cause:ty => $variant:ident),* $(,)?) => {
        $(impl From<$cause> for SimError {
            fn from(e: $cause) -> Self {
                Self::$variant(e)
            }
        })*
    };
}

sim_error_from!(
    RigError => Rig,
    InverseError => Inverse,
    PidError => Pid,
    StructureError => Structure,
    ActuatorError => Actuator,
    SignalError => Signal,
);

/// The Section 5 presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ScenarioKind {
    /// `tracking`: Section 5.1.
    Tracking,
    /// `step-disturbance`: Section 5.2, Figure 17a.
    StepDisturbance,
    /// `white-noise`: Section 5.2, Figure 17b.
    WhiteNoise,
}

impl ScenarioKind {
    /// All presets.
    pub const ALL: [Self; 3] = [Self::Tracking, Self::StepDisturbance, Self::WhiteNoise];

    /// The name: `tracking`, `step-disturbance`, `white-noise`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Tracking => "tracking",
            Self::StepDisturbance => "step-disturbance",
            Self::WhiteNoise => "white-noise",
        }
    }
}

impl fmt::Display for ScenarioKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ScenarioKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| {
                format!(
                    "unknown scenario `{s}`: expected tracking, step-disturbance or white-noise"
                )
            })
    }
}

/// A run to make: reference, sampling and the injected signals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    /// The reference y_d, L/min.
    pub reference: SignalSpec,
    /// Sample time, s.
    pub ts_s: f64,
    /// Duration, s (samples at 0, T, …, up to it).
    pub duration_s: f64,
    /// d(t), V (replaces the rig configuration's).
    pub input_disturbance: DisturbanceSpec,
    /// n(t), L/min (replaces the rig configuration's).
    pub output_noise: DisturbanceSpec,
}

impl Scenario {
    /// Section 5.1: triangle 0.01 Hz, 0–9.6 L/min, 100 s at T = 0.1 s, no
    /// injected signal.
    #[must_use]
    pub fn section5_tracking() -> Self {
        Self {
            reference: SignalSpec::Triangle {
                freq_hz: 0.01,
                amplitude: 9.6,
                offset: 0.0,
            },
            ts_s: Sampling::PAPER_TS_S,
            duration_s: 100.0,
            input_disturbance: DisturbanceSpec::None,
            output_noise: DisturbanceSpec::None,
        }
    }

    /// The preset `kind` (see the [module docs](self)).
    #[must_use]
    pub fn preset(kind: ScenarioKind) -> Self {
        let base = Self::section5_tracking();
        match kind {
            ScenarioKind::Tracking => base,
            ScenarioKind::StepDisturbance => Self {
                input_disturbance: DisturbanceSpec::section5_step(),
                ..base
            },
            ScenarioKind::WhiteNoise => Self {
                output_noise: DisturbanceSpec::section5_white_noise(),
                ..base
            },
        }
    }

    /// The reference samples y_d(k), L/min.
    ///
    /// # Errors
    /// [`SimError::Signal`] for a bad sampling or a frequency at or above
    /// Nyquist.
    pub fn reference_samples(&self) -> Result<Vec<f64>, SimError> {
        let sampling = Sampling::new(self.ts_s, self.duration_s)?;
        Ok(self.reference.build(sampling)?.samples())
    }

    /// `base` with this scenario's sample time and injected signals.
    #[must_use]
    pub fn rig_config(&self, base: &RigConfig) -> RigConfig {
        RigConfig {
            ts_s: self.ts_s,
            input_disturbance: self.input_disturbance,
            output_noise: self.output_noise,
            ..base.clone()
        }
    }
}

/// How a controller is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerSpec {
    /// Which structure.
    pub structure: StructureKind,
    /// The inverse model Φ̂⁻¹ (all structures but `fb`).
    pub inverse: InversePiParams,
    /// The PID gains (all structures but `ff`), output in L/min.
    pub gains: PidGains,
    /// How the PID's integral is discretised.
    pub integrator: Integrator,
    /// k_v, V per L/min, for `fb` and `parallel`; `None`: the inverse
    /// model's mean slope along the reference (see the module docs).
    pub kv_v_per_lpm: Option<f64>,
    /// The PID's derivative filter τ_f, s; `None`: T/10.
    pub tau_f_s: Option<f64>,
    /// The PID's anti-windup.
    pub anti_windup: AntiWindup,
}

impl ControllerSpec {
    /// The defaults of `ehvs simulate`: [`default_inverse`] and
    /// [`PidGains::PAPER`] in structure `structure`, k_v measured.
    #[must_use]
    pub fn section5(structure: StructureKind) -> Self {
        Self {
            structure,
            inverse: default_inverse(),
            gains: PidGains::PAPER,
            integrator: Integrator::Tustin,
            kv_v_per_lpm: None,
            tau_f_s: None,
            anti_windup: AntiWindup::Clamping,
        }
    }

    /// Feedforward only with the inverse model `inverse`: the compensated
    /// valve Φ* ∘ Φ̂⁻¹ of Sections 2–4 (the PID fields are unused).
    #[must_use]
    pub fn feedforward(inverse: InversePiParams) -> Self {
        Self {
            inverse,
            ..Self::section5(StructureKind::FeedforwardOnly)
        }
    }

    /// This spec with the settings of a controller file: its gains,
    /// integrator, anti-windup and τ_f, and its structure and k_v where it
    /// has them (a given k_v is kept if the file has none).
    ///
    /// # Errors
    /// [`SimError::Unsupported`] for PID output limits: every structure sets
    /// the PID's limits itself each sample (what the actuator has left), so
    /// a fixed limit from the file would be silently replaced.
    pub fn with_file(self, file: &ControllerFile) -> Result<Self, SimError> {
        if file.output_limits.is_some() {
            return Err(SimError::Unsupported(
                "pid.output_min/output_max: PID output limits are set by the structure each sample (what the actuator has left); remove them from the file",
            ));
        }
        Ok(Self {
            gains: file.gains,
            integrator: file.integrator,
            anti_windup: file.anti_windup,
            tau_f_s: file.tau_f_s,
            structure: file.structure.map_or(self.structure, |s| s.kind),
            kv_v_per_lpm: file
                .structure
                .and_then(|s| s.kv_v_per_lpm)
                .or(self.kv_v_per_lpm),
            ..self
        })
    }

    /// The k_v of the spec for the reference `reference_lpm`: the given
    /// one, or the inverse model's mean slope along the reference; for a
    /// reference that does not move, the mean slope over [`KV_BAND`] of a
    /// 1 L/min band centred on it.
    ///
    /// # Errors
    /// [`SimError::Inverse`] for bad parameters, [`SimError::Structure`] if
    /// the slope is not positive.
    pub fn kv_v_per_lpm(
        &self,
        reference_lpm: &[f64],
        volt_range: VoltRange,
    ) -> Result<f64, SimError> {
        if let Some(kv) = self.kv_v_per_lpm {
            return Ok(kv);
        }
        let mut ff = InversePi::new(self.inverse, volt_range)?;
        match trajectory_slope(&mut ff, reference_lpm) {
            Ok(s) => Ok(s.kv_v_per_lpm),
            Err(StructureError::StillReference { .. }) => {
                let (lo, hi) = crate::signal::min_max(reference_lpm);
                let mid = 0.5 * (lo + hi);
                let span = (hi - lo).max(1.0);
                let band = (
                    mid + (KV_BAND.0 - 0.5) * span,
                    mid + (KV_BAND.1 - 0.5) * span,
                );
                Ok(feedforward_slope(&mut ff, band.0, band.1, KV_STEPS)?.kv_v_per_lpm)
            }
            Err(e) => Err(e.into()),
        }
    }

    /// Builds the controller for sample time `ts_s`, the valve range
    /// ±`full_scale_v` and the reference `reference_lpm`; returns it
    /// with the k_v used (`None` for `ff` and `cascade`, which have none).
    ///
    /// # Errors
    /// Any [`SimError`] from the parts.
    pub fn build(
        &self,
        ts_s: f64,
        full_scale_v: f64,
        reference_lpm: &[f64],
    ) -> Result<(Structure<InversePi>, Option<f64>), SimError> {
        self.build_in_range(ts_s, -full_scale_v, full_scale_v, reference_lpm)
    }

    /// As [`build`](Self::build) for the valve range `[min_v, max_v]` (a
    /// device whose commands are limited to less than its full scale): the
    /// actuator, the feedforward's range and the anti-windup all use it.
    ///
    /// # Errors
    /// Any [`SimError`] from the parts (an empty or non-finite range).
    pub fn build_in_range(
        &self,
        ts_s: f64,
        min_v: f64,
        max_v: f64,
        reference_lpm: &[f64],
    ) -> Result<(Structure<InversePi>, Option<f64>), SimError> {
        let actuator = Actuator::new(min_v, max_v)?;
        let volt_range = actuator.range();
        let ff = InversePi::new(self.inverse, volt_range)?;
        let mut pid = Pid::new(self.gains, ts_s)?
            .with_integrator(self.integrator)?
            .with_anti_windup(self.anti_windup)?;
        if let Some(tau_f_s) = self.tau_f_s {
            pid = pid.with_tau_f(tau_f_s)?;
        }
        // Each structure from its own constructor: k_v only where it applies.
        Ok(match self.structure {
            StructureKind::FeedforwardOnly => (
                Structure::FeedforwardOnly(FeedforwardOnly::new(ff, actuator)),
                None,
            ),
            StructureKind::Cascade => (Structure::Cascade(Cascade::new(ff, pid, actuator)), None),
            StructureKind::PidOnly => {
                let kv = self.kv_v_per_lpm(reference_lpm, volt_range)?;
                (
                    Structure::PidOnly(PidOnly::new(pid, actuator, kv)?),
                    Some(kv),
                )
            }
            StructureKind::Parallel => {
                let kv = self.kv_v_per_lpm(reference_lpm, volt_range)?;
                (
                    Structure::Parallel(Parallel::new(ff, pid, actuator, kv)?),
                    Some(kv),
                )
            }
        })
    }
}

/// A finished scenario: the time series, their metrics and what was used.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioRun {
    /// The recorded run.
    pub run: Run,
    /// Tracking metrics of the run against its reference.
    pub metrics: Metrics,
    /// k_v used, V per L/min (`None` for `ff` and `cascade`).
    pub kv_v_per_lpm: Option<f64>,
    /// The rig's seed.
    pub seed: u64,
}

/// Runs `scenario` with `controller` on the rig `base` (its sample time
/// and injected signals replaced by the scenario's), seed `seed`.
///
/// # Errors
/// Any [`SimError`].
pub fn run_scenario(
    scenario: &Scenario,
    base: &RigConfig,
    controller: &ControllerSpec,
    seed: u64,
    metrics: &MetricsConfig,
) -> Result<ScenarioRun, SimError> {
    let reference = scenario.reference_samples()?;
    run_reference(
        &reference,
        &scenario.rig_config(base),
        controller,
        seed,
        metrics,
    )
}

/// Runs reference samples `reference_lpm` (one per sample of the rig's
/// `ts_s`) with `controller` on rig `config`, seed `seed`.
///
/// # Errors
/// Any [`SimError`]; [`SimError::Reference`] for an empty or non-finite
/// reference.
pub fn run_reference(
    reference_lpm: &[f64],
    config: &RigConfig,
    controller: &ControllerSpec,
    seed: u64,
    metrics: &MetricsConfig,
) -> Result<ScenarioRun, SimError> {
    if reference_lpm.is_empty() {
        return Err(SimError::Reference("no samples".to_owned()));
    }
    if let Some((k, v)) = reference_lpm
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(SimError::Reference(format!(
            "sample {k} = {v} is not finite"
        )));
    }
    let mut rig = VirtualRig::new(config, seed)?;
    let (mut c, kv) = controller.build(config.ts_s, config.actuator.full_scale_v, reference_lpm)?;
    let run = simulate(&mut c, &mut rig, reference_lpm);
    let metrics = run.metrics(metrics)?;
    Ok(ScenarioRun {
        run,
        metrics,
        kv_v_per_lpm: kv,
        seed,
    })
}
