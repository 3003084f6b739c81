//! Speed of the Section 4 design (issue 6: the paper case in ≤ 1 s).
//!
//! - `tune_pid_paper`: the whole default tuning of the paper case (box,
//!   CNT-PSO, SLP refinement, certificate), seed 1.
//! - `design_point_paper`: one evaluation of (23)–(25) (closed-loop poles
//!   and two certified H∞ norms), the unit of work of the swarm.
//! - `analyze_and_sampled_check_paper`: `ehvs analyze`'s computations for
//!   the paper's gains (norms, margins, ZOH discretisation, discrete poles,
//!   margins and norms).
//! - `spectrum_and_cutoff_301`: the amplitude spectrum of a 301-sample
//!   error and the cutoff rule.
//! - `sampled/…` (issue 14): constraints (24)–(25) certified on the sampled
//!   loop of the paper's gains at T = 0.1 s (`design::sampled`): the ZOH
//!   preparation once per plant and sample time (`loop_new`), one
//!   certified supremum (`sup_ws_s`), `gamma` (stability + both certified
//!   suprema), `gamma_estimate` (the same uncertified, for a tuner's inner
//!   loop) and the full `check`.
//!   Run alone with `cargo bench -p ehvs --bench design -- sampled
//!   --warm-up-time 1 --measurement-time 3`.
//! - `robust/…` (issue 14, items 2-3): the robust + sampled tuning on the
//!   demo's 10-model set at 0.05 s (goal: <= 1 s), its certificate alone,
//!   and the full design of the paper's infeasible spec at 0.1 s (decay
//!   search, then the diagnosis: min-max, W_S scaling, sample times).
#![allow(missing_docs)]

use std::f64::consts::PI;
use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ehvs::core::pid::PidGains;
use ehvs::design::analysis::{analyze, sampled_data_check};
use ehvs::design::check::DEFAULT_MARGIN;
use ehvs::design::closed_loop::paper_plant;
use ehvs::design::cutoff::{CutoffRule, select_cutoff};
use ehvs::design::gain_bounds::derive_gain_bounds;
use ehvs::design::infeasible::diagnose;
use ehvs::design::problem::PidDesignProblem;
use ehvs::design::robust::{Goal, ModelSet, RobustOptions, certify, tune_robust};
use ehvs::design::sampled::{SampledLoop, SampledSpec};
use ehvs::design::spectrum::amplitude_spectrum;
use ehvs::design::tuning::{TuningOptions, tune_pid};
use ehvs::design::weights::Weights;
use ehvs::lti::{SupOptions, weighted_sampled_sup};

#[path = "../tests/demo_set/mod.rs"]
mod demo_set;
use demo_set::demo_set;

fn benches(c: &mut Criterion) {
    let p = paper_plant();
    let w = Weights::paper();
    c.bench_function("tune_pid_paper", |b| {
        b.iter(|| tune_pid(black_box(&p), &w, &TuningOptions::default()).unwrap())
    });
    let gamma = 1.0 - DEFAULT_MARGIN;
    let bounds = derive_gain_bounds(&p, &w, gamma).unwrap();
    let prob = PidDesignProblem::new(&p, &w, &bounds, gamma).unwrap();
    c.bench_function("design_point_paper", |b| {
        b.iter(|| prob.point(black_box(&PidGains::PAPER)))
    });
    c.bench_function("analyze_and_sampled_check_paper", |b| {
        b.iter(|| {
            let a = analyze(&p, black_box(&PidGains::PAPER), &w, DEFAULT_MARGIN).unwrap();
            sampled_data_check(&p, &PidGains::PAPER, 0.1, None, &a).unwrap()
        })
    });
    let opts = SupOptions::default();
    let mut g = c.benchmark_group("sampled");
    g.bench_function("loop_new", |b| {
        b.iter(|| SampledLoop::new(black_box(&p), SampledSpec::new(0.1)).unwrap())
    });
    let lp = SampledLoop::new(&p, SampledSpec::new(0.1)).unwrap();
    let s_d = lp.closed_loop(&PidGains::PAPER).unwrap().s_d;
    g.bench_function("sup_ws_s", |b| {
        b.iter(|| weighted_sampled_sup(w.ws(), black_box(&s_d), &opts).unwrap())
    });
    g.bench_function("gamma", |b| {
        b.iter(|| lp.gamma(black_box(&PidGains::PAPER), &w, &opts).unwrap())
    });
    g.bench_function("gamma_estimate", |b| {
        b.iter(|| lp.gamma_estimate(black_box(&PidGains::PAPER), &w).unwrap())
    });
    g.bench_function("check", |b| {
        b.iter(|| {
            lp.check(black_box(&PidGains::PAPER), &w, DEFAULT_MARGIN, &opts)
                .unwrap()
        })
    });
    g.finish();
    // Issue 14, items 2-3: the demo's 10-model set (robust + sampled at
    // 0.05 s, feasible), and the full design of an infeasible spec (the
    // paper's at 0.1 s: decay search, min-max, W_S scaling, sample times).
    let demo = demo_set(Some(0.05));
    let ro = RobustOptions::default();
    let mut g = c.benchmark_group("robust");
    g.sample_size(10);
    g.bench_function("decay_demo10_sampled_t0p05", |b| {
        b.iter(|| tune_robust(black_box(&demo), &w, Goal::Decay, &ro).unwrap())
    });
    g.bench_function("certify_demo10_sampled_t0p05", |b| {
        b.iter(|| certify(black_box(&demo), &PidGains::PAPER, &w, DEFAULT_MARGIN).unwrap())
    });
    let paper_set = ModelSet::nominal(p.clone()).with_sampled(Some(SampledSpec::new(0.1)));
    g.bench_function("full_design_paper_t0p1_infeasible", |b| {
        b.iter(|| {
            let r = tune_robust(black_box(&paper_set), &w, Goal::Decay, &ro).unwrap();
            assert!(!r.feasible);
            diagnose(&paper_set, &w, &ro).unwrap()
        })
    });
    g.finish();
    let e: Vec<f64> = (0..301)
        .map(|k| {
            let t = k as f64 * 0.1;
            0.6 * (0.8 * PI * t).sin() + 0.25 * (1.6 * PI * t).sin() + 0.08 * (2.4 * PI * t).sin()
        })
        .collect();
    c.bench_function("spectrum_and_cutoff_301", |b| {
        b.iter(|| {
            let s = amplitude_spectrum(black_box(&e), 0.1).unwrap();
            select_cutoff(&s, &CutoffRule::default()).unwrap()
        })
    });
}

criterion_group!(design, benches);
criterion_main!(design);
