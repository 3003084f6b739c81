//! The demo's model set, shared by `tests/design_robust.rs` and
//! `benches/design.rs` (the bench includes this file by path).

use ehvs::design::robust::ModelSet;
use ehvs::design::sampled::SampledSpec;
use ehvs::lti::Tf;

/// The nominal model of the demo's plant.toml (`ehvs demo`, master seed 1).
pub const DEMO_NOMINAL: ([f64; 2], [f64; 3]) = (
    [20.78546990492194, 10.61009678269729],
    [1.0, 21.94562971036534, 10.691542840311003],
);
/// Its 10 candidate models, in file order (candidate 3 is the nominal
/// model, which the set drops).
pub const DEMO_CANDIDATES: [([f64; 2], [f64; 3]); 10] = [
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
        [20.78546990492194, 10.61009678269729],
        [1.0, 21.94562971036534, 10.691542840311003],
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

/// The model set of the nominal model and its candidates, with the
/// sampled loop at `ts_s` if given.
pub fn demo_set(ts_s: Option<f64>) -> ModelSet {
    let tf = |(n, d): ([f64; 2], [f64; 3])| Tf::new(n, d).unwrap();
    let c: Vec<Tf> = DEMO_CANDIDATES.iter().map(|&m| tf(m)).collect();
    ModelSet::with_candidates(tf(DEMO_NOMINAL), &c).with_sampled(ts_s.map(SampledSpec::new))
}
