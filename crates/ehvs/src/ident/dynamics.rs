//! Identification of the compensated linear dynamics (Section 3): the fit
//! of eq. (12),
//!
//! ```text
//! L(X_model) = Σ_k | y(k) − y_model(k; X_model) |,
//! P(s) = (β₁ s + β₂)/(s² + α₁ s + α₂),   X_model = (α₁, α₂, β₁, β₂),   (11)
//! ```
//!
//! where y_model is the exact zero-order-hold simulation of P(s) at the
//! record's sample time, driven by the record's excitation r (the PRBS fed
//! to the feedforward-compensated valve, Figure 7).
//!
//! # Simulation
//! P(s) in controllable canonical form, x₁' = −α₁x₁ − α₂x₂ + r, x₂' = x₁,
//! y = β₁x₁ + β₂x₂, discretised exactly under ZOH
//! ([`ehvs_lti::DiscreteSiso::zoh`]: e^{AT} and ∫e^{Aτ}dτ of the 2 × 2
//! matrix, allocation-free) and stepped sample by sample: y_model(k) =
//! C x(k), x(k+1) = Φx(k) + Γr(k). There is no direct feedthrough, so
//! y_model(k) depends on r up to k − 1, as a sampled ZOH system does.
//!
//! **Initial state** ([`InitialState`]): either x(0) = 0 (the rig was at
//! rest, y starts at 0) or the steady state of the first input sample,
//! x(0) = (0, r(0)/α₂) (the rig was held at r(0) before the record, y
//! starts at P(0)·r(0)). [`InitialState::Auto`], the default, picks the one
//! that matches how the record starts: steady state if |y(0) − r(0)| <
//! |y(0)|, zero otherwise (the compensated valve has a static gain near 1).
//!
//! # Search
//! y_model is linear in β for fixed α (the state trajectory depends on α
//! only), so the fit is separable (variable projection, Golub & Pereyra
//! 1973): for each α the best β is the least-absolute-deviations regression
//! of y on the two state trajectories, solved by iteratively reweighted
//! least squares, and CNT-PSO searches only (log₁₀α₁, log₁₀α₂), seeded with
//! nothing but its random particles. Three independent swarms
//! ([`DynamicsFit::with_runs`]; one alone ends in a local minimum for about
//! 1 record in 25; one [`ehvs_optim::Plan`], [`DynamicsFit::default_search`])
//! and Nelder–Mead polishes the best α. The
//! bounds put both poles in [ω_min, ω_max] = [2π/(10·T_rec), 10·π/T_s]
//! (T_rec the record's length): α₁ ∈ [ω_min, 2ω_max], α₂ ∈ [ω_min²,
//! ω_max²]. Both are > 0, so every candidate is stable. For the paper's
//! 25 s at 0.1 s this is α₁ ∈ [0.025, 628], α₂ ∈ [6.3·10⁻⁴, 9.9·10⁴],
//! which contains X_nomi of eq. (13).
//!
//! # Search on block sums (long records)
//! The continuous-time model does not depend on the logging rate, so the
//! swarm need not see every sample of a long record.
//! [`DynamicsFit::with_search_blocks`] (off by default; `ehvs identify
//! dynamics` turns it on with [`SearchBlocks::Auto`]) lets the swarms search
//! on the record cut into blocks of m samples, with the objective
//! L_m = Σ_j |Σ_{k∈j} y(k) − Σ_{k∈j} y_model(k)| (eq. (12) of the block
//! sums; L_m ≤ L by the triangle inequality).
//! - **Exact:** the block sums of y_model are those of the full-rate ZOH
//!   simulation (to rounding): over a block where r is constant the state
//!   sum is S_m x + G_m r with S_m = Σ_{i<m} Φⁱ, G_m = Σ_{i<m} Γ_i and the
//!   next block starts at Φᵐ x + Γ_m r (Γ_i the ZOH input map over i
//!   samples), so such a block costs O(1); any other block is stepped
//!   sample by sample. The last polish (Nelder–Mead over all four
//!   parameters, below) runs on every sample, so the returned model is a
//!   local minimum of eq. (12) on the full record, as without blocks; its
//!   objective is computed on every sample. Without polish, β is the LAD
//!   solve on every sample.
//! - **Approximated:** only where the search looks (the swarms and the
//!   profile polish run on the blocks). L_m weighs the
//!   dynamics faster than the block rate less, so the swarm's basin can
//!   differ from the full search's; bench `ident_growth` and test
//!   `ident_dynamics_blocks` measure the final parameters against the
//!   full-rate fit (1 kHz PRBS records, 0.1 s and 1 ms bits: relative
//!   change ≤ 10⁻³ in every parameter, along the flat valley of the LAD
//!   objective, and the objective equal within 10⁻⁶, either side).
//! - **Auto block length:** first m₀ = ⌊K/250⌋ (at least 250 blocks, the
//!   paper's 10 Hz record has 251 samples); after the swarm the block
//!   Nyquist rate π/(mT_s) must be 4 times the fastest fitted pole,
//!   |p|max ≤ π/(4·mT_s) (block means then keep 97.5 % of a sinusoid at
//!   |p|max), else the search is redone with the m that
//!   satisfies it (at most 3 passes; m = 1 is the full search). With g the
//!   greatest common divisor of r's runs of constant value (the PRBS
//!   clock), m is cut to g, or to a divisor of g when one is at least m/2,
//!   so every block is O(1).
//! - **Cost:** a swarm evaluation is O(K/m + m) for a PRBS record (O(K) for
//!   an input that changes every sample, but the LAD solve, which needs 7
//!   passes, still runs on K/m blocks); the last polish is one O(K)
//!   simulation per evaluation.
//!
//! # References
//! G. H. Golub, V. Pereyra (1973), "The differentiation of pseudo-inverses
//! and nonlinear least squares problems whose variables separate", *SIAM J.
//! Numer. Anal.* 10(2), 413–432, <https://doi.org/10.1137/0710036>.

use std::ops::ControlFlow;
use std::time::{Duration, Instant};

use ehvs_lti::{DiscreteSiso, Tf};
use ehvs_optim::{
    Bounds, CntPso, DEFAULT_SEED, Evaluation, NelderMead, Observer, Plan, Problem, Progress,
    StopReason, StopRules,
};

use crate::signal::min_max;

use super::model_structure::check_pole_band;
use super::{IdentError, check_at_least_one, check_signal};

/// How the simulation of P(s) starts (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum InitialState {
    /// Steady state if the record starts near r(0), else zero (the default).
    #[default]
    Auto,
    /// x(0) = 0: y_model(0) = 0.
    Zero,
    /// The steady state of r(0): y_model(0) = P(0)·r(0).
    SteadyState,
}

impl InitialState {
    /// The concrete choice for a record (never `Auto`).
    #[must_use]
    pub fn resolve(self, r: &[f64], y: &[f64]) -> Self {
        match self {
            Self::Auto => match (r.first(), y.first()) {
                (Some(&r0), Some(&y0)) if (y0 - r0).abs() < y0.abs() => Self::SteadyState,
                _ => Self::Zero,
            },
            other => other,
        }
    }

    /// `"auto"`, `"zero"` or `"steady"`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Zero => "zero",
            Self::SteadyState => "steady",
        }
    }
}

/// Whether the swarm searches on block sums of a long record (module docs,
/// "Search on block sums").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SearchBlocks {
    /// Every sample (the default: the paper's fit).
    #[default]
    Off,
    /// The block length from the record and the fitted poles.
    Auto,
    /// Blocks of this many samples (1 is `Off`).
    Samples(usize),
}

/// Fewest blocks of the first auto pass (the paper's record has 251 samples).
pub const AUTO_MIN_BLOCKS: usize = 250;
/// The auto rule's margin: π/(m·T_s) ≥ this many times the fastest pole.
pub const AUTO_POLE_MARGIN: f64 = 4.0;
/// Passes of the auto rule at most.
const AUTO_MAX_PASSES: usize = 3;

/// Reweightings of the inner least-absolute-deviations solve in the swarm
/// (the profile to about 10⁻⁵ relative, enough to rank candidates).
const LAD_SWARM_ITER: usize = 6;
/// Reweightings of the inner solve in the polish and for the final β.
const LAD_MAX_ITER: usize = 40;
/// The stall tolerance of the default search, relative to Σ|y|.
const STALL_REL_TOL: f64 = 1e-8;

/// The options of an eq. (12) fit: a plan, run by [`DynamicsFit::run`].
///
/// The model options (initial state, pole band, polish) are the fit's; how
/// the swarms search is one [`Plan`] ([`with_search`](Self::with_search)),
/// which the `with_*` shorthands for seed, swarm size, iterations and runs
/// change.
///
/// # Example
/// ```
/// use ehvs::ident::DynamicsFit;
/// use ehvs::lti::DiscreteSiso;
/// // A record made by the paper's nominal model (13) under a square wave.
/// let r: Vec<f64> = (0..251).map(|k| if (k / 20) % 2 == 0 { 8.8 } else { 0.8 }).collect();
/// let mut sim = DiscreteSiso::<2>::zoh_tf(&[21.620760, 14.488049], &[1.0, 22.163734, 13.738445], 0.1)?;
/// let y: Vec<f64> = r.iter().map(|&u| sim.step(u)).collect();
/// let fit = DynamicsFit::new().with_seed(3).run(&r, &y, 0.1)?;
/// assert!(fit.mean_abs_err_lpm < 1e-6, "{}", fit.mean_abs_err_lpm);
/// assert!((fit.plant.dc_gain()? - 14.488049 / 13.738445).abs() < 1e-6);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsFit {
    search: Plan<CntPso>,
    initial_state: InitialState,
    pole_band_rad_s: Option<(f64, f64)>,
    polish: bool,
    search_blocks: SearchBlocks,
}

impl Default for DynamicsFit {
    fn default() -> Self {
        Self::new()
    }
}

impl DynamicsFit {
    /// Fewest samples a record must have: twice the 4 parameters.
    pub const MIN_SAMPLES: usize = 8;

    /// The defaults: the search [`default_search`](Self::default_search),
    /// [`InitialState::Auto`], pole band from the record (module docs),
    /// Nelder–Mead polish on.
    #[must_use]
    pub fn new() -> Self {
        Self {
            search: Self::default_search(),
            initial_state: InitialState::Auto,
            pole_band_rad_s: None,
            polish: true,
            search_blocks: SearchBlocks::Off,
        }
    }

    /// The default search: seed [`DEFAULT_SEED`], 3 runs of 20 particles
    /// (ring of radius 1, sequential evaluation: one profile costs
    /// microseconds), at most 200 iterations each, stopped after 25
    /// iterations without an improvement of 10⁻⁸ (relative: the fit scales
    /// the stall tolerance by Σ|y|), no polish in the plan (the fit polishes
    /// the best swarm's result itself, module docs).
    #[must_use]
    pub fn default_search() -> Plan<CntPso> {
        let solver = CntPso::new(DEFAULT_SEED)
            .with_swarm_size(20)
            .expect("valid default swarm")
            .with_evaluation(Evaluation::Sequential);
        let rules = StopRules::new()
            .with_max_iterations(200)
            .with_stall(25, STALL_REL_TOL)
            .expect("valid default stall rule");
        Plan::new(solver)
            .with_stop_rules(rules)
            .with_runs(3)
            .expect("valid default runs")
    }

    /// Sets how the swarms search; defaults to
    /// [`default_search`](Self::default_search). Its stall tolerance is
    /// relative to Σ|y|; a polish in it polishes each swarm on the fast
    /// profile, before the fit's own polish of the best.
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

    /// Sets the number of particles; defaults to 20.
    ///
    /// # Errors
    /// [`IdentError::Optim`] below 2 (a ring of radius 1 needs three, which
    /// is checked when the fit runs).
    pub fn with_swarm_size(mut self, n: usize) -> Result<Self, IdentError> {
        let solver = self.search.solver().clone().with_swarm_size(n)?;
        self.search = self.search.with_solver(solver);
        Ok(self)
    }

    /// Sets the swarm's iteration cap; defaults to 200.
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

    /// Sets the number of independent swarm runs (seeds
    /// [`run_seed`](ehvs_optim::run_seed)`(seed, i)`); the best swarm result is polished and
    /// kept. Defaults to 3: a single swarm of the default size ends in a
    /// local minimum (poles near −114 and −17 rad/s where the rig's are
    /// −21.6 and −0.6) for about 1 record in 25.
    ///
    /// # Errors
    /// [`IdentError::Optim`] for 0 runs.
    pub fn with_runs(mut self, runs: u32) -> Result<Self, IdentError> {
        self.search = self.search.with_runs(runs)?;
        Ok(self)
    }

    /// Sets the initial state of the simulation; defaults to
    /// [`InitialState::Auto`].
    #[must_use]
    pub fn with_initial_state(mut self, x0: InitialState) -> Self {
        self.initial_state = x0;
        self
    }

    /// Sets the band [ω_min, ω_max] (rad/s) both poles are searched in;
    /// defaults to [2π/(10·T_rec), 10·π/T_s].
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless 0 < ω_min < ω_max, both finite.
    pub fn with_pole_band(
        mut self,
        w_min_rad_s: f64,
        w_max_rad_s: f64,
    ) -> Result<Self, IdentError> {
        check_pole_band(w_min_rad_s, w_max_rad_s)?;
        self.pole_band_rad_s = Some((w_min_rad_s, w_max_rad_s));
        Ok(self)
    }

    /// Turns the Nelder–Mead polish on (default) or off.
    #[must_use]
    pub fn with_polish(mut self, on: bool) -> Self {
        self.polish = on;
        self
    }

    /// Sets whether the swarms search on block sums (module docs);
    /// defaults to [`SearchBlocks::Off`].
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] for `Samples(0)`.
    pub fn with_search_blocks(mut self, blocks: SearchBlocks) -> Result<Self, IdentError> {
        if blocks == SearchBlocks::Samples(0) {
            return Err(IdentError::InvalidOption {
                name: "search block (samples)",
                value: 0.0,
                requirement: ">= 1",
            });
        }
        self.search_blocks = blocks;
        Ok(self)
    }

    /// Whether the swarms search on block sums.
    #[must_use]
    pub fn search_blocks(&self) -> SearchBlocks {
        self.search_blocks
    }

    /// The random seed of the fit's swarm runs.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.search.seed()
    }

    /// How the swarms search.
    #[must_use]
    pub fn search(&self) -> &Plan<CntPso> {
        &self.search
    }

    /// The band the poles are searched in for a record of `samples` samples
    /// at `ts_s`, rad/s.
    #[must_use]
    pub fn pole_band_rad_s(&self, samples: usize, ts_s: f64) -> (f64, f64) {
        self.pole_band_rad_s.unwrap_or_else(|| {
            let t_rec = ts_s * samples.saturating_sub(1).max(1) as f64;
            (
                2.0 * std::f64::consts::PI / (10.0 * t_rec),
                10.0 * std::f64::consts::PI / ts_s,
            )
        })
    }

    /// Fits eq. (12) to one record: excitation `r` and measured output `y`
    /// (L/min) sampled every `ts_s` seconds.
    ///
    /// # Errors
    /// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`] (fewer
    /// than [`MIN_SAMPLES`](Self::MIN_SAMPLES)), [`IdentError::NotFinite`],
    /// [`IdentError::ConstantSignal`] (r does not change),
    /// [`IdentError::InvalidOption`] for a bad `ts_s`.
    pub fn run(&self, r: &[f64], y: &[f64], ts_s: f64) -> Result<DynamicsFitResult, IdentError> {
        self.run_observed(r, y, ts_s, &mut |_: &Progress| ControlFlow::Continue(()))
    }

    /// [`run`](Self::run), reporting the swarm's progress to `observer`.
    ///
    /// # Errors
    /// As [`run`](Self::run).
    pub fn run_observed(
        &self,
        r: &[f64],
        y: &[f64],
        ts_s: f64,
        observer: &mut dyn Observer,
    ) -> Result<DynamicsFitResult, IdentError> {
        let start = Instant::now();
        if r.len() != y.len() {
            return Err(IdentError::LengthMismatch {
                input: "r",
                input_len: r.len(),
                output: "y",
                output_len: y.len(),
            });
        }
        check_signal("r", r, Self::MIN_SAMPLES)?;
        check_signal("y", y, Self::MIN_SAMPLES)?;
        if !(ts_s.is_finite() && ts_s > 0.0) {
            return Err(IdentError::InvalidOption {
                name: "sample time (s)",
                value: ts_s,
                requirement: "finite and > 0",
            });
        }
        let (r_lo, r_hi) = min_max(r);
        if r_hi <= r_lo {
            return Err(IdentError::ConstantSignal {
                signal: "r",
                value: r_lo,
            });
        }
        let x0 = self.initial_state.resolve(r, y);
        let (w_lo, w_hi) = self.pole_band_rad_s(r.len(), ts_s);
        let bounds = Bounds::new(
            vec![w_lo.log10(), 2.0 * w_lo.log10()],
            vec![(2.0 * w_hi).log10(), 2.0 * w_hi.log10()],
        )?;
        let problem = Profile {
            bounds,
            r,
            y,
            ts_s,
            x0,
            lad_iter: LAD_SWARM_ITER,
            blocks: None,
        };
        // Independent swarms, progress reported continued across the runs;
        // the best is polished. With blocks, the swarms may run more than
        // once (module docs, auto rule).
        let mut m = match self.search_blocks {
            SearchBlocks::Off => 1,
            SearchBlocks::Samples(m) => m.min(r.len()),
            SearchBlocks::Auto => block_length(r, r.len() / AUTO_MIN_BLOCKS),
        };
        let (mut iterations, mut evaluations) = (0, 0);
        let mut pass = 0;
        let (swarm, search_block_samples) = loop {
            pass += 1;
            let blocks = (m > 1).then(|| Blocks::new(r, y, m));
            let p = Profile {
                bounds: problem.bounds.clone(),
                blocks: blocks.as_ref(),
                ..problem
            };
            let scale: f64 = match &blocks {
                Some(b) => b.y.iter().map(|v| v.abs()).sum(),
                None => y.iter().map(|v| v.abs()).sum(),
            };
            let rules = self.search.rules().clone().with_stall_tol_scaled(scale)?;
            let out = self
                .search
                .clone()
                .with_stop_rules(rules)
                .run_observed(&p, &[], observer)?;
            iterations += out.iterations;
            evaluations += out.evaluations;
            let best = out.into_best();
            if self.search_blocks != SearchBlocks::Auto || m == 1 || pass == AUTO_MAX_PASSES {
                break (best, m);
            }
            let alpha = [10f64.powf(best.x[0]), 10f64.powf(best.x[1])];
            let m_max = (std::f64::consts::PI
                / (AUTO_POLE_MARGIN * fastest_pole_rad_s(alpha) * ts_s))
                .floor();
            if m_max >= m as f64 {
                break (best, m);
            }
            // m_max ≥ 0 here (a finite, positive pole), and below m.
            m = block_length(r, m_max as usize);
        };
        // The polish and the final β use the full LAD solve.
        let fine = Profile {
            bounds: problem.bounds.clone(),
            lad_iter: LAD_MAX_ITER,
            ..problem
        };
        // With blocks, the profile polish runs on them too (it needs up to
        // 41 passes per evaluation) and the last polish on every sample.
        let blocks = (search_block_samples > 1).then(|| Blocks::new(r, y, search_block_samples));
        let fine_search = Profile {
            bounds: problem.bounds.clone(),
            lad_iter: LAD_MAX_ITER,
            blocks: blocks.as_ref(),
            ..problem
        };
        let mut theta = swarm.x.clone();
        let mut polish = None;
        if self.polish {
            let nm = NelderMead::new()
                .with_tol(1e-10)?
                .with_max_iter(2000)
                .with_initial_step(1e-3)?;
            let start_cost = fine_search.cost(&theta);
            let p = nm.minimize(&fine_search, &theta)?;
            evaluations += p.evaluations + 1;
            if p.cost < start_cost {
                theta = p.x;
            }
            polish = Some(p.stop_reason);
        }
        let alpha = [10f64.powf(theta[0]), 10f64.powf(theta[1])];
        let beta_from = if self.polish { &fine_search } else { &fine };
        let (mut beta, _) = beta_from.beta(alpha).unwrap_or(([0.0; 2], f64::INFINITY));
        let mut x = [theta[0], theta[1], beta[0], beta[1]];
        if self.polish {
            // IRLS stops within ~10⁻⁴ of the exact LAD optimum when it is
            // degenerate; a last Nelder–Mead on eq. (12) itself, over all
            // four parameters, finishes it.
            let raw = Raw::around(&fine, x)?;
            let start_cost = raw.cost(&x);
            let p = NelderMead::new()
                .with_tol(1e-12)?
                .with_max_iter(4000)
                .with_initial_step(1e-4)?
                .minimize(&raw, &x)?;
            evaluations += p.evaluations + 1;
            if p.cost < start_cost {
                x = [p.x[0], p.x[1], p.x[2], p.x[3]];
            }
        }
        let alpha = [10f64.powf(x[0]), 10f64.powf(x[1])];
        beta = [x[2], x[3]];
        let model_y = simulate(alpha, beta, r, ts_s, x0)?;
        let objective: f64 = y.iter().zip(&model_y).map(|(a, b)| (a - b).abs()).sum();
        Ok(DynamicsFitResult {
            alpha,
            beta,
            plant: Tf::new([beta[0], beta[1]], [1.0, alpha[0], alpha[1]])?,
            objective,
            mean_abs_err_lpm: objective / y.len() as f64,
            model_y,
            initial_state: x0,
            ts_s,
            history: swarm.history,
            polish,
            stop_reason: swarm.stop_reason,
            seed: self.seed(),
            iterations,
            evaluations,
            search_block_samples,
            elapsed: start.elapsed(),
        })
    }
}

/// The block length for a wanted `m`, with g the gcd of r's runs of
/// constant value: g if m ≥ g, else a divisor of g (every block then O(1))
/// if one is at least m/2, else m itself; 1 when m < 2.
fn block_length(r: &[f64], m: usize) -> usize {
    if m < 2 {
        return 1;
    }
    let mut g = 0usize;
    let mut run = 1usize;
    for w in r.windows(2) {
        if w[1].to_bits() == w[0].to_bits() {
            run += 1;
        } else {
            g = gcd(g, run);
            run = 1;
            if g == 1 {
                return m;
            }
        }
    }
    if g < 2 {
        return m;
    }
    if m >= g {
        // Longer blocks would hold several runs and be stepped.
        return g;
    }
    (1..=m)
        .rev()
        .find(|d| g.is_multiple_of(*d))
        .filter(|&d| 2 * d >= m)
        .unwrap_or(m)
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// The largest |p| of the roots of s² + α₁s + α₂, rad/s.
fn fastest_pole_rad_s(alpha: [f64; 2]) -> f64 {
    let disc = alpha[0] * alpha[0] - 4.0 * alpha[1];
    if disc >= 0.0 {
        0.5 * (alpha[0] + disc.sqrt())
    } else {
        alpha[1].sqrt()
    }
}

/// A record cut into blocks of m samples (the last may be shorter): the
/// block sums of y, and per block its first r and whether r is constant
/// over a full block.
struct Blocks {
    m: usize,
    y: Vec<f64>,
    r0: Vec<f64>,
    constant: Vec<bool>,
}

impl Blocks {
    fn new(r: &[f64], y: &[f64], m: usize) -> Self {
        let y_sum = y.chunks(m).map(|c| c.iter().sum()).collect();
        let r0 = r.chunks(m).map(|c| c[0]).collect();
        let constant = r
            .chunks(m)
            .map(|c| c.len() == m && c.iter().all(|v| v.to_bits() == c[0].to_bits()))
            .collect();
        Self {
            m,
            y: y_sum,
            r0,
            constant,
        }
    }

    /// The block sums of the state of `sys` driven by `r` from its state.
    fn state_sums(&self, sys: &DiscreteSiso<2>, r: &[f64]) -> Vec<[f64; 2]> {
        let (a, b, _, _) = sys.matrices();
        let (a, b) = (*a, *b);
        let mv = |p: &[[f64; 2]; 2], x: [f64; 2]| {
            [
                p[0][0] * x[0] + p[0][1] * x[1],
                p[1][0] * x[0] + p[1][1] * x[1],
            ]
        };
        // Φᵐ, S_m = Σ_{i<m} Φⁱ, Γ_m and G_m = Σ_{i<m} Γ_i.
        let (mut pw, mut s) = ([[1.0, 0.0], [0.0, 1.0]], [[0.0; 2]; 2]);
        let (mut gi, mut gs) = ([0.0; 2], [0.0; 2]);
        for _ in 0..self.m {
            for i in 0..2 {
                for j in 0..2 {
                    s[i][j] += pw[i][j];
                }
                gs[i] += gi[i];
            }
            let g = mv(&a, gi);
            gi = [g[0] + b[0], g[1] + b[1]];
            let c0 = mv(&a, [pw[0][0], pw[1][0]]);
            let c1 = mv(&a, [pw[0][1], pw[1][1]]);
            pw = [[c0[0], c1[0]], [c0[1], c1[1]]];
        }
        let mut x = *sys.state();
        let mut out = Vec::with_capacity(self.y.len());
        for (j, chunk) in r.chunks(self.m).enumerate() {
            if self.constant[j] {
                let u = self.r0[j];
                let sx = mv(&s, x);
                out.push([sx[0] + gs[0] * u, sx[1] + gs[1] * u]);
                let px = mv(&pw, x);
                x = [px[0] + gi[0] * u, px[1] + gi[1] * u];
            } else {
                let mut acc = [0.0; 2];
                for &u in chunk {
                    acc[0] += x[0];
                    acc[1] += x[1];
                    let ax = mv(&a, x);
                    x = [ax[0] + b[0] * u, ax[1] + b[1] * u];
                }
                out.push(acc);
            }
        }
        out
    }
}

/// The result of an eq. (12) fit.
#[derive(Debug, Clone, PartialEq)]
pub struct DynamicsFitResult {
    /// (α₁, α₂) of eq. (11), 1/s and 1/s².
    pub alpha: [f64; 2],
    /// (β₁, β₂) of eq. (11).
    pub beta: [f64; 2],
    /// P(s) = (β₁s + β₂)/(s² + α₁s + α₂), continuous time.
    pub plant: Tf,
    /// L of eq. (12) (L/min summed over the samples).
    pub objective: f64,
    /// L/K: mean absolute output error, L/min.
    pub mean_abs_err_lpm: f64,
    /// y_model(k) for every sample, L/min (Figure 9).
    pub model_y: Vec<f64>,
    /// The initial state used (never `Auto`).
    pub initial_state: InitialState,
    /// The record's sample time, s.
    pub ts_s: f64,
    /// The best swarm's convergence history (its cost is eq. (12) with the best
    /// β for each α).
    pub history: Vec<Progress>,
    /// Why the Nelder–Mead polish stopped (`None` without polish).
    pub polish: Option<StopReason>,
    /// Why the best swarm stopped.
    pub stop_reason: StopReason,
    /// The random seed used.
    pub seed: u64,
    /// Swarm iterations, all runs.
    pub iterations: u64,
    /// Profile evaluations (one ZOH, one simulation and one LAD solve each).
    pub evaluations: u64,
    /// The block length m the best swarm searched with (1: every sample;
    /// module docs, "Search on block sums").
    pub search_block_samples: usize,
    /// Wall-clock time of the fit.
    pub elapsed: Duration,
}

impl DynamicsFitResult {
    /// X_model = (α₁, α₂, β₁, β₂) in the paper's order.
    #[must_use]
    pub fn x_model(&self) -> [f64; 4] {
        [self.alpha[0], self.alpha[1], self.beta[0], self.beta[1]]
    }
}

/// The ZOH discretisation of the canonical form of 1/(s² + α₁s + α₂)
/// (state output), and its initial state for input `r0`.
fn discretise(
    alpha: [f64; 2],
    ts_s: f64,
    x0: InitialState,
    r0: f64,
) -> Result<DiscreteSiso<2>, IdentError> {
    let a = [[-alpha[0], -alpha[1]], [1.0, 0.0]];
    let mut sys = DiscreteSiso::<2>::zoh(&a, &[1.0, 0.0], &[1.0, 0.0], 0.0, ts_s)?;
    if x0 == InitialState::SteadyState {
        sys.set_state([0.0, r0 / alpha[1]]);
    }
    Ok(sys)
}

/// y_model of eq. (12): the ZOH simulation of P(s) driven by `r`, from
/// the steady state of r(0) for [`InitialState::SteadyState`] and from zero
/// otherwise (`Auto` needs a measurement to resolve; see
/// [`InitialState::resolve`]).
///
/// # Errors
/// [`IdentError::Lti`] if the discretisation fails (non-finite values).
pub fn simulate(
    alpha: [f64; 2],
    beta: [f64; 2],
    r: &[f64],
    ts_s: f64,
    x0: InitialState,
) -> Result<Vec<f64>, IdentError> {
    let mut sys = discretise(alpha, ts_s, x0, r.first().copied().unwrap_or(0.0))?;
    Ok(r.iter()
        .map(|&u| {
            let x = *sys.state();
            sys.step(u);
            beta[0] * x[0] + beta[1] * x[1]
        })
        .collect())
}

/// Eq. (12) profiled over β: a function of θ = (log₁₀α₁, log₁₀α₂).
struct Profile<'a> {
    bounds: Bounds,
    r: &'a [f64],
    y: &'a [f64],
    ts_s: f64,
    x0: InitialState,
    /// Reweightings of the inner LAD solve.
    lad_iter: usize,
    /// Search on these block sums instead of every sample.
    blocks: Option<&'a Blocks>,
}

impl Profile<'_> {
    /// The best β for α and its eq. (12) value (of the block sums, with
    /// blocks).
    fn beta(&self, alpha: [f64; 2]) -> Option<([f64; 2], f64)> {
        let mut sys = discretise(alpha, self.ts_s, self.x0, self.r[0]).ok()?;
        if let Some(b) = self.blocks {
            return lad2(&b.state_sums(&sys, self.r), &b.y, self.lad_iter);
        }
        let phi: Vec<[f64; 2]> = self
            .r
            .iter()
            .map(|&u| {
                let x = *sys.state();
                sys.step(u);
                x
            })
            .collect();
        lad2(&phi, self.y, self.lad_iter)
    }
}

impl Problem for Profile<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, theta: &[f64]) -> f64 {
        let alpha = [10f64.powf(theta[0]), 10f64.powf(theta[1])];
        self.beta(alpha).map_or(f64::INFINITY, |(_, l1)| l1)
    }
}

/// Eq. (12) itself over x = (log₁₀α₁, log₁₀α₂, β₁, β₂), for the final
/// polish: α in the profile's bounds, each β within 2(|β| + s) of its start
/// (s = max|y|/max|φ| scale of that regressor).
struct Raw<'a> {
    bounds: Bounds,
    r: &'a [f64],
    y: &'a [f64],
    ts_s: f64,
    x0: InitialState,
}

impl<'a> Raw<'a> {
    fn around(p: &Profile<'a>, x: [f64; 4]) -> Result<Self, IdentError> {
        let (lo, hi) = (p.bounds.lower(), p.bounds.upper());
        let y_max =
            p.y.iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
                .max(f64::MIN_POSITIVE);
        let w = |b: f64| 2.0 * (b.abs() + 1e-3 * y_max);
        Ok(Self {
            bounds: Bounds::new(
                vec![lo[0], lo[1], x[2] - w(x[2]), x[3] - w(x[3])],
                vec![hi[0], hi[1], x[2] + w(x[2]), x[3] + w(x[3])],
            )?,
            r: p.r,
            y: p.y,
            ts_s: p.ts_s,
            x0: p.x0,
        })
    }
}

impl Problem for Raw<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let alpha = [10f64.powf(x[0]), 10f64.powf(x[1])];
        let Ok(mut sys) = discretise(alpha, self.ts_s, self.x0, self.r[0]) else {
            return f64::INFINITY;
        };
        let mut l1 = 0.0;
        for (&u, &yk) in self.r.iter().zip(self.y) {
            let s = *sys.state();
            sys.step(u);
            l1 += (yk - x[2] * s[0] - x[3] * s[1]).abs();
        }
        l1
    }
}

/// Least absolute deviations min_β Σ|y − φβ| for two regressors by
/// iteratively reweighted least squares (weights 1/max(|e|, δ), δ = 10⁻¹²
/// of the mean |y|), at most `max_iter` reweightings, returning the best
/// iterate and its cost. Each reweighting is one pass over the data: the
/// residuals of the current β give both its cost and the next weights.
/// `None` if the regressors are not finite or both zero.
fn lad2(phi: &[[f64; 2]], y: &[f64], max_iter: usize) -> Option<([f64; 2], f64)> {
    let mut s = [0.0f64; 2];
    for p in phi {
        s[0] = s[0].max(p[0].abs());
        s[1] = s[1].max(p[1].abs());
    }
    if !(s[0].is_finite() && s[1].is_finite()) || (s[0] == 0.0 && s[1] == 0.0) {
        return None;
    }
    let s = s.map(|v| if v > 0.0 { v } else { 1.0 });
    let delta = 1e-12 * (y.iter().map(|v| v.abs()).sum::<f64>() / y.len() as f64).max(1e-300);
    // Least-squares start.
    let mut n = Normal::default();
    for (p, &yk) in phi.iter().zip(y) {
        n.add(p, yk, 1.0);
    }
    let mut b = n.solve(s)?;
    let mut best = (b, f64::INFINITY);
    let mut prev_cost = f64::INFINITY;
    for it in 0..=max_iter {
        let mut n = Normal::default();
        let mut cost = 0.0;
        for (p, &yk) in phi.iter().zip(y) {
            let e = (yk - b[0] * p[0] - b[1] * p[1]).abs();
            cost += e;
            n.add(p, yk, 1.0 / e.max(delta));
        }
        if cost < best.1 {
            best = (b, cost);
        }
        if it == max_iter || (prev_cost - cost).abs() <= 1e-10 * cost {
            break;
        }
        prev_cost = cost;
        match n.solve(s) {
            Some(next) => b = next,
            None => break,
        }
    }
    best.1.is_finite().then_some(best)
}

/// The weighted normal equations of two regressors.
#[derive(Default)]
struct Normal {
    a11: f64,
    a12: f64,
    a22: f64,
    b1: f64,
    b2: f64,
}

impl Normal {
    #[inline(always)]
    fn add(&mut self, p: &[f64; 2], y: f64, w: f64) {
        let (wp1, wp2) = (w * p[0], w * p[1]);
        self.a11 += wp1 * p[0];
        self.a12 += wp1 * p[1];
        self.a22 += wp2 * p[1];
        self.b1 += wp1 * y;
        self.b2 += wp2 * y;
    }

    /// Solves with the columns scaled by `s` (Jacobi scaling, so the
    /// singularity test is scale free); one regressor alone if singular.
    fn solve(&self, s: [f64; 2]) -> Option<[f64; 2]> {
        let (a11, a12, a22) = (
            self.a11 / (s[0] * s[0]),
            self.a12 / (s[0] * s[1]),
            self.a22 / (s[1] * s[1]),
        );
        let (b1, b2) = (self.b1 / s[0], self.b2 / s[1]);
        let det = a11 * a22 - a12 * a12;
        let x = if det > 1e-13 * a11 * a22 {
            [(a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det]
        } else if a11 >= a22 && a11 > 0.0 {
            [b1 / a11, 0.0]
        } else if a22 > 0.0 {
            [0.0, b2 / a22]
        } else {
            return None;
        };
        let b = [x[0] / s[0], x[1] / s[1]];
        (b[0].is_finite() && b[1].is_finite()).then_some(b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// LAD against a brute-force reference: the optimum of a 2-parameter
    /// LAD problem passes through two data points, so the best line through
    /// every pair of points is the exact minimiser.
    #[test]
    fn lad_matches_exhaustive_pairs() {
        let mut state = 0x5EED_u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let phi: Vec<[f64; 2]> = (0..40).map(|_| [rnd() * 4.0, 1.0 + rnd()]).collect();
        let y: Vec<f64> = phi
            .iter()
            .map(|p| 2.0 * p[0] - 0.5 * p[1] + rnd() * rnd() * 3.0)
            .collect();
        let cost = |b: [f64; 2]| -> f64 {
            phi.iter()
                .zip(&y)
                .map(|(p, yk)| (yk - b[0] * p[0] - b[1] * p[1]).abs())
                .sum()
        };
        let mut exact = f64::INFINITY;
        for i in 0..phi.len() {
            for j in i + 1..phi.len() {
                let det = phi[i][0] * phi[j][1] - phi[i][1] * phi[j][0];
                if det.abs() < 1e-12 {
                    continue;
                }
                let b0 = (y[i] * phi[j][1] - phi[i][1] * y[j]) / det;
                let b1 = (phi[i][0] * y[j] - y[i] * phi[j][0]) / det;
                exact = exact.min(cost([b0, b1]));
            }
        }
        let (b, c) = lad2(&phi, &y, LAD_MAX_ITER).unwrap();
        assert!((cost(b) - c).abs() < 1e-12);
        // IRLS stalls near a degenerate LP vertex: here 1.5e-4 above the
        // optimum (the fit's last Nelder–Mead on eq. (12) removes that).
        assert!(
            c - exact < 5e-4 * exact && c >= exact - 1e-12,
            "{c} vs {exact}"
        );
    }

    #[test]
    fn initial_state_rule() {
        assert_eq!(
            InitialState::Auto.resolve(&[8.8, 0.8], &[0.05, 1.0]),
            InitialState::Zero
        );
        assert_eq!(
            InitialState::Auto.resolve(&[8.8, 0.8], &[8.7, 1.0]),
            InitialState::SteadyState
        );
        assert_eq!(
            InitialState::Zero.resolve(&[8.8], &[8.8]),
            InitialState::Zero
        );
    }
}
