//! Controller structures: feedforward only, PID only, and the cascade and
//! parallel feedforward-plus-feedback connections of the paper's Figure 14.
//!
//! Each structure advances one sample per [`Controller::step`], from the
//! desired flow y_d (L/min) and the measured flow y (L/min) to a valve
//! command v (V), without allocation. [`Structure`] wraps the four so the
//! simulator and the real-time loop run any of them through one type.
//!
//! | structure | command |
//! |---|---|
//! | [`FeedforwardOnly`] | v = Φ̂⁻¹\[y_d\] |
//! | [`PidOnly`] | v = k_v · K e |
//! | [`Cascade`] (Figure 14a) | u = K e (L/min), v = Φ̂⁻¹\[u\] |
//! | [`Parallel`] (Figure 14b) | v = Φ̂⁻¹\[y_d\] + k_v · K e |
//!
//! with e = y_d − y and every v passed through the [`Actuator`].
//!
//! # The scaling k_v (V per L/min)
//!
//! The PID K is designed on the compensated plant P_n of eq. (13), whose
//! input is the reference r of the inverse model in L/min and whose output is
//! the flow y in L/min (Section 3 identifies P_n from r to y through
//! Φ* ∘ Φ̂⁻¹). In the cascade the PID output enters Φ̂⁻¹ directly, so K sees
//! exactly P_n. In the parallel structure the correction is added in volts
//! after Φ̂⁻¹. Around the trajectory,
//!
//! ```text
//! Φ̂⁻¹[y_d + u_fb] ≈ Φ̂⁻¹[y_d] + (dΦ̂⁻¹/dr)|_{y_d} · u_fb ,
//! ```
//!
//! so a correction of u_fb L/min at the inverse model's input is the same as
//! k_v · u_fb volts at its output with k_v = dΦ̂⁻¹/dr, the local slope of
//! the inverse model; with it the loop K sees is P_n again and the H∞ design
//! holds. On a monotone branch (plays engaged) that slope is
//! `c_v/c_y · (g₀ + Σ g_j) · dγ⁻¹/dw`, which varies along the trajectory; a
//! constant k_v is used. It is an explicit parameter. Two measurements come
//! from the inverse model itself:
//! * [`trajectory_slope`]: the |Δr|-weighted mean of dΦ̂⁻¹/dr along the
//!   reference as it will run (the default of `ehvs`): the loop gain the PID
//!   sees averages to the designed one over the run;
//! * [`feedforward_slope`]: the mean of the rising- and falling-branch
//!   secant slopes over a band of flows. For the paper's atanh envelopes the
//!   slope is smallest near the centre of the envelope domain, so a k_v
//!   taken there (e.g. 40–60 % of the span) makes the loop gain at most the
//!   designed one elsewhere (conservative: slower, not less stable, for an
//!   integral-dominated PID).
//!
//! [`PidOnly`] uses the same k_v to turn the flow-unit PID into volts.
//!
//! # The cascade reproduces the chattering
//!
//! In [`Cascade`] the PID output u, which carries the measurement noise
//! through e, is the input of Φ̂⁻¹, so the branch of eq. (1) follows the sign
//! of u(k) − u(k−1) and noise flips it: the chattering of Figure 15. This is
//! deliberate and nothing filters it. [`Parallel`] feeds Φ̂⁻¹ with y_d only.
//!
//! # Limits and anti-windup
//!
//! * Parallel: the feedback may use only what the actuator has left this
//!   sample, `[(lo − u_ff)/k_v, (hi − u_ff)/k_v]` with `(lo, hi)` =
//!   [`Actuator::bounds`], so the PID's anti-windup acts on the real limit.
//! * PID only: `[lo/k_v, hi/k_v]`.
//! * Cascade: u is clamped to a flow range (default
//!   [`DEFAULT_CASCADE_U_LIMITS_LPM`]); when the actuator or the inverse model
//!   saturates, [`Pid::reject_windup`] discards the integral increment that
//!   pushed into it. The side is the actuator's for an actuator limit (range
//!   or rate; exact, as Φ̂⁻¹ is increasing); for a saturation inside the inverse model, which
//!   [`FfOutput`] reports without a side, it is inferred from the direction u
//!   moved since the last unsaturated sample (u above it: upper). Windup is
//!   bounded by the flow range in any case.
//!
//! # Non-finite inputs
//!
//! Never propagated. A non-finite y_d is replaced by the last finite y_d
//! (0 before the first); a non-finite y freezes the feedback: the PID keeps
//! its state and its last output. Either sets [`ControlOutput::input_fault`].
//! A non-finite feedforward output (a broken [`Feedforward`]) becomes the
//! actuator's safe command. Every field of every [`ControlOutput`] is finite,
//! and v is inside the actuator range, for any input.

use core::fmt;
use core::str::FromStr;

use crate::actuator::{Actuator, LimitSide};
use crate::feedforward::{Branch, Feedforward, FfOutput};
use crate::finite::sat;
use crate::pid::{Pid, PidOutput};

/// Default flow range of the PID output in the cascade, L/min: ±c_y with the
/// paper's c_y = 10 (the flow scale of the inverse model's normalisation).
pub const DEFAULT_CASCADE_U_LIMITS_LPM: (f64, f64) = (-10.0, 10.0);

/// One controller sample.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ControlOutput {
    /// Valve command, V: finite, inside the actuator range.
    pub v: f64,
    /// Feedforward part, V: Φ̂⁻¹\[y_d\] (parallel, feedforward only) or
    /// Φ̂⁻¹\[u\] (cascade), clamped to the actuator range; 0 for PID only.
    pub u_ff: f64,
    /// Feedback part, L/min: the PID output K e (in the flow units the PID
    /// was designed in; the parallel structure adds k_v · u_fb volts);
    /// 0 for feedforward only.
    pub u_fb: f64,
    /// The envelope branch of Φ̂⁻¹ this sample; `None` without feedforward.
    pub branch: Option<Branch>,
    /// True when any limit acted: the PID output clamp, the inverse model's
    /// own clamp, or the actuator range or rate.
    pub saturated: bool,
    /// True when a non-finite input was replaced this sample.
    pub input_fault: bool,
}

/// One controller structure advancing one sample per call.
pub trait Controller {
    /// Advances one sample with desired flow `y_d_lpm` and measured flow
    /// `y_meas_lpm` (both L/min).
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput;
    /// Forgets all state (feedforward, PID, actuator rate memory).
    fn reset(&mut self);
}

/// A rejected structure configuration or slope estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StructureError {
    /// k_v must be finite and > 0 with a finite reciprocal (a negative k_v
    /// turns negative feedback into positive).
    InvalidKv {
        /// The rejected k_v, V per L/min.
        kv_v_per_lpm: f64,
    },
    /// Cascade flow limits must be finite with lo < hi.
    InvalidFlowLimits {
        /// The rejected lower limit, L/min.
        lo_lpm: f64,
        /// The rejected upper limit, L/min.
        hi_lpm: f64,
    },
    /// The slope range must be finite with lo < hi and at least 2 steps.
    InvalidSlopeRange {
        /// Lower flow, L/min.
        lo_lpm: f64,
        /// Upper flow, L/min.
        hi_lpm: f64,
        /// Steps per ramp.
        steps: u32,
    },
    /// The inverse model's slope over the range is not finite and > 0.
    NonPositiveSlope {
        /// Rising-branch secant slope, V per L/min.
        rising_v_per_lpm: f64,
        /// Falling-branch secant slope, V per L/min.
        falling_v_per_lpm: f64,
    },
    /// The reference never moves between two unsaturated samples, so no
    /// slope can be measured along it.
    StillReference {
        /// Samples of the reference.
        samples: usize,
    },
    /// The inverse model's mean slope along the reference is not finite
    /// and > 0.
    NonPositiveTrajectorySlope {
        /// The measured mean slope, V per L/min.
        kv_v_per_lpm: f64,
    },
}

impl fmt::Display for StructureError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidKv { kv_v_per_lpm } => write!(
                f,
                "k_v = {kv_v_per_lpm} V per L/min: must be finite and > 0"
            ),
            Self::InvalidFlowLimits { lo_lpm, hi_lpm } => write!(
                f,
                "cascade flow limits [{lo_lpm}, {hi_lpm}] L/min: need finite lo < hi"
            ),
            Self::InvalidSlopeRange {
                lo_lpm,
                hi_lpm,
                steps,
            } => write!(
                f,
                "slope range [{lo_lpm}, {hi_lpm}] L/min with {steps} steps: need finite lo < hi and steps >= 2"
            ),
            Self::NonPositiveSlope {
                rising_v_per_lpm,
                falling_v_per_lpm,
            } => write!(
                f,
                "feedforward slope is not positive (rising {rising_v_per_lpm}, falling {falling_v_per_lpm} V per L/min)"
            ),
            Self::StillReference { samples } => write!(
                f,
                "the reference does not move over its {samples} samples outside saturation: no slope to measure"
            ),
            Self::NonPositiveTrajectorySlope { kv_v_per_lpm } => write!(
                f,
                "the inverse model's mean slope along the reference is {kv_v_per_lpm} V per L/min: must be finite and > 0"
            ),
        }
    }
}

impl core::error::Error for StructureError {}

fn check_kv(kv_v_per_lpm: f64) -> Result<f64, StructureError> {
    if kv_v_per_lpm.is_finite() && kv_v_per_lpm > 0.0 && (1.0 / kv_v_per_lpm).is_finite() {
        Ok(kv_v_per_lpm)
    } else {
        Err(StructureError::InvalidKv { kv_v_per_lpm })
    }
}

/// Replaces a non-finite reference by the last finite one.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct ReferenceGuard {
    last_lpm: f64,
}

impl ReferenceGuard {
    #[inline(always)]
    fn admit(&mut self, y_d_lpm: f64) -> (f64, bool) {
        if y_d_lpm.is_finite() {
            self.last_lpm = y_d_lpm;
            (y_d_lpm, false)
        } else {
            (self.last_lpm, true)
        }
    }
}

/// The feedforward output after the actuator's static range.
struct AdmittedFf {
    /// Clamped to the range; NaN → safe command.
    v: f64,
    /// The model saturated or the clamp acted.
    saturated: bool,
    /// The side of the range clamp, if it acted (None for NaN).
    side: Option<LimitSide>,
}

#[inline(always)]
fn admit_ff(actuator: &Actuator, ff: FfOutput) -> AdmittedFf {
    let side = if ff.v > actuator.max_v() {
        Some(LimitSide::Upper)
    } else if ff.v < actuator.min_v() {
        Some(LimitSide::Lower)
    } else {
        None
    };
    AdmittedFf {
        v: actuator.clamp(ff.v),
        saturated: ff.saturated || ff.v.is_nan() || side.is_some(),
        side,
    }
}

/// Steps the PID with the error, or holds it when the measurement is not
/// finite. Returns the output and whether it stepped.
#[inline(always)]
fn feedback(pid: &mut Pid, y_d: f64, y_meas: f64, lo: f64, hi: f64) -> (PidOutput, bool) {
    if y_meas.is_finite() {
        (pid.step_within(sat(y_d - y_meas), lo, hi), true)
    } else {
        (pid.hold_within(lo, hi), false)
    }
}

/// Open-loop feedforward: v = Φ̂⁻¹\[y_d\]. The measurement is ignored.
#[derive(Debug, Clone, PartialEq)]
pub struct FeedforwardOnly<F> {
    ff: F,
    actuator: Actuator,
    guard: ReferenceGuard,
}

impl<F: Feedforward> FeedforwardOnly<F> {
    /// Feedforward `ff` through `actuator`.
    pub fn new(ff: F, actuator: Actuator) -> Self {
        Self {
            ff,
            actuator,
            guard: ReferenceGuard::default(),
        }
    }

    /// The feedforward Φ̂⁻¹, with its play states.
    pub fn feedforward(&self) -> &F {
        &self.ff
    }

    /// The actuator that limits the valve command.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }
}

impl<F: Feedforward> Controller for FeedforwardOnly<F> {
    fn step(&mut self, y_d_lpm: f64, _y_meas_lpm: f64) -> ControlOutput {
        let (y_d, input_fault) = self.guard.admit(y_d_lpm);
        let ff = self.ff.step(y_d);
        let AdmittedFf {
            v: u_ff,
            saturated: ff_sat,
            ..
        } = admit_ff(&self.actuator, ff);
        let cmd = self.actuator.apply(u_ff);
        ControlOutput {
            v: cmd.v,
            u_ff,
            u_fb: 0.0,
            branch: Some(ff.branch),
            saturated: ff_sat || cmd.limited.is_some(),
            input_fault,
        }
    }

    fn reset(&mut self) {
        self.ff.reset();
        self.actuator.reset();
        self.guard = ReferenceGuard::default();
    }
}

/// Feedback only: v = k_v · K e.
#[derive(Debug, Clone, PartialEq)]
pub struct PidOnly {
    pid: Pid,
    actuator: Actuator,
    kv: f64,
    inv_kv: f64,
    guard: ReferenceGuard,
}

impl PidOnly {
    /// PID `pid` (output in L/min) scaled by `kv_v_per_lpm` into volts.
    ///
    /// # Errors
    /// [`StructureError::InvalidKv`] unless k_v is finite and > 0 (and not
    /// subnormal).
    pub fn new(pid: Pid, actuator: Actuator, kv_v_per_lpm: f64) -> Result<Self, StructureError> {
        let kv = check_kv(kv_v_per_lpm)?;
        Ok(Self {
            pid,
            actuator,
            kv,
            inv_kv: 1.0 / kv,
            guard: ReferenceGuard::default(),
        })
    }

    /// The PID controller, with its state.
    pub fn pid(&self) -> &Pid {
        &self.pid
    }

    /// The actuator that limits the valve command.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// k_v, V per L/min.
    pub fn kv_v_per_lpm(&self) -> f64 {
        self.kv
    }
}

impl Controller for PidOnly {
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput {
        let (y_d, ref_fault) = self.guard.admit(y_d_lpm);
        let (lo, hi) = self.actuator.bounds();
        let (fb, _) = feedback(
            &mut self.pid,
            y_d,
            y_meas_lpm,
            sat(lo * self.inv_kv),
            sat(hi * self.inv_kv),
        );
        let cmd = self.actuator.apply(self.kv * fb.u);
        ControlOutput {
            v: cmd.v,
            u_ff: 0.0,
            u_fb: fb.u,
            branch: None,
            saturated: fb.limited.is_some() || cmd.limited.is_some(),
            input_fault: ref_fault || !y_meas_lpm.is_finite(),
        }
    }

    fn reset(&mut self) {
        self.pid.reset();
        self.actuator.reset();
        self.guard = ReferenceGuard::default();
    }
}

/// Figure 14a: u = K e in L/min, v = Φ̂⁻¹\[u\].
#[derive(Debug, Clone, PartialEq)]
pub struct Cascade<F> {
    ff: F,
    pid: Pid,
    actuator: Actuator,
    u_lo: f64,
    u_hi: f64,
    u_last_free: Option<f64>,
    guard: ReferenceGuard,
}

impl<F: Feedforward> Cascade<F> {
    /// PID `pid` feeding feedforward `ff`, u limited to
    /// [`DEFAULT_CASCADE_U_LIMITS_LPM`].
    pub fn new(ff: F, pid: Pid, actuator: Actuator) -> Self {
        Self {
            ff,
            pid,
            actuator,
            u_lo: DEFAULT_CASCADE_U_LIMITS_LPM.0,
            u_hi: DEFAULT_CASCADE_U_LIMITS_LPM.1,
            u_last_free: None,
            guard: ReferenceGuard::default(),
        }
    }

    /// Sets the flow range of u, L/min.
    ///
    /// # Errors
    /// [`StructureError::InvalidFlowLimits`] unless finite with lo < hi.
    pub fn with_u_limits_lpm(mut self, lo_lpm: f64, hi_lpm: f64) -> Result<Self, StructureError> {
        if !(lo_lpm.is_finite() && hi_lpm.is_finite() && lo_lpm < hi_lpm) {
            return Err(StructureError::InvalidFlowLimits { lo_lpm, hi_lpm });
        }
        self.u_lo = lo_lpm;
        self.u_hi = hi_lpm;
        Ok(self)
    }

    /// The flow range of u, L/min.
    pub fn u_limits_lpm(&self) -> (f64, f64) {
        (self.u_lo, self.u_hi)
    }

    /// The feedforward Φ̂⁻¹, with its play states.
    pub fn feedforward(&self) -> &F {
        &self.ff
    }

    /// The PID controller, with its state.
    pub fn pid(&self) -> &Pid {
        &self.pid
    }

    /// The actuator that limits the valve command.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }
}

impl<F: Feedforward> Controller for Cascade<F> {
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput {
        let (y_d, ref_fault) = self.guard.admit(y_d_lpm);
        let (fb, stepped) = feedback(&mut self.pid, y_d, y_meas_lpm, self.u_lo, self.u_hi);
        // The noisy u drives the inverse model and its branch: Figure 14a.
        let ff = self.ff.step(fb.u);
        let admitted = admit_ff(&self.actuator, ff);
        let (u_ff, ff_sat) = (admitted.v, admitted.saturated);
        let cmd = self.actuator.apply(u_ff);
        // Φ̂⁻¹ is increasing: a command at a limit means u is too far that way.
        let side = match cmd.limited.or(admitted.side) {
            Some(side) => Some(side),
            None if ff_sat => match self.u_last_free {
                Some(u0) if fb.u > u0 => Some(LimitSide::Upper),
                Some(u0) if fb.u < u0 => Some(LimitSide::Lower),
                _ => None,
            },
            None => None,
        };
        if !ff_sat && cmd.limited.is_none() {
            self.u_last_free = Some(fb.u);
        }
        if stepped && let Some(side) = side {
            self.pid.reject_windup(side);
        }
        ControlOutput {
            v: cmd.v,
            u_ff,
            u_fb: fb.u,
            branch: Some(ff.branch),
            saturated: fb.limited.is_some() || ff_sat || cmd.limited.is_some(),
            input_fault: ref_fault || !y_meas_lpm.is_finite(),
        }
    }

    fn reset(&mut self) {
        self.ff.reset();
        self.pid.reset();
        self.actuator.reset();
        self.u_last_free = None;
        self.guard = ReferenceGuard::default();
    }
}

/// Figure 14b, the paper's proposal: v = Φ̂⁻¹\[y_d\] + k_v · K e.
#[derive(Debug, Clone, PartialEq)]
pub struct Parallel<F> {
    ff: F,
    pid: Pid,
    actuator: Actuator,
    kv: f64,
    inv_kv: f64,
    guard: ReferenceGuard,
}

impl<F: Feedforward> Parallel<F> {
    /// Feedforward `ff` on y_d plus PID `pid` (output in L/min) scaled by
    /// `kv_v_per_lpm`.
    ///
    /// # Errors
    /// [`StructureError::InvalidKv`] unless k_v is finite and > 0.
    pub fn new(
        ff: F,
        pid: Pid,
        actuator: Actuator,
        kv_v_per_lpm: f64,
    ) -> Result<Self, StructureError> {
        let kv = check_kv(kv_v_per_lpm)?;
        Ok(Self {
            ff,
            pid,
            actuator,
            kv,
            inv_kv: 1.0 / kv,
            guard: ReferenceGuard::default(),
        })
    }

    /// The feedforward Φ̂⁻¹, with its play states.
    pub fn feedforward(&self) -> &F {
        &self.ff
    }

    /// The PID controller, with its state.
    pub fn pid(&self) -> &Pid {
        &self.pid
    }

    /// The actuator that limits the valve command.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// k_v, V per L/min.
    pub fn kv_v_per_lpm(&self) -> f64 {
        self.kv
    }
}

impl<F: Feedforward> Controller for Parallel<F> {
    #[inline]
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput {
        let (y_d, ref_fault) = self.guard.admit(y_d_lpm);
        let ff = self.ff.step(y_d);
        let AdmittedFf {
            v: u_ff,
            saturated: ff_sat,
            ..
        } = admit_ff(&self.actuator, ff);
        let (lo, hi) = self.actuator.bounds();
        let (fb, _) = feedback(
            &mut self.pid,
            y_d,
            y_meas_lpm,
            sat((lo - u_ff) * self.inv_kv),
            sat((hi - u_ff) * self.inv_kv),
        );
        let cmd = self.actuator.apply(u_ff + self.kv * fb.u);
        ControlOutput {
            v: cmd.v,
            u_ff,
            u_fb: fb.u,
            branch: Some(ff.branch),
            saturated: ff_sat || fb.limited.is_some() || cmd.limited.is_some(),
            input_fault: ref_fault || !y_meas_lpm.is_finite(),
        }
    }

    fn reset(&mut self) {
        self.ff.reset();
        self.pid.reset();
        self.actuator.reset();
        self.guard = ReferenceGuard::default();
    }
}

/// The four structures by name, for command lines and configuration files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum StructureKind {
    /// `ff`: feedforward only.
    #[cfg_attr(feature = "serde", serde(rename = "ff"))]
    FeedforwardOnly,
    /// `fb`: PID only.
    #[cfg_attr(feature = "serde", serde(rename = "fb"))]
    PidOnly,
    /// `cascade`: Figure 14a.
    #[cfg_attr(feature = "serde", serde(rename = "cascade"))]
    Cascade,
    /// `parallel`: Figure 14b.
    #[cfg_attr(feature = "serde", serde(rename = "parallel"))]
    Parallel,
}

impl StructureKind {
    /// All kinds, in the order of the paper's discussion.
    pub const ALL: [Self; 4] = [
        Self::FeedforwardOnly,
        Self::PidOnly,
        Self::Cascade,
        Self::Parallel,
    ];

    /// The name: `ff`, `fb`, `cascade` or `parallel`.
    #[must_use]
    pub fn as_str(self) -> &'static str {
        match self {
            Self::FeedforwardOnly => "ff",
            Self::PidOnly => "fb",
            Self::Cascade => "cascade",
            Self::Parallel => "parallel",
        }
    }
}

impl fmt::Display for StructureKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A structure name other than `ff`, `fb`, `cascade`, `parallel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownStructure;

impl fmt::Display for UnknownStructure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown structure: expected one of ff, fb, cascade, parallel")
    }
}

impl core::error::Error for UnknownStructure {}

impl FromStr for StructureKind {
    type Err = UnknownStructure;

    /// Parses `ff`, `fb`, `cascade` or `parallel` (exact, lower case).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|k| k.as_str() == s)
            .ok_or(UnknownStructure)
    }
}

/// Any of the four structures, chosen at run time.
#[derive(Debug, Clone, PartialEq)]
pub enum Structure<F> {
    /// See [`FeedforwardOnly`].
    FeedforwardOnly(FeedforwardOnly<F>),
    /// See [`PidOnly`].
    PidOnly(PidOnly),
    /// See [`Cascade`].
    Cascade(Cascade<F>),
    /// See [`Parallel`].
    Parallel(Parallel<F>),
}

impl<F: Feedforward> Structure<F> {
    /// Builds structure `kind` from the parts; parts a structure does not
    /// use are dropped (the PID for `ff`, the feedforward for `fb`, k_v for
    /// `ff` and `cascade`). The cascade gets
    /// [`DEFAULT_CASCADE_U_LIMITS_LPM`]; build [`Cascade`] directly for others.
    ///
    /// # Errors
    /// [`StructureError::InvalidKv`] for `fb` and `parallel` unless k_v is
    /// finite and > 0.
    pub fn new(
        kind: StructureKind,
        ff: F,
        pid: Pid,
        actuator: Actuator,
        kv_v_per_lpm: f64,
    ) -> Result<Self, StructureError> {
        Ok(match kind {
            StructureKind::FeedforwardOnly => {
                Self::FeedforwardOnly(FeedforwardOnly::new(ff, actuator))
            }
            StructureKind::PidOnly => Self::PidOnly(PidOnly::new(pid, actuator, kv_v_per_lpm)?),
            StructureKind::Cascade => Self::Cascade(Cascade::new(ff, pid, actuator)),
            StructureKind::Parallel => {
                Self::Parallel(Parallel::new(ff, pid, actuator, kv_v_per_lpm)?)
            }
        })
    }

    /// Which structure this is.
    #[must_use]
    pub fn kind(&self) -> StructureKind {
        match self {
            Self::FeedforwardOnly(_) => StructureKind::FeedforwardOnly,
            Self::PidOnly(_) => StructureKind::PidOnly,
            Self::Cascade(_) => StructureKind::Cascade,
            Self::Parallel(_) => StructureKind::Parallel,
        }
    }
}

impl<F: Feedforward> Controller for Structure<F> {
    #[inline]
    fn step(&mut self, y_d_lpm: f64, y_meas_lpm: f64) -> ControlOutput {
        match self {
            Self::FeedforwardOnly(c) => c.step(y_d_lpm, y_meas_lpm),
            Self::PidOnly(c) => c.step(y_d_lpm, y_meas_lpm),
            Self::Cascade(c) => c.step(y_d_lpm, y_meas_lpm),
            Self::Parallel(c) => c.step(y_d_lpm, y_meas_lpm),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::FeedforwardOnly(c) => c.reset(),
            Self::PidOnly(c) => c.reset(),
            Self::Cascade(c) => c.reset(),
            Self::Parallel(c) => c.reset(),
        }
    }
}

/// Secant slopes of a feedforward over a flow range: the default k_v.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlopeEstimate {
    /// k_v: mean of the rising and falling slopes, V per L/min.
    pub kv_v_per_lpm: f64,
    /// Secant slope on a rising ramp, V per L/min.
    pub rising_v_per_lpm: f64,
    /// Secant slope on a falling ramp, V per L/min.
    pub falling_v_per_lpm: f64,
    /// Samples of the measured ramps on which the feedforward saturated
    /// (if > 0 the slope is understated: narrow the range).
    pub saturated_samples: u32,
}

/// Measures the mean slope dΦ̂⁻¹/dr of a feedforward over
/// `[lo_lpm, hi_lpm]`: the default k_v of [`Parallel`] and [`PidOnly`].
///
/// The feedforward is reset, driven up from `lo_lpm` to `hi_lpm` in `steps`
/// equal steps (to engage the plays on the rising side), down again, and up
/// again; the falling slope is the secant between the first and last samples
/// of the descent, the rising slope that of the second ascent. The
/// feedforward is reset again before returning. Cost: 3 · `steps` + 1 steps.
///
/// # Errors
/// [`StructureError::InvalidSlopeRange`] unless the bounds are finite with
/// lo < hi and `steps` ≥ 2; [`StructureError::NonPositiveSlope`] if either
/// slope is not finite and > 0.
pub fn feedforward_slope<F: Feedforward>(
    ff: &mut F,
    lo_lpm: f64,
    hi_lpm: f64,
    steps: u32,
) -> Result<SlopeEstimate, StructureError> {
    let dy = (hi_lpm - lo_lpm) / f64::from(steps.max(1));
    let valid = lo_lpm.is_finite()
        && hi_lpm.is_finite()
        && lo_lpm < hi_lpm
        && steps >= 2
        && dy.is_finite()
        && dy > 0.0;
    if !valid {
        return Err(StructureError::InvalidSlopeRange {
            lo_lpm,
            hi_lpm,
            steps,
        });
    }
    let at = |from: f64, sign: f64, i: u32| from + sign * dy * f64::from(i);
    ff.reset();
    for i in 0..=steps {
        ff.step(at(lo_lpm, 1.0, i));
    }
    let mut saturated_samples = 0_u32;
    let mut ramp = |ff: &mut F, from: f64, sign: f64| {
        let (mut first, mut last) = (0.0, 0.0);
        for i in 1..=steps {
            let out = ff.step(at(from, sign, i));
            saturated_samples += u32::from(out.saturated);
            if i == 1 {
                first = out.v;
            }
            last = out.v;
        }
        (first, last)
    };
    let span = dy * f64::from(steps - 1);
    let (f_first, f_last) = ramp(ff, hi_lpm, -1.0);
    let (r_first, r_last) = ramp(ff, lo_lpm, 1.0);
    ff.reset();
    let falling_v_per_lpm = (f_first - f_last) / span;
    let rising_v_per_lpm = (r_last - r_first) / span;
    let kv_v_per_lpm = 0.5 * (falling_v_per_lpm + rising_v_per_lpm);
    let ok = |s: f64| s.is_finite() && s > 0.0;
    if !(ok(falling_v_per_lpm) && ok(rising_v_per_lpm) && ok(kv_v_per_lpm)) {
        return Err(StructureError::NonPositiveSlope {
            rising_v_per_lpm,
            falling_v_per_lpm,
        });
    }
    Ok(SlopeEstimate {
        kv_v_per_lpm,
        rising_v_per_lpm,
        falling_v_per_lpm,
        saturated_samples,
    })
}

/// The inverse model's mean slope along a reference: k_v as the loop sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectorySlope {
    /// k_v = Σ Δv·sign(Δr) / Σ |Δr| over the steps used, V per L/min: the
    /// mean of the secant slopes Δv/Δr weighted by |Δr|.
    pub kv_v_per_lpm: f64,
    /// Σ |Δr| over the steps used, L/min.
    pub path_lpm: f64,
    /// Steps used (Δr ≠ 0, neither end saturated).
    pub steps_used: usize,
    /// Steps left out because the feedforward saturated at either end.
    pub saturated_steps: usize,
}

/// Measures the mean slope dΦ̂⁻¹/dr of a feedforward along the reference
/// `reference_lpm` as it will run: the feedforward is reset, driven through
/// every sample (so the plays take the branch the run takes), and reset
/// again. Each step k → k+1 with Δr ≠ 0 and neither output saturated adds
/// its secant slope Δv/Δr with weight |Δr|, so
/// `k_v = Σ Δv·sign(Δr) / Σ |Δr|`. Then a PID correction of u_fb L/min moves
/// the valve on average as the same change of the inverse model's input
/// would along that trajectory, and the loop gain the PID sees averages to
/// the designed one. Cost: one feedforward step per sample, no allocation.
///
/// # Errors
/// [`StructureError::StillReference`] if no step is usable (a constant or
/// fully saturated reference); [`StructureError::NonPositiveTrajectorySlope`]
/// if the mean is not finite and > 0.
pub fn trajectory_slope<F: Feedforward>(
    ff: &mut F,
    reference_lpm: &[f64],
) -> Result<TrajectorySlope, StructureError> {
    ff.reset();
    let (mut num_v, mut path_lpm) = (0.0_f64, 0.0_f64);
    let (mut steps_used, mut saturated_steps) = (0_usize, 0_usize);
    let mut prev: Option<(f64, FfOutput)> = None;
    for &r in reference_lpm {
        if !r.is_finite() {
            prev = None;
            continue;
        }
        let out = ff.step(r);
        if let Some((r0, o0)) = prev {
            let dr = r - r0;
            if dr != 0.0 {
                if o0.saturated || out.saturated {
                    saturated_steps += 1;
                } else {
                    num_v += (out.v - o0.v) * dr.signum();
                    path_lpm += dr.abs();
                    steps_used += 1;
                }
            }
        }
        prev = Some((r, out));
    }
    ff.reset();
    if steps_used == 0 {
        return Err(StructureError::StillReference {
            samples: reference_lpm.len(),
        });
    }
    let kv_v_per_lpm = num_v / path_lpm;
    if !(kv_v_per_lpm.is_finite() && kv_v_per_lpm > 0.0) {
        return Err(StructureError::NonPositiveTrajectorySlope { kv_v_per_lpm });
    }
    Ok(TrajectorySlope {
        kv_v_per_lpm,
        path_lpm,
        steps_used,
        saturated_steps,
    })
}
