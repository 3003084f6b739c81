//! Robust PID design of Section 4 of the paper (eqs. 13–25).
//!
//! The steps, one file each:
//! - [`spectrum`]: the single-sided amplitude spectrum of the feedforward
//!   compensation error `e = r − y` (rustfft; Figure 12's data);
//! - [`cutoff`]: the deterministic rule that picks the cutoff ωc of the
//!   weighting functions from that spectrum;
//! - [`cutoff_scan`]: the min-max γ* at candidate cutoffs, the feasible
//!   window, the nearest feasible cutoff;
//! - [`weights`]: the weighting functions `W_S` (19) and `W_T` (20);
//! - [`closed_loop`]: the loop polynomials `c(s)`, `S`, `T`;
//! - [`check`]: poles and certified H∞ norms of one design;
//! - [`gain_bounds`]: the search box, derived from the constraints;
//! - [`problem`]: (23)–(25) as an [`ehvs_optim::Problem`];
//! - [`refine`]: the SLP boundary refinement after the swarm (with the tiny
//!   LP solver of `lp.rs`);
//! - [`infeasible`]: the min-max gains of an infeasible spec and the ways
//!   out (a shorter sample time, a scaled W_S);
//! - [`tuning`]: swarm, refinement and certificate in one call;
//! - [`analysis`]: margins, the sampled loop's margins and warnings, and
//!   the Bode data of Figure 13 for given gains;
//! - [`sampled`]: (24)–(25) certified on the sampled loop that runs (ZOH
//!   plant, the discrete PID, k_v, delay), stability by Schur–Cohn, the
//!   min-max objective γ and the largest feasible sample time;
//! - [`robust`]: (24)–(25) on a model set, continuous and sampled; the
//!   worst-case decay design, the min-max gains and the W_S scaling;
//! - [`sweep`]: frequency grids and peak search used by the refinement.
//!
//! Everything returns data; nothing prints.

mod error;
mod lp;

pub mod analysis;
pub mod check;
pub mod closed_loop;
pub mod cutoff;
pub mod cutoff_scan;
pub mod gain_bounds;
pub mod infeasible;
pub mod problem;
pub mod refine;
pub mod robust;
pub mod sampled;
pub mod spectrum;
pub mod sweep;
pub mod tuning;
pub mod weights;

pub use error::DesignError;
