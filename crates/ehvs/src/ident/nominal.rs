//! The nominal model out of several identified candidates (Figure 8), and
//! the whole Section 3 step: one eq. (12) fit per PRBS record, then the
//! selection ([`identify_plant`]).
//!
//! # Rule: minimax relative distance of frequency responses
//! The feedback design treats the spread of the candidates as multiplicative
//! uncertainty around the nominal model (the W_T bound of eq. (18)). For
//! candidate i as nominal, the relative error that covers candidate j is
//!
//! ```text
//! d_ij = max_{ω ∈ band} |P_j(jω) − P_i(jω)| / |P_i(jω)|,
//! ```
//!
//! and the nominal is the candidate whose worst case max_j d_ij is smallest:
//! the smallest multiplicative uncertainty radius that covers all the others.
//! Ties go to the lower eq. (12) objective, then to the lower index. The band
//! is the one the records inform: from 2π/T_rec (one cycle over the longest
//! record) to the Nyquist frequency π/T_s (the shortest sample time), on
//! [`SELECTION_POINTS`] logarithmically spaced frequencies. A candidate with
//! a zero of |P_i| on the band has an infinite radius and is picked only if
//! every candidate has one.

use std::time::{Duration, Instant};

use ehvs_lti::{BodeData, Tf, bode, log_grid};
use rayon::prelude::*;

use super::IdentError;
use super::dynamics::{DynamicsFit, DynamicsFitResult};
use crate::data::plant_file::{PlantCandidate, PlantFile};

/// Frequencies of the selection grid.
pub const SELECTION_POINTS: usize = 200;

/// Frequencies of the Bode data.
pub const BODE_POINTS: usize = 300;

/// The selection rule (module docs). One rule today; an enum so that the
/// report names it and a future rule does not change the result type.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum NominalRule {
    /// argmin_i max_j max_ω |P_j − P_i|/|P_i| over the band.
    #[default]
    MinimaxRelative,
}

/// The outcome of [`select_nominal`].
#[derive(Debug, Clone, PartialEq)]
pub struct NominalSelection {
    /// The rule applied.
    pub rule: NominalRule,
    /// Index of the nominal candidate.
    pub index: usize,
    /// The band, rad/s.
    pub band_rad_s: (f64, f64),
    /// `distance[i][j]` = d_ij (0 on the diagonal, may be +∞, never NaN).
    pub distance: Vec<Vec<f64>>,
    /// max_j d_ij for every candidate i: the multiplicative radius needed
    /// with i as nominal.
    pub worst_distance: Vec<f64>,
}

/// Applies the minimax rule (module docs) to `plants` over `band_rad_s`;
/// `objectives` (same length, or empty) break ties.
///
/// # Errors
/// [`IdentError::NoExperiments`] for no plants; [`IdentError::InvalidOption`]
/// unless 0 < band.0 < band.1, both finite.
pub fn select_nominal(
    plants: &[Tf],
    objectives: &[f64],
    band_rad_s: (f64, f64),
) -> Result<NominalSelection, IdentError> {
    if plants.is_empty() {
        return Err(IdentError::NoExperiments);
    }
    let (lo, hi) = band_rad_s;
    if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo) {
        return Err(IdentError::InvalidOption {
            name: "selection band (rad/s)",
            value: if lo.is_finite() && lo > 0.0 { hi } else { lo },
            requirement: "0 < lower < upper, finite",
        });
    }
    let grid = log_grid(lo, hi, SELECTION_POINTS);
    let responses: Vec<Vec<_>> = plants
        .iter()
        .map(|p| grid.iter().map(|&w| p.freq_response(w)).collect())
        .collect();
    let n = plants.len();
    let mut distance = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            let d = responses[i]
                .iter()
                .zip(&responses[j])
                .map(|(pi, pj)| {
                    let e = (pj - pi).norm() / pi.norm();
                    if e.is_nan() { f64::INFINITY } else { e }
                })
                .fold(0.0, f64::max);
            distance[i][j] = d;
        }
    }
    let worst_distance: Vec<f64> = distance
        .iter()
        .map(|row| row.iter().copied().fold(0.0, f64::max))
        .collect();
    let objective = |i: usize| objectives.get(i).copied().unwrap_or(0.0);
    let index = (0..n)
        .min_by(|&a, &b| {
            worst_distance[a]
                .total_cmp(&worst_distance[b])
                .then(objective(a).total_cmp(&objective(b)))
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    Ok(NominalSelection {
        rule: NominalRule::MinimaxRelative,
        index,
        band_rad_s,
        distance,
        worst_distance,
    })
}

/// One PRBS record: excitation r, measured output y (L/min), sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DynamicsRecord<'a> {
    /// The excitation fed to the compensated valve.
    pub r: &'a [f64],
    /// The measured flow, L/min.
    pub y: &'a [f64],
    /// The sample time, s.
    pub ts_s: f64,
}

/// The result of [`identify_plant`]: every candidate, the selection and
/// the Bode data of all of them (Figure 8).
#[derive(Debug, Clone, PartialEq)]
pub struct PlantIdentification {
    /// One fit per record, in record order; candidate i used seed
    /// `fit.seed() + i` (wrapping).
    pub candidates: Vec<DynamicsFitResult>,
    /// The selection.
    pub selection: NominalSelection,
    /// Bode data of every candidate ([`ehvs_lti::bode`]) on one grid, from
    /// a decade below to a decade above the selection band ([`BODE_POINTS`]
    /// frequencies).
    pub bode: Vec<BodeData>,
    /// Wall-clock time of all fits and the selection.
    pub elapsed: Duration,
}

impl PlantIdentification {
    /// Index of the nominal candidate.
    #[must_use]
    pub fn nominal_index(&self) -> usize {
        self.selection.index
    }

    /// The nominal fit.
    #[must_use]
    pub fn nominal(&self) -> &DynamicsFitResult {
        &self.candidates[self.selection.index]
    }

    /// The `plant.toml` contents: the nominal plant and every candidate with
    /// its objective.
    #[must_use]
    pub fn plant_file(&self) -> PlantFile {
        PlantFile {
            plant: self.nominal().plant.clone(),
            delay_s: 0.0,
            candidates: self
                .candidates
                .iter()
                .map(|c| PlantCandidate {
                    plant: c.plant.clone(),
                    delay_s: 0.0,
                    objective: c.objective,
                })
                .collect(),
        }
    }
}

/// Fits eq. (12) to every record (in parallel, each fit sequential and
/// seeded, so the result does not depend on the thread count) and selects
/// the nominal model. `band_rad_s` overrides the selection band (module
/// docs).
///
/// # Errors
/// [`IdentError::NoExperiments`], and the first error of any fit (with the
/// record's data problem), of the selection, or of a candidate's Bode data
/// ([`IdentError::Lti`]).
pub fn identify_plant(
    records: &[DynamicsRecord<'_>],
    fit: &DynamicsFit,
    band_rad_s: Option<(f64, f64)>,
) -> Result<PlantIdentification, IdentError> {
    let start = Instant::now();
    if records.is_empty() {
        return Err(IdentError::NoExperiments);
    }
    let candidates = records
        .par_iter()
        .enumerate()
        .map(|(i, rec)| {
            fit.clone()
                .with_seed(fit.seed().wrapping_add(i as u64))
                .run(rec.r, rec.y, rec.ts_s)
        })
        .collect::<Result<Vec<_>, _>>()?;
    let band = band_rad_s.unwrap_or_else(|| default_band(records));
    let plants: Vec<Tf> = candidates.iter().map(|c| c.plant.clone()).collect();
    let objectives: Vec<f64> = candidates.iter().map(|c| c.objective).collect();
    let selection = select_nominal(&plants, &objectives, band)?;
    let grid = log_grid(band.0 / 10.0, band.1 * 10.0, BODE_POINTS);
    let bode = plants
        .iter()
        .map(|p| bode(p, &grid))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(PlantIdentification {
        candidates,
        selection,
        bode,
        elapsed: start.elapsed(),
    })
}

/// [2π/T_rec, π/T_s] over the records: longest record, shortest sample time.
fn default_band(records: &[DynamicsRecord<'_>]) -> (f64, f64) {
    let t_rec = records
        .iter()
        .map(|r| r.ts_s * r.r.len().saturating_sub(1).max(1) as f64)
        .fold(0.0, f64::max);
    let ts = records.iter().map(|r| r.ts_s).fold(f64::INFINITY, f64::min);
    (
        2.0 * std::f64::consts::PI / t_rec,
        std::f64::consts::PI / ts,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three candidates where the middle one is closest to both others: the
    /// rule must pick it, and the distances must equal a direct evaluation.
    #[test]
    fn picks_the_centre() {
        let p = |k: f64| Tf::new([k], [1.0, 1.0]).unwrap();
        let plants = [p(0.8), p(1.0), p(1.3)];
        let s = select_nominal(&plants, &[], (0.1, 10.0)).unwrap();
        assert_eq!(s.index, 1);
        // Static gains: |1.3 − 1|/1 = 0.3 and |0.8 − 1|/1 = 0.2, independent
        // of ω for equal poles.
        assert!((s.worst_distance[1] - 0.3).abs() < 1e-12);
        assert!((s.distance[0][2] - 0.5 / 0.8).abs() < 1e-12);
    }
}
