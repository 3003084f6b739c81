//! Multi-model and sampled-data design (issue 14, items 2, 3 and 6)
//! against what was not built here.
//!
//! Sources of the reference numbers:
//! * `refs/sampled_refs.rs` (`refs/make_sampled_refs.py`, mpmath, 50
//!   digits, the loop built from first principles): the sampled norms of
//!   the paper's gains on the demo's worst candidate model
//!   (`demo_candidate7_paper_t0p1`) and of the min-max gains at 0.1 s
//!   (`paper_minmax_t0p1`);
//! * issue 14 ("Why"), an independent min-max search over PID gains: at
//!   T = 0.1 s no gains meet both sampled constraints, the smallest worst
//!   norm is about 1.097 at 1 Hz; at T = 0.05 s about 0.990 (feasible); at
//!   `--cutoff-hz 0.6` (continuous) the old least-violating gains have
//!   1.447 while 1.227 is achievable.
//!
//! The min-max values are a search's, so they are checked as the issue
//! states them (to about 1e-3, or "at most"), and their certificates
//! against the mpmath recomputation to 1e-9.

use ehvs::core::pid::PidGains;
use ehvs::design::check::DEFAULT_MARGIN;
use ehvs::design::closed_loop::paper_plant;
use ehvs::design::infeasible::diagnose;
use ehvs::design::robust::{Goal, ModelSet, RobustOptions, certify, tune_robust};
use ehvs::design::sampled::SampledSpec;
use ehvs::design::tuning::{TuningOptions, tune_pid};
use ehvs::design::weights::{WeightBounds, Weights};

mod demo_set;
mod refs;
use demo_set::demo_set;
use refs::reference;

fn paper_sampled(ts_s: f64) -> ModelSet {
    ModelSet::nominal(paper_plant()).with_sampled(Some(SampledSpec::new(ts_s)))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn the_demo_set_drops_the_duplicate_nominal_model() {
    let s = demo_set(None);
    assert_eq!(s.models.len(), 10);
    assert_eq!(s.labels, [0, 1, 2, 3, 5, 6, 7, 8, 9, 10]);
}

#[test]
fn per_model_sampled_norms_match_the_mpmath_reference() {
    let r = reference("demo_candidate7_paper_t0p1");
    let c = certify(
        &demo_set(Some(0.1)),
        &PidGains::PAPER,
        &Weights::paper(),
        DEFAULT_MARGIN,
    )
    .unwrap();
    let m = c.models.iter().find(|m| m.index == 8).unwrap();
    let s = m.sampled.as_ref().unwrap();
    let (ws, wt) = (s.ws_s.unwrap(), s.wt_t.unwrap());
    assert!(ws.value <= r.ws_s * (1.0 + 1e-12) && r.ws_s <= ws.upper_bound * (1.0 + 1e-12));
    assert!(rel(ws.value, r.ws_s) < 1e-9 && rel(wt.value, r.wt_t) < 1e-9);
    assert!(rel(s.stability.max_pole_abs, r.max_pole_abs) < 1e-9);
    // The paper's gains violate (24) on every model of the set at 0.1 s.
    assert!(!c.feasible);
    assert!(
        c.models
            .iter()
            .all(|m| !m.sampled.as_ref().unwrap().feasible)
    );
}

#[test]
fn at_0p1_s_the_paper_spec_is_infeasible_and_the_min_max_is_the_issues() {
    let w = Weights::paper();
    let o = RobustOptions::default();
    let set = paper_sampled(0.1);
    let d = tune_robust(&set, &w, Goal::Decay, &o).unwrap();
    assert!(!d.feasible && !d.certificate.feasible);
    let m = tune_robust(&set, &w, Goal::MinMax, &o).unwrap();
    let g = &m.certificate;
    // Issue: "about 1.097 at 1 Hz".
    assert!(
        (g.gamma_upper_bound - 1.097).abs() < 1.5e-3,
        "{}",
        g.gamma_upper_bound
    );
    assert!(g.gamma <= g.gamma_upper_bound && g.gamma_upper_bound / g.gamma - 1.0 < 1e-9);
    // The gains' sampled W_S norm, recomputed by mpmath.
    let r = reference("paper_minmax_t0p1");
    let gains = PidGains {
        kp: r.gains[0],
        ki: r.gains[1],
        kd: r.gains[2],
    };
    let c = certify(&set, &gains, &w, DEFAULT_MARGIN).unwrap();
    let s = c.models[0].sampled.as_ref().unwrap();
    assert!(
        rel(s.ws_s.unwrap().value, r.ws_s) < 1e-9,
        "{} vs {}",
        s.ws_s.unwrap().value,
        r.ws_s
    );
    assert!(rel(s.wt_t.unwrap().value, r.wt_t) < 1e-9);
}

#[test]
fn at_0p05_s_it_is_feasible_and_the_min_max_is_the_issues() {
    let w = Weights::paper();
    let o = RobustOptions::default();
    let set = paper_sampled(0.05);
    let d = tune_robust(&set, &w, Goal::Decay, &o).unwrap();
    assert!(d.feasible && d.certificate.feasible);
    assert!(d.certificate.gamma_upper_bound <= 1.0 - DEFAULT_MARGIN);
    // "with a decay rate close to the continuous optimum" (-0.676993 rad/s,
    // tests/refs/paper_optimum.py).
    assert!((d.certificate.worst_max_pole_re - -0.676993).abs() < 2e-3);
    let m = tune_robust(&set, &w, Goal::MinMax, &o).unwrap();
    // Issue: "feasible (about 0.990)".
    assert!((m.certificate.gamma_upper_bound - 0.990).abs() < 1.5e-3);
}

#[test]
fn at_0p6_hz_the_min_max_beats_the_old_least_violating_gains() {
    let w = Weights::from_hz(0.6, WeightBounds::PAPER).unwrap();
    let old = tune_pid(&paper_plant(), &w, &TuningOptions::default()).unwrap();
    assert!(!old.feasible);
    let worst = old
        .check
        .ws_s
        .unwrap()
        .value
        .max(old.check.wt_t.unwrap().value);
    // Issue: the old output's worst norm is 1.447 ...
    assert!((worst - 1.447).abs() < 1e-3, "{worst}");
    // ... while 1.227 is achievable.
    let m = tune_robust(
        &ModelSet::nominal(paper_plant()),
        &w,
        Goal::MinMax,
        &RobustOptions::default(),
    )
    .unwrap();
    assert!(
        m.certificate.gamma_upper_bound <= 1.227,
        "{}",
        m.certificate.gamma_upper_bound
    );
}

#[test]
fn the_w_s_remedy_makes_the_spec_feasible() {
    let w = Weights::paper();
    let o = RobustOptions::default();
    let set = paper_sampled(0.1);
    let d = diagnose(&set, &w, &o).unwrap();
    let s = d.ws_scale.unwrap();
    assert!(s.factor < 1.0);
    // With M1 scaled by the factor (less a hair), the reported gains are
    // certified feasible: W_S is linear in M1.
    let b = WeightBounds {
        m1: s.m1 * (1.0 - 1e-7),
        ..WeightBounds::PAPER
    };
    let w2 = Weights::from_hz(1.0, b).unwrap();
    assert!(
        certify(&set, &s.gains, &w2, DEFAULT_MARGIN)
            .unwrap()
            .feasible
    );
    // A shorter sample time: on the grid 0.05 s is feasible (as the issue's
    // independent 0.990 at 0.05 s says) and 0.075 s is not; the bisection
    // moves the answer up inside that bracket, to within 1/8 of it, and the
    // sample time just above the answer was tried and is infeasible.
    let t = d.sample_time.unwrap();
    assert!(t.continuous_gamma_upper_bound <= 1.0);
    let ts = t.ts_s.unwrap();
    assert!((0.05..0.075).contains(&ts), "{ts}");
    assert!(!t.trials[0].feasible);
    assert!(
        t.trials
            .iter()
            .any(|x| x.feasible && (x.ts_s - 0.05).abs() < 1e-12)
    );
    let above = t
        .trials
        .iter()
        .filter(|x| x.ts_s > ts)
        .map(|x| x.ts_s)
        .fold(f64::INFINITY, f64::min);
    assert!(above - ts <= 0.025 / 8.0 + 1e-12, "{ts} {above}");
    assert!(!t.trials.iter().any(|x| x.ts_s > ts && x.feasible));
}

#[test]
fn robust_and_sampled_on_the_demo_set_certifies_every_model() {
    let w = Weights::paper();
    let r = tune_robust(
        &demo_set(Some(0.05)),
        &w,
        Goal::Decay,
        &RobustOptions::default(),
    )
    .unwrap();
    assert!(r.feasible);
    for m in &r.certificate.models {
        assert!(m.continuous.feasible, "model {}", m.index);
        assert!(m.sampled.as_ref().unwrap().feasible, "model {}", m.index);
    }
    // The objective is the worst sampled decay: ln|z|max/T of the worst model.
    let z = r.certificate.worst_max_pole_abs.unwrap();
    assert!((r.objective - z.ln() / 0.05).abs() < 1e-12);
    // The same seed gives the same gains.
    let again = tune_robust(
        &demo_set(Some(0.05)),
        &w,
        Goal::Decay,
        &RobustOptions::default(),
    )
    .unwrap();
    assert_eq!(again.gains, r.gains);
}
