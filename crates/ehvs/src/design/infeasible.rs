//! What to say when a spec is infeasible (issue 14, item 6): the min-max
//! gains with `γ*` certified, and what would make the spec feasible.
//!
//! * **Min-max gains**: [`tune_robust`] with [`Goal::MinMax`], the gains
//!   that minimise `γ`, the worst constrained norm over the model set and
//!   the loops; `γ*` is certified for those gains (a proven interval), its
//!   optimality is not (a seeded swarm and a polish).
//! * **Scaling of `W_S`** (equivalently of `M1`, eq. 19: `W_S` is linear
//!   in `M1`): [`Goal::MinWs`] minimises the worst `W_S` norm with every
//!   `W_T` norm held at the limit; with those gains the spec holds for
//!   `M1' = c·M1`, `c = limit / ū`, `ū` the certified worst `W_S` upper
//!   bound (exact: the norm scales with `c`). `None` if even the `W_T`
//!   constraints alone cannot be met.
//! * **Sample time** (with a sampled loop): if the continuous constraints
//!   alone are feasible (min-max `γ* <= limit` without the sampled loop),
//!   the min-max search is repeated at the sample times
//!   `T·f`, `f ∈ `[`TS_FACTORS`], largest first, down to the first with
//!   `γ* <= limit`; then [`TS_BISECTIONS`] halvings of the bracket between
//!   it and the infeasible sample time above it move the answer up to the
//!   largest feasible sample time in that bracket (within 1/2^3 of it).
//!   Feasibility need not be monotone in `T` (see
//!   [`super::sampled::max_feasible_ts`]), so a larger feasible `T` above
//!   an infeasible grid point is not searched for.

use ehvs_core::pid::PidGains;

use super::DesignError;
use super::robust::{Goal, ModelSet, RobustOptions, RobustResult, tune_robust};
use super::weights::Weights;

/// The fractions of the sample time tried by the sample-time remedy.
pub const TS_FACTORS: [f64; 6] = [0.75, 0.5, 0.35, 0.25, 0.15, 0.1];

/// Halvings of the bracket around the first feasible grid sample time.
pub const TS_BISECTIONS: usize = 3;

/// The smallest scaling of `W_S` (of `M1`) that makes the spec feasible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WsScale {
    /// `c`: the spec holds with `c·W_S` (`c < 1` tightens nothing: it
    /// relaxes (24)).
    pub factor: f64,
    /// `c·M1`.
    pub m1: f64,
    /// The gains that meet it.
    pub gains: PidGains,
}

/// One sample time tried by the sample-time remedy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsTrial {
    /// The sample time, s.
    pub ts_s: f64,
    /// Certified upper bound of the min-max `γ*` found there.
    pub gamma_upper_bound: f64,
    /// `γ* <= limit`.
    pub feasible: bool,
}

/// The sample-time remedy.
#[derive(Debug, Clone, PartialEq)]
pub struct TsRemedy {
    /// The min-max `γ*` of the continuous constraints alone (certified
    /// upper bound); above the limit no sample time helps.
    pub continuous_gamma_upper_bound: f64,
    /// The largest feasible sample time found (module docs), s.
    pub ts_s: Option<f64>,
    /// The min-max gains there.
    pub gains: Option<PidGains>,
    /// Every sample time tried, largest first.
    pub trials: Vec<TsTrial>,
}

/// The diagnosis of an infeasible spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Infeasibility {
    /// The min-max gains and their certificate (`γ*` is
    /// `certificate.gamma` … `certificate.gamma_upper_bound`).
    pub min_max: RobustResult,
    /// The labels of the models whose constraints bind at the min-max
    /// gains (an upper bound within 1e-4 of `γ*`).
    pub binding_models: Vec<usize>,
    /// The `W_S` (`M1`) scaling.
    pub ws_scale: Option<WsScale>,
    /// The sample-time remedy (with a sampled loop only).
    pub sample_time: Option<TsRemedy>,
}

/// Diagnoses the spec `set`, `w` (module docs).
///
/// # Errors
/// As [`tune_robust`].
pub fn diagnose(
    set: &ModelSet,
    w: &Weights,
    opts: &RobustOptions,
) -> Result<Infeasibility, DesignError> {
    let limit = 1.0 - opts.margin;
    let min_max = tune_robust(set, w, Goal::MinMax, opts)?;
    let g = min_max.certificate.gamma_upper_bound;
    let mut binding_models: Vec<usize> = min_max
        .certificate
        .active
        .iter()
        .filter(|a| a.upper_bound >= g * (1.0 - 1e-4))
        .map(|a| a.model)
        .collect();
    binding_models.sort_unstable();
    binding_models.dedup();
    let ws = tune_robust(set, w, Goal::MinWs, opts)?;
    let ws_scale = (ws.feasible && ws.objective.is_finite() && ws.objective > 0.0).then(|| {
        let factor = limit / ws.objective;
        WsScale {
            factor,
            m1: factor * w.bounds().m1,
            gains: ws.gains,
        }
    });
    let sample_time = match set.sampled {
        Some(spec) if set.continuous => {
            let cont_set = set.clone().with_sampled(None);
            let cont = tune_robust(&cont_set, w, Goal::MinMax, opts)?;
            let cg = cont.certificate.gamma_upper_bound;
            let mut trials = Vec::new();
            let (mut ts_s, mut gains) = (None, None);
            let trial = |ts: f64, trials: &mut Vec<TsTrial>| {
                let s = set.clone().with_sampled(Some(spec.with_ts(ts)));
                let r = tune_robust(&s, w, Goal::MinMax, opts)?;
                let gu = r.certificate.gamma_upper_bound;
                trials.push(TsTrial {
                    ts_s: ts,
                    gamma_upper_bound: gu,
                    feasible: gu <= limit,
                });
                Ok::<_, DesignError>((gu <= limit).then_some(r.gains))
            };
            if cg <= limit {
                // The spec's own sample time is infeasible (else no diagnosis).
                let mut above = spec.ts_s;
                for f in TS_FACTORS {
                    let ts = spec.ts_s * f;
                    if let Some(g) = trial(ts, &mut trials)? {
                        (ts_s, gains) = (Some(ts), Some(g));
                        break;
                    }
                    above = ts;
                }
                if let Some(mut below) = ts_s {
                    for _ in 0..TS_BISECTIONS {
                        let mid = 0.5 * (below + above);
                        match trial(mid, &mut trials)? {
                            Some(g) => {
                                (below, ts_s, gains) = (mid, Some(mid), Some(g));
                            }
                            None => above = mid,
                        }
                    }
                }
                trials.sort_by(|a, b| b.ts_s.total_cmp(&a.ts_s));
            }
            Some(TsRemedy {
                continuous_gamma_upper_bound: cg,
                ts_s,
                gains,
                trials,
            })
        }
        _ => None,
    };
    Ok(Infeasibility {
        min_max,
        binding_models,
        ws_scale,
        sample_time,
    })
}
