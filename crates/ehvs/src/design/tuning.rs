//! The robust PID tuning of Section 4: solve (23)–(25) with CNT-PSO, land on
//! the constraint boundary with the SLP refinement, certify with the H∞
//! norm.
//!
//! 1. **Box**: [`derive_gain_bounds`] (contains every feasible gain), or
//!    the caller's [`GainBounds`].
//! 2. **Swarm**: [`CntPso`] on [`PidDesignProblem`] (Deb's rules rank the
//!    stability and norm constraints), seeded, with the convergence
//!    history kept. Up to a third of the particles start at deterministic
//!    small gains (`kd = 0`, `kp`, `ki` at 10⁻¹…10⁻³ of the box), which
//!    stabilise most plants and which uniform sampling rarely visits.
//! 3. **Polish** (only if the swarm found no feasible point): a constrained
//!    Nelder–Mead under Deb's rules from the swarm's best, which lowers the
//!    violation and reports the least-violating gains.
//!
//!    Steps 2 and 3 are one [`Plan`] ([`TuningOptions::search`]): the swarm
//!    `then` a [`Polish`] that runs [`PolishWhen::Infeasible`].
//! 4. **Refinement** from the best feasible point: [`refine`], the SLP
//!    method that lands on the constraint boundary, where the optimum sits
//!    and a swarm only gets near.
//! 5. **Certificate**: [`check_design`] at the final gains: stable, and
//!    both H∞ upper bounds `<= 1 − margin`.
//!
//! The whole run is deterministic for a given seed (the swarm is
//! bit-identical whatever the number of threads, the refinement has no
//! randomness); only [`TuningResult::elapsed`] varies.

use std::time::{Duration, Instant};

use ehvs_core::pid::PidGains;
use ehvs_lti::Tf;
use ehvs_optim::{
    CntPso, DEFAULT_SEED, Fitness, NelderMead, Plan, Polish, PolishWhen, StopReason, StopRules,
};

use super::DesignError;
use super::check::{DEFAULT_MARGIN, DesignCheck, check_design};
use super::closed_loop::check_plant;
use super::gain_bounds::{GainBounds, derive_gain_bounds};
use super::problem::{PidDesignProblem, gains_of};
use super::refine::{RefineOptions, RefineStop, Refinement, refine};
use super::weights::Weights;

/// The design level used while searching, relative to the certified one:
/// the constraints are solved at `(1 − margin)·(1 − SEARCH_SLACK)`, so that
/// the certified upper bound of the result (within 2e-12 of the value)
/// stays below `1 − margin`.
pub const SEARCH_SLACK: f64 = 1e-11;

/// Options of [`tune_pid`].
#[derive(Debug, Clone, PartialEq)]
pub struct TuningOptions {
    /// Seed of the swarm's random stream (reported in the result); it
    /// replaces the seed of `search`'s solver. Default [`DEFAULT_SEED`].
    pub seed: u64,
    /// Margin of the constraints: certified norms `<= 1 − margin`.
    /// Default [`DEFAULT_MARGIN`] (1e-9).
    pub margin: f64,
    /// How the swarm searches, and the polish of an infeasible result;
    /// default [`TuningOptions::default_search`]. The stall tolerance is
    /// relative to ωc (of `max Re λ`, rad/s), and the small-gain start
    /// points (module docs) go to every run.
    pub search: Plan<CntPso>,
    /// The search box; `None` derives it ([`derive_gain_bounds`]).
    pub bounds: Option<GainBounds>,
    /// The refinement after the swarm; `None` skips it.
    pub refine: Option<RefineOptions>,
}

impl Default for TuningOptions {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            margin: DEFAULT_MARGIN,
            search: Self::default_search(),
            bounds: None,
            refine: Some(RefineOptions::default()),
        }
    }
}

impl TuningOptions {
    /// The default search: one swarm of 24 particles (ring of radius 1,
    /// parallel evaluation), at most 150 iterations, stopped after 40
    /// iterations without an improvement of more than `1e-9·ωc` in
    /// `max Re λ` (or in the violation while infeasible), then, if its best
    /// point is infeasible, Nelder–Mead under Deb's rules (tol 10⁻¹², at
    /// most 2000 iterations).
    #[must_use]
    pub fn default_search() -> Plan<CntPso> {
        let solver = CntPso::new(DEFAULT_SEED)
            .with_swarm_size(24)
            .expect("valid default swarm");
        let rules = StopRules::new()
            .with_max_iterations(150)
            .with_stall(40, 1e-9)
            .expect("valid default stall rule");
        let polish = NelderMead::new()
            .with_tol(1e-12)
            .expect("valid polish tolerance")
            .with_max_iter(2000);
        Plan::new(solver)
            .with_stop_rules(rules)
            .then(Polish::new(polish).with_when(PolishWhen::Infeasible))
    }
}

/// Which stage a convergence record belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The CNT-PSO swarm (iteration 0 is the initial swarm).
    Swarm,
    /// The SLP boundary refinement.
    Refine,
    /// The Nelder–Mead polish of an infeasible swarm result.
    Polish,
}

impl Stage {
    /// `"swarm"`, `"refine"` or `"polish"`.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Stage::Swarm => "swarm",
            Stage::Refine => "refine",
            Stage::Polish => "polish",
        }
    }
}

/// One point of the convergence history (no wall-clock time, so the
/// history is reproducible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvergencePoint {
    /// The stage that produced the point (swarm, refinement or polish).
    pub stage: Stage,
    /// Iteration within the stage.
    pub iteration: u64,
    /// Problem evaluations since the start of the run.
    pub evaluations: u64,
    /// Best `max Re λ` so far, rad/s.
    pub best_max_pole_re: f64,
    /// Total constraint violation of the best point (0 when feasible).
    pub best_violation: f64,
    /// Whether the best point so far is feasible.
    pub feasible: bool,
}

/// What the swarm did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SwarmSummary {
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Swarm iterations, the initial swarm not counted.
    pub iterations: u64,
    /// Problem evaluations of the swarm.
    pub evaluations: u64,
    /// Its best `max Re λ`.
    pub best_max_pole_re: f64,
    /// Whether its best point was feasible.
    pub feasible: bool,
    /// Its best gains.
    pub best: PidGains,
}

/// The outcome of [`tune_pid`].
#[derive(Debug, Clone, PartialEq)]
pub struct TuningResult {
    /// The tuned gains: certified feasible if [`TuningResult::feasible`],
    /// the least-violating gains found otherwise.
    pub gains: PidGains,
    /// Poles and certified norms of the tuned gains.
    pub check: DesignCheck,
    /// Whether the gains are certified feasible (stable, both H∞ upper
    /// bounds `<= 1 − margin`).
    pub feasible: bool,
    /// The margin used.
    pub margin: f64,
    /// The search box.
    pub bounds: GainBounds,
    /// The swarm's seed.
    pub seed: u64,
    /// What the swarm did.
    pub swarm: SwarmSummary,
    /// What the refinement did (`None` if it was skipped or the swarm found
    /// no feasible point).
    pub refinement: Option<Refinement>,
    /// Convergence history: the swarm's iterations, then the refinement's
    /// (or the polish's) steps.
    pub history: Vec<ConvergencePoint>,
    /// Problem evaluations in total.
    pub evaluations: u64,
    /// Wall-clock time of the run (machine-dependent; everything else is
    /// reproducible from the seed).
    pub elapsed: Duration,
}

/// Deterministic start points at small gains, which uniform sampling of the
/// box rarely visits but which stabilise most plants (a small integral gain
/// with a smaller proportional one): `kd = 0`,
/// `kp = ±kp_max·10^−a` (the sign of the plant's high-frequency gain),
/// `ki = ki_bound·10^−b` for `a, b ∈ {1, 2, 3}`, at most a third of the
/// swarm.
pub(crate) fn small_gain_seeds(plant: &Tf, b: &GainBounds, swarm: usize) -> Vec<Vec<f64>> {
    let n = plant.num().coeffs();
    let d = plant.den().coeffs();
    let sign = if n[0] / d[0] >= 0.0 { 1.0 } else { -1.0 };
    let kp_edge = if sign > 0.0 { b.kp[1] } else { b.kp[0] };
    let ki_edge = if b.ki[1].abs() >= b.ki[0].abs() {
        b.ki[1]
    } else {
        b.ki[0]
    };
    let kd = 0.0_f64.clamp(b.kd[0], b.kd[1]);
    let mut out = Vec::new();
    for a in 1..=3 {
        for bb in 1..=3 {
            let kp = (kp_edge * 10f64.powi(-a)).clamp(b.kp[0], b.kp[1]);
            let ki = (ki_edge * 10f64.powi(-bb)).clamp(b.ki[0], b.ki[1]);
            out.push(vec![kp, ki, kd]);
        }
    }
    out.truncate(swarm / 3);
    out
}

/// Tunes the PID of eq. (14) for `plant` under the weights `w`: solves
/// (23)–(25) as described in the [module docs](self).
///
/// # Errors
/// [`DesignError::InvalidPlant`] (discrete plant, zero numerator, zero at
/// `s = 0`), [`DesignError::InvalidParameter`] (margin outside `(0, 1)`,
/// swarm smaller than 2), [`DesignError::UnboundedGains`] (no explicit box
/// and `|W_T| <= 1` everywhere), [`DesignError::InvalidGainBounds`],
/// [`DesignError::Optim`], [`DesignError::Lti`].
///
/// # Example
/// ```
/// use ehvs::design::tuning::{tune_pid, TuningOptions};
/// use ehvs::design::weights::Weights;
/// use ehvs::lti::Tf;
/// let p = Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445])?;
/// let r = tune_pid(&p, &Weights::paper(), &TuningOptions::default())?;
/// assert!(r.feasible);
/// assert!(r.check.ws_s.unwrap().upper_bound <= 1.0 - 1e-9);
/// assert!((r.check.max_pole_re - -0.676993428).abs() < 1e-8);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn tune_pid(
    plant: &Tf,
    w: &Weights,
    opts: &TuningOptions,
) -> Result<TuningResult, DesignError> {
    let start = Instant::now();
    check_plant(plant)?;
    if !(opts.margin.is_finite() && opts.margin > 0.0 && opts.margin < 1.0) {
        return Err(DesignError::InvalidParameter {
            name: "margin",
            value: opts.margin,
            requirement: "in (0, 1)",
        });
    }
    let gamma = (1.0 - opts.margin) * (1.0 - SEARCH_SLACK);
    let bounds = match opts.bounds {
        Some(b) => {
            b.validate()?;
            b
        }
        None => derive_gain_bounds(plant, w, gamma)?,
    };
    let problem = PidDesignProblem::new(plant, w, &bounds, gamma)?;
    let swarm_size = opts.search.solver().swarm_size();
    let starts = small_gain_seeds(plant, &bounds, swarm_size);
    let solver = opts.search.solver().clone().with_seed(opts.seed);
    let rules = opts
        .search
        .rules()
        .clone()
        .with_stall_tol_scaled(w.cutoff_rad_s())?;
    let out = opts
        .search
        .clone()
        .with_solver(solver)
        .with_stop_rules(rules)
        .run(&problem, &starts)?;
    // All runs' evaluations; the history and the summary are the best run's.
    let total_evaluations = out.evaluations;
    let run = out.into_best();
    let mut history: Vec<ConvergencePoint> = run
        .history
        .iter()
        .map(|p| ConvergencePoint {
            stage: Stage::Swarm,
            iteration: p.iteration,
            evaluations: p.evaluations,
            best_max_pole_re: p.best_cost,
            best_violation: p.best_violation,
            feasible: p.best_feasible,
        })
        .collect();
    // The swarm's own best, before a polish.
    let (swarm_x, swarm_cost, swarm_violation, polish_evaluations) = match &run.polish {
        Some(p) => (
            p.swarm_x.clone(),
            p.swarm_cost,
            p.swarm_violation,
            p.evaluations,
        ),
        None => (run.x.clone(), run.cost, run.violation, 0),
    };
    let summary = SwarmSummary {
        stop_reason: run.stop_reason,
        iterations: run.iterations,
        evaluations: run.evaluations - polish_evaluations,
        best_max_pole_re: swarm_cost,
        feasible: Fitness::new(swarm_cost, swarm_violation).is_feasible(),
        best: gains_of(&swarm_x),
    };
    let mut evaluations = total_evaluations - polish_evaluations;
    if let Some(p) = &run.polish {
        for r in &p.runs {
            evaluations += r.evaluations;
            history.push(ConvergencePoint {
                stage: Stage::Polish,
                iteration: r.iterations,
                evaluations,
                best_max_pole_re: r.cost.min(f64::MAX),
                best_violation: r.violation.min(f64::MAX),
                feasible: r.feasible,
            });
        }
    }
    let mut x = run.x;
    let feasible = run.feasible;
    let mut refinement = None;
    if let (true, Some(ro)) = (feasible, &opts.refine) {
        let r = refine(&problem, &x, ro);
        for s in &r.steps {
            history.push(ConvergencePoint {
                stage: Stage::Refine,
                iteration: s.iteration,
                evaluations: evaluations + s.evaluations,
                best_max_pole_re: s.max_pole_re,
                best_violation: 0.0,
                feasible: true,
            });
        }
        evaluations += r.evaluations;
        if r.stop != RefineStop::InfeasibleStart {
            x.clone_from(&r.x);
        }
        refinement = Some(r);
    }
    let gains = gains_of(&x);
    let check = check_design(plant, &gains, w, opts.margin)?;
    Ok(TuningResult {
        gains,
        feasible: check.feasible,
        check,
        margin: opts.margin,
        bounds,
        seed: opts.seed,
        swarm: summary,
        refinement,
        history,
        evaluations,
        elapsed: start.elapsed(),
    })
}
