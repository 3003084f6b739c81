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
use ehvs::lti::{SupOptions, Tf, weighted_sampled_sup};

/// The demo's model set (`ehvs demo`, master seed 1), duplicates dropped.
fn demo_set(spec: Option<SampledSpec>) -> ModelSet {
    const M: [([f64; 2], [f64; 3]); 10] = [
        (
            [20.78546990492194, 10.61009678269729],
            [1.0, 21.94562971036534, 10.691542840311003],
        ),
        (
            [20.7730158738471, 9.105238457244598],
            [1.0, 21.899978670194024, 9.172425275187711],
        ),
        (
            [20.879612591548376, 8.826707869179112],
            [1.0, 21.978467055783035, 8.888538984666516],
        ),
        (
            [20.907439551550144, 15.945366044323144],
            [1.0, 22.46541631241653, 16.086768736686487],
        ),
        (
            [20.692965704246255, 11.502067479192],
            [1.0, 21.952419008183018, 11.601457184567241],
        ),
        (
            [20.704415813615277, 12.095572008048798],
            [1.0, 21.941683979627367, 12.178949211501216],
        ),
        (
            [20.89437174555856, 12.513044386146305],
            [1.0, 22.273112977523002, 12.618836700087387],
        ),
        (
            [20.948121115118784, 22.368783191445026],
            [1.0, 22.80219475838304, 22.53865288603386],
        ),
        (
            [20.72023169242632, 14.873894742666927],
            [1.0, 22.132319890527654, 14.999092479077678],
        ),
        (
            [20.87921062015753, 14.518908661679006],
            [1.0, 22.278977473231947, 14.631474844475978],
        ),
    ];
    let tf: Vec<Tf> = M.iter().map(|(n, d)| Tf::new(*n, *d).unwrap()).collect();
    ModelSet::with_candidates(tf[0].clone(), &tf[1..]).with_sampled(spec)
}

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
    let demo = demo_set(Some(SampledSpec::new(0.05)));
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
