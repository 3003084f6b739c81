//! Analysis of a given PID design: the figures of (23)–(25) with where the
//! norms peak, the loop's stability margins, the sampled loop's margins and
//! warnings at the controller's sample time (beyond the paper), and the
//! Bode data of `S`, `T`, `1/W_S`, `1/W_T` (Figure 13).
//!
//! # Sampled-data check
//!
//! The paper designs in continuous time and runs the controller at
//! `T_s = 0.1 s`. The sampled loop is assembled by
//! [`super::sampled::SampledLoop`] (ZOH plant, the discrete PID exactly as
//! it runs, Tustin integral, `τ_f = T_s/10` by default; no delay, `g_v = 1`)
//! and its stability decided there (interval Schur–Cohn). This module adds
//! the unweighted `‖S_d‖∞`, `‖T_d‖∞` and the margins of `L_d`, with
//! warnings; constraints (24)–(25) on the sampled loop, certified, are
//! [`super::sampled`]'s.
//!
//! Warnings ([`SamplingWarning`]) are raised when the sampled loop is
//! unstable, when its phase margin is below [`MIN_PHASE_MARGIN_DEG`], its
//! gain margin below [`MIN_GAIN_MARGIN`], its peak sensitivity above
//! [`MAX_SENSITIVITY_PEAK`], or when the sampling is slow for the
//! crossover, `ω_gc·T_s >` [`MAX_CROSSOVER_TIMES_TS`] (Åström &
//! Wittenmark's rule of thumb `ω_gc·h ≈ 0.15–0.5`; at 0.5 the hold alone
//! costs `ω_gc·T_s/2 ≈ 14°` of phase margin).
//!
//! # References
//! K. J. Åström, B. Wittenmark, *Computer-Controlled Systems: Theory and
//! Design*, 3rd ed., Prentice Hall 1997 (the rule of thumb for the
//! sampling interval of a discretised continuous-time controller).

use ehvs_core::pid::PidGains;
use ehvs_lti::{
    BodeData, Complex64, HinfOptions, Margins, Poly, Tf, bode, hinf_norm_tf, log_grid_per_decade,
    margins,
};

use super::DesignError;
use super::check::{DesignCheck, NormAt, check_design};
use super::closed_loop::{complementary_sensitivity, pid_numerator, sensitivity};
use super::sampled::{SampledLoop, SampledSpec};
use super::weights::Weights;

/// Phase margin below which the sampled loop gets a warning, degrees.
pub const MIN_PHASE_MARGIN_DEG: f64 = 30.0;
/// Gain margin (factor) below which the sampled loop gets a warning (6 dB).
pub const MIN_GAIN_MARGIN: f64 = 2.0;
/// Peak sensitivity `‖S_d‖∞` above which the sampled loop gets a warning
/// (6 dB: the Nyquist curve comes within 0.5 of −1).
pub const MAX_SENSITIVITY_PEAK: f64 = 2.0;
/// Largest `ω_gc·T_s` before the sampling counts as slow.
pub const MAX_CROSSOVER_TIMES_TS: f64 = 0.5;

/// The continuous-time analysis of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopAnalysis {
    /// Poles, `‖W_S S‖∞`, `‖W_T T‖∞`, feasibility.
    pub check: DesignCheck,
    /// Margins of `L = P·K` (`None` fields: no crossover, infinite margin;
    /// `None` altogether if `L` is improper, a biproper plant with
    /// `kd ≠ 0`, or identically zero).
    pub margins: Option<Margins>,
    /// `‖S‖∞` (peak sensitivity `Ms`), when stable.
    pub s_peak: Option<NormAt>,
    /// `‖T‖∞` (peak complementary sensitivity `Mt`), when stable.
    pub t_peak: Option<NormAt>,
}

/// Analyses the design `gains` on `plant` with the weights `w`.
///
/// # Errors
/// As [`check_design`].
///
/// # Example
/// ```
/// use ehvs::core::pid::PidGains;
/// use ehvs::design::analysis::analyze;
/// use ehvs::design::weights::Weights;
/// use ehvs::lti::Tf;
/// let p = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445])?;
/// let a = analyze(&p, &PidGains::PAPER, &Weights::paper(), 1e-9)?;
/// assert!((a.check.max_pole_re - -0.676993735267).abs() < 1e-11);
/// assert!(a.margins.unwrap().phase_margin_deg.unwrap() > 60.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn analyze(
    plant: &Tf,
    gains: &PidGains,
    w: &Weights,
    margin: f64,
) -> Result<LoopAnalysis, DesignError> {
    let check = check_design(plant, gains, w, margin)?;
    let l = Tf::new(
        plant.num() * &pid_numerator(gains),
        &Poly::s() * plant.den(),
    );
    let margins = match l {
        // L ≡ 0 (all gains zero) has no crossover at all.
        Ok(l) if !l.num().is_zero() => Some(margins(&l)?),
        _ => None,
    };
    let (s_peak, t_peak) = if check.stable {
        let opts = HinfOptions::default();
        let s = sensitivity(plant, gains)?;
        let t = complementary_sensitivity(plant, gains)?;
        (
            Some(NormAt::from(hinf_norm_tf(&s, &opts)?)),
            Some(NormAt::from(hinf_norm_tf(&t, &opts)?)),
        )
    } else {
        (None, None)
    };
    Ok(LoopAnalysis {
        check,
        margins,
        s_peak,
        t_peak,
    })
}

/// A reason to distrust the sampled loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum SamplingWarning {
    /// The sampled loop is not certified stable: a discrete closed-loop
    /// pole lies on or outside the unit circle, or within rounding of it.
    Unstable {
        /// Largest pole modulus.
        max_pole_abs: f64,
    },
    /// The phase margin is below [`MIN_PHASE_MARGIN_DEG`].
    LowPhaseMargin {
        /// Continuous-time phase margin, degrees (`None`: infinite).
        continuous_deg: Option<f64>,
        /// Sampled-loop phase margin, degrees.
        discrete_deg: f64,
    },
    /// The gain margin is below [`MIN_GAIN_MARGIN`].
    LowGainMargin {
        /// Continuous-time gain margin (`None`: infinite).
        continuous: Option<f64>,
        /// Sampled-loop gain margin.
        discrete: f64,
    },
    /// `‖S_d‖∞` exceeds [`MAX_SENSITIVITY_PEAK`].
    HighSensitivityPeak {
        /// Continuous-time `‖S‖∞` (`None` if unstable).
        continuous: Option<f64>,
        /// Sampled-loop `‖S_d‖∞`.
        discrete: f64,
    },
    /// `ω_gc·T_s` exceeds [`MAX_CROSSOVER_TIMES_TS`].
    SlowSampling {
        /// Gain-crossover frequency of the sampled loop, rad/s.
        w_gc_rad_s: f64,
        /// `ω_gc·T_s`.
        w_gc_times_ts: f64,
    },
}

impl std::fmt::Display for SamplingWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let opt =
            |v: Option<f64>, unit: &str| v.map_or("inf".to_owned(), |x| format!("{x:.4}{unit}"));
        match *self {
            Self::Unstable { max_pole_abs } => write!(
                f,
                "sampling loses stability: the sampled loop is not certified stable (largest pole |z| = {max_pole_abs:.6})"
            ),
            Self::LowPhaseMargin {
                continuous_deg,
                discrete_deg,
            } => write!(
                f,
                "sampled phase margin {discrete_deg:.2} deg is below {MIN_PHASE_MARGIN_DEG} deg (continuous: {})",
                opt(continuous_deg, " deg")
            ),
            Self::LowGainMargin {
                continuous,
                discrete,
            } => write!(
                f,
                "sampled gain margin {:.2} dB is below {:.2} dB (continuous: {})",
                20.0 * discrete.log10(),
                20.0 * MIN_GAIN_MARGIN.log10(),
                continuous.map_or("inf".to_owned(), |g| format!("{:.2} dB", 20.0 * g.log10()))
            ),
            Self::HighSensitivityPeak {
                continuous,
                discrete,
            } => write!(
                f,
                "sampled peak sensitivity ||S_d|| = {discrete:.4} exceeds {MAX_SENSITIVITY_PEAK} (continuous: {})",
                opt(continuous, "")
            ),
            Self::SlowSampling {
                w_gc_rad_s,
                w_gc_times_ts,
            } => write!(
                f,
                "sampling is slow for the crossover: w_gc*Ts = {w_gc_times_ts:.3} > {MAX_CROSSOVER_TIMES_TS} (w_gc = {w_gc_rad_s:.4} rad/s)"
            ),
        }
    }
}

/// The sampled-data check of a design (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct SampledDataCheck {
    /// Sample time, s.
    pub ts_s: f64,
    /// Derivative filter time constant of the discrete PID, s.
    pub tau_f_s: f64,
    /// `P_d(z)`, the ZOH discretisation of the plant.
    pub plant_z: Tf,
    /// `K_d(z)`, the discrete PID.
    pub controller_z: Tf,
    /// Discrete closed-loop poles, largest modulus first.
    pub poles_z: Vec<Complex64>,
    /// Largest pole modulus.
    pub max_pole_abs: f64,
    /// `ln(max |z|)/T_s`, rad/s: the continuous-time real part the slowest
    /// discrete pole corresponds to (compare with `max Re λ`).
    pub equivalent_max_pole_re: f64,
    /// Whether every pole has `|z| < 1`, certified by the interval
    /// Schur–Cohn test ([`ehvs_lti::schur_stability`]).
    pub stable: bool,
    /// Margins of `L_d = P_d·K_d`.
    pub margins: Margins,
    /// `‖S_d‖∞` over `[0, π/T_s]`, when stable.
    pub s_peak: Option<NormAt>,
    /// `‖T_d‖∞` over `[0, π/T_s]`, when stable.
    pub t_peak: Option<NormAt>,
    /// Everything that looks wrong, in the order of [`SamplingWarning`].
    pub warnings: Vec<SamplingWarning>,
}

/// Closes the loop in discrete time at `ts_s` with the rig's discrete PID
/// (derivative filter `tau_f_s`, default `T_s/10`) and compares with the
/// continuous analysis `cont`.
///
/// # Errors
/// [`DesignError::InvalidParameter`] for a sample time or filter constant
/// the PID rejects (or non-finite gains); [`DesignError::Lti`] from the
/// discretisation, root or norm computations.
///
/// # Example
/// ```
/// use ehvs::core::pid::PidGains;
/// use ehvs::design::analysis::{analyze, sampled_data_check};
/// use ehvs::design::weights::Weights;
/// use ehvs::lti::Tf;
/// let p = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445])?;
/// let a = analyze(&p, &PidGains::PAPER, &Weights::paper(), 1e-9)?;
/// let d = sampled_data_check(&p, &PidGains::PAPER, 0.1, None, &a)?;
/// assert!(d.stable && d.max_pole_abs < 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn sampled_data_check(
    plant: &Tf,
    gains: &PidGains,
    ts_s: f64,
    tau_f_s: Option<f64>,
    cont: &LoopAnalysis,
) -> Result<SampledDataCheck, DesignError> {
    let spec = SampledSpec {
        tau_f_s,
        ..SampledSpec::new(ts_s)
    };
    sampled_data_check_spec(plant, gains, spec, cont)
}

/// [`sampled_data_check`] for any [`SampledSpec`] (delay, integral rule,
/// loop-gain factor).
///
/// # Errors
/// As [`sampled_data_check`].
pub fn sampled_data_check_spec(
    plant: &Tf,
    gains: &PidGains,
    spec: SampledSpec,
    cont: &LoopAnalysis,
) -> Result<SampledDataCheck, DesignError> {
    let ts_s = spec.ts_s;
    let lp = SampledLoop::new(plant, spec)?;
    let cl = lp.closed_loop(gains)?;
    let st = lp.stability(gains)?;
    let stable = st.is_stable();
    let max_pole_abs = st.max_pole_abs;
    let margins = margins(&cl.loop_z)?;
    let (s_peak, t_peak) = if stable {
        let opts = HinfOptions::default();
        (
            Some(NormAt::from(hinf_norm_tf(&cl.s_d, &opts)?)),
            Some(NormAt::from(hinf_norm_tf(&cl.t_d, &opts)?)),
        )
    } else {
        (None, None)
    };
    let mut warnings = Vec::new();
    let cm = cont.margins.unwrap_or(Margins {
        gain_margin: None,
        phase_margin_deg: None,
        w_gc_rad_s: None,
        w_pc_rad_s: None,
    });
    if !stable {
        warnings.push(SamplingWarning::Unstable { max_pole_abs });
    }
    if let Some(pm) = margins.phase_margin_deg
        && pm < MIN_PHASE_MARGIN_DEG
    {
        warnings.push(SamplingWarning::LowPhaseMargin {
            continuous_deg: cm.phase_margin_deg,
            discrete_deg: pm,
        });
    }
    if let Some(gm) = margins.gain_margin
        && gm < MIN_GAIN_MARGIN
    {
        warnings.push(SamplingWarning::LowGainMargin {
            continuous: cm.gain_margin,
            discrete: gm,
        });
    }
    if let Some(s) = s_peak
        && s.value > MAX_SENSITIVITY_PEAK
    {
        warnings.push(SamplingWarning::HighSensitivityPeak {
            continuous: cont.s_peak.map(|n| n.value),
            discrete: s.value,
        });
    }
    if let Some(wgc) = margins.w_gc_rad_s
        && wgc * ts_s > MAX_CROSSOVER_TIMES_TS
    {
        warnings.push(SamplingWarning::SlowSampling {
            w_gc_rad_s: wgc,
            w_gc_times_ts: wgc * ts_s,
        });
    }
    Ok(SampledDataCheck {
        ts_s,
        tau_f_s: lp.pid(gains)?.tau_f_s(),
        plant_z: lp.plant_z().clone(),
        controller_z: cl.controller_z,
        equivalent_max_pole_re: st.max_pole_ln_over_ts,
        poles_z: st.poles_z,
        max_pole_abs,
        stable,
        margins,
        s_peak,
        t_peak,
        warnings,
    })
}

/// Bode data of the closed loop and the bounds the weights put on it
/// (Figure 13): `|S|`, `|T|` against `|1/W_S|`, `|1/W_T|`.
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivityBode {
    /// Frequencies, rad/s.
    pub w_rad_s: Vec<f64>,
    /// `S(jω)`: magnitude (dB) and unwrapped phase (degrees).
    pub s: BodeData,
    /// `T(jω)`: magnitude (dB) and unwrapped phase (degrees).
    pub t: BodeData,
    /// `20·log10|1/W_S(jω)|`, dB: the bound `|S|` must stay below.
    pub inv_ws_db: Vec<f64>,
    /// `20·log10|1/W_T(jω)|`, dB: the bound `|T|` must stay below.
    pub inv_wt_db: Vec<f64>,
}

/// The default frequency grid of [`sensitivity_bode`]: 50 points per decade
/// from `N1·ωc/100` to `100·ωc/N2`.
#[must_use]
pub fn default_bode_grid(w: &Weights) -> Vec<f64> {
    let b = w.bounds();
    let wc = w.cutoff_rad_s();
    log_grid_per_decade(b.n1 * wc / 100.0, 100.0 * wc / b.n2, 50)
}

/// Bode data of `S`, `T`, `1/W_S`, `1/W_T` on `w_rad_s` (Figure 13).
///
/// # Errors
/// [`DesignError::Lti`] for an ill-posed loop or a frequency that is
/// negative or not finite.
pub fn sensitivity_bode(
    plant: &Tf,
    gains: &PidGains,
    w: &Weights,
    w_rad_s: &[f64],
) -> Result<SensitivityBode, DesignError> {
    let s = bode(&sensitivity(plant, gains)?, w_rad_s)?;
    let t = bode(&complementary_sensitivity(plant, gains)?, w_rad_s)?;
    let inv_db = |tf: &Tf| -> Vec<f64> {
        w_rad_s
            .iter()
            .map(|&om| -20.0 * tf.freq_response(om).norm().log10())
            .collect()
    };
    Ok(SensitivityBode {
        w_rad_s: w_rad_s.to_vec(),
        inv_ws_db: inv_db(w.ws()),
        inv_wt_db: inv_db(w.wt()),
        s,
        t,
    })
}
