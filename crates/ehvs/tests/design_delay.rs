//! Per-model delay in the model set ([`ModelSet::delays`]): model `i`'s
//! sampled loop has the spec's `delay_samples` plus its own.
//!
//! Reference: the identity that a model's own delay of `K` samples is the
//! same loop as the spec's `K` (it does not depend on the code path), and
//! the mpmath number of crates/ehvs/tests/refs/make_sampled_refs.py, case
//! `paper_t0p1_delay1` (one sample of delay in a loop built there from
//! first principles; value in crates/ehvs/tests/refs/sampled_refs.rs).

use ehvs::core::pid::PidGains;
use ehvs::design::check::DEFAULT_MARGIN;
use ehvs::design::closed_loop::paper_plant;
use ehvs::design::robust::{ModelSet, certify};
use ehvs::design::sampled::SampledSpec;
use ehvs::design::weights::Weights;
use ehvs::lti::Tf;

fn other() -> Tf {
    Tf::new(vec![21.5, 14.4], vec![1.0, 22.0, 13.7]).unwrap()
}

#[test]
fn a_models_own_delay_is_the_specs_delay() {
    let w = Weights::paper();
    let g = PidGains::PAPER;
    let spec = |k| {
        Some(SampledSpec {
            delay_samples: k,
            ..SampledSpec::new(0.1)
        })
    };
    let own =
        ModelSet::with_delayed_candidates(paper_plant(), 1, [(&other(), 2)]).with_sampled(spec(0));
    let split =
        ModelSet::with_delayed_candidates(paper_plant(), 0, [(&other(), 1)]).with_sampled(spec(1));
    assert_eq!(own.sampled_spec(0).unwrap().delay_samples, 1);
    assert_eq!(own.sampled_spec(1).unwrap().delay_samples, 2);
    let a = certify(&own, &g, &w, DEFAULT_MARGIN).unwrap();
    let n0 = certify(
        &ModelSet::nominal(paper_plant()).with_sampled(spec(1)),
        &g,
        &w,
        DEFAULT_MARGIN,
    )
    .unwrap();
    let n1 = certify(
        &ModelSet::nominal(other()).with_sampled(spec(2)),
        &g,
        &w,
        DEFAULT_MARGIN,
    )
    .unwrap();
    assert_eq!(a.models[0].sampled, n0.models[0].sampled);
    assert_eq!(a.models[1].sampled, n1.models[0].sampled);
    // The spec's delay is added to every model's own.
    let s = certify(&split, &g, &w, DEFAULT_MARGIN).unwrap();
    assert_eq!(s.models[0].sampled, n0.models[0].sampled);
    assert_eq!(s.models[1].sampled, n1.models[0].sampled);
    // paper_t0p1_delay1 (mpmath): ||W_S S_d|| = 1.871312682974799…
    let ws = a.models[0].sampled.as_ref().unwrap().ws_s_hinf();
    assert!((ws - 1.871_312_682_974_799_2).abs() <= 1e-9 * ws, "{ws}");
}

#[test]
fn the_same_plant_with_another_delay_is_another_model() {
    let p = paper_plant();
    let set = ModelSet::with_delayed_candidates(p.clone(), 2, [(&p, 2), (&p, 0), (&other(), 0)]);
    assert_eq!(set.labels, [0, 2, 3]);
    assert_eq!(set.delays, [2, 0, 0]);
    // Without a sampled loop there is no spec to add a delay to.
    assert!(set.sampled_spec(0).is_none());
    // The delay-free constructor keeps its old behaviour.
    let plain = ModelSet::with_candidates(p.clone(), [&p, &other()]);
    assert_eq!(plain.labels, [0, 2]);
    assert_eq!(plain.delays, [0, 0]);
}
