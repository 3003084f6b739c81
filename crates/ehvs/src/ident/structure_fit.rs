//! The fit of a linear model of any [`ModelStructure`] (N ≤ 4 poles, M < N
//! zeros, K samples of input delay) to one record or to several at once
//! (`identify dynamics --poles/--zeros/--delay-samples/--joint`).
//!
//! # Objective
//! Eq. (12) generalised: L = Σ_records Σ_k |y(k) − ŷ(k)|, ŷ the exact ZOH
//! simulation of [`LinearModel::simulate`] from each record's initial
//! state ([`InitialState::resolve`] per record). A joint fit shares one
//! model across the records; each record keeps its own initial state and
//! sample time.
//!
//! # Search
//! As [`super::dynamics`] for eq. (12): ŷ is linear in the numerator b for
//! a fixed denominator, so the fit is separable. CNT-PSO searches θ_den
//! (the log₁₀ factor coefficients of [`ModelStructure::den_from_theta`],
//! stable by construction) in the box of [`ModelStructure::den_bounds`]
//! for the pole band [ω_min, ω_max] = [2π/(10·T_rec), 10π/T_s] (longest
//! record, shortest sample time); for each θ_den the best b is the
//! least-absolute-deviations regression of y on the regressors of
//! [`ModelStructure::regressors`] (stacked over the records), solved by
//! iteratively reweighted least squares. Nelder–Mead polishes the best
//! swarm result on the profile with the full inner solve. IRLS stops
//! within about 10⁻⁴ (relative) of the exact LAD optimum when that is
//! degenerate; the objective reported is eq. (12) of the returned model,
//! computed by simulation.

use std::time::{Duration, Instant};

use ehvs_optim::{Bounds, CntPso, NelderMead, Plan, Problem, StopReason};

use super::dynamics::InitialState;
use super::model_structure::{IoRecord, LinearModel, ModelStructure, check_pole_band};
use super::{IdentError, check_at_least_one, check_signal};
use crate::signal::min_max;

/// Reweightings of the inner LAD solve during the swarm search.
const LAD_SWARM_ITER: usize = 6;
/// Reweightings of the inner solve in the polish and for the final b.
const LAD_MAX_ITER: usize = 40;

/// The options of a structure fit: run by [`StructureFit::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct StructureFit {
    search: Plan<CntPso>,
    initial_state: InitialState,
    pole_band_rad_s: Option<(f64, f64)>,
    polish: bool,
}

impl Default for StructureFit {
    fn default() -> Self {
        Self::new()
    }
}

impl StructureFit {
    /// The defaults: [`default_search`](Self::default_search),
    /// [`InitialState::Auto`], the pole band from the records, polish on.
    #[must_use]
    pub fn new() -> Self {
        Self {
            search: Self::default_search(),
            initial_state: InitialState::Auto,
            pole_band_rad_s: None,
            polish: true,
        }
    }

    /// The default search, as [`super::DynamicsFit::default_search`]: seed
    /// [`ehvs_optim::DEFAULT_SEED`], 3 runs of 20 particles, at most 200 iterations,
    /// stopped after 25 iterations without a relative improvement of 10⁻⁸.
    #[must_use]
    pub fn default_search() -> Plan<CntPso> {
        super::DynamicsFit::default_search()
    }

    /// Sets the random seed.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        let solver = self.search.solver().clone().with_seed(seed);
        self.search = self.search.with_solver(solver);
        self
    }

    /// Sets the number of independent swarm runs; defaults to 3.
    ///
    /// # Errors
    /// [`IdentError::Optim`] for 0.
    pub fn with_runs(mut self, runs: u32) -> Result<Self, IdentError> {
        self.search = self.search.with_runs(runs)?;
        Ok(self)
    }

    /// Sets each swarm's iteration cap; defaults to 200.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] for 0.
    pub fn with_max_iterations(mut self, n: u64) -> Result<Self, IdentError> {
        check_at_least_one("max iterations", n)?;
        let rules = self.search.rules().clone().with_max_iterations(n);
        self.search = self.search.with_stop_rules(rules);
        Ok(self)
    }

    /// Sets the initial-state rule (resolved per record); defaults to
    /// [`InitialState::Auto`].
    #[must_use]
    pub fn with_initial_state(mut self, x0: InitialState) -> Self {
        self.initial_state = x0;
        self
    }

    /// Sets the pole band [ω_min, ω_max], rad/s.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless 0 < ω_min < ω_max, finite.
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

    /// The random seed.
    #[must_use]
    pub fn seed(&self) -> u64 {
        self.search.seed()
    }

    /// The pole band for `records`: the set band, or [2π/(10·T_rec),
    /// 10π/T_s] with the longest T_rec and the shortest T_s.
    #[must_use]
    pub fn pole_band_rad_s(&self, records: &[IoRecord<'_>]) -> (f64, f64) {
        self.pole_band_rad_s.unwrap_or_else(|| {
            let t_rec = records
                .iter()
                .map(|r| r.ts_s * r.r.len().saturating_sub(1).max(1) as f64)
                .fold(0.0f64, f64::max);
            let ts = records.iter().map(|r| r.ts_s).fold(f64::INFINITY, f64::min);
            (
                2.0 * std::f64::consts::PI / (10.0 * t_rec),
                10.0 * std::f64::consts::PI / ts,
            )
        })
    }

    /// Fits `structure` to `records` jointly (one record: an ordinary fit).
    ///
    /// # Errors
    /// [`IdentError::NoExperiments`] for no record;
    /// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`] (fewer
    /// than twice the parameters, or than K + 2), [`IdentError::NotFinite`],
    /// [`IdentError::ConstantSignal`] (r constant in every record),
    /// [`IdentError::InvalidOption`] for a bad sample time, and the
    /// optimiser's errors.
    pub fn run(
        &self,
        structure: &ModelStructure,
        records: &[IoRecord<'_>],
    ) -> Result<StructureFitResult, IdentError> {
        let start = Instant::now();
        if records.is_empty() {
            return Err(IdentError::NoExperiments);
        }
        let needed = (2 * structure.n_params()).max(structure.delay_samples + 2);
        let mut excited = false;
        for rec in records {
            if rec.r.len() != rec.y.len() {
                return Err(IdentError::LengthMismatch {
                    input: "r",
                    input_len: rec.r.len(),
                    output: "y",
                    output_len: rec.y.len(),
                });
            }
            check_signal("r", rec.r, needed)?;
            check_signal("y", rec.y, needed)?;
            if !(rec.ts_s.is_finite() && rec.ts_s > 0.0) {
                return Err(IdentError::InvalidOption {
                    name: "sample time (s)",
                    value: rec.ts_s,
                    requirement: "finite and > 0",
                });
            }
            let (lo, hi) = min_max(rec.r);
            excited |= hi > lo;
        }
        if !excited {
            return Err(IdentError::ConstantSignal {
                signal: "r",
                value: records[0].r[0],
            });
        }
        let x0: Vec<InitialState> = records
            .iter()
            .map(|rec| self.initial_state.resolve(rec.r, rec.y))
            .collect();
        let (w_lo, w_hi) = self.pole_band_rad_s(records);
        let (lower, upper) = structure.den_bounds(w_lo, w_hi)?;
        let y: Vec<f64> = records.iter().flat_map(|r| r.y.iter().copied()).collect();
        let problem = Profile {
            bounds: Bounds::new(lower, upper)?,
            structure: *structure,
            records,
            x0: &x0,
            y: &y,
            lad_iter: LAD_SWARM_ITER,
        };
        let rules = self
            .search
            .rules()
            .clone()
            .with_stall_tol_scaled(y.iter().map(|v| v.abs()).sum::<f64>())?;
        let out = self
            .search
            .clone()
            .with_stop_rules(rules)
            .run(&problem, &[])?;
        let (iterations, mut evaluations) = (out.iterations, out.evaluations);
        let swarm = out.into_best();
        let fine = Profile {
            lad_iter: LAD_MAX_ITER,
            bounds: problem.bounds.clone(),
            ..problem
        };
        let mut theta = swarm.x.clone();
        let mut polish = None;
        if self.polish {
            let nm = NelderMead::new()
                .with_tol(1e-10)?
                .with_max_iter(2000)
                .with_initial_step(1e-3)?;
            let start_cost = fine.cost(&theta);
            let p = nm.minimize(&fine, &theta)?;
            evaluations += p.evaluations + 1;
            if p.cost < start_cost {
                theta = p.x;
            }
            polish = Some(p.stop_reason);
        }
        let b = fine
            .numerator(&theta)
            .map(|(b, _)| b)
            .ok_or(IdentError::InvalidOption {
                name: "fit",
                value: 0.0,
                requirement: "regressors that are finite and not all zero",
            })?;
        let mut full = theta.clone();
        full.extend_from_slice(&b);
        let model = structure.model(&full)?;
        let mut objective = 0.0;
        let mut model_y = Vec::with_capacity(records.len());
        for (rec, &x) in records.iter().zip(&x0) {
            let yh = model.simulate(rec.r, rec.ts_s, x)?;
            objective += rec
                .y
                .iter()
                .zip(&yh)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>();
            model_y.push(yh);
        }
        Ok(StructureFitResult {
            structure: *structure,
            model,
            objective,
            mean_abs_err_lpm: objective / y.len() as f64,
            model_y,
            initial_states: x0,
            band_rad_s: (w_lo, w_hi),
            stop_reason: swarm.stop_reason,
            polish,
            seed: self.seed(),
            iterations,
            evaluations,
            elapsed: start.elapsed(),
        })
    }
}

/// The result of a [`StructureFit`].
#[derive(Debug, Clone, PartialEq)]
pub struct StructureFitResult {
    /// The structure fitted.
    pub structure: ModelStructure,
    /// The model (monic denominator, K samples of delay).
    pub model: LinearModel,
    /// Σ|y − ŷ| over every record's samples, L/min.
    pub objective: f64,
    /// The objective over the total number of samples, L/min.
    pub mean_abs_err_lpm: f64,
    /// ŷ of every record, in record order.
    pub model_y: Vec<Vec<f64>>,
    /// The initial state of every record (never `Auto`).
    pub initial_states: Vec<InitialState>,
    /// The pole band searched, rad/s.
    pub band_rad_s: (f64, f64),
    /// Why the best swarm stopped.
    pub stop_reason: StopReason,
    /// Why the polish stopped (`None` without polish).
    pub polish: Option<StopReason>,
    /// The random seed.
    pub seed: u64,
    /// Swarm iterations, all runs.
    pub iterations: u64,
    /// Profile evaluations.
    pub evaluations: u64,
    /// Wall-clock time of the fit.
    pub elapsed: Duration,
}

/// The objective profiled over the numerator: a function of θ_den.
struct Profile<'a> {
    bounds: Bounds,
    structure: ModelStructure,
    records: &'a [IoRecord<'a>],
    x0: &'a [InitialState],
    /// Every record's y, concatenated.
    y: &'a [f64],
    lad_iter: usize,
}

impl Profile<'_> {
    /// The best numerator for θ_den and its objective.
    fn numerator(&self, theta_den: &[f64]) -> Option<(Vec<f64>, f64)> {
        let p = self.structure.zeros + 1;
        let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(self.y.len()); p];
        for (rec, &x0) in self.records.iter().zip(self.x0) {
            let phi = self
                .structure
                .regressors(theta_den, rec.r, rec.ts_s, x0)
                .ok()?;
            for (c, f) in cols.iter_mut().zip(phi) {
                c.extend(f);
            }
        }
        lad(&cols, self.y, self.lad_iter)
    }
}

impl Problem for Profile<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, theta: &[f64]) -> f64 {
        self.numerator(theta).map_or(f64::INFINITY, |(_, c)| c)
    }
}

/// Least absolute deviations min_b Σ|y − Σ_i b_i φ_i| (columns `phi`, at
/// most 4) by iteratively reweighted least squares (weights 1/max(|e|, δ),
/// δ = 10⁻¹² of the mean |y|), at most `max_iter` reweightings; the best
/// iterate and its cost. `None` if the columns are not finite or all zero.
// The small dense solves index as the formulas do.
#[allow(clippy::needless_range_loop)]
pub(crate) fn lad(phi: &[Vec<f64>], y: &[f64], max_iter: usize) -> Option<(Vec<f64>, f64)> {
    let p = phi.len();
    let scale: Vec<f64> = phi
        .iter()
        .map(|c| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .collect();
    if scale.iter().any(|s| !s.is_finite()) || scale.iter().all(|&s| s == 0.0) {
        return None;
    }
    let scale: Vec<f64> = scale
        .iter()
        .map(|&s| if s > 0.0 { s } else { 1.0 })
        .collect();
    let delta = 1e-12 * (y.iter().map(|v| v.abs()).sum::<f64>() / y.len() as f64).max(1e-300);
    let residual = |b: &[f64], k: usize| -> f64 {
        let mut e = y[k];
        for (bi, c) in b.iter().zip(phi) {
            e -= bi * c[k];
        }
        e
    };
    let solve = |w: &dyn Fn(usize) -> f64| -> Option<Vec<f64>> {
        let mut a = [[0.0f64; 5]; 4];
        for k in 0..y.len() {
            let wk = w(k);
            for i in 0..p {
                let pi = phi[i][k] / scale[i] * wk;
                for j in i..p {
                    a[i][j] += pi * phi[j][k] / scale[j];
                }
                a[i][4] += pi * y[k];
            }
        }
        for i in 0..p {
            for j in 0..i {
                a[i][j] = a[j][i];
            }
        }
        let x = gauss(&mut a, p)?;
        let b: Vec<f64> = x.iter().zip(&scale).map(|(v, s)| v / s).collect();
        b.iter().all(|v| v.is_finite()).then_some(b)
    };
    let mut b = solve(&|_| 1.0)?;
    let mut best = (b.clone(), f64::INFINITY);
    let mut prev = f64::INFINITY;
    for it in 0..=max_iter {
        let e: Vec<f64> = (0..y.len()).map(|k| residual(&b, k).abs()).collect();
        let cost: f64 = e.iter().sum();
        if cost < best.1 {
            best = (b.clone(), cost);
        }
        if it == max_iter || (prev - cost).abs() <= 1e-10 * cost {
            break;
        }
        prev = cost;
        match solve(&|k| 1.0 / e[k].max(delta)) {
            Some(next) => b = next,
            None => break,
        }
    }
    best.1.is_finite().then_some(best)
}

/// Solves the p × p system in `a` (augmented column 4) by Gaussian
/// elimination with partial pivoting; `None` if (numerically) singular.
#[allow(clippy::needless_range_loop)]
fn gauss(a: &mut [[f64; 5]; 4], p: usize) -> Option<Vec<f64>> {
    let diag_max = (0..p).map(|i| a[i][i].abs()).fold(0.0f64, f64::max);
    if diag_max <= 0.0 {
        return None;
    }
    for col in 0..p {
        let piv = (col..p).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-13 * diag_max {
            return None;
        }
        a.swap(col, piv);
        for row in col + 1..p {
            let f = a[row][col] / a[col][col];
            for c in col..p {
                a[row][c] -= f * a[col][c];
            }
            a[row][4] -= f * a[col][4];
        }
    }
    let mut x = vec![0.0; p];
    for i in (0..p).rev() {
        let mut s = a[i][4];
        for j in i + 1..p {
            s -= a[i][j] * x[j];
        }
        x[i] = s / a[i][i];
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With one column LAD is the weighted median: b minimises Σ|y − b φ|,
    /// for φ = 1 the median of y.
    #[test]
    fn lad_of_a_constant_column_is_the_median() {
        let y = [3.0, -1.0, 7.0, 2.0, 100.0];
        let (b, c) = lad(&[vec![1.0; 5]], &y, 60).unwrap();
        assert!((b[0] - 3.0).abs() < 1e-6, "{b:?}");
        assert!((c - (4.0 + 0.0 + 4.0 + 1.0 + 97.0)).abs() < 1e-5, "{c}");
    }

    #[test]
    fn gauss_solves_and_refuses_singular() {
        let mut a = [[0.0; 5]; 4];
        a[0] = [2.0, 1.0, 0.0, 0.0, 5.0];
        a[1] = [1.0, 3.0, 0.0, 0.0, 10.0];
        let x = gauss(&mut a, 2).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-15 && (x[1] - 3.0).abs() < 1e-15);
        let mut s = [[0.0; 5]; 4];
        s[0] = [1.0, 2.0, 0.0, 0.0, 1.0];
        s[1] = [2.0, 4.0, 0.0, 0.0, 2.0];
        assert!(gauss(&mut s, 2).is_none());
    }
}
