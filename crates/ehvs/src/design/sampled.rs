//! Constraints (24)–(25) certified on the loop that actually runs: the
//! sampled loop of the ehvs-core discrete PID and the zero-order-hold
//! plant, judged with the continuous weights at the physical frequency
//! (issue 14, items 1 and 6).
//!
//! # The loop
//! With sample time `T` (`ts_s`):
//! * plant: `P_d(z) = N_P/D_P`, the ZOH discretisation of `P(s)`
//!   ([`ehvs_lti::c2d()`], [`C2dMethod::Zoh`]: exact for the held command);
//! * controller: `K_d(z) = N_K/D_K` of [`Pid::discrete_tf`], the transfer
//!   function of the recursion [`Pid::step`] runs (integral rule
//!   [`Integrator`], derivative by backward Euler through the filter `τ_f`,
//!   default `T/10`);
//! * `g_v`, the loop-gain factor of the structure ([`structure_loop_gain`]):
//!   `K` is designed on `P_n`, from the inverse model's input to the flow;
//!   the parallel and PID-only structures add `k_v·u` volts after the
//!   inverse model, which the plant sees as `(k_v/s_inv)·u` at the model's
//!   input, `s_inv = dΦ̂⁻¹/dr` the slope along the reference run. So
//!   `g_v = k_v/s_inv` (1 when `k_v` is that slope, and in the cascade);
//! * `K` samples of delay (`delay_samples`): `z^{−K}` in the loop.
//!
//! ```text
//! L_d = g_v N_K N_P / (z^K D_K D_P),   χ(z) = z^K D_K D_P + g_v N_K N_P,
//! S_d = z^K D_K D_P / χ,               T_d = g_v N_K N_P / χ.
//! ```
//!
//! # The certificate
//! `‖W_S S_d‖ = sup_{0<ω<π/T} |W_S(jω) S_d(e^{jωT})|` and the same for
//! `W_T T_d`, by [`ehvs_lti::weighted_sampled_sup`] (branch and bound with
//! interval Taylor bounds; what is exact and what is bounded is stated
//! there). Closed-loop stability is decided on `χ` by the interval
//! Schur–Cohn test ([`ehvs_lti::schur_stability`]), not by computed roots;
//! the roots give the reported `|z|max` and `ln|z|max / T` (the decay rate
//! comparable with the continuous `max Re λ`).
//!
//! The norms are only defined for a stable loop; an unstable or undecided
//! loop has no norms (`∞`) and is not feasible.
//!
//! # For the tuner (item 6)
//! [`SampledLoop::gamma`] returns `γ = max(‖W_S S_d‖, ‖W_T T_d‖)` with its
//! certified bounds (`+∞` for a loop that is not certified stable), the
//! quantity a min-max search minimises; [`SampledLoop::gamma_estimate`] is
//! the same without the certificates of the norms, for the inner loop of
//! a search. [`max_feasible_ts`] searches the largest sample time at which
//! given gains meet both constraints.

use ehvs_core::pid::{Integrator, Pid, PidError, PidGains};
use ehvs_core::structure::StructureKind;
use ehvs_lti::{
    C2dMethod, Complex64, Discretize, LtiError, Poly, SchurStability, SupBound, SupOptions, Tf,
    WeightedSampled, schur_stability, weighted_sampled_sup,
};

use super::DesignError;
use super::check::{DesignCheck, check_design};
use super::closed_loop::check_plant;
use super::weights::Weights;

/// Largest delay accepted, samples.
pub const MAX_DELAY_SAMPLES: u32 = 16;

/// How the loop runs: sample time, delay, the PID's discretisation and the
/// structure's loop-gain factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledSpec {
    /// Sample time `T`, s.
    pub ts_s: f64,
    /// Samples of computation or transport delay `K` (`z^{−K}` in the
    /// loop), at most [`MAX_DELAY_SAMPLES`].
    pub delay_samples: u32,
    /// Derivative filter time constant `τ_f`, s; `None`: the PID's default
    /// `T/10` ([`ehvs_core::pid::DEFAULT_TAU_F_FRACTION`]).
    pub tau_f_s: Option<f64>,
    /// Discretisation of the integral.
    pub integrator: Integrator,
    /// Loop-gain factor `g_v` (dimensionless, > 0): `k_v` over the inverse
    /// model's slope for the parallel and PID-only structures, 1 for the
    /// cascade (see [`structure_loop_gain`]).
    pub loop_gain: f64,
}

impl SampledSpec {
    /// The loop at `ts_s` as `ehvs run` builds it by default: no delay,
    /// `τ_f = T/10`, Tustin integral, `g_v = 1`.
    #[must_use]
    pub fn new(ts_s: f64) -> Self {
        Self {
            ts_s,
            delay_samples: 0,
            tau_f_s: None,
            integrator: Integrator::Tustin,
            loop_gain: 1.0,
        }
    }

    /// The same loop at another sample time (`τ_f` kept if explicit).
    #[must_use]
    pub fn with_ts(self, ts_s: f64) -> Self {
        Self { ts_s, ..self }
    }

    fn validate(&self) -> Result<(), DesignError> {
        if !(self.ts_s.is_finite() && self.ts_s > 0.0) {
            return Err(DesignError::InvalidParameter {
                name: "ts (s)",
                value: self.ts_s,
                requirement: "finite and > 0",
            });
        }
        if self.delay_samples > MAX_DELAY_SAMPLES {
            return Err(DesignError::InvalidParameter {
                name: "delay_samples",
                value: f64::from(self.delay_samples),
                requirement: "at most 16",
            });
        }
        if let Some(t) = self.tau_f_s
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(DesignError::InvalidParameter {
                name: "tau_f (s)",
                value: t,
                requirement: "finite and >= 0",
            });
        }
        if !(self.loop_gain.is_finite() && self.loop_gain > 0.0) {
            return Err(DesignError::InvalidParameter {
                name: "loop_gain",
                value: self.loop_gain,
                requirement: "finite and > 0 (k_v over the inverse model's slope)",
            });
        }
        Ok(())
    }
}

/// The loop-gain factor `g_v` a structure puts in front of the PID's
/// output, as the plant `P_n` sees it (module docs): `None` for
/// feedforward only (no feedback loop), 1 for the cascade, and
/// `kv_v_per_lpm / slope_v_per_lpm` for the parallel and PID-only
/// structures, with `slope_v_per_lpm` the inverse model's slope `dΦ̂⁻¹/dr`
/// along the reference run.
#[must_use]
pub fn structure_loop_gain(
    kind: StructureKind,
    kv_v_per_lpm: f64,
    slope_v_per_lpm: f64,
) -> Option<f64> {
    match kind {
        StructureKind::FeedforwardOnly => None,
        StructureKind::Cascade => Some(1.0),
        StructureKind::Parallel | StructureKind::PidOnly => Some(kv_v_per_lpm / slope_v_per_lpm),
    }
}

/// The polynomials of the sampled loop for one set of gains (module docs),
/// highest power of `z` first.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledClosedLoop {
    /// `K_d(z)`, the discrete PID (without `g_v` and delay).
    pub controller_z: Tf,
    /// `χ(z) = z^K D_K D_P + g_v N_K N_P`.
    pub char_poly: Poly,
    /// `S_d = z^K D_K D_P / χ`.
    pub s_d: Tf,
    /// `T_d = g_v N_K N_P / χ`.
    pub t_d: Tf,
    /// `L_d = g_v N_K N_P / (z^K D_K D_P)`.
    pub loop_z: Tf,
}

/// Stability of the sampled loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledStability {
    /// The interval Schur–Cohn verdict on `χ`.
    pub verdict: SchurStability,
    /// Closed-loop poles (roots of `χ`), largest modulus first.
    pub poles_z: Vec<Complex64>,
    /// `|z|max`, the largest pole modulus (from the roots).
    pub max_pole_abs: f64,
    /// `ln(|z|max)/T`, 1/s: the continuous-time real part the slowest pole
    /// corresponds to (compare with the continuous `max Re λ`).
    pub max_pole_ln_over_ts: f64,
}

impl SampledStability {
    /// Whether the loop is certified stable.
    #[must_use]
    pub fn is_stable(&self) -> bool {
        self.verdict == SchurStability::Stable
    }
}

/// Where the continuous-time peaks of (24)–(25) lie relative to the
/// Nyquist frequency: a continuous peak above `π/T` is a constraint the
/// sampled loop cannot see as designed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContinuousPeaks {
    /// Peak of `|W_S S|` of the continuous loop, rad/s (`∞`: at ω → ∞).
    pub ws_s_peak_rad_s: f64,
    /// Peak of `|W_T T|` of the continuous loop, rad/s.
    pub wt_t_peak_rad_s: f64,
    /// `ws_s_peak_rad_s > π/T`.
    pub ws_s_above_nyquist: bool,
    /// `wt_t_peak_rad_s > π/T`.
    pub wt_t_above_nyquist: bool,
}

/// Constraints (24)–(25) on the sampled loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledCheck {
    /// The loop checked.
    pub spec: SampledSpec,
    /// The gains checked.
    pub gains: PidGains,
    /// `τ_f` of the discrete PID actually used, s.
    pub tau_f_s: f64,
    /// `π/T`, rad/s.
    pub nyquist_rad_s: f64,
    /// Closed-loop stability of the sampled loop.
    pub stability: SampledStability,
    /// `‖W_S S_d‖` over `0 < ω < π/T`, certified; `None` unless stable.
    pub ws_s: Option<SupBound>,
    /// `‖W_T T_d‖` over `0 < ω < π/T`, certified; `None` unless stable.
    pub wt_t: Option<SupBound>,
    /// The level both certified upper bounds must not exceed: `1 − margin`.
    pub limit: f64,
    /// Certified stable and both upper bounds `<= limit`.
    pub feasible: bool,
    /// The continuous loop's peaks against `π/T` (filled by
    /// [`sampled_check`]; `None` from [`SampledLoop::check`] or when the
    /// continuous loop is unstable).
    pub continuous: Option<ContinuousPeaks>,
}

impl SampledCheck {
    /// `‖W_S S_d‖` (the certified lower bound, within `tol` of the norm);
    /// `+∞` unless the loop is stable.
    #[must_use]
    pub fn ws_s_hinf(&self) -> f64 {
        self.ws_s.map_or(f64::INFINITY, |n| n.value)
    }

    /// `‖W_T T_d‖`, as [`SampledCheck::ws_s_hinf`].
    #[must_use]
    pub fn wt_t_hinf(&self) -> f64 {
        self.wt_t.map_or(f64::INFINITY, |n| n.value)
    }

    /// Frequency of the `W_S S_d` peak, rad/s (`None` unless stable).
    #[must_use]
    pub fn ws_s_peak_rad_s(&self) -> Option<f64> {
        self.ws_s.map(|n| n.peak_rad_s)
    }

    /// Frequency of the `W_T T_d` peak, rad/s (`None` unless stable).
    #[must_use]
    pub fn wt_t_peak_rad_s(&self) -> Option<f64> {
        self.wt_t.map(|n| n.peak_rad_s)
    }
}

/// Which constraint is the larger (binding) one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Binding {
    /// (24), `‖W_S S_d‖`.
    Sensitivity,
    /// (25), `‖W_T T_d‖`.
    Complementary,
}

/// `γ = max(‖W_S S_d‖, ‖W_T T_d‖)` of one set of gains, certified: the
/// min-max objective of an infeasible spec (item 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledGamma {
    /// Proven lower bound of `γ` (`+∞` unless stable).
    pub value: f64,
    /// Proven upper bound of `γ` (`+∞` unless stable).
    pub upper_bound: f64,
    /// The constraint that attains the maximum (`None` unless stable).
    pub binding: Option<Binding>,
    /// `|z|max` of the sampled loop.
    pub max_pole_abs: f64,
    /// Whether the loop is certified stable.
    pub stable: bool,
}

/// `γ` and `|z|max` of one set of gains without the certificate of the
/// norms ([`SampledLoop::gamma_estimate`]); stability is still certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GammaEstimate {
    /// `max(|W_S S_d|, |W_T T_d|)` at the best points found (binary64; a
    /// lower bound up to rounding; `+∞` unless stable).
    pub value: f64,
    /// The constraint that attains it (`None` unless stable).
    pub binding: Option<Binding>,
    /// `|z|max` of the sampled loop.
    pub max_pole_abs: f64,
    /// Whether the loop is certified stable.
    pub stable: bool,
}

/// The sampled loop of one plant at one [`SampledSpec`], prepared once
/// (the ZOH discretisation) and evaluated for any gains.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLoop {
    spec: SampledSpec,
    plant_z: Tf,
}

impl SampledLoop {
    /// Discretises `plant` (continuous, proper, nonzero) at `spec.ts_s`.
    ///
    /// # Errors
    /// [`DesignError::InvalidPlant`], [`DesignError::InvalidParameter`] for
    /// a spec out of range, [`DesignError::Lti`] from the discretisation.
    ///
    /// # Example
    /// ```
    /// use ehvs::core::pid::PidGains;
    /// use ehvs::design::check::DEFAULT_MARGIN;
    /// use ehvs::design::closed_loop::paper_plant;
    /// use ehvs::design::sampled::{SampledLoop, SampledSpec};
    /// use ehvs::design::weights::Weights;
    /// use ehvs::lti::SupOptions;
    /// let lp = SampledLoop::new(&paper_plant(), SampledSpec::new(0.1))?;
    /// let c = lp.check(&PidGains::PAPER, &Weights::paper(), DEFAULT_MARGIN, &SupOptions::default())?;
    /// // The issue's measurement: (24) is violated by 10 % at 5.0 rad/s.
    /// assert!((c.ws_s_hinf() - 1.1052085).abs() < 1e-6 && !c.feasible);
    /// assert!((c.ws_s_peak_rad_s().unwrap() - 5.007).abs() < 1e-3);
    /// # Ok::<(), ehvs::design::DesignError>(())
    /// ```
    pub fn new(plant: &Tf, spec: SampledSpec) -> Result<Self, DesignError> {
        check_plant(plant)?;
        spec.validate()?;
        let plant_z = plant.c2d(spec.ts_s, C2dMethod::Zoh)?;
        Ok(Self { spec, plant_z })
    }

    /// The spec.
    #[must_use]
    pub fn spec(&self) -> &SampledSpec {
        &self.spec
    }

    /// `P_d(z)`, the ZOH discretisation of the plant.
    #[must_use]
    pub fn plant_z(&self) -> &Tf {
        &self.plant_z
    }

    /// `π/T`, rad/s.
    #[must_use]
    pub fn nyquist_rad_s(&self) -> f64 {
        std::f64::consts::PI / self.spec.ts_s
    }

    /// The ehvs-core PID exactly as the loop runs it.
    ///
    /// # Errors
    /// [`DesignError::InvalidParameter`] for gains (or a `τ_f`) the PID
    /// rejects.
    pub fn pid(&self, gains: &PidGains) -> Result<Pid, DesignError> {
        let mut pid = Pid::new(*gains, self.spec.ts_s).map_err(pid_error)?;
        if let Some(t) = self.spec.tau_f_s {
            pid = pid.with_tau_f(t).map_err(pid_error)?;
        }
        pid.with_integrator(self.spec.integrator).map_err(pid_error)
    }

    /// The loop's polynomials and closed-loop transfer functions.
    ///
    /// # Errors
    /// As [`SampledLoop::pid`]; [`DesignError::Lti`]
    /// ([`LtiError::IllPosedFeedback`] if `χ` loses its leading term, a
    /// biproper plant with a derivative).
    pub fn closed_loop(&self, gains: &PidGains) -> Result<SampledClosedLoop, DesignError> {
        let (kn, kd) = self.pid(gains)?.discrete_tf();
        let ts = self.spec.ts_s;
        let controller_z = Tf::discrete(kn.to_vec(), kd.to_vec(), ts)?;
        let mut delay = vec![0.0; self.spec.delay_samples as usize + 1];
        delay[0] = 1.0;
        let delay = Poly::new(delay);
        let ln = (controller_z.num() * self.plant_z.num()).scale(self.spec.loop_gain);
        let ld = &(controller_z.den() * self.plant_z.den()) * &delay;
        let char_poly = &ld + &ln;
        let ill = |e: LtiError| match e {
            LtiError::Improper { .. } | LtiError::ZeroDenominator => {
                DesignError::Lti(LtiError::IllPosedFeedback)
            }
            other => DesignError::Lti(other),
        };
        let s_d = Tf::discrete(ld.clone(), char_poly.clone(), ts).map_err(ill)?;
        let t_d = Tf::discrete(ln.clone(), char_poly.clone(), ts).map_err(ill)?;
        let loop_z = Tf::discrete(ln, ld, ts).map_err(ill)?;
        Ok(SampledClosedLoop {
            controller_z,
            char_poly,
            s_d,
            t_d,
            loop_z,
        })
    }

    /// Stability of the closed loop `χ` (Schur–Cohn verdict, poles).
    ///
    /// # Errors
    /// As [`SampledLoop::closed_loop`], and [`DesignError::Lti`] if the
    /// root finder fails.
    pub fn stability(&self, gains: &PidGains) -> Result<SampledStability, DesignError> {
        let cl = self.closed_loop(gains)?;
        self.stability_of(&cl.char_poly)
    }

    fn stability_of(&self, char_poly: &Poly) -> Result<SampledStability, DesignError> {
        let verdict = schur_stability(char_poly)?;
        let mut poles_z = char_poly.roots()?;
        poles_z.sort_by(|a, b| b.norm().total_cmp(&a.norm()).then(b.im.total_cmp(&a.im)));
        let max_pole_abs = poles_z.first().map_or(0.0, |p| p.norm());
        Ok(SampledStability {
            verdict,
            max_pole_ln_over_ts: max_pole_abs.ln() / self.spec.ts_s,
            poles_z,
            max_pole_abs,
        })
    }

    /// Checks (24)–(25) on the sampled loop at `1 − margin` (see the
    /// module docs). [`SampledCheck::continuous`] is left `None`.
    ///
    /// # Errors
    /// [`DesignError::InvalidParameter`] for a margin outside `[0, 1)` or
    /// gains the PID rejects; [`DesignError::Lti`] from the loop, the
    /// roots or the suprema.
    pub fn check(
        &self,
        gains: &PidGains,
        w: &Weights,
        margin: f64,
        opts: &SupOptions,
    ) -> Result<SampledCheck, DesignError> {
        check_margin(margin)?;
        let cl = self.closed_loop(gains)?;
        let stability = self.stability_of(&cl.char_poly)?;
        let (ws_s, wt_t) = if stability.is_stable() {
            (
                Some(weighted_sampled_sup(w.ws(), &cl.s_d, opts)?),
                Some(weighted_sampled_sup(w.wt(), &cl.t_d, opts)?),
            )
        } else {
            (None, None)
        };
        let limit = 1.0 - margin;
        let feasible = stability.is_stable()
            && ws_s.is_some_and(|n| n.upper_bound <= limit)
            && wt_t.is_some_and(|n| n.upper_bound <= limit);
        Ok(SampledCheck {
            spec: self.spec,
            gains: *gains,
            tau_f_s: self.pid(gains)?.tau_f_s(),
            nyquist_rad_s: self.nyquist_rad_s(),
            stability,
            ws_s,
            wt_t,
            limit,
            feasible,
            continuous: None,
        })
    }

    /// `γ = max(‖W_S S_d‖, ‖W_T T_d‖)`, certified (`+∞` unless the loop
    /// is certified stable).
    ///
    /// # Errors
    /// As [`SampledLoop::check`].
    ///
    /// # Example
    /// ```
    /// use ehvs::core::pid::PidGains;
    /// use ehvs::design::closed_loop::paper_plant;
    /// use ehvs::design::sampled::{Binding, SampledLoop, SampledSpec};
    /// use ehvs::design::weights::Weights;
    /// use ehvs::lti::SupOptions;
    /// let lp = SampledLoop::new(&paper_plant(), SampledSpec::new(0.1))?;
    /// let g = lp.gamma(&PidGains::PAPER, &Weights::paper(), &SupOptions::default())?;
    /// assert_eq!(g.binding, Some(Binding::Sensitivity));
    /// assert!(g.value <= g.upper_bound && g.upper_bound < 1.10521);
    /// # Ok::<(), ehvs::design::DesignError>(())
    /// ```
    pub fn gamma(
        &self,
        gains: &PidGains,
        w: &Weights,
        opts: &SupOptions,
    ) -> Result<SampledGamma, DesignError> {
        let (cl, stable, max_pole_abs) = self.closed_loop_checked(gains)?;
        if !stable {
            return Ok(SampledGamma {
                value: f64::INFINITY,
                upper_bound: f64::INFINITY,
                binding: None,
                max_pole_abs,
                stable: false,
            });
        }
        let s = weighted_sampled_sup(w.ws(), &cl.s_d, opts)?;
        let t = weighted_sampled_sup(w.wt(), &cl.t_d, opts)?;
        let binding = if s.value >= t.value {
            Binding::Sensitivity
        } else {
            Binding::Complementary
        };
        Ok(SampledGamma {
            value: s.value.max(t.value),
            upper_bound: s.upper_bound.max(t.upper_bound),
            binding: Some(binding),
            max_pole_abs,
            stable: true,
        })
    }
}

impl SampledLoop {
    /// [`SampledLoop::gamma`] without the certificates of the two norms
    /// ([`WeightedSampled::estimate`]: a grid and Brent refinement, about
    /// a tenth of the cost): for the inner loop of a min-max search, whose
    /// result is then certified with [`SampledLoop::gamma`].
    ///
    /// # Errors
    /// As [`SampledLoop::gamma`].
    pub fn gamma_estimate(
        &self,
        gains: &PidGains,
        w: &Weights,
    ) -> Result<GammaEstimate, DesignError> {
        let n = self.norms_estimate(gains, w)?;
        let binding = n.stable.then_some(if n.ws_s >= n.wt_t {
            Binding::Sensitivity
        } else {
            Binding::Complementary
        });
        Ok(GammaEstimate {
            value: n.ws_s.max(n.wt_t),
            binding,
            max_pole_abs: n.max_pole_abs,
            stable: n.stable,
        })
    }
}

/// Both sampled norms of one set of gains, uncertified
/// ([`SampledLoop::norms_estimate`]); stability is still certified.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormsEstimate {
    /// `|W_S S_d|` at the best point found (`+∞` unless stable).
    pub ws_s: f64,
    /// `|W_T T_d|` at the best point found (`+∞` unless stable).
    pub wt_t: f64,
    /// `|z|max` of the sampled loop.
    pub max_pole_abs: f64,
    /// Whether the loop is certified stable.
    pub stable: bool,
}

impl SampledLoop {
    /// The two norms of [`SampledLoop::gamma_estimate`] separately (a
    /// search that constrains one and minimises the other needs both).
    ///
    /// # Errors
    /// As [`SampledLoop::gamma`].
    pub fn norms_estimate(
        &self,
        gains: &PidGains,
        w: &Weights,
    ) -> Result<NormsEstimate, DesignError> {
        let (cl, stable, max_pole_abs) = self.closed_loop_checked(gains)?;
        if !stable {
            return Ok(NormsEstimate {
                ws_s: f64::INFINITY,
                wt_t: f64::INFINITY,
                max_pole_abs,
                stable: false,
            });
        }
        Ok(NormsEstimate {
            ws_s: WeightedSampled::new(w.ws(), &cl.s_d)?.estimate().value,
            wt_t: WeightedSampled::new(w.wt(), &cl.t_d)?.estimate().value,
            max_pole_abs,
            stable: true,
        })
    }
}

impl SampledLoop {
    /// The closed loop of `gains`, whether it is certified stable
    /// (interval Schur–Cohn), and `|z|max` from its roots.
    fn closed_loop_checked(
        &self,
        gains: &PidGains,
    ) -> Result<(SampledClosedLoop, bool, f64), DesignError> {
        let cl = self.closed_loop(gains)?;
        let stable = schur_stability(&cl.char_poly)? == SchurStability::Stable;
        let max_pole_abs = cl
            .char_poly
            .roots()?
            .iter()
            .fold(0.0_f64, |m, p| m.max(p.norm()));
        Ok((cl, stable, max_pole_abs))
    }
}

fn check_margin(margin: f64) -> Result<(), DesignError> {
    if margin.is_finite() && (0.0..1.0).contains(&margin) {
        Ok(())
    } else {
        Err(DesignError::InvalidParameter {
            name: "margin",
            value: margin,
            requirement: "in [0, 1)",
        })
    }
}

fn pid_error(e: PidError) -> DesignError {
    match e {
        PidError::InvalidSampleTime { ts_s } => DesignError::InvalidParameter {
            name: "ts (s)",
            value: ts_s,
            requirement: "finite and > 0",
        },
        PidError::InvalidTauF { tau_f_s } => DesignError::InvalidParameter {
            name: "tau_f (s)",
            value: tau_f_s,
            requirement: "finite and >= 0",
        },
        PidError::NonFiniteGain { name, value } => DesignError::InvalidParameter {
            name,
            value,
            requirement: "finite",
        },
        _ => DesignError::InvalidParameter {
            name: "PID gains",
            value: f64::INFINITY,
            requirement: "small enough for finite discrete coefficients at this sample time",
        },
    }
}

/// The continuous peaks of `cont` against the Nyquist frequency `π/ts_s`
/// (`None` if the continuous loop is unstable).
#[must_use]
pub fn continuous_peaks(cont: &DesignCheck, ts_s: f64) -> Option<ContinuousPeaks> {
    let nyq = std::f64::consts::PI / ts_s;
    match (cont.ws_s, cont.wt_t) {
        (Some(s), Some(t)) => Some(ContinuousPeaks {
            ws_s_peak_rad_s: s.peak_rad_s,
            wt_t_peak_rad_s: t.peak_rad_s,
            ws_s_above_nyquist: s.peak_rad_s > nyq,
            wt_t_above_nyquist: t.peak_rad_s > nyq,
        }),
        _ => None,
    }
}

/// The sampled check of `gains` on `plant` with weights `w`, with the
/// continuous loop's peaks compared with `π/T` (what `ehvs analyze --ts`
/// reports). Uses [`SupOptions::default`].
///
/// # Errors
/// As [`SampledLoop::new`], [`SampledLoop::check`] and [`check_design`].
pub fn sampled_check(
    plant: &Tf,
    gains: &PidGains,
    w: &Weights,
    spec: SampledSpec,
    margin: f64,
) -> Result<SampledCheck, DesignError> {
    let lp = SampledLoop::new(plant, spec)?;
    let mut c = lp.check(gains, w, margin, &SupOptions::default())?;
    let cont = check_design(plant, gains, w, margin)?;
    c.continuous = continuous_peaks(&cont, spec.ts_s);
    Ok(c)
}

/// The search of [`max_feasible_ts`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsSearch {
    /// Smallest sample time tried, s.
    pub ts_min_s: f64,
    /// Largest sample time tried, s.
    pub ts_max_s: f64,
    /// Points of the logarithmic grid over `[ts_min_s, ts_max_s]` (≥ 2).
    pub grid: usize,
    /// Relative width at which the bisection stops (`T_hi/T_lo − 1`).
    pub tol: f64,
    /// Maximum number of bisection steps.
    pub max_iter: usize,
}

impl Default for TsSearch {
    /// 1 ms to 1 s, 31 grid points (10 per decade), `tol = 1e-3`,
    /// `max_iter = 40`.
    fn default() -> Self {
        Self {
            ts_min_s: 1e-3,
            ts_max_s: 1.0,
            grid: 31,
            tol: 1e-3,
            max_iter: 40,
        }
    }
}

/// Why [`max_feasible_ts`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TsStop {
    /// The bracket `[ts_s, infeasible_above_s]` is narrower than `tol`.
    Converged,
    /// `max_iter` bisection steps.
    MaxIterations,
    /// Feasible at `ts_max_s` (the largest tried): the answer is at least it.
    FeasibleAtMax,
    /// Feasible at no grid point.
    NoneFeasible,
}

/// The largest feasible sample time found.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxTs {
    /// A sample time at which the spec is met (certified), s; `None` if
    /// none was found.
    pub ts_s: Option<f64>,
    /// The smallest sample time above `ts_s` found infeasible, s (`None`
    /// for [`TsStop::FeasibleAtMax`] and [`TsStop::NoneFeasible`]).
    pub infeasible_above_s: Option<f64>,
    /// Whether every grid point below `ts_s` was feasible too (feasibility
    /// is not monotone in `T`; this says whether it was on the grid).
    pub feasible_below_on_grid: bool,
    /// The check at `ts_s`.
    pub check: Option<SampledCheck>,
    /// Sampled checks computed.
    pub evaluations: usize,
    /// Why the search stopped.
    pub stop: TsStop,
}

/// The largest sample time at which `gains` meet (24)–(25) on the sampled
/// loop (`base` gives everything but `T`; an explicit `τ_f` stays fixed,
/// the default `T/10` follows `T`).
///
/// Feasibility is **not** monotone in `T` in general (the hold's phase lag
/// grows with `T`, but the filter, the delay `K·T` and the weights' shape
/// against `π/T` all move), so no bisection alone is sound. What is
/// searched: the logarithmic grid of `search.grid` points over
/// `[ts_min_s, ts_max_s]` is checked from the top; the largest feasible
/// grid point and the infeasible grid point above it bracket a
/// feasibility boundary, which bisection in `log T` narrows to
/// `search.tol`. The result is a certified-feasible `T` with an infeasible
/// `T` at most `tol` above it; a feasible region between coarser grid
/// points above could be missed, and `feasible_below_on_grid` says
/// whether every grid point below was feasible.
///
/// # Errors
/// [`DesignError::InvalidParameter`] for a search out of range; as
/// [`SampledLoop::new`] and [`SampledLoop::check`].
pub fn max_feasible_ts(
    plant: &Tf,
    gains: &PidGains,
    w: &Weights,
    base: SampledSpec,
    margin: f64,
    search: &TsSearch,
) -> Result<MaxTs, DesignError> {
    let bad = |name, value, requirement| DesignError::InvalidParameter {
        name,
        value,
        requirement,
    };
    if !(search.ts_min_s.is_finite() && search.ts_min_s > 0.0) {
        return Err(bad("ts_min (s)", search.ts_min_s, "finite and > 0"));
    }
    if !(search.ts_max_s.is_finite() && search.ts_max_s > search.ts_min_s) {
        return Err(bad("ts_max (s)", search.ts_max_s, "finite and > ts_min"));
    }
    if search.grid < 2 {
        return Err(bad("grid", search.grid as f64, "at least 2"));
    }
    if !(search.tol.is_finite() && search.tol > 0.0) {
        return Err(bad("tol", search.tol, "finite and > 0"));
    }
    let opts = SupOptions::default();
    let mut evaluations = 0;
    let mut run = |ts: f64| -> Result<SampledCheck, DesignError> {
        evaluations += 1;
        SampledLoop::new(plant, base.with_ts(ts))?.check(gains, w, margin, &opts)
    };
    let (l0, l1) = (search.ts_min_s.ln(), search.ts_max_s.ln());
    let n = search.grid;
    let grid: Vec<f64> = (0..n)
        .map(|i| {
            if i + 1 == n {
                search.ts_max_s
            } else {
                (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp()
            }
        })
        .collect();
    // From the top: the first feasible grid point.
    let mut found: Option<(usize, SampledCheck)> = None;
    for i in (0..n).rev() {
        let c = run(grid[i])?;
        if c.feasible {
            found = Some((i, c));
            break;
        }
    }
    let Some((i, mut best)) = found else {
        return Ok(MaxTs {
            ts_s: None,
            infeasible_above_s: None,
            feasible_below_on_grid: false,
            check: None,
            evaluations,
            stop: TsStop::NoneFeasible,
        });
    };
    let mut feasible_below_on_grid = true;
    for &t in grid[..i].iter().rev() {
        if !run(t)?.feasible {
            feasible_below_on_grid = false;
            break;
        }
    }
    if i + 1 == n {
        return Ok(MaxTs {
            ts_s: Some(grid[i]),
            infeasible_above_s: None,
            feasible_below_on_grid,
            check: Some(best),
            evaluations,
            stop: TsStop::FeasibleAtMax,
        });
    }
    let (mut lo, mut hi) = (grid[i], grid[i + 1]);
    let mut stop = TsStop::MaxIterations;
    for _ in 0..search.max_iter {
        if hi / lo - 1.0 <= search.tol {
            stop = TsStop::Converged;
            break;
        }
        let mid = (lo * hi).sqrt();
        let c = run(mid)?;
        if c.feasible {
            lo = mid;
            best = c;
        } else {
            hi = mid;
        }
    }
    if stop == TsStop::MaxIterations && hi / lo - 1.0 <= search.tol {
        stop = TsStop::Converged;
    }
    Ok(MaxTs {
        ts_s: Some(lo),
        infeasible_above_s: Some(hi),
        feasible_below_on_grid,
        check: Some(best),
        evaluations,
        stop,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::closed_loop::paper_plant;

    #[test]
    fn controller_matches_the_pid_recursion() {
        // With e(0) = 0 the PID's output is the zero-state response of
        // K_d(z) (pid.rs, "Start"): run both on the same error sequence.
        let base = SampledLoop::new(&paper_plant(), SampledSpec::new(0.1)).unwrap();
        let g = PidGains {
            kp: 0.3,
            ki: 2.0,
            kd: 0.05,
        };
        for rule in [
            Integrator::Tustin,
            Integrator::BackwardEuler,
            Integrator::ForwardEuler,
        ] {
            for tau_f_s in [None, Some(0.0), Some(0.03)] {
                let lp = SampledLoop {
                    spec: SampledSpec {
                        integrator: rule,
                        tau_f_s,
                        ..base.spec
                    },
                    ..base.clone()
                };
                let mut pid = lp.pid(&g).unwrap();
                let k = lp.closed_loop(&g).unwrap().controller_z;
                let (n, d) = (k.num().coeffs(), k.den().coeffs());
                let e: Vec<f64> = (0..40)
                    .map(|i| {
                        if i == 0 {
                            0.0
                        } else {
                            (i as f64 * 0.7).sin() + 0.2
                        }
                    })
                    .collect();
                // d(z)u = n(z)e with zero initial conditions, degrees aligned.
                let off = d.len() - n.len();
                let mut u = vec![0.0; e.len()];
                for t in 0..e.len() {
                    let mut acc = 0.0;
                    for (i, ni) in n.iter().enumerate() {
                        if t >= i + off {
                            acc += ni * e[t - i - off];
                        }
                    }
                    for (i, di) in d.iter().enumerate().skip(1) {
                        if t >= i {
                            acc -= di * u[t - i];
                        }
                    }
                    u[t] = acc / d[0];
                }
                for (t, &ek) in e.iter().enumerate() {
                    let up = pid.step(ek).u;
                    assert!(
                        (up - u[t]).abs() <= 1e-12 * (1.0 + u[t].abs()),
                        "{rule:?} {tau_f_s:?} k={t}: {up} vs {}",
                        u[t]
                    );
                }
            }
        }
    }

    #[test]
    fn structure_gain() {
        assert_eq!(
            structure_loop_gain(StructureKind::Cascade, 0.9, 0.5),
            Some(1.0)
        );
        let g = structure_loop_gain(StructureKind::Parallel, 0.9, 0.5).unwrap();
        assert!((g - 1.8).abs() < 1e-15);
        assert_eq!(
            structure_loop_gain(StructureKind::FeedforwardOnly, 0.9, 0.5),
            None
        );
    }

    #[test]
    fn rejects_bad_specs() {
        let p = paper_plant();
        for spec in [
            SampledSpec::new(0.0),
            SampledSpec {
                delay_samples: 17,
                ..SampledSpec::new(0.1)
            },
            SampledSpec {
                tau_f_s: Some(-1.0),
                ..SampledSpec::new(0.1)
            },
            SampledSpec {
                loop_gain: 0.0,
                ..SampledSpec::new(0.1)
            },
        ] {
            assert!(matches!(
                SampledLoop::new(&p, spec),
                Err(DesignError::InvalidParameter { .. })
            ));
        }
    }
}
