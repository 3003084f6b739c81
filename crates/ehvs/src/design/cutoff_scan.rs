//! From the cutoff to the design (issue 14, item 7): the smallest
//! achievable worst norm `γ*` at candidate cutoffs, and the feasible
//! window.
//!
//! Candidates: a logarithmic grid over 0.1–10 Hz ([`default_candidates`])
//! and, when a spectrum is at hand, the middle of each gap between
//! consecutive harmonics ([`harmonic_gaps_hz`]). At each, the min-max
//! search of [`super::robust`] ([`Goal::MinMax`], seeded) on the model
//! set with the weights' bounds kept; `γ*` is certified for the gains
//! found (not its optimality), so a cutoff marked feasible is feasible.

use super::DesignError;
use super::cutoff::Harmonic;
use super::robust::{Goal, ModelSet, RobustOptions, tune_robust};
use super::weights::{WeightBounds, Weights};

/// Points per decade of [`default_candidates`].
pub const GRID_PER_DECADE: usize = 5;

/// One candidate cutoff.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CutoffPoint {
    /// The cutoff, Hz.
    pub cutoff_hz: f64,
    /// Certified upper bound of the min-max `γ*` found.
    pub gamma_upper_bound: f64,
    /// `γ* <= 1 − margin`.
    pub feasible: bool,
    /// Whether the candidate is the middle of a gap between harmonics.
    pub harmonic_gap: bool,
}

/// The log grid over 0.1–10 Hz, [`GRID_PER_DECADE`] points per decade.
#[must_use]
pub fn default_candidates() -> Vec<f64> {
    let n = 2 * GRID_PER_DECADE;
    (0..=n)
        .map(|i| 10f64.powf(-1.0 + 2.0 * i as f64 / n as f64))
        .collect()
}

/// The middle (geometric) of each gap between consecutive harmonics, Hz.
#[must_use]
pub fn harmonic_gaps_hz(harmonics: &[Harmonic]) -> Vec<f64> {
    harmonics
        .windows(2)
        .map(|h| (h[0].freq_hz * h[1].freq_hz).sqrt())
        .collect()
}

/// `γ*` at each cutoff of `grid_hz` and of `gaps_hz` (sorted, ascending).
///
/// # Errors
/// As [`Weights::from_hz`] and [`tune_robust`].
pub fn scan_cutoffs(
    set: &ModelSet,
    bounds: WeightBounds,
    grid_hz: &[f64],
    gaps_hz: &[f64],
    opts: &RobustOptions,
) -> Result<Vec<CutoffPoint>, DesignError> {
    let limit = 1.0 - opts.margin;
    let mut cands: Vec<(f64, bool)> = grid_hz.iter().map(|&f| (f, false)).collect();
    cands.extend(gaps_hz.iter().map(|&f| (f, true)));
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = Vec::with_capacity(cands.len());
    for (f, gap) in cands {
        let w = Weights::from_hz(f, bounds)?;
        let r = tune_robust(set, &w, Goal::MinMax, opts)?;
        let g = r.certificate.gamma_upper_bound;
        out.push(CutoffPoint {
            cutoff_hz: f,
            gamma_upper_bound: g,
            feasible: g <= limit,
            harmonic_gap: gap,
        });
    }
    Ok(out)
}

/// The feasible cutoff nearest to `cutoff_hz` in log distance.
#[must_use]
pub fn nearest_feasible(points: &[CutoffPoint], cutoff_hz: f64) -> Option<CutoffPoint> {
    points
        .iter()
        .filter(|p| p.feasible)
        .min_by(|a, b| {
            let d = |p: &CutoffPoint| (p.cutoff_hz / cutoff_hz).ln().abs();
            d(a).total_cmp(&d(b))
        })
        .copied()
}

/// The lowest and highest feasible cutoffs scanned (the window; feasible
/// points need not be contiguous, see the points).
#[must_use]
pub fn feasible_window(points: &[CutoffPoint]) -> Option<(f64, f64)> {
    let f: Vec<f64> = points
        .iter()
        .filter(|p| p.feasible)
        .map(|p| p.cutoff_hz)
        .collect();
    Some((*f.first()?, *f.last()?))
}
