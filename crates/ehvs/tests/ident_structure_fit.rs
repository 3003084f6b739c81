//! The structure fit driver (`ehvs::ident::StructureFit`): records made by
//! a known third-order model with an input delay, simulated here by RK4 on
//! the continuous-time state equations (100 steps per sample, the input
//! held over each sample; independent of the ZOH discretisation the fit
//! uses), plus seeded white noise. The fit recovers the model, and
//! cross-validation over every structure up to 4 poles and 5 samples of
//! delay recovers poles, zeros and delay.

use ehvs::ident::InitialState;
use ehvs::ident::StructureFit;
use ehvs::ident::model_structure::{
    DEFAULT_MARGIN_PERCENT, IoRecord, ModelStructure, cross_validate,
};
use ehvs::signal::{Prbs, Signal};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

const TS: f64 = 0.1;
const DELAY: usize = 3;

/// 40/((s + 1)(s² + 4s + 40)) = 40/(s³ + 5s² + 44s + 40): static gain 1,
/// poles −1 and −2 ± 6j.
const DEN: [f64; 4] = [1.0, 5.0, 44.0, 40.0];
const NUM: f64 = 40.0;

/// RK4 on x' = A x + B u (controllable canonical form of NUM/DEN), u held
/// at r(k − DELAY) over [kT, (k+1)T], from rest; y(k) = NUM·x₃(kT).
fn simulate_rk4(r: &[f64]) -> Vec<f64> {
    let f = |x: [f64; 3], u: f64| -> [f64; 3] {
        [
            -DEN[1] * x[0] - DEN[2] * x[1] - DEN[3] * x[2] + u,
            x[0],
            x[1],
        ]
    };
    let steps = 100;
    let h = TS / steps as f64;
    let mut x = [0.0; 3];
    let mut y = Vec::with_capacity(r.len());
    for k in 0..r.len() {
        y.push(NUM * x[2]);
        let u = if k >= DELAY { r[k - DELAY] } else { 0.0 };
        for _ in 0..steps {
            let add = |a: [f64; 3], b: [f64; 3], s: f64| {
                [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
            };
            let k1 = f(x, u);
            let k2 = f(add(x, k1, h / 2.0), u);
            let k3 = f(add(x, k2, h / 2.0), u);
            let k4 = f(add(x, k3, h), u);
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    y
}

/// The paper's PRBS (25 s at 0.1 s, 0.8–8.8 L/min) with register seed
/// `seed`, through the plant, plus white noise σ = 0.05 L/min.
fn record(seed: u32) -> (Vec<f64>, Vec<f64>) {
    let r = Prbs::section3_identification()
        .with_seed(seed)
        .unwrap()
        .samples();
    let mut rng = ChaCha8Rng::seed_from_u64(u64::from(seed));
    let noise = Normal::new(0.0, 0.05).unwrap();
    let y = simulate_rk4(&r)
        .into_iter()
        .map(|v| v + noise.sample(&mut rng))
        .collect();
    (r, y)
}

#[test]
fn fits_the_known_structure() {
    let (r, y) = record(5);
    let s = ModelStructure::new(3, 0, DELAY).unwrap();
    let rec = IoRecord {
        r: &r,
        y: &y,
        ts_s: TS,
    };
    let fit = StructureFit::new().with_seed(7).run(&s, &[rec]).unwrap();
    assert_eq!(fit.initial_states, vec![InitialState::Zero]);
    assert_eq!(fit.model.delay_samples, DELAY);
    for (got, want) in fit.model.den.iter().zip(DEN) {
        assert!((got - want).abs() < 0.05 * want, "{:?}", fit.model.den);
    }
    assert!(
        (fit.model.num[0] - NUM).abs() < 0.05 * NUM,
        "{:?}",
        fit.model.num
    );
    // Noise alone: mean |e| of N(0, σ²) is σ·√(2/π) = 0.0399.
    assert!(fit.mean_abs_err_lpm < 0.045, "{}", fit.mean_abs_err_lpm);

    // The joint fit of three records is at least as good on the truth.
    let recs: Vec<_> = [5, 9, 17].map(record).to_vec();
    let io: Vec<IoRecord<'_>> = recs
        .iter()
        .map(|(r, y)| IoRecord { r, y, ts_s: TS })
        .collect();
    let joint = StructureFit::new().with_seed(7).run(&s, &io).unwrap();
    assert_eq!(joint.model_y.len(), 3);
    assert!(joint.mean_abs_err_lpm < 0.045, "{}", joint.mean_abs_err_lpm);
    for (got, want) in joint.model.den.iter().zip(DEN) {
        assert!((got - want).abs() < 0.03 * want, "{:?}", joint.model.den);
    }
}

#[test]
fn cross_validation_finds_poles_zeros_and_delay() {
    let recs: Vec<_> = [3, 11, 23].map(record).to_vec();
    let io: Vec<IoRecord<'_>> = recs
        .iter()
        .map(|(r, y)| IoRecord { r, y, ts_s: TS })
        .collect();
    let candidates = ModelStructure::all_up_to(4, 5).unwrap();
    let fit = StructureFit::new().with_seed(1).with_runs(1).unwrap();
    let sel = cross_validate(&io, &candidates, DEFAULT_MARGIN_PERCENT, |s, rec| {
        fit.run(s, std::slice::from_ref(rec)).map(|f| f.model)
    })
    .unwrap();
    let chosen = sel.chosen_structure();
    let table: Vec<_> = sel
        .table
        .iter()
        .map(|row| {
            (
                row.structure.poles,
                row.structure.zeros,
                row.structure.delay_samples,
                row.mean_fit_percent,
            )
        })
        .collect();
    assert_eq!(
        (chosen.poles, chosen.zeros, chosen.delay_samples),
        (3, 0, DELAY),
        "{table:?}"
    );
}
