//! Multi-model and sampled-data PID design (issue 14, items 2, 3 and 6):
//! constraints (24)–(25) on every model of a set (the nominal plant and a
//! plant file's `[[candidates]]`), in continuous time and, with a sample
//! time, on the sampled loop that runs ([`super::sampled`]).
//!
//! # The problems
//! With `x = (kp, ki, kd)` and the models `P_1 … P_m`, one search of three
//! [`Goal`]s over the gain box:
//! * [`Goal::Decay`]: minimise the worst decay rate, `max_i max Re λ_i`
//!   (continuous), or with a sample time `max_i ln|z|max,i / T` (the
//!   largest sampled closed-loop pole modulus, as a rate), subject to every
//!   norm `<= level` and every loop stable;
//! * [`Goal::MinMax`]: minimise `γ`, the worst of all the constrained
//!   norms, subject to stability (item 6: the min-max gains of an
//!   infeasible spec);
//! * [`Goal::MinWs`]: minimise the worst `W_S` norm subject to every `W_T`
//!   norm `<= level`: the smallest scaling `c` of the whole `W_S` (that is,
//!   of `M1`, eq. 19) for which a spec is feasible is `level / min`.
//!
//! Inside the search the continuous norms are certified upper bounds
//! ([`ehvs_lti::hinf_norm_tf`]) and the sampled ones estimates
//! ([`SampledLoop::norms_estimate`], grid and Brent, ~13 µs); stability is
//! certified (eigenvalues, interval Schur–Cohn). The constraints are the
//! worst over the models, ranked by Deb's rules as in [`super::problem`].
//!
//! # The search and the certificate
//! CNT-PSO (seeded; the small-gain start points of [`super::tuning`]),
//! then Nelder–Mead under Deb's rules from the swarm's best
//! ([`RobustOptions::search`]). The result is certified by [`certify`]:
//! every continuous norm by the level set, every sampled norm by the
//! interval branch and bound, every loop's stability. Because the sampled
//! norms inside the search are lower estimates, a point the search calls
//! feasible can certify a few 1e-9 above the level; then the level is
//! lowered by the excess and the polish rerun from that point, at most
//! [`RobustOptions::certify_retries`] times
//! ([`RobustStop::CertificationFailed`] if it never certifies).
//!
//! What is and is not certified: the gains' norms and stability are
//! (bounds, not estimates); the optimality of the gains is not (a swarm
//! and a polish, deterministic for the seed).

use std::time::{Duration, Instant};

use ehvs_core::pid::PidGains;
use ehvs_lti::{HinfOptions, LtiError, SupOptions, Tf, hinf_norm_tf};
use ehvs_optim::{
    Bounds, CntPso, DEFAULT_SEED, Fitness, NelderMead, Plan, Polish, PolishWhen, Problem,
    StopReason, StopRules,
};

use super::DesignError;
use super::check::{DEFAULT_MARGIN, DesignCheck, check_design};
use super::closed_loop::{characteristic_polynomial, check_plant, weighted};
use super::gain_bounds::{GainBounds, derive_gain_bounds};
use super::problem::{UNSTABLE_VIOLATION, gains_of};
use super::sampled::{SampledCheck, SampledLoop, SampledSpec};
use super::tuning::{SEARCH_SLACK, small_gain_seeds};
use super::weights::Weights;

/// A constrained norm counts as active when its certified value is within
/// this relative distance below the limit (or above it).
pub const ACTIVE_BAND: f64 = 1e-4;

/// The level the search box is derived at for [`Goal::MinMax`] (the
/// min-max γ of an infeasible spec lies above 1).
pub const MINMAX_BOX_LEVEL: f64 = 2.0;

/// What a search minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Goal {
    /// The worst decay rate, subject to every norm `<= level`.
    Decay,
    /// The worst constrained norm `γ`, subject to stability.
    MinMax,
    /// The worst `W_S` norm, subject to every `W_T` norm `<= level`.
    MinWs,
}

/// Which loop a figure belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoopKind {
    /// The continuous loop `P(s)·K(s)`.
    Continuous,
    /// The sampled loop `P_d(z)·K_d(z)`.
    Sampled,
}

impl LoopKind {
    /// `"continuous"` or `"sampled"`.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Continuous => "continuous",
            Self::Sampled => "sampled",
        }
    }
}

/// Which of the two constraints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Constraint {
    /// (24), `‖W_S S‖`.
    Ws,
    /// (25), `‖W_T T‖`.
    Wt,
}

impl Constraint {
    /// `"(24) W_S S"` or `"(25) W_T T"`.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Ws => "(24) W_S S",
            Self::Wt => "(25) W_T T",
        }
    }
}

/// The model set and the loops to constrain.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSet {
    /// The models; index 0 is the nominal one by convention.
    pub models: Vec<Tf>,
    /// Each model's index as the user knows it (e.g. 0 for the nominal
    /// plant, `i + 1` for `[[candidates]]` entry `i`).
    pub labels: Vec<usize>,
    /// Each model's own delay in samples of the sampled loop (a plant
    /// file's `delay_s / ts`), one per model; model `i`'s sampled loop has
    /// `sampled.delay_samples + delays[i]` samples of delay (the spec's
    /// is the computation delay common to all). The continuous loops are
    /// the rational parts `P_i(s)`, without the delay.
    pub delays: Vec<u32>,
    /// The sampled loop, if constraints (24)–(25) must hold on it.
    pub sampled: Option<SampledSpec>,
    /// Whether (24)–(25) must hold in continuous time too.
    pub continuous: bool,
}

impl ModelSet {
    /// The nominal plant alone, continuous constraints, no sampled loop.
    #[must_use]
    pub fn nominal(plant: Tf) -> Self {
        Self {
            models: vec![plant],
            labels: vec![0],
            delays: vec![0],
            sampled: None,
            continuous: true,
        }
    }

    /// The nominal plant and the candidates, exact duplicates of an
    /// earlier model dropped (a plant file's nominal model is usually one
    /// of its candidates); labels 0 (nominal) and `i + 1` (candidate `i`).
    #[must_use]
    pub fn with_candidates<'a>(nominal: Tf, candidates: impl IntoIterator<Item = &'a Tf>) -> Self {
        Self::with_delayed_candidates(nominal, 0, candidates.into_iter().map(|c| (c, 0)))
    }

    /// As [`with_candidates`](Self::with_candidates), each model with its
    /// own delay in samples ([`ModelSet::delays`]); a duplicate is the same
    /// transfer function with the same delay.
    #[must_use]
    pub fn with_delayed_candidates<'a>(
        nominal: Tf,
        nominal_delay: u32,
        candidates: impl IntoIterator<Item = (&'a Tf, u32)>,
    ) -> Self {
        let mut s = Self::nominal(nominal);
        s.delays[0] = nominal_delay;
        for (i, (c, k)) in candidates.into_iter().enumerate() {
            if !s
                .models
                .iter()
                .zip(&s.delays)
                .any(|(m, &d)| m == c && d == k)
            {
                s.models.push(c.clone());
                s.labels.push(i + 1);
                s.delays.push(k);
            }
        }
        s
    }

    /// The sampled loop of model `i` (position in the set): the set's spec
    /// with the model's own delay added; `None` without a sampled loop.
    #[must_use]
    pub fn sampled_spec(&self, i: usize) -> Option<SampledSpec> {
        self.sampled.map(|s| SampledSpec {
            delay_samples: s
                .delay_samples
                .saturating_add(self.delays.get(i).copied().unwrap_or(0)),
            ..s
        })
    }

    /// The same set with the sampled loop `spec`.
    #[must_use]
    pub fn with_sampled(mut self, spec: Option<SampledSpec>) -> Self {
        self.sampled = spec;
        self
    }

    fn validate(&self) -> Result<(), DesignError> {
        if self.models.is_empty()
            || self.labels.len() != self.models.len()
            || self.delays.len() != self.models.len()
        {
            return Err(DesignError::InvalidParameter {
                name: "model set",
                value: self.models.len() as f64,
                requirement: "at least one model, one label and one delay per model",
            });
        }
        if !self.continuous && self.sampled.is_none() {
            return Err(DesignError::InvalidParameter {
                name: "model set",
                value: 0.0,
                requirement: "continuous constraints or a sampled loop (or both)",
            });
        }
        for m in &self.models {
            check_plant(m)?;
        }
        Ok(())
    }
}

/// One evaluation of the search problem (worst over the models).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobustPoint {
    /// The decay objective: worst `ln|z|max/T` with a sampled loop, else
    /// worst `max Re λ`, 1/s.
    pub decay: f64,
    /// Worst `W_S` norm (continuous: certified upper bound; sampled:
    /// estimate); `+∞` if a loop is unstable.
    pub ws: f64,
    /// Worst `W_T` norm, as `ws`.
    pub wt: f64,
    /// Every loop stable.
    pub stable: bool,
}

/// The search problem of the [module docs](self) as an
/// [`ehvs_optim::Problem`].
#[derive(Debug, Clone)]
pub struct RobustProblem<'a> {
    set: &'a ModelSet,
    loops: Vec<Option<SampledLoop>>,
    weights: &'a Weights,
    bounds: Bounds,
    level: f64,
    goal: Goal,
    opts: HinfOptions,
    norm_models: Vec<bool>,
}

impl<'a> RobustProblem<'a> {
    /// The problem of `goal` over the box `bounds` at the level `level`.
    ///
    /// # Errors
    /// [`DesignError::InvalidParameter`] for a bad set or level,
    /// [`DesignError::InvalidGainBounds`], and as [`SampledLoop::new`].
    pub fn new(
        set: &'a ModelSet,
        weights: &'a Weights,
        bounds: &GainBounds,
        level: f64,
        goal: Goal,
    ) -> Result<Self, DesignError> {
        set.validate()?;
        bounds.validate()?;
        if !(level.is_finite() && level > 0.0) {
            return Err(DesignError::InvalidParameter {
                name: "constraint level",
                value: level,
                requirement: "finite and > 0",
            });
        }
        let loops = set
            .models
            .iter()
            .enumerate()
            .map(|(i, m)| {
                set.sampled_spec(i)
                    .map(|s| SampledLoop::new(m, s))
                    .transpose()
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (lo, hi) = bounds.to_vecs();
        Ok(Self {
            set,
            loops,
            weights,
            bounds: Bounds::new(lo, hi)?,
            level,
            goal,
            opts: HinfOptions::default(),
            norm_models: vec![true; set.models.len()],
        })
    }

    /// The same problem with the norms evaluated on the models `active`
    /// (positions in the set) only; stability and the decay objective stay
    /// on every model. [`tune_robust`] grows this set from the nominal
    /// model with the models the certificate finds violated.
    #[must_use]
    pub fn with_norm_models(mut self, active: &[usize]) -> Self {
        self.norm_models = (0..self.set.models.len())
            .map(|i| active.contains(&i))
            .collect();
        self
    }

    /// The same problem at another level.
    #[must_use]
    pub fn with_level(mut self, level: f64) -> Self {
        self.level = level;
        self
    }

    /// The constraint level.
    #[must_use]
    pub fn level(&self) -> f64 {
        self.level
    }

    /// Evaluates the worst figures over the models at `gains` (NaN decay
    /// for a loop whose figures cannot be computed).
    #[must_use]
    pub fn point(&self, gains: &PidGains) -> RobustPoint {
        let unstable = |decay: f64| RobustPoint {
            decay,
            ws: f64::INFINITY,
            wt: f64::INFINITY,
            stable: false,
        };
        let nan = unstable(f64::NAN);
        // Stability of every loop first (cheap), then the norms.
        let mut decay = f64::NEG_INFINITY;
        let mut worst_re = f64::NEG_INFINITY;
        for m in &self.set.models {
            let Ok(poles) = characteristic_polynomial(m, gains).roots() else {
                return nan;
            };
            let re = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
            if !re.is_finite() {
                return nan;
            }
            worst_re = worst_re.max(re);
        }
        if worst_re >= 0.0 {
            return unstable(worst_re);
        }
        let (mut ws, mut wt) = (0.0_f64, 0.0_f64);
        if self.set.sampled.is_none() {
            decay = worst_re;
        }
        for ((m, lp), &norms) in self
            .set
            .models
            .iter()
            .zip(&self.loops)
            .zip(&self.norm_models)
        {
            if let Some(lp) = lp {
                let (stable, z, e) = if norms {
                    let Ok(e) = lp.norms_estimate(gains, self.weights) else {
                        return nan;
                    };
                    (e.stable, e.max_pole_abs, Some(e))
                } else {
                    let Ok(st) = lp.stability(gains) else {
                        return nan;
                    };
                    (st.is_stable(), st.max_pole_abs, None)
                };
                let rate = z.ln() / lp.spec().ts_s;
                if !stable {
                    return unstable(rate.max(0.0));
                }
                decay = decay.max(rate);
                if let Some(e) = e {
                    ws = ws.max(e.ws_s);
                    wt = wt.max(e.wt_t);
                }
            }
            if self.set.continuous && norms {
                let Ok((s, t)) = weighted(m, gains, self.weights) else {
                    return nan;
                };
                match (hinf_norm_tf(&s, &self.opts), hinf_norm_tf(&t, &self.opts)) {
                    (Ok(ns), Ok(nt)) => {
                        ws = ws.max(ns.upper_bound);
                        wt = wt.max(nt.upper_bound);
                    }
                    (Err(LtiError::Unstable { .. } | LtiError::PoleOnBoundary { .. }), _)
                    | (_, Err(LtiError::Unstable { .. } | LtiError::PoleOnBoundary { .. })) => {
                        return unstable(0.0);
                    }
                    _ => return nan,
                }
            }
        }
        RobustPoint {
            decay,
            ws,
            wt,
            stable: true,
        }
    }

    fn stability_constraint(&self, p: &RobustPoint) -> f64 {
        let wc = self.weights.cutoff_rad_s();
        if p.stable {
            (p.decay / wc).min(0.0)
        } else {
            UNSTABLE_VIOLATION + p.decay.max(0.0) / wc
        }
    }
}

impl Problem for RobustProblem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let mut g = vec![0.0; self.n_constraints()];
        self.evaluate(x, &mut g)
    }

    fn n_constraints(&self) -> usize {
        match self.goal {
            Goal::Decay => 3,
            Goal::MinMax => 1,
            Goal::MinWs => 2,
        }
    }

    fn constraints(&self, x: &[f64], g: &mut [f64]) {
        let _ = self.evaluate(x, g);
    }

    fn evaluate(&self, x: &[f64], g: &mut [f64]) -> f64 {
        let p = self.point(&gains_of(x));
        if p.decay.is_nan() {
            g.fill(f64::NAN);
            return f64::NAN;
        }
        g[0] = self.stability_constraint(&p);
        let (ws, wt) = if p.stable { (p.ws, p.wt) } else { (0.0, 0.0) };
        match self.goal {
            Goal::Decay => {
                g[1] = ws - self.level;
                g[2] = wt - self.level;
                p.decay
            }
            Goal::MinMax => {
                if p.stable {
                    p.ws.max(p.wt)
                } else {
                    f64::INFINITY
                }
            }
            Goal::MinWs => {
                g[1] = wt - self.level;
                if p.stable { p.ws } else { f64::INFINITY }
            }
        }
    }
}

/// The certified figures of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelCertificate {
    /// The model's label ([`ModelSet::labels`]).
    pub index: usize,
    /// Continuous poles and certified norms (always computed, also when
    /// the continuous constraints are not part of the spec).
    pub continuous: DesignCheck,
    /// The sampled loop's certified check, with a sampled loop.
    pub sampled: Option<SampledCheck>,
    /// The worst certified `W_S` upper bound over the constrained loops
    /// (`+∞` if one is unstable).
    pub ws_upper_bound: f64,
    /// The worst certified `W_T` upper bound over the constrained loops.
    pub wt_upper_bound: f64,
}

/// A constraint at (or beyond) its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveConstraint {
    /// The model's label.
    pub model: usize,
    /// The loop.
    pub loop_kind: LoopKind,
    /// The constraint.
    pub constraint: Constraint,
    /// Its certified norm (the proven lower bound).
    pub value: f64,
    /// Its certified upper bound.
    pub upper_bound: f64,
    /// Where it peaks, rad/s.
    pub peak_rad_s: f64,
}

/// [`certify`]'s verdict on one set of gains over a model set.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustCertificate {
    /// The gains.
    pub gains: PidGains,
    /// Per model, in the set's order.
    pub models: Vec<ModelCertificate>,
    /// `1 − margin`.
    pub limit: f64,
    /// Every constrained loop certified stable with both upper bounds
    /// `<= limit`.
    pub feasible: bool,
    /// Worst `max Re λ` over the models (continuous), 1/s.
    pub worst_max_pole_re: f64,
    /// Worst sampled `|z|max` (with a sampled loop).
    pub worst_max_pole_abs: Option<f64>,
    /// `γ`: the worst constrained norm, proven lower bound (`+∞` if a
    /// constrained loop is unstable).
    pub gamma: f64,
    /// `γ`'s proven upper bound.
    pub gamma_upper_bound: f64,
    /// The worst constrained `W_S` norm's upper bound.
    pub worst_ws_upper_bound: f64,
    /// The worst constrained `W_T` norm's upper bound.
    pub worst_wt_upper_bound: f64,
    /// The constraints within [`ACTIVE_BAND`] of the limit or beyond it,
    /// largest first.
    pub active: Vec<ActiveConstraint>,
}

impl RobustCertificate {
    /// The decay objective: worst `ln|z|max/T` with a sampled loop, else
    /// worst `max Re λ`, 1/s.
    #[must_use]
    pub fn decay(&self) -> f64 {
        let ts = self
            .models
            .first()
            .and_then(|m| m.sampled.as_ref())
            .map(|s| s.spec.ts_s);
        match (self.worst_max_pole_abs, ts) {
            (Some(z), Some(ts)) => z.ln() / ts,
            _ => self.worst_max_pole_re,
        }
    }
}

/// Certifies `gains` on every model of `set` (module docs): continuous
/// checks ([`check_design`]) and, with a sampled loop, sampled checks
/// ([`SampledLoop::check`], [`SupOptions::default`]).
///
/// # Errors
/// As [`check_design`], [`SampledLoop::new`] and [`SampledLoop::check`].
pub fn certify(
    set: &ModelSet,
    gains: &PidGains,
    w: &Weights,
    margin: f64,
) -> Result<RobustCertificate, DesignError> {
    set.validate()?;
    let opts = SupOptions::default();
    let limit = 1.0 - margin;
    let mut models = Vec::with_capacity(set.models.len());
    let mut active = Vec::new();
    let (mut feasible, mut worst_re, mut worst_z) = (true, f64::NEG_INFINITY, None::<f64>);
    let (mut gamma, mut gamma_ub, mut ws_ub, mut wt_ub) = (0.0_f64, 0.0_f64, 0.0_f64, 0.0_f64);
    // One loop's two certified norms, (value, upper bound, peak), or `None`
    // if it is not stable: into the set's worst figures, the model's, and
    // the active list.
    let mut take = |index: usize,
                    kind: LoopKind,
                    norms: Option<[(f64, f64, f64); 2]>,
                    m_ws: &mut f64,
                    m_wt: &mut f64| {
        let Some([s, t]) = norms else {
            *m_ws = f64::INFINITY;
            *m_wt = f64::INFINITY;
            gamma = f64::INFINITY;
            gamma_ub = f64::INFINITY;
            ws_ub = f64::INFINITY;
            wt_ub = f64::INFINITY;
            return;
        };
        gamma = gamma.max(s.0).max(t.0);
        gamma_ub = gamma_ub.max(s.1).max(t.1);
        ws_ub = ws_ub.max(s.1);
        wt_ub = wt_ub.max(t.1);
        *m_ws = m_ws.max(s.1);
        *m_wt = m_wt.max(t.1);
        for (c, (v, ub, at)) in [(Constraint::Ws, s), (Constraint::Wt, t)] {
            if ub >= limit * (1.0 - ACTIVE_BAND) {
                active.push(ActiveConstraint {
                    model: index,
                    loop_kind: kind,
                    constraint: c,
                    value: v,
                    upper_bound: ub,
                    peak_rad_s: at,
                });
            }
        }
    };
    for (i, (m, &index)) in set.models.iter().zip(&set.labels).enumerate() {
        let (mut m_ws, mut m_wt) = (0.0_f64, 0.0_f64);
        let cont = check_design(m, gains, w, margin)?;
        worst_re = worst_re.max(cont.max_pole_re);
        if set.continuous {
            feasible &= cont.feasible;
            let norms = cont.ws_s.zip(cont.wt_t).map(|(s, t)| {
                [
                    (s.value, s.upper_bound, s.peak_rad_s),
                    (t.value, t.upper_bound, t.peak_rad_s),
                ]
            });
            take(index, LoopKind::Continuous, norms, &mut m_ws, &mut m_wt);
        }
        let sampled = match set.sampled_spec(i) {
            Some(spec) => {
                let c = SampledLoop::new(m, spec)?.check(gains, w, margin, &opts)?;
                feasible &= c.feasible;
                worst_z = Some(worst_z.unwrap_or(0.0).max(c.stability.max_pole_abs));
                let norms = c.ws_s.zip(c.wt_t).map(|(s, t)| {
                    [
                        (s.value, s.upper_bound, s.peak_rad_s),
                        (t.value, t.upper_bound, t.peak_rad_s),
                    ]
                });
                take(index, LoopKind::Sampled, norms, &mut m_ws, &mut m_wt);
                Some(c)
            }
            None => None,
        };
        models.push(ModelCertificate {
            index,
            continuous: cont,
            sampled,
            ws_upper_bound: m_ws,
            wt_upper_bound: m_wt,
        });
    }
    active.sort_by(|a, b| b.upper_bound.total_cmp(&a.upper_bound));
    Ok(RobustCertificate {
        gains: *gains,
        models,
        limit,
        feasible,
        worst_max_pole_re: worst_re,
        worst_max_pole_abs: worst_z,
        gamma,
        gamma_upper_bound: gamma_ub,
        worst_ws_upper_bound: ws_ub,
        worst_wt_upper_bound: wt_ub,
        active,
    })
}

/// Options of [`tune_robust`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustOptions {
    /// Seed of the swarm (reported). Default [`DEFAULT_SEED`].
    pub seed: u64,
    /// Margin: certified norms `<= 1 − margin`. Default [`DEFAULT_MARGIN`].
    pub margin: f64,
    /// The swarm and its polish; default [`RobustOptions::default_search`].
    pub search: Plan<CntPso>,
    /// The search box; `None`: the hull of every model's
    /// [`derive_gain_bounds`] (at [`MINMAX_BOX_LEVEL`] for
    /// [`Goal::MinMax`]).
    pub bounds: Option<GainBounds>,
    /// Polish reruns at a lowered level when the certificate fails.
    pub certify_retries: usize,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            margin: DEFAULT_MARGIN,
            search: Self::default_search(),
            bounds: None,
            certify_retries: 3,
        }
    }
}

impl RobustOptions {
    /// 24 particles, at most 100 iterations, stopped after 30 iterations
    /// without an improvement of `1e-9` (relative to ωc for
    /// [`Goal::Decay`]); then Nelder–Mead under Deb's rules (tol 1e-10, at
    /// most 400 iterations) from the swarm's best, always.
    #[must_use]
    pub fn default_search() -> Plan<CntPso> {
        let solver = CntPso::new(DEFAULT_SEED)
            .with_swarm_size(24)
            .expect("valid default swarm");
        let rules = StopRules::new()
            .with_max_iterations(100)
            .with_stall(30, 1e-9)
            .expect("valid default stall rule");
        Plan::new(solver)
            .with_stop_rules(rules)
            .then(Polish::new(polish_solver()).with_when(PolishWhen::Always))
    }
}

fn polish_solver() -> NelderMead {
    NelderMead::new()
        .with_tol(1e-10)
        .expect("valid polish tolerance")
        .with_max_iter(400)
}

/// Why [`tune_robust`] ended as it did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustStop {
    /// The search's result certified at the first try.
    Certified,
    /// Certified after lowering the level (`retries` polish reruns).
    CertifiedAfterRetry {
        /// Reruns needed.
        retries: usize,
    },
    /// The search found a point it judged feasible that did not certify.
    CertificationFailed,
    /// The search found no feasible point (for [`Goal::Decay`] and
    /// [`Goal::MinWs`]); for [`Goal::MinMax`] never (it has no norm
    /// constraint).
    Infeasible,
}

/// The outcome of [`tune_robust`].
#[derive(Debug, Clone, PartialEq)]
pub struct RobustResult {
    /// What was minimised.
    pub goal: Goal,
    /// The gains.
    pub gains: PidGains,
    /// Their certificate over the set.
    pub certificate: RobustCertificate,
    /// The goal's figure at the gains from the certificate: the decay
    /// objective, `γ` (upper bound) or the worst `W_S` upper bound.
    pub objective: f64,
    /// Whether the goal's constraints hold, certified.
    pub feasible: bool,
    /// The level the last search ran at.
    pub level: f64,
    /// The search box.
    pub bounds: GainBounds,
    /// The seed.
    pub seed: u64,
    /// Why the swarm stopped.
    pub swarm_stop: StopReason,
    /// Swarm iterations.
    pub iterations: u64,
    /// Problem evaluations in total (swarm, polish, reruns).
    pub evaluations: u64,
    /// How it ended.
    pub stop: RobustStop,
    /// Wall-clock time (machine-dependent).
    pub elapsed: Duration,
}

fn hull(a: GainBounds, b: GainBounds) -> GainBounds {
    GainBounds {
        kp: [a.kp[0].min(b.kp[0]), a.kp[1].max(b.kp[1])],
        ki: [a.ki[0].min(b.ki[0]), a.ki[1].max(b.ki[1])],
        kd: [a.kd[0].min(b.kd[0]), a.kd[1].max(b.kd[1])],
    }
}

/// The search box of `set` for `goal`: the hull of every model's
/// [`derive_gain_bounds`] at the level (at least [`MINMAX_BOX_LEVEL`] for
/// [`Goal::MinMax`]).
///
/// # Errors
/// As [`derive_gain_bounds`].
pub fn robust_gain_bounds(
    set: &ModelSet,
    w: &Weights,
    level: f64,
    goal: Goal,
) -> Result<GainBounds, DesignError> {
    let level = if goal == Goal::MinMax {
        level.max(MINMAX_BOX_LEVEL)
    } else {
        level
    };
    let mut b: Option<GainBounds> = None;
    for m in &set.models {
        let bm = derive_gain_bounds(m, w, level)?;
        b = Some(b.map_or(bm, |b| hull(b, bm)));
    }
    b.ok_or(DesignError::InvalidParameter {
        name: "model set",
        value: 0.0,
        requirement: "at least one model",
    })
}

/// The models (positions in the set) outside `active` whose certified
/// figures break what the search on `active` assumed: a violated
/// constraint ([`Goal::Decay`], the `W_T` side of [`Goal::MinWs`]) or a
/// norm above the active models' worst ([`Goal::MinMax`], the `W_S` side
/// of [`Goal::MinWs`]).
fn violated_models(goal: Goal, c: &RobustCertificate, active: &[usize], limit: f64) -> Vec<usize> {
    let worst = |f: &dyn Fn(&ModelCertificate) -> f64| {
        active
            .iter()
            .map(|&i| f(&c.models[i]))
            .fold(0.0_f64, f64::max)
    };
    let a_gamma = worst(&|m| m.ws_upper_bound.max(m.wt_upper_bound));
    let a_ws = worst(&|m| m.ws_upper_bound);
    (0..c.models.len())
        .filter(|i| !active.contains(i))
        .filter(|&i| {
            let m = &c.models[i];
            match goal {
                Goal::Decay => m.ws_upper_bound > limit || m.wt_upper_bound > limit,
                Goal::MinMax => m.ws_upper_bound.max(m.wt_upper_bound) > a_gamma,
                Goal::MinWs => m.wt_upper_bound > limit || m.ws_upper_bound > a_ws,
            }
        })
        .collect()
}

fn goal_objective(goal: Goal, c: &RobustCertificate) -> f64 {
    match goal {
        Goal::Decay => c.decay(),
        Goal::MinMax => c.gamma_upper_bound,
        Goal::MinWs => c.worst_ws_upper_bound,
    }
}

fn goal_feasible(goal: Goal, c: &RobustCertificate, limit: f64) -> bool {
    match goal {
        Goal::Decay => c.feasible,
        Goal::MinMax => c.gamma_upper_bound.is_finite(),
        Goal::MinWs => c.worst_wt_upper_bound <= limit,
    }
}

/// Tunes the PID for `goal` over `set` (see the [module docs](self)).
///
/// # Errors
/// [`DesignError::InvalidParameter`] (margin outside `(0, 1)`, bad set),
/// and as [`derive_gain_bounds`], [`RobustProblem::new`], [`certify`] and
/// the optimiser.
///
/// # Example
/// ```
/// use ehvs::design::closed_loop::paper_plant;
/// use ehvs::design::robust::{Goal, ModelSet, RobustOptions, tune_robust};
/// use ehvs::design::sampled::SampledSpec;
/// use ehvs::design::weights::Weights;
/// // At T = 0.05 s the paper's spec is feasible on the sampled loop.
/// let set = ModelSet::nominal(paper_plant()).with_sampled(Some(SampledSpec::new(0.05)));
/// let r = tune_robust(&set, &Weights::paper(), Goal::Decay, &RobustOptions::default())?;
/// assert!(r.feasible && r.certificate.feasible);
/// # Ok::<(), ehvs::design::DesignError>(())
/// ```
pub fn tune_robust(
    set: &ModelSet,
    w: &Weights,
    goal: Goal,
    opts: &RobustOptions,
) -> Result<RobustResult, DesignError> {
    let start = Instant::now();
    set.validate()?;
    if !(opts.margin.is_finite() && opts.margin > 0.0 && opts.margin < 1.0) {
        return Err(DesignError::InvalidParameter {
            name: "margin",
            value: opts.margin,
            requirement: "in (0, 1)",
        });
    }
    let limit = 1.0 - opts.margin;
    let mut level = limit * (1.0 - SEARCH_SLACK);
    let bounds = match opts.bounds {
        Some(b) => {
            b.validate()?;
            b
        }
        None => robust_gain_bounds(set, w, level, goal)?,
    };
    // The norms on the nominal model first; the models the certificate
    // finds violated join the active set, then a polish from the point.
    let mut active = vec![0];
    let full = RobustProblem::new(set, w, &bounds, level, goal)?;
    let problem = full.clone().with_norm_models(&active);
    let swarm_size = opts.search.solver().swarm_size();
    let starts = small_gain_seeds(&set.models[0], &bounds, swarm_size);
    let solver = opts.search.solver().clone().with_seed(opts.seed);
    let scale = if goal == Goal::Decay {
        w.cutoff_rad_s()
    } else {
        1.0
    };
    let rules = opts.search.rules().clone().with_stall_tol_scaled(scale)?;
    let out = opts
        .search
        .clone()
        .with_solver(solver)
        .with_stop_rules(rules)
        .run(&problem, &starts)?;
    let mut evaluations = out.evaluations;
    let run = out.into_best();
    let (swarm_stop, iterations) = (run.stop_reason, run.iterations);
    let mut x = run.x;
    let mut search_feasible = Fitness::new(run.cost, run.violation).is_feasible();
    let mut cert = certify(set, &gains_of(&x), w, opts.margin)?;
    let mut rounds = 0;
    loop {
        let add = violated_models(goal, &cert, &active, limit);
        if add.is_empty() || rounds >= set.models.len() {
            break;
        }
        rounds += 1;
        active.extend(add);
        let p = full.clone().with_level(level).with_norm_models(&active);
        let r = polish_solver().minimize(&p, &x)?;
        evaluations += r.evaluations;
        search_feasible = r.feasible;
        x = r.x;
        cert = certify(set, &gains_of(&x), w, opts.margin)?;
    }
    let mut stop = if !search_feasible {
        RobustStop::Infeasible
    } else if goal_feasible(goal, &cert, limit) {
        RobustStop::Certified
    } else {
        RobustStop::CertificationFailed
    };
    let mut retries = 0;
    while stop == RobustStop::CertificationFailed && retries < opts.certify_retries {
        retries += 1;
        let worst = match goal {
            Goal::MinWs => cert.worst_wt_upper_bound,
            _ => cert.worst_ws_upper_bound.max(cert.worst_wt_upper_bound),
        };
        if !worst.is_finite() {
            break;
        }
        level *= (limit / worst).min(1.0) * (1.0 - 1e-9 * retries as f64);
        let p = full.clone().with_level(level);
        let r = polish_solver().minimize(&p, &x)?;
        evaluations += r.evaluations;
        if r.feasible {
            x = r.x;
            cert = certify(set, &gains_of(&x), w, opts.margin)?;
            if goal_feasible(goal, &cert, limit) {
                stop = RobustStop::CertifiedAfterRetry { retries };
            }
        }
    }
    let feasible = goal_feasible(goal, &cert, limit);
    Ok(RobustResult {
        goal,
        gains: gains_of(&x),
        objective: goal_objective(goal, &cert),
        certificate: cert,
        feasible,
        level,
        bounds,
        seed: opts.seed,
        swarm_stop,
        iterations,
        evaluations,
        stop,
        elapsed: start.elapsed(),
    })
}
