//! The eq. (12) fit of P(s) and the nominal selection
//! ([`ehvs::ident::DynamicsFit`], [`ehvs::ident::identify_plant`]).

use ehvs::core::actuator::VoltRange;
use ehvs::core::inverse::InversePi;
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::ident::dynamics::simulate;
use ehvs::ident::{
    DynamicsFit, DynamicsRecord, IdentError, InitialState, identify_plant, select_nominal,
};
use ehvs::lti::{DiscreteSiso, Tf};
use ehvs::rig::{RigConfig, VirtualRig, default_inverse};
use ehvs::signal::{Prbs, Signal};

/// The paper's nominal model, eq. (13): X_nomi = (α₁, α₂, β₁, β₂).
const X_NOMI: [f64; 4] = [22.163734, 13.738445, 21.620760, 14.488049];
const TS_S: f64 = 0.1;

fn prbs() -> Vec<f64> {
    Prbs::section3_identification().samples()
}

/// Noise-free output of X_NOMI from rest.
fn nominal_response(r: &[f64]) -> Vec<f64> {
    let mut sim =
        DiscreteSiso::<2>::zoh_tf(&X_NOMI[2..], &[1.0, X_NOMI[0], X_NOMI[1]], TS_S).unwrap();
    r.iter().map(|&u| sim.step(u)).collect()
}

/// A PRBS record of the default virtual rig (noise seed `seed`) under the
/// rig's own feedforward, as in Section 3.
fn rig_record(seed: u64) -> Vec<f64> {
    let mut rig = VirtualRig::new(&RigConfig::default(), seed).unwrap();
    let mut inv = InversePi::new(default_inverse(), VoltRange::default()).unwrap();
    prbs()
        .iter()
        .map(|&rk| {
            let y = rig.output().y_meas_lpm;
            rig.step(inv.step(rk).v);
            y
        })
        .collect()
}

/// Ten records, noise seeds 0–9.
fn rig_records() -> Vec<Vec<f64>> {
    (0..10u64).map(rig_record).collect()
}

/// One swarm of the default size can end in a local minimum with both
/// poles fast (found by scanning rig seeds 0–39 × fit seeds 1–5 with one
/// run: 3 of 200, all with fit seed 3); the default three runs escape it.
#[test]
fn three_swarms_escape_the_local_minimum() {
    let r = prbs();
    for rig_seed in [3, 13, 23] {
        let y = rig_record(rig_seed);
        let fit = DynamicsFit::new().with_seed(3);
        let one = fit.clone().with_runs(1).unwrap().run(&r, &y, TS_S).unwrap();
        let three = fit.run(&r, &y, TS_S).unwrap();
        assert!(one.alpha[0] > 200.0, "rig seed {rig_seed}: {:?}", one.alpha);
        assert!(
            (three.alpha[0] - 22.4).abs() < 0.5,
            "rig seed {rig_seed}: {:?}",
            three.alpha
        );
        assert!(three.objective < 0.9 * one.objective);
        assert_eq!((one.seed, three.seed), (3, 3));
    }
    assert!(DynamicsFit::new().with_runs(0).is_err());
}

/// Noise-free data of eq. (13) on the paper's PRBS: the fit returns eq. (13).
#[test]
fn recovers_the_paper_nominal_model() {
    let r = prbs();
    let y = nominal_response(&r);
    let fit = DynamicsFit::new().run(&r, &y, TS_S).unwrap();
    assert_eq!(fit.initial_state, InitialState::Zero);
    // The record: 251 samples up to 8.8 L/min; observed L = 1.9e-11 and
    // X_model within 8e-13 relative of eq. (13).
    assert!(fit.objective < 1e-6, "L = {}", fit.objective);
    for (got, want) in fit.x_model().iter().zip(X_NOMI) {
        assert!((got - want).abs() < 1e-5 * want, "{:?}", fit.x_model());
    }
    // The simulated output is what the objective summed.
    let l: f64 = y.iter().zip(&fit.model_y).map(|(a, b)| (a - b).abs()).sum();
    assert!((l - fit.objective).abs() <= 1e-12);
}

/// A record that starts in the steady state of r(0) is recognised (Auto)
/// and fitted from that state.
#[test]
fn steady_initial_state() {
    let r = prbs();
    let y = simulate(
        [X_NOMI[0], X_NOMI[1]],
        [X_NOMI[2], X_NOMI[3]],
        &r,
        TS_S,
        InitialState::SteadyState,
    )
    .unwrap();
    let dc = X_NOMI[3] / X_NOMI[1];
    assert!((y[0] - dc * r[0]).abs() < 1e-12);
    let fit = DynamicsFit::new().run(&r, &y, TS_S).unwrap();
    assert_eq!(fit.initial_state, InitialState::SteadyState);
    assert!(fit.objective < 1e-6, "L = {}", fit.objective);
    // Forcing the wrong initial state costs a start-up transient.
    let zero = DynamicsFit::new()
        .with_initial_state(InitialState::Zero)
        .run(&r, &y, TS_S)
        .unwrap();
    assert!(zero.objective > 1.0, "{}", zero.objective);
}

/// The β returned are the exact least-absolute-deviations optimum for the
/// returned α: the optimum of a 2-parameter LAD passes through two data
/// points, so the best fit through every pair is the reference.
#[test]
fn beta_is_lad_optimal() {
    let r = prbs();
    let y = &rig_records()[3];
    let fit = DynamicsFit::new().run(&r, y, TS_S).unwrap();
    let x0 = fit.initial_state;
    let p1 = simulate(fit.alpha, [1.0, 0.0], &r, TS_S, x0).unwrap();
    let p2 = simulate(fit.alpha, [0.0, 1.0], &r, TS_S, x0).unwrap();
    let cost = |b: [f64; 2]| -> f64 {
        (0..y.len())
            .map(|k| (y[k] - b[0] * p1[k] - b[1] * p2[k]).abs())
            .sum()
    };
    let mut exact = f64::INFINITY;
    for i in 0..y.len() {
        for j in i + 1..y.len() {
            let det = p1[i] * p2[j] - p2[i] * p1[j];
            if det.abs() < 1e-12 {
                continue;
            }
            let b = [
                (y[i] * p2[j] - p2[i] * y[j]) / det,
                (p1[i] * y[j] - y[i] * p1[j]) / det,
            ];
            exact = exact.min(cost(b));
        }
    }
    assert!(
        fit.objective <= exact * (1.0 + 1e-8),
        "{} vs {exact}",
        fit.objective
    );
}

/// Section 3 on the virtual rig: ten records, ten candidates near the rig's
/// G(s) = P_n(s)/P_n(0) times the compensated static gain, a nominal chosen
/// by the documented rule, and a plant.toml that reads back.
#[test]
fn ten_rig_records_give_a_nominal_model() {
    let r = prbs();
    let ys = rig_records();
    let recs: Vec<_> = ys
        .iter()
        .map(|y| DynamicsRecord {
            r: &r,
            y,
            ts_s: TS_S,
        })
        .collect();
    let id = identify_plant(&recs, &DynamicsFit::new(), None).unwrap();
    for (i, c) in id.candidates.iter().enumerate() {
        println!(
            "{i}: X = {:?}, L = {:.4}, mean {:.4} L/min, P(0) = {:.4}, radius {:.4}",
            c.x_model(),
            c.objective,
            c.mean_abs_err_lpm,
            c.plant.dc_gain().unwrap(),
            id.selection.worst_distance[i]
        );
    }
    println!("nominal {}", id.nominal_index());
    assert_eq!(id.candidates.len(), 10);
    assert_eq!(id.bode.len(), 10);
    for (i, c) in id.candidates.iter().enumerate() {
        assert_eq!(c.seed, 1 + i as u64);
        let dc = c.plant.dc_gain().unwrap();
        // Observed 0.990–0.992: the rig's feedforward undershoots ~1 %.
        assert!((dc - 1.0).abs() < 0.03, "candidate {i}: P(0) = {dc}");
        // The fast pole of P_n (21.5 rad/s) is found in every record.
        assert!((c.alpha[0] - 22.2).abs() < 1.0, "{:?}", c.x_model());
        assert!(c.mean_abs_err_lpm < 0.06, "{}", c.mean_abs_err_lpm);
        assert!(c.alpha[0] > 0.0 && c.alpha[1] > 0.0);
    }
    // The rule, checked directly.
    let plants: Vec<Tf> = id.candidates.iter().map(|c| c.plant.clone()).collect();
    let sel = select_nominal(&plants, &[], id.selection.band_rad_s).unwrap();
    assert_eq!(sel.index, id.nominal_index());
    let w = &id.selection.worst_distance;
    assert!(w.iter().all(|&d| d >= w[id.nominal_index()]));
    assert!((id.selection.band_rad_s.0 - 2.0 * std::f64::consts::PI / 25.0).abs() < 1e-12);
    assert!((id.selection.band_rad_s.1 - std::f64::consts::PI / TS_S).abs() < 1e-12);
    // The candidates agree to a few per cent over the band (observed ≤ 1.2 %).
    assert!(w[id.nominal_index()] < 0.05, "{w:?}");

    let file = id.plant_file();
    let text = file.encode(&[]).unwrap();
    let back = PlantFile::parse("plant.toml", &text).unwrap();
    assert_eq!(back, file);
    assert_eq!(back.candidates.len(), 10);

    // Independent of the order of the records (up to the seeds): the same
    // model wins when the records come reversed with matching seeds.
    let fits: Vec<_> = id
        .candidates
        .iter()
        .rev()
        .map(|c| c.plant.clone())
        .collect();
    let rev = select_nominal(&fits, &[], id.selection.band_rad_s).unwrap();
    assert_eq!(rev.index, 9 - id.nominal_index());
}

#[test]
fn bad_input_is_rejected() {
    let r = prbs();
    let y = nominal_response(&r);
    let fit = DynamicsFit::new();
    assert_eq!(
        fit.run(&r[..5], &y[..5], TS_S).unwrap_err().to_string(),
        "r: 5 samples, but the fit needs at least 8"
    );
    assert_eq!(
        fit.run(&r, &y[..9], TS_S).unwrap_err().to_string(),
        "r has 251 samples but y has 9"
    );
    assert_eq!(
        fit.run(&vec![4.8; 30], &y[..30], TS_S)
            .unwrap_err()
            .to_string(),
        "r is constant (4.8): the experiment does not excite the model"
    );
    let mut bad = y.clone();
    bad[3] = f64::INFINITY;
    assert!(matches!(
        fit.run(&r, &bad, TS_S),
        Err(IdentError::NotFinite {
            signal: "y",
            index: 3,
            ..
        })
    ));
    assert!(fit.run(&r, &y, 0.0).is_err());
    assert!(matches!(
        identify_plant(&[], &fit, None),
        Err(IdentError::NoExperiments)
    ));
    assert!(DynamicsFit::new().with_pole_band(1.0, 0.5).is_err());
}
