//! Direct identification of the inverse generalized Prandtl–Ishlinskii
//! model from a triangle experiment: the minimisation of the paper's
//! eq. (6),
//!
//! ```text
//! L(X_hyste) = Σ_k | v(k)/c_v − Φ⁻¹[y/c_y](k; X_hyste) |,
//! ```
//!
//! with v the measured valve voltage (V), y the measured flow (L/min) and
//! Φ⁻¹ the model of eqs. (1)–(5) in [`ehvs_core::inverse`], evaluated from
//! rest exactly as the feedforward controller will run it
//! ([`InversePi::sum_abs_error`], actuator clamp included).
//!
//! # The search space
//! X_hyste = (b_q, c_g0, c_g1, c_g2, a_ℓ1..a_ℓ4, a_r1..a_r4) ∈ R¹² has two
//! exact redundancies, and a box in it is mostly outside the atanh domain.
//! The fit therefore searches 11 coordinates θ that remove both
//! redundancies and keep every envelope argument inside (−1, 1) by
//! construction; the result is converted back to the paper's 12 parameters
//! (so the `[inverse]` TOML is in the paper's parameterisation).
//!
//! 1. **Scale.** a₂ multiplies the whole z = g₀r + Σ g_j R_j, so
//!    (c_g0, c_g1, a_ℓ2, a_r2) → (κc_g0, κc_g1, a_ℓ2/κ, a_r2/κ) changes
//!    nothing. The fit fixes **A_N = g₀ + Σ_{j=1..N} g_j = 1**: the slope of
//!    z over r once every play is dragged (a long monotone stretch). Then z
//!    is in the units of r and |z − r| ≤ B = Σ_j |g_j| q_j (each play stays
//!    within q_j of its input), so z over the data lies in
//!    [Z_lo, Z_hi] = [r_min − B, r_max + B], r = y/c_y.
//! 2. **Sign.** atanh is odd, so (a₁, a₂, a₃) → (−a₁, −a₂, −a₃) changes
//!    nothing. The fit keeps a₂ > 0.
//! 3. **Density.** With A_N = 1 the weights are set by λ = ln(g₀/A_N):
//!    g₀ = e^λ and c_g1 = (1 − e^λ)/Σ_j e^{c_g2 q_j}. Every partial sum
//!    A_m = g₀ + … + g_m then lies between e^λ and 1, so z increases with r
//!    on every monotone stretch whatever the sign of the play weights (the
//!    paper's own fit has g_j < 0).
//! 4. **Envelopes.** Each γ⁻¹(z) = a₁ atanh(a₂z − a₃) − a₄ is described by
//!    its values at the ends of [Z_lo, Z_hi]: u_lo = γ⁻¹(Z_lo) and
//!    u_lo + w = γ⁻¹(Z_hi) (u = v/c_v), and by the part [τ_lo, τ_hi] of
//!    atanh's graph it uses: a₂Z_lo − a₃ = tanh τ_lo, a₂Z_hi − a₃ = tanh τ_hi.
//!    So |a₂z − a₃| ≤ tanh(τ_max) < 1 over the data for every θ in the box:
//!    the domain constraint holds by construction, with a margin
//!    1 − tanh(τ_max) (2·10⁻⁴ for the default τ_max = 4.6), and the model
//!    never reaches the domain clamp on data inside the identified range.
//!    With τ_lo < 0 < τ_hi the envelope contains atanh's inflection point:
//!    it may be steep at both ends (dead zone below, saturation above: the
//!    S shape of a valve inverse), at one end, or at neither (near linear).
//!
//! | θ | meaning | bounds (default) |
//! |---|---|---|
//! | q_max | N·b_q, largest play threshold (scaled flow) | [0, r_max − r_min] |
//! | η | c_g2·q_max: g_N/g_1 = e^{η(N−1)/N} | [−8, 8] |
//! | λ | ln(g₀/A_N) | [−3, 3] |
//! | u_lo (ℓ, r) | envelope value at Z_lo (V/c_v) | [u_min − Δu, u_max] |
//! | w (ℓ, r) | envelope rise over [Z_lo, Z_hi] (V/c_v) | [0, 3Δu] (or [−3Δu, 0] if v falls as y rises) |
//! | τ_lo (ℓ, r) | atanh argument at Z_lo is tanh τ_lo | [−τ_max, −10⁻³] |
//! | τ_hi (ℓ, r) | atanh argument at Z_hi is tanh τ_hi | [10⁻³, τ_max] |
//!
//! (u_min, u_max: range of v/c_v over the data; Δu = u_max − u_min.) In the
//! paper's coordinates these bounds contain its printed values (7)–(10) except
//! where those leave the atanh domain on data reaching above 4.79 L/min
//! (see [`InversePiParams::paper`]): b_q = 0.000403 (q_max = 0.004),
//! c_g2 = −10⁻⁶ (η ≈ 0), g₀/A_N = 2.909 (λ = 1.068), a_ℓ3 = 0.889 and
//! a_r3 = 0.864 (τ_lo = −1.42 and −1.31 at z = 0) are all inside. The paper's
//! point is used as a seed after projection onto the box
//! ([`HysteresisFit::with_paper_seed`]).
//!
//! # The search
//! CNT-PSO ([`ehvs_optim::CntPso`], ring topology of radius 1: the cyclic
//! network) over θ, seeded with (a) a physically derived initial guess:
//! plays off (z = r), and for each branch the best envelope on a 9 × 9 grid
//! of (τ_lo, τ_hi) with (u_lo, w) by least squares on the samples that the
//! model assigns to that branch; (b) the paper's values, rescaled and
//! projected onto the box; (c) any user seeds. Each swarm is followed by a
//! Nelder–Mead polish ([`ehvs_optim::NelderMead`]) restarted from its own
//! result (a standard remedy for a collapsed simplex). Several independent
//! swarms ([`HysteresisFit::with_runs`], seeds [`run_seed`]) guard against
//! the one local minimum seen in testing, where the play thresholds
//! collapse to 0; the best polished run is kept. All of that is one
//! [`ehvs_optim::Plan`] ([`HysteresisFit::default_search`]), the seed points
//! its start points. Everything is reproducible
//! for a given seed: each swarm's random numbers come from one ChaCha8
//! stream and evaluation order does not matter ([`ehvs_optim`] guarantees
//! bit-identical results whatever the thread count).
//!
//! # What a triangle identifies
//! On a single rise and fall the plays shape the model only near the two
//! reversals (within q_max of them), so their parameters are weakly
//! determined: on noise-free single-triangle data from a known model the
//! default fit reached L < 10⁻⁸ for 2 seeds of 10 and stopped between
//! 10⁻⁵ and 0.26 for the others (a mean voltage error of at most 2.6 mV). A record with minor loops (reversals inside the range)
//! identifies them; on one the fit recovers a known model to L ≈ 10⁻⁹ and
//! its parameters to 10⁻⁹ (`tests/ident_hysteresis.rs`). On measured data
//! the noise, not the optimiser, sets the objective: 10 seeds agree within
//! 0.003 % on the virtual valve.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use ehvs_core::actuator::VoltRange;
use ehvs_core::feedforward::Branch;
use ehvs_core::inverse::{InverseError, InversePi, InversePiParams, MAX_PLAYS, SeriesStats};
use ehvs_optim::{
    Bounds, CntPso, DEFAULT_SEED, Evaluation, NelderMead, Observer, Offset, OptimResult, Plan,
    Polish, Problem, Progress, StopReason, StopRules, Topology,
};

pub use super::run_seed;
use crate::signal::min_max;

use super::compress::{CompressOptions, CompressedRecord, compress, trend};
use super::validate::{Eq6Residual, eq6_residual};
use super::{IdentError, check_at_least_one, check_signal};

/// Number of search coordinates θ (12 paper parameters less the scale).
pub const DIM: usize = 11;

/// Names of the search coordinates θ, in order (see the module docs).
pub const COORDINATE_NAMES: [&str; DIM] = [
    "q_max", "eta", "lambda", "l.u_lo", "l.w", "l.tau_lo", "l.tau_hi", "r.u_lo", "r.w", "r.tau_lo",
    "r.tau_hi",
];

/// Default τ_max: the envelope arguments stay within ±tanh(4.6) = ±0.99980,
/// where atanh's slope is 2500 times its slope at 0.
pub const DEFAULT_TAU_MAX: f64 = 4.6;

/// Smallest |τ_lo|, |τ_hi|: keeps τ_hi − τ_lo ≥ 2·10⁻³ so a₁ stays finite.
const TAU_MIN: f64 = 1e-3;
/// Bound on η = c_g2·q_max: the play weights vary by at most e⁸ over the plays.
const ETA_MAX: f64 = 8.0;
/// Bound on λ = ln(g₀/A_N).
const LAMBDA_MAX: f64 = 3.0;
/// Upper bound of |w| in units of the data's voltage span.
const W_SPAN: f64 = 3.0;
/// Grid points per τ in the physical initial guess.
const GUESS_GRID: usize = 9;
/// Tolerance of each Nelder–Mead run of the polish.
const POLISH_TOL: f64 = 1e-9;
/// Initial simplex step of the first polish run (each restart halves it).
const POLISH_STEP: f64 = 0.02;

/// The options of an eq. (6) fit: a plan, run by [`HysteresisFit::run`].
///
/// The model options (N, scalings, actuator range, τ_max, seed points) are
/// the fit's; how the optimiser searches is one [`Plan`]
/// ([`with_search`](Self::with_search)). The `with_*` shorthands for the
/// search (seed, runs, swarm size, iterations, stall, polish, evaluation)
/// change that plan.
///
/// # Example
/// ```
/// use ehvs::core::actuator::VoltRange;
/// use ehvs::core::inverse::{InversePiParams, eval_series};
/// use ehvs::ident::HysteresisFit;
///
/// // A record made by a known inverse model: flow up to 9 L/min and back.
/// let truth = InversePiParams {
///     n: 10, c_v: 10.0, c_y: 10.0,
///     a_l: [0.25, 1.4, 0.45, -0.35], a_r: [0.22, 1.5, 0.55, -0.30],
///     b_q: 0.012, c_g: [1.6, -0.1790, -20.0],
/// };
/// let y: Vec<f64> = (0..201).map(|k| 9.0 * (1.0 - (k as f64 - 100.0).abs() / 100.0)).collect();
/// let mut v = vec![0.0; y.len()];
/// eval_series(&truth, VoltRange::default(), &y, &mut v)?;
///
/// let fit = HysteresisFit::new().with_seed(7).run(&v, &y)?;
/// assert_eq!(fit.seed, 7);
/// assert!(fit.mean_abs_err_v < 1e-3, "{}", fit.mean_abs_err_v);
/// assert_eq!(fit.stats.domain_clamped, 0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HysteresisFit {
    n: usize,
    c_v: f64,
    c_y: f64,
    range: VoltRange,
    tau_max: f64,
    paper_seed: bool,
    seeds: Vec<InversePiParams>,
    search: Plan<CntPso>,
    compression: Option<CompressOptions>,
}

impl Default for HysteresisFit {
    fn default() -> Self {
        Self::new()
    }
}

impl HysteresisFit {
    /// Fewest samples a record must have: twice the 12 parameters.
    pub const MIN_SAMPLES: usize = 24;

    /// The defaults: N = 10, c_v = c_y = 10 (the paper's), ±10 V actuator
    /// range, τ_max = [`DEFAULT_TAU_MAX`], the paper's values as a seed
    /// point, and the search [`default_search`](Self::default_search).
    #[must_use]
    pub fn new() -> Self {
        Self {
            n: 10,
            c_v: 10.0,
            c_y: 10.0,
            range: VoltRange::default(),
            tau_max: DEFAULT_TAU_MAX,
            paper_seed: true,
            seeds: Vec::new(),
            search: Self::default_search(),
            compression: None,
        }
    }

    /// The default search: seed [`DEFAULT_SEED`], 3 independent runs of
    /// 40 particles on a ring of radius 1 with parallel evaluation, each of
    /// at most 300 iterations and stopped after 100 iterations without an
    /// improvement of 10⁻⁶ (relative: the fit scales the stall tolerance by
    /// the objective of its best seed point), the seed points (physical
    /// guess, the paper's values) in every run, and a polish of up to 3
    /// Nelder–Mead runs of at most 3000 iterations each (tol 10⁻⁹, initial
    /// step 0.02, halved at each restart).
    ///
    /// Why these (measured while choosing them, seeds 1–10): on the virtual
    /// valve's 1001-sample triangle (0.03 L/min noise) every configuration
    /// tried reached the same objective within 0.02 %; on noise-free data
    /// from a known model with minor loops, one run of 600 iterations (ring
    /// or global topology) ended in the "collapsed plays" local minimum
    /// (q_max → 0, L ≈ 2 instead of 0) for 1–3 seeds out of 10, three runs
    /// of 300 iterations with the seeds in each for none (L ≤ 2.7·10⁻⁹).
    #[must_use]
    pub fn default_search() -> Plan<CntPso> {
        let solver = CntPso::new(DEFAULT_SEED)
            .with_swarm_size(40)
            .and_then(|s| s.with_topology(Topology::Ring { radius: 1 }))
            .expect("valid default swarm")
            .with_evaluation(Evaluation::Parallel);
        let rules = StopRules::new()
            .with_max_iterations(300)
            .with_stall(100, 1e-6)
            .expect("valid default stall rule");
        Plan::new(solver)
            .with_stop_rules(rules)
            .with_runs(3)
            .expect("valid default runs")
            .then(polish(3, 3000))
    }

    /// Sets the number N of play operators (besides j = 0); defaults to 10.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] if N > [`MAX_PLAYS`].
    pub fn with_n(mut self, n: usize) -> Result<Self, IdentError> {
        if n > MAX_PLAYS {
            return Err(IdentError::InvalidOption {
                name: "n",
                value: n as f64,
                requirement: "<= 32",
            });
        }
        self.n = n;
        Ok(self)
    }

    /// Sets the scalings c_v (V) and c_y (L/min) of Figure 4; default 10 each.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless both are finite and > 0.
    pub fn with_scaling(mut self, c_v: f64, c_y: f64) -> Result<Self, IdentError> {
        for (name, value) in [("c_v", c_v), ("c_y", c_y)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(IdentError::InvalidOption {
                    name,
                    value,
                    requirement: "finite and > 0",
                });
            }
        }
        self.c_v = c_v;
        self.c_y = c_y;
        Ok(self)
    }

    /// Sets the actuator range the model output is clamped to; default ±10 V.
    ///
    /// # Errors
    /// [`IdentError::Inverse`] for an invalid range.
    pub fn with_range(mut self, range: VoltRange) -> Result<Self, IdentError> {
        range.validate().map_err(InverseError::Range)?;
        self.range = range;
        Ok(self)
    }

    /// Sets τ_max, the bound on how close to ±1 the atanh arguments may get
    /// (|a₂z − a₃| ≤ tanh τ_max over the data); defaults to
    /// [`DEFAULT_TAU_MAX`].
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless 0.01 ≤ τ_max ≤ 12.
    pub fn with_tau_max(mut self, tau_max: f64) -> Result<Self, IdentError> {
        if !(0.01..=12.0).contains(&tau_max) {
            return Err(IdentError::InvalidOption {
                name: "tau_max",
                value: tau_max,
                requirement: "in [0.01, 12]",
            });
        }
        self.tau_max = tau_max;
        Ok(self)
    }

    /// Whether the paper's values (7)–(10), rescaled to this fit's N, c_v,
    /// c_y and projected onto the box, seed one particle; default true.
    #[must_use]
    pub fn with_paper_seed(mut self, on: bool) -> Self {
        self.paper_seed = on;
        self
    }

    /// Adds parameter sets (a previous fit, say) that seed particles after
    /// projection onto the box. Sets with another N are ignored; other
    /// scalings are converted exactly.
    #[must_use]
    pub fn with_seed_params(mut self, seeds: Vec<InversePiParams>) -> Self {
        self.seeds = seeds;
        self
    }

    /// Sets how the optimiser searches; defaults to
    /// [`default_search`](Self::default_search). Its stall tolerance is
    /// relative to the objective of the best seed point, and the seed
    /// points (physical guess, the paper's values, [`with_seed_params`](Self::with_seed_params))
    /// are the plan's start points.
    #[must_use]
    pub fn with_search(mut self, search: Plan<CntPso>) -> Self {
        self.search = search;
        self
    }

    /// Sets the random seed (the search's); defaults to [`DEFAULT_SEED`].
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        let solver = self.search.solver().clone().with_seed(seed);
        self.search = self.search.with_solver(solver);
        self
    }

    /// Sets the number of particles; defaults to 40.
    ///
    /// # Errors
    /// [`IdentError::Optim`] below 2 (a ring of radius 1 needs three, which
    /// is checked when the fit runs).
    pub fn with_swarm_size(mut self, n: usize) -> Result<Self, IdentError> {
        let solver = self.search.solver().clone().with_swarm_size(n)?;
        self.search = self.search.with_solver(solver);
        Ok(self)
    }

    /// Sets each run's iteration cap; defaults to 300.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] for 0 (the fit runs at least one
    /// iteration).
    pub fn with_max_iterations(mut self, n: u64) -> Result<Self, IdentError> {
        check_at_least_one("max iterations", n)?;
        let rules = self.search.rules().clone().with_max_iterations(n);
        self.search = self.search.with_stop_rules(rules);
        Ok(self)
    }

    /// Stops each run once its best objective has not improved by more
    /// than `rel_tol` times the objective of the best seed point over
    /// `iterations` iterations; defaults to (100, 10⁻⁶).
    ///
    /// # Errors
    /// [`IdentError::Optim`] for 0 iterations or a `rel_tol` that is not
    /// finite and ≥ 0.
    pub fn with_stall(mut self, iterations: u64, rel_tol: f64) -> Result<Self, IdentError> {
        let rules = self
            .search
            .rules()
            .clone()
            .with_stall(iterations, rel_tol)?;
        self.search = self.search.with_stop_rules(rules);
        Ok(self)
    }

    /// Sets the polish after each run: up to `runs` Nelder–Mead runs (each
    /// from the previous result, with half its initial step) of at most
    /// `max_iter` iterations each; defaults to 3 × 3000. `runs = 0` turns
    /// the polish off.
    #[must_use]
    pub fn with_polish(mut self, runs: u32, max_iter: u64) -> Self {
        self.search = if runs == 0 {
            self.search.without_polish()
        } else {
            self.search.then(polish(runs, max_iter))
        };
        self
    }

    /// Sets the number of independent swarm runs (each polished; the best
    /// is kept); defaults to 3. Which runs get the seed points is the
    /// search's [`StartsIn`](ehvs_optim::StartsIn) (every run by default).
    ///
    /// # Errors
    /// [`IdentError::Optim`] for 0 runs.
    pub fn with_runs(mut self, runs: u32) -> Result<Self, IdentError> {
        self.search = self.search.with_runs(runs)?;
        Ok(self)
    }

    /// Fits the compressed record ([`compress`](super::compress::compress)
    /// with `options`) instead of every sample: the search's cost is set by
    /// the record's extrema and flow range, not its sampling rate. `None`
    /// (default) fits every sample. With a deadband δ > 0 the search
    /// minimises the objective of the trend ŷ (the compress module docs say
    /// what is exact and what approximated); the result reports L on the
    /// full record and, then, L on the full trend
    /// ([`HysteresisFitResult::trend_objective`]).
    #[must_use]
    pub fn with_compression(mut self, options: Option<CompressOptions>) -> Self {
        self.compression = options;
        self
    }

    /// Sets parallel (default) or sequential evaluation; the result is the
    /// same bit for bit.
    #[must_use]
    pub fn with_evaluation(mut self, evaluation: Evaluation) -> Self {
        let solver = self.search.solver().clone().with_evaluation(evaluation);
        self.search = self.search.with_solver(solver);
        self
    }

    /// The fit's seed (run i uses [`run_seed`]`(seed, i)`).
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.search.seed()
    }

    /// The number N of play operators of the fitted model.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// (c_v, c_y).
    #[must_use]
    pub fn scaling(&self) -> (f64, f64) {
        (self.c_v, self.c_y)
    }

    /// How the optimiser searches.
    #[must_use]
    pub fn search(&self) -> &Plan<CntPso> {
        &self.search
    }

    /// Number of independent swarm runs.
    #[must_use]
    pub fn runs(&self) -> u32 {
        self.search.runs()
    }

    /// Each run's iteration cap.
    #[must_use]
    pub fn max_iterations(&self) -> u64 {
        self.search.rules().max_iterations()
    }

    /// Fits eq. (6) to measured voltages `v_v` (V) and flows `y_lpm`
    /// (L/min), sample by sample.
    ///
    /// # Errors
    /// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`]
    /// (fewer than [`MIN_SAMPLES`](Self::MIN_SAMPLES)),
    /// [`IdentError::NotFinite`], [`IdentError::ConstantSignal`], and
    /// configuration errors of the optimiser.
    pub fn run(&self, v_v: &[f64], y_lpm: &[f64]) -> Result<HysteresisFitResult, IdentError> {
        self.run_observed(v_v, y_lpm, &mut |_: &Progress| ControlFlow::Continue(()))
    }

    /// [`run`](Self::run), reporting the swarm's progress to `observer`
    /// after every iteration (a progress bar, a Ctrl-C check), the runs in a
    /// row ([`Plan`]), the evaluations counting the seed points' too.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn run_observed(
        &self,
        v_v: &[f64],
        y_lpm: &[f64],
        observer: &mut dyn Observer,
    ) -> Result<HysteresisFitResult, IdentError> {
        let start = Instant::now();
        let compressed = match &self.compression {
            Some(o) => {
                check_signal("y", y_lpm, Self::MIN_SAMPLES)?;
                Some(compress(v_v, y_lpm, o)?)
            }
            None => None,
        };
        let (fit_v, fit_y) = compressed
            .as_ref()
            .map_or((v_v, y_lpm), |c| (c.v_v(), c.y_lpm()));
        let mut problem = self.problem(fit_v, fit_y)?;
        problem.compressed = compressed.as_ref();
        let mut seeds = vec![problem.space.initial_guess(fit_v, fit_y)];
        if self.paper_seed {
            let paper = rescale(&InversePiParams::paper(), self.c_v, self.c_y);
            if let Some(theta) = problem.space.project(&paper) {
                seeds.push(theta);
            }
        }
        for p in &self.seeds {
            if let Some(theta) = problem.space.project(&rescale(p, self.c_v, self.c_y)) {
                seeds.push(theta);
            }
        }
        seeds.truncate(self.search.solver().swarm_size());
        let seed_cost = seeds
            .iter()
            .map(|s| problem.cost(s))
            .fold(f64::INFINITY, f64::min);
        let scale = if seed_cost.is_finite() {
            seed_cost
        } else {
            0.0
        };
        let rules = self.search.rules().clone().with_stall_tol_scaled(scale)?;
        let search = self.search.clone().with_stop_rules(rules);
        // The seed points' costs (for the stall tolerance) count too.
        let prior_evaluations = seeds.len() as u64;
        let out = search.run_observed(
            &problem,
            &seeds,
            &mut Offset::new(observer, 0, prior_evaluations),
        )?;

        let best_run = out.best;
        let theta = out.best().x.clone();
        let runs = out.runs.into_iter().map(SwarmRun::from).collect();
        let params = problem.space.decode(&theta);
        let model = InversePi::new(params, self.range)?;
        let Eq6Residual {
            model_v,
            stats,
            objective,
        } = eq6_residual(&model, v_v, y_lpm)?;
        let samples = y_lpm.len() as f64;
        let trend_objective = match &compressed {
            Some(c) if c.options().deadband_lpm() > 0.0 => {
                Some(model.sum_abs_error(&trend(y_lpm, c.options().deadband_lpm()), v_v)?)
            }
            Some(_) => Some(objective),
            None => None,
        };
        Ok(HysteresisFitResult {
            params,
            objective,
            trend_objective,
            compressed_points: compressed.as_ref().map(CompressedRecord::len),
            // c_v·L/K, not validate's in-order Σ/K: L sums in four lanes,
            // so the two may differ in the last bit.
            mean_abs_err_v: objective * self.c_v / samples,
            model_v,
            stats,
            max_abs_arg: problem.space.max_abs_arg(&theta),
            theta,
            bounds: problem.space.bounds_report(),
            best_run,
            runs,
            seed: self.seed(),
            evaluations: prior_evaluations + out.evaluations,
            elapsed: start.elapsed(),
        })
    }

    /// Validates the data and builds the eq. (6) problem over θ.
    fn problem<'a>(&self, v_v: &'a [f64], y_lpm: &'a [f64]) -> Result<Eq6Problem<'a>, IdentError> {
        if v_v.len() != y_lpm.len() {
            return Err(IdentError::LengthMismatch {
                input: "v",
                input_len: v_v.len(),
                output: "y",
                output_len: y_lpm.len(),
            });
        }
        check_signal("v", v_v, Self::MIN_SAMPLES)?;
        check_signal("y", y_lpm, Self::MIN_SAMPLES)?;
        let space = Space::new(self, v_v, y_lpm)?;
        let (lower, upper) = space.box_bounds();
        Ok(Eq6Problem {
            bounds: Bounds::new(lower.to_vec(), upper.to_vec())?,
            space,
            v_v,
            y_lpm,
            range: self.range,
            compressed: None,
        })
    }
}

/// The fit's polish: up to `runs` Nelder–Mead runs of at most `max_iter`
/// iterations (`runs >= 1`).
fn polish(runs: u32, max_iter: u64) -> Polish {
    let nm = NelderMead::new()
        .with_tol(POLISH_TOL)
        .and_then(|nm| nm.with_initial_step(POLISH_STEP))
        .expect("valid polish constants")
        .with_max_iter(max_iter);
    Polish::new(nm)
        .with_runs(runs.max(1))
        .expect("at least one run")
}

impl From<OptimResult> for SwarmRun {
    fn from(r: OptimResult) -> Self {
        let (swarm_objective, polish) = match r.polish {
            Some(p) => (
                p.swarm_cost,
                p.runs
                    .iter()
                    .map(|q| PolishRun {
                        stop_reason: q.stop_reason,
                        iterations: q.iterations,
                        evaluations: q.evaluations,
                        start_objective: q.start_cost,
                        objective: q.cost.min(q.start_cost),
                    })
                    .collect(),
            ),
            None => (r.cost, Vec::new()),
        };
        SwarmRun {
            seed: r.seed,
            swarm_objective,
            objective: r.cost,
            history: r.history,
            polish,
            stop_reason: r.stop_reason,
            iterations: r.iterations,
            evaluations: r.evaluations,
        }
    }
}

/// The result of an eq. (6) fit: everything the report and the CLI need.
#[derive(Debug, Clone, PartialEq)]
pub struct HysteresisFitResult {
    /// The identified parameters in the paper's parameterisation, normalised
    /// to A_N = g₀ + Σ g_j = 1 and a₂ > 0 (module docs).
    pub params: InversePiParams,
    /// L of eq. (6) at `params` (dimensionless, scaled units), on every
    /// sample of the record.
    pub objective: f64,
    /// With compression: L on the record's trend ŷ (the objective a
    /// compressed fit minimises; equal to `objective` without a deadband).
    pub trend_objective: Option<f64>,
    /// With compression: the points the search evaluated per objective.
    pub compressed_points: Option<usize>,
    /// Mean absolute voltage error c_v·L/K over the K samples, V.
    pub mean_abs_err_v: f64,
    /// `Φ̂⁻¹[y](k)` of the fitted model for every sample, V (Figure 5).
    pub model_v: Vec<f64>,
    /// Saturation counts of the fitted model on the data
    /// (`domain_clamped` is 0 by construction).
    pub stats: SeriesStats,
    /// Guaranteed bound on |a₂z − a₃| over the data (≤ tanh τ_max < 1).
    pub max_abs_arg: f64,
    /// The optimum in the search coordinates θ ([`COORDINATE_NAMES`]).
    pub theta: Vec<f64>,
    /// The search box used.
    pub bounds: HysteresisBounds,
    /// Index into `runs` of the run that gave `params`.
    pub best_run: usize,
    /// Every independent swarm run with its polish, in order.
    pub runs: Vec<SwarmRun>,
    /// The fit's seed (run i used [`run_seed`]`(seed, i)`).
    pub seed: u64,
    /// Objective evaluations of all runs, swarms and polishes.
    pub evaluations: u64,
    /// Wall-clock time of the whole fit.
    pub elapsed: Duration,
}

/// One independent swarm run of a fit, with its polish.
#[derive(Debug, Clone, PartialEq)]
pub struct SwarmRun {
    /// The run's random seed.
    pub seed: u64,
    /// L at the swarm's best point, before the polish.
    pub swarm_objective: f64,
    /// L after the polish.
    pub objective: f64,
    /// The swarm's convergence history, one record per iteration (0 = the
    /// initial swarm).
    pub history: Vec<Progress>,
    /// One record per Nelder–Mead run (empty without polish).
    pub polish: Vec<PolishRun>,
    /// Why the swarm stopped.
    pub stop_reason: StopReason,
    /// Swarm iterations.
    pub iterations: u64,
    /// Objective evaluations, swarm and polish.
    pub evaluations: u64,
}

/// One Nelder–Mead run of the polish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PolishRun {
    /// Why it stopped.
    pub stop_reason: StopReason,
    /// Its iterations.
    pub iterations: u64,
    /// Its objective evaluations.
    pub evaluations: u64,
    /// L at its start point.
    pub start_objective: f64,
    /// L at its end (never above the start).
    pub objective: f64,
}

/// The search box of a fit, in the coordinates θ of the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct HysteresisBounds {
    /// Lower bounds, in the order of [`COORDINATE_NAMES`].
    pub lower: [f64; DIM],
    /// Upper bounds.
    pub upper: [f64; DIM],
    /// Smallest and largest scaled flow y/c_y of the data.
    pub r_range: (f64, f64),
    /// Smallest and largest scaled voltage v/c_v of the data.
    pub u_range: (f64, f64),
    /// τ_max.
    pub tau_max: f64,
}

/// `p` with the same input–output map Φ̂⁻¹ under the scalings c_v, c_y
/// (exact: z, thresholds and envelope output are rescaled).
#[must_use]
pub fn rescale(p: &InversePiParams, c_v: f64, c_y: f64) -> InversePiParams {
    // r' = kr·r with kr = c_y/c_y'. The play operator is positively
    // homogeneous (R_{kq}[k·r] = k·R_q[r]), so thresholds scale by kr and
    // weights by 1/kr (c_g2 too, as it multiplies q) and z is unchanged;
    // u' = ku·u with ku = c_v/c_v'.
    let kr = p.c_y / c_y;
    let ku = p.c_v / c_v;
    let env = |a: [f64; 4]| [a[0] * ku, a[1], a[2], a[3] * ku];
    InversePiParams {
        n: p.n,
        c_v,
        c_y,
        a_l: env(p.a_l),
        a_r: env(p.a_r),
        b_q: p.b_q * kr,
        c_g: [p.c_g[0] / kr, p.c_g[1] / kr, p.c_g[2] / kr],
    }
}

/// The data-dependent map between θ and the paper's parameters.
#[derive(Debug, Clone, PartialEq)]
struct Space {
    n: usize,
    c_v: f64,
    c_y: f64,
    r_min: f64,
    r_max: f64,
    u_min: f64,
    u_max: f64,
    /// +1 if v rises with y over the data, −1 if it falls.
    sign: f64,
    tau_max: f64,
}

/// One envelope in θ coordinates.
#[derive(Debug, Clone, Copy)]
struct EnvCoords {
    u_lo: f64,
    w: f64,
    tau_lo: f64,
    tau_hi: f64,
}

impl Space {
    fn new(fit: &HysteresisFit, v_v: &[f64], y_lpm: &[f64]) -> Result<Self, IdentError> {
        let (y_lo, y_hi) = min_max(y_lpm);
        let (v_lo, v_hi) = min_max(v_v);
        if y_hi <= y_lo {
            return Err(IdentError::ConstantSignal {
                signal: "y",
                value: y_lo,
            });
        }
        if v_hi <= v_lo {
            return Err(IdentError::ConstantSignal {
                signal: "v",
                value: v_lo,
            });
        }
        // Sign of the least-squares slope of v over y.
        let k = y_lpm.len() as f64;
        let (my, mv) = (y_lpm.iter().sum::<f64>() / k, v_v.iter().sum::<f64>() / k);
        let cov: f64 = y_lpm
            .iter()
            .zip(v_v)
            .map(|(y, v)| (y - my) * (v - mv))
            .sum();
        Ok(Self {
            n: fit.n,
            c_v: fit.c_v,
            c_y: fit.c_y,
            r_min: y_lo / fit.c_y,
            r_max: y_hi / fit.c_y,
            u_min: v_lo / fit.c_v,
            u_max: v_hi / fit.c_v,
            sign: if cov < 0.0 { -1.0 } else { 1.0 },
            tau_max: fit.tau_max,
        })
    }

    fn r_span(&self) -> f64 {
        self.r_max - self.r_min
    }

    fn u_span(&self) -> f64 {
        self.u_max - self.u_min
    }

    fn box_bounds(&self) -> ([f64; DIM], [f64; DIM]) {
        let du = self.u_span();
        let (w_lo, w_hi) = if self.sign > 0.0 {
            (0.0, W_SPAN * du)
        } else {
            (-W_SPAN * du, 0.0)
        };
        let plays = if self.n == 0 { 0.0 } else { 1.0 };
        let env_lo = [self.u_min - du, w_lo, -self.tau_max, TAU_MIN];
        let env_hi = [self.u_max, w_hi, -TAU_MIN, self.tau_max];
        let mut lo = [0.0; DIM];
        let mut hi = [0.0; DIM];
        lo[..3].copy_from_slice(&[0.0, -ETA_MAX * plays, -LAMBDA_MAX * plays]);
        hi[..3].copy_from_slice(&[self.r_span() * plays, ETA_MAX * plays, LAMBDA_MAX * plays]);
        lo[3..7].copy_from_slice(&env_lo);
        hi[3..7].copy_from_slice(&env_hi);
        lo[7..].copy_from_slice(&env_lo);
        hi[7..].copy_from_slice(&env_hi);
        (lo, hi)
    }

    fn bounds_report(&self) -> HysteresisBounds {
        let (lower, upper) = self.box_bounds();
        HysteresisBounds {
            lower,
            upper,
            r_range: (self.r_min, self.r_max),
            u_range: (self.u_min, self.u_max),
            tau_max: self.tau_max,
        }
    }

    /// (b_q, c_g, B) of the play part of θ.
    fn plays(&self, q_max: f64, eta: f64, lambda: f64) -> (f64, [f64; 3], f64) {
        if self.n == 0 {
            return (0.0, [1.0, 0.0, 0.0], 0.0);
        }
        let b_q = q_max / self.n as f64;
        // η = c_g2·q_max; with (numerically) no thresholds c_g2 is moot.
        let c_g2 = if q_max > 1e-12 * self.r_span() {
            eta / q_max
        } else {
            0.0
        };
        let (mut s, mut sq) = (0.0, 0.0);
        for j in 1..=self.n {
            let q = b_q * j as f64;
            let e = (c_g2 * q).exp();
            s += e;
            sq += e * q;
        }
        let g0 = lambda.exp();
        let c_g1 = (1.0 - g0) / s;
        (b_q, [g0, c_g1, c_g2], c_g1.abs() * sq)
    }

    /// The envelope coefficients [a₁, a₂, a₃, a₄] of θ's envelope part.
    fn envelope(e: EnvCoords, z_lo: f64, z_hi: f64) -> [f64; 4] {
        let (x_lo, x_hi) = (e.tau_lo.tanh(), e.tau_hi.tanh());
        let a2 = (x_hi - x_lo) / (z_hi - z_lo);
        let a3 = a2 * z_lo - x_lo;
        let a1 = e.w / (e.tau_hi - e.tau_lo);
        let a4 = a1 * e.tau_lo - e.u_lo;
        [a1, a2, a3, a4]
    }

    fn env_coords(theta: &[f64], at: usize) -> EnvCoords {
        EnvCoords {
            u_lo: theta[at],
            w: theta[at + 1],
            tau_lo: theta[at + 2],
            tau_hi: theta[at + 3],
        }
    }

    /// θ → the paper's parameters.
    fn decode(&self, theta: &[f64]) -> InversePiParams {
        let (b_q, c_g, b) = self.plays(theta[0], theta[1], theta[2]);
        let (z_lo, z_hi) = (self.r_min - b, self.r_max + b);
        InversePiParams {
            n: self.n,
            c_v: self.c_v,
            c_y: self.c_y,
            a_l: Self::envelope(Self::env_coords(theta, 3), z_lo, z_hi),
            a_r: Self::envelope(Self::env_coords(theta, 7), z_lo, z_hi),
            b_q,
            c_g,
        }
    }

    /// The guaranteed bound on |a₂z − a₃| over the data at θ.
    fn max_abs_arg(&self, theta: &[f64]) -> f64 {
        [theta[5], theta[6], theta[9], theta[10]]
            .iter()
            .map(|t| t.tanh().abs())
            .fold(0.0, f64::max)
    }

    /// Parameters with this fit's N, c_v, c_y → the nearest θ in the box,
    /// or `None` if they cannot be normalised (A_N ≤ 0, g₀/A_N ≤ 0, other N).
    fn project(&self, p: &InversePiParams) -> Option<Vec<f64>> {
        if p.n != self.n || p.validate().is_err() {
            return None;
        }
        let (lo, hi) = self.box_bounds();
        let a_n: f64 = (0..=p.n).map(|j| p.weight(j)).sum();
        let mut theta = [0.0; DIM];
        if self.n > 0 {
            if !(a_n > 0.0 && p.c_g[0] > 0.0) {
                return None;
            }
            theta[0] = p.b_q * self.n as f64;
            theta[1] = p.c_g[2] * theta[0];
            theta[2] = (p.c_g[0] / a_n).ln();
        }
        let a_n = if self.n > 0 { a_n } else { p.c_g[0] };
        for i in 0..3 {
            theta[i] = theta[i].clamp(lo[i], hi[i]);
        }
        let (_, _, b) = self.plays(theta[0], theta[1], theta[2]);
        let (z_lo, z_hi) = (self.r_min - b, self.r_max + b);
        for (at, a) in [(3, p.a_l), (7, p.a_r)] {
            // Normalised z: a₂ → a₂·A_N; then make a₂ > 0.
            let (mut a1, mut a2, mut a3, a4) = (a[0], a[1] * a_n, a[2], a[3]);
            if a2 < 0.0 {
                (a1, a2, a3) = (-a1, -a2, -a3);
            }
            let clamp_tau = |x: f64, l: f64, h: f64| {
                let x = x.clamp(-0.999_999_999, 0.999_999_999);
                (0.5 * ((1.0 + x) / (1.0 - x)).ln()).clamp(l, h)
            };
            let tau_lo = clamp_tau(a2 * z_lo - a3, lo[at + 2], hi[at + 2]);
            let tau_hi = clamp_tau(a2 * z_hi - a3, lo[at + 3], hi[at + 3]);
            let u_lo = a1 * tau_lo - a4;
            let w = a1 * (tau_hi - tau_lo);
            theta[at] = u_lo.clamp(lo[at], hi[at]);
            theta[at + 1] = w.clamp(lo[at + 1], hi[at + 1]);
            theta[at + 2] = tau_lo;
            theta[at + 3] = tau_hi;
        }
        Some(theta.to_vec())
    }

    /// The physically derived initial guess (module docs): plays off, each
    /// envelope the best on a (τ_lo, τ_hi) grid with (u_lo, w) by least
    /// squares on the samples the model puts on that branch.
    fn initial_guess(&self, v_v: &[f64], y_lpm: &[f64]) -> Vec<f64> {
        let (lo, hi) = self.box_bounds();
        let mut theta = vec![0.0; DIM];
        // Branch of every sample, as eq. (1) with the model's rules assigns it.
        let mut left = (Vec::new(), Vec::new());
        let mut right = (Vec::new(), Vec::new());
        let (mut r_prev, mut branch) = (0.0, Branch::Left);
        for (&v, &y) in v_v.iter().zip(y_lpm) {
            let r = y / self.c_y;
            if r > r_prev {
                branch = Branch::Left;
            } else if r < r_prev {
                branch = Branch::Right;
            }
            r_prev = r;
            let side = if branch == Branch::Left {
                &mut left
            } else {
                &mut right
            };
            side.0.push(r);
            side.1.push(v / self.c_v);
        }
        let (left, right) = match (left.0.is_empty(), right.0.is_empty()) {
            (true, _) => (right.clone(), right),
            (_, true) => (left.clone(), left),
            _ => (left, right),
        };
        for (at, (r, u)) in [(3, &left), (7, &right)] {
            let e = self.best_envelope(r, u, &lo[at..at + 4], &hi[at..at + 4]);
            theta[at..at + 4].copy_from_slice(&e);
        }
        theta
    }

    fn best_envelope(&self, r: &[f64], u: &[f64], lo: &[f64], hi: &[f64]) -> [f64; 4] {
        let (z_lo, z_hi) = (self.r_min, self.r_max);
        let mut best = ([lo[0].max(self.u_min), 0.0, lo[2], hi[3]], f64::INFINITY);
        let grid =
            |i: usize| TAU_MIN + (self.tau_max - TAU_MIN) * i as f64 / (GUESS_GRID - 1) as f64;
        let mut phi = vec![0.0; r.len()];
        for i in 0..GUESS_GRID {
            for j in 0..GUESS_GRID {
                let (tau_lo, tau_hi) = (-grid(i), grid(j));
                let (x_lo, x_hi) = (tau_lo.tanh(), tau_hi.tanh());
                for (p, &rk) in phi.iter_mut().zip(r) {
                    let x = x_lo + (rk - z_lo) * (x_hi - x_lo) / (z_hi - z_lo);
                    *p = (x.atanh() - tau_lo) / (tau_hi - tau_lo);
                }
                // Least squares u ≈ u_lo + w·φ.
                let k = phi.len() as f64;
                let (mp, mu) = (phi.iter().sum::<f64>() / k, u.iter().sum::<f64>() / k);
                let (mut spp, mut spu) = (0.0, 0.0);
                for (&p, &uk) in phi.iter().zip(u) {
                    spp += (p - mp) * (p - mp);
                    spu += (p - mp) * (uk - mu);
                }
                let w = if spp > 0.0 { spu / spp } else { 0.0 };
                let w = w.clamp(lo[1], hi[1]);
                let u_lo = (mu - w * mp).clamp(lo[0], hi[0]);
                let l1: f64 = phi
                    .iter()
                    .zip(u)
                    .map(|(&p, &uk)| (uk - u_lo - w * p).abs())
                    .sum();
                if l1 < best.1 {
                    best = ([u_lo, w, tau_lo, tau_hi], l1);
                }
            }
        }
        best.0
    }
}

std::thread_local! {
    /// The model outputs of a compressed objective, one buffer per thread
    /// (an evaluation of a short compressed record would spend a tenth of
    /// its time allocating it).
    static BUF: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Eq. (6) over θ.
struct Eq6Problem<'a> {
    bounds: Bounds,
    space: Space,
    v_v: &'a [f64],
    y_lpm: &'a [f64],
    range: VoltRange,
    /// The compressed record whose weighted objective is the cost.
    compressed: Option<&'a CompressedRecord>,
}

impl Problem for Eq6Problem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, theta: &[f64]) -> f64 {
        let params = self.space.decode(theta);
        match (InversePi::new(params, self.range), self.compressed) {
            (Ok(m), Some(c)) => BUF
                .with_borrow_mut(|buf| c.objective_with(&m, buf))
                .unwrap_or(f64::INFINITY),
            (Ok(m), None) => m
                .sum_abs_error(self.y_lpm, self.v_v)
                .unwrap_or(f64::INFINITY),
            (Err(_), _) => f64::INFINITY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn space() -> Space {
        Space {
            n: 10,
            c_v: 10.0,
            c_y: 10.0,
            r_min: 0.0,
            r_max: 0.9,
            u_min: 0.0,
            u_max: 0.75,
            sign: 1.0,
            tau_max: DEFAULT_TAU_MAX,
        }
    }

    /// decode ∘ project is the identity on the box (up to rounding): the
    /// coordinates really parameterise the normalised model.
    #[test]
    fn project_inverts_decode() {
        let s = space();
        let theta = [0.3, 1.5, 0.7, 0.1, 0.6, -2.0, 1.5, 0.05, 0.65, -1.2, 3.0];
        let p = s.decode(&theta);
        let a_n: f64 = (0..=p.n).map(|j| p.weight(j)).sum();
        assert!((a_n - 1.0).abs() < 1e-14, "A_N = {a_n}");
        assert!(p.a_l[1] > 0.0 && p.a_r[1] > 0.0);
        let back = s.project(&p).unwrap();
        for (a, b) in theta.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12, "{theta:?}\n{back:?}");
        }
    }

    /// The scale redundancy: multiplying c_g0, c_g1 by κ and a₂ by 1/κ maps
    /// to the same θ.
    #[test]
    fn scale_redundancy_is_removed() {
        let s = space();
        let theta = [0.2, -1.0, -0.5, 0.1, 0.6, -2.0, 1.5, 0.05, 0.65, -1.2, 3.0];
        let p = s.decode(&theta);
        let mut q = p;
        let k = 3.7;
        q.c_g[0] *= k;
        q.c_g[1] *= k;
        q.a_l[1] /= k;
        q.a_r[1] /= k;
        let back = s.project(&q).unwrap();
        for (a, b) in theta.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    /// The paper's values project to the documented coordinates (module
    /// docs): q_max = 10·b_q, η ≈ 0, λ = ln(g₀/A_N).
    #[test]
    fn paper_values_project_inside() {
        let s = space();
        let theta = s.project(&InversePiParams::paper()).unwrap();
        let (lo, hi) = s.box_bounds();
        assert!((theta[0] - 0.00403).abs() < 1e-12);
        assert!(theta[1].abs() < 1e-7);
        // g₀/A_N = 13.204966/(13.204966 + Σ g_j), Σ g_j ≈ 10·(−0.8666).
        let a_n: f64 = (0..=10).map(|j| InversePiParams::paper().weight(j)).sum();
        assert!((theta[2] - (13.204966 / a_n).ln()).abs() < 1e-12);
        assert!((theta[2] - 1.0678).abs() < 1e-3, "{}", theta[2]);
        for (d, t) in theta.iter().enumerate() {
            assert!(lo[d] <= *t && *t <= hi[d], "{d}: {t}");
        }
    }

    proptest::proptest! {
        /// Every θ in the box gives valid parameters whose envelope
        /// arguments stay within ±tanh(τ_max) on any record inside the
        /// data's flow range: the domain constraint holds by construction.
        #[test]
        fn every_point_of_the_box_stays_in_the_domain(
            u in proptest::collection::vec(0.0..=1.0f64, DIM),
            freq in 0.001..0.05f64,
        ) {
            let s = space();
            let (lo, hi) = s.box_bounds();
            let theta: Vec<f64> = (0..DIM).map(|d| lo[d] + u[d] * (hi[d] - lo[d])).collect();
            let p = s.decode(&theta);
            proptest::prop_assert!(p.validate().is_ok());
            // A record with minor loops anywhere in [r_min, r_max]·c_y.
            let y: Vec<f64> = (0..800)
                .map(|k| {
                    let x = (k as f64 * freq).sin() * (k as f64 * 0.0031).cos();
                    s.c_y * (s.r_min + (s.r_max - s.r_min) * 0.5 * (1.0 + x))
                })
                .collect();
            let mut v = vec![0.0; y.len()];
            let stats = ehvs_core::inverse::eval_series(&p, VoltRange::default(), &y, &mut v).unwrap();
            proptest::prop_assert_eq!(stats.domain_clamped, 0);
            proptest::prop_assert!(s.max_abs_arg(&theta) <= DEFAULT_TAU_MAX.tanh());
        }
    }

    /// The search shorthands change the fit's plan, and the plan's checks
    /// reject what they should.
    #[test]
    fn shorthands_change_the_search() {
        let f = HysteresisFit::new()
            .with_seed(9)
            .with_runs(2)
            .unwrap()
            .with_swarm_size(12)
            .unwrap()
            .with_max_iterations(5)
            .unwrap()
            .with_stall(7, 1e-3)
            .unwrap()
            .with_polish(0, 10)
            .with_evaluation(Evaluation::Sequential);
        let s = f.search();
        assert_eq!((s.seed(), s.runs(), s.solver().swarm_size()), (9, 2, 12));
        assert_eq!((f.seed(), f.runs(), f.max_iterations()), (9, 2, 5));
        assert_eq!(s.rules().stall(), Some((7, 1e-3)));
        assert!(s.polish().is_none());
        assert_eq!(s.solver().evaluation(), Evaluation::Sequential);
        let polish = HysteresisFit::new().with_polish(2, 10);
        let p = polish.search().polish().unwrap();
        assert_eq!((p.runs(), p.solver().max_iter()), (2, 10));
        assert!(HysteresisFit::new().with_swarm_size(1).is_err());
        assert!(HysteresisFit::new().with_stall(0, 1e-6).is_err());
        assert!(HysteresisFit::new().with_max_iterations(0).is_err());
        assert!(HysteresisFit::new().with_runs(0).is_err());
        assert_eq!(
            HysteresisFit::new().with_search(HysteresisFit::default_search()),
            HysteresisFit::new()
        );
    }

    /// rescale keeps Φ̂⁻¹ bit-close on a record.
    #[test]
    fn rescale_keeps_the_map() {
        let p = InversePiParams::paper();
        let q = rescale(&p, 7.5, 12.0);
        let y: Vec<f64> = (0..300)
            .map(|k| 4.5 * (1.0 - (k as f64 - 150.0).abs() / 150.0))
            .collect();
        let (mut a, mut b) = (vec![0.0; 300], vec![0.0; 300]);
        ehvs_core::inverse::eval_series(&p, VoltRange::default(), &y, &mut a).unwrap();
        ehvs_core::inverse::eval_series(&q, VoltRange::default(), &y, &mut b).unwrap();
        for (x, z) in a.iter().zip(&b) {
            assert!((x - z).abs() < 1e-12, "{x} {z}");
        }
    }
}
