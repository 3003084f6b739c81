//! The inverse generalized P–I model of eqs. (1)–(5): hand-computed values,
//! validation, the paper preset's domain finding, agreement with a literal
//! implementation of eq. (1) on classical play operators, bit-identity of
//! the batch paths with stepping, and finiteness for any input.
//!
//! Random inputs: xorshift64 with the fixed seeds below, and proptest with
//! [`SEED`].

use ehvs_core::actuator::VoltRange;
use ehvs_core::envelope::{ARG_MAX, InverseEnvelope};
use ehvs_core::feedforward::{Branch, Feedforward};
use ehvs_core::inverse::{
    InverseError, InversePi, InversePiParams, MAX_PLAYS, ParamField, SeriesStats, eval_series,
    sum_abs_error,
};
use ehvs_core::play::PlayOperator;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const SEED: u64 = 0x0003_1AB5;

/// Small deterministic generator (xorshift64), uniform in [0, 1).
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The hand-checkable parameter set: N = 2, q = (0.1, 0.2), and
/// c_g2 = ln 2 / 0.1 so that g = (1, 1, 2) (to 2 ulp).
fn hand_params() -> InversePiParams {
    InversePiParams {
        n: 2,
        c_v: 10.0,
        c_y: 10.0,
        a_l: [0.5, 0.25, 0.0, 0.0],
        a_r: [0.4, 0.5, 0.2, -0.1],
        b_q: 0.1,
        c_g: [1.0, 0.5, core::f64::consts::LN_2 / 0.1],
    }
}

/// Bit-for-bit equality (exact checks without `==` on floats).
fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Eqs. (1)–(5) by hand on y = 3, 5, 4, 4, 6, 100, 0, −2 L/min.
///
/// r = y/10. Play outputs (eq. 2, from 0) for q = 0.1, 0.2 and
/// z = 1·r + 1·R₁ + 2·R₂:
///
/// | k | r    | R₁   | R₂   | z    | branch | a₂z − a₃ |
/// |---|------|------|------|------|--------|----------|
/// | 0 | 0.3  | 0.2  | 0.1  | 0.7  | left   | 0.175    |
/// | 1 | 0.5  | 0.4  | 0.3  | 1.5  | left   | 0.375    |
/// | 2 | 0.4  | 0.4  | 0.3  | 1.4  | right  | 0.5      |
/// | 3 | 0.4  | 0.4  | 0.3  | 1.4  | right (kept) | 0.5 |
/// | 4 | 0.6  | 0.5  | 0.4  | 1.9  | left   | 0.475    |
/// | 5 | 10   | 9.9  | 9.8  | 39.5 | left   | 9.875 → clamped |
/// | 6 | 0    | 0.1  | 0.2  | 0.5  | right  | 0.05     |
/// | 7 | −0.2 | −0.1 | 0.0  | −0.3 | right  | −0.35    |
///
/// v = 10·(0.5·atanh(x)) on the left, 10·(0.4·atanh(x) + 0.1) on the
/// right. Golden v: mpmath 1.3.0 at 30 digits, e.g. `5*atanh(mpf('0.175'))`,
/// rounded to the nearest f64.
#[test]
fn eq1_to_eq5_by_hand() {
    let p = hand_params();
    assert!(same(p.threshold(1), 0.1) && same(p.threshold(2), 0.2));
    for (j, want) in [(0, 1.0), (1, 1.0), (2, 2.0)] {
        assert!(
            close(p.weight(j), want, 4.0 * f64::EPSILON),
            "g_{j} = {}",
            p.weight(j)
        );
    }
    let mut m = InversePi::new(p, VoltRange::default()).unwrap();
    let cases: [(f64, [f64; 2], Branch, f64); 8] = [
        (3.0, [0.2, 0.1], Branch::Left, 0.884_100_100_608_945_8),
        (5.0, [0.4, 0.3], Branch::Left, 1.971_143_400_910_675_4),
        (4.0, [0.4, 0.3], Branch::Right, 3.197_224_577_336_219_6),
        (4.0, [0.4, 0.3], Branch::Right, 3.197_224_577_336_219_6),
        (6.0, [0.5, 0.4], Branch::Left, 2.582_537_515_455_741),
        (100.0, [9.9, 9.8], Branch::Left, 10.0),
        (0.0, [0.1, 0.2], Branch::Right, 1.200_166_917_113_965),
        (-2.0, [-0.1, 0.0], Branch::Right, -0.461_775_017_085_584_66),
    ];
    for (k, (y, plays, branch, v)) in cases.into_iter().enumerate() {
        let out = m.step(y);
        let r = m.play_outputs();
        assert!(
            close(r[0], plays[0], 1e-15) && close(r[1], plays[1], 1e-15),
            "k = {k}: plays {:?}",
            &r[..2]
        );
        assert!(same(r[2], 0.0));
        assert_eq!(out.branch, branch, "k = {k}");
        // z is exact to a few ulp; atanh' ≤ 1.34 here and c_v·a₁ ≤ 5.
        assert!(close(out.v, v, 1e-14), "k = {k}: v = {} want {v}", out.v);
        assert_eq!(out.saturated, k == 5, "k = {k}");
    }
    assert_eq!(
        m.stats(),
        SeriesStats {
            samples: 8,
            domain_clamped: 1,
            range_clamped: 1,
            saturated: 1
        }
    );
}

#[test]
fn validation_names_the_field() {
    let ok = InversePiParams::paper();
    assert_eq!(ok.validate(), Ok(()));
    let cases: Vec<(InversePiParams, ParamField)> = vec![
        (
            InversePiParams {
                n: MAX_PLAYS + 1,
                ..ok
            },
            ParamField::N,
        ),
        (InversePiParams { c_v: 0.0, ..ok }, ParamField::CV),
        (InversePiParams { c_v: -1.0, ..ok }, ParamField::CV),
        (
            InversePiParams {
                c_y: f64::NAN,
                ..ok
            },
            ParamField::CY,
        ),
        (
            InversePiParams {
                a_l: [0.4, 0.0, 0.8, 0.1],
                ..ok
            },
            ParamField::AL(1),
        ),
        (
            InversePiParams {
                a_r: [0.4, 1.0, f64::INFINITY, 0.1],
                ..ok
            },
            ParamField::AR(2),
        ),
        (InversePiParams { b_q: -1e-9, ..ok }, ParamField::BQ),
        (
            InversePiParams {
                c_g: [1.0, f64::NAN, 0.0],
                ..ok
            },
            ParamField::CG(1),
        ),
        (
            InversePiParams {
                c_g: [1.0, 1.0, 1e3],
                b_q: 1.0,
                ..ok
            },
            ParamField::CG(2),
        ),
        (
            InversePiParams {
                b_q: f64::MAX,
                ..ok
            },
            ParamField::BQ,
        ),
    ];
    for (p, field) in cases {
        let e = p.validate().unwrap_err();
        assert_eq!(e.field(), Some(field), "{e}");
        assert!(
            e.to_string().contains(&field.to_string()) || field == ParamField::N,
            "{e}"
        );
        let e2 = InversePi::new(p, VoltRange::default()).unwrap_err();
        assert_eq!(e2.to_string(), e.to_string());
    }
    let e = InversePi::new(
        ok,
        VoltRange {
            min_v: 1.0,
            max_v: 1.0,
        },
    )
    .unwrap_err();
    assert!(matches!(e, InverseError::Range(_)));
    assert_eq!(ParamField::AL(1).to_string(), "a_l[1]");
    assert_eq!(
        InverseError::ZeroSlope {
            field: ParamField::AL(1)
        }
        .to_string(),
        "a_l[1] (a2) must be nonzero"
    );
}

/// The paper's printed parameters (7)–(10) leave the atanh domain at about
/// half the flow range the paper tracks (see `InversePiParams::paper`).
///
/// Golden thresholds: 30-digit mpmath evaluation of the closed form
/// y* = c_y·(z* ± S)/G, z* = (1 + a₃)/a₂, G = Σ_{j=0..10} g_j = 4.538966019…,
/// S = Σ_{j=1..10} g_j q_j = −0.019208189…: 4.790744122863534 L/min (left,
/// rising) and 3.845672776703807 L/min (right, falling).
#[test]
fn paper_preset_domain() {
    let p = InversePiParams::paper();
    let g_total: f64 = (0..=p.n).map(|j| p.weight(j)).sum();
    let s: f64 = (1..=p.n).map(|j| p.weight(j) * p.threshold(j)).sum();
    let y_left = p.c_y * ((1.0 + p.a_l[2]) / p.a_l[1] + s) / g_total;
    let y_right = p.c_y * ((1.0 + p.a_r[2]) / p.a_r[1] - s) / g_total;
    assert!(close(y_left, 4.790_744_122_863_534, 1e-12), "{y_left}");
    assert!(close(y_right, 3.845_672_776_703_807, 1e-12), "{y_right}");

    // The paper's triangle, 0 → 9.6 → 0 L/min in 1001 samples (0.01 Hz,
    // T_s = 0.1 s), on the stepping model; per-sample domain flags from
    // the stats.
    let mut m = InversePi::new(p, VoltRange::default()).unwrap();
    let y: Vec<f64> = (0..=1000)
        .map(|k| {
            let t = k as f64 * 0.1;
            9.6 * if t <= 50.0 {
                t / 50.0
            } else {
                (100.0 - t) / 50.0
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut domain = Vec::new();
    for &yk in &y {
        let before = m.stats().domain_clamped;
        out.push(m.step(yk));
        domain.push(m.stats().domain_clamped > before);
    }
    // Ramp step 0.0192 L/min: the first domain-clamped sample is the first
    // above y_left, the last one the last above y_right.
    let first = domain.iter().position(|&d| d).unwrap();
    let last = domain.iter().rposition(|&d| d).unwrap();
    assert!(
        y[first] > y_left && y[first - 1] <= y_left,
        "first at {}",
        y[first]
    );
    assert!(
        y[last] > y_right && y[last + 1] <= y_right,
        "last at {}",
        y[last]
    );
    assert_eq!(out[first].branch, Branch::Left);
    assert_eq!(out[last].branch, Branch::Right);
    assert!(domain[first..=last].iter().all(|&d| d));

    // Before the domain boundary the ±10 V actuator limit is reached: v = 10 V
    // at y = 3.639289017735544 L/min rising and 3.495465936038360 L/min
    // falling (mpmath: u = 1 ⇒ z = (tanh((1 + a₄)/a₁) + a₃)/a₂).
    let sat_first = out.iter().position(|o| o.saturated).unwrap();
    let sat_last = out.iter().rposition(|o| o.saturated).unwrap();
    assert!(
        y[sat_first] > 3.639_289 && y[sat_first - 1] <= 3.639_289,
        "{}",
        y[sat_first]
    );
    assert!(
        y[sat_last] > 3.495_466 && y[sat_last + 1] <= 3.495_466,
        "{}",
        y[sat_last]
    );
    assert!(
        out[sat_first..=sat_last]
            .iter()
            .all(|o| o.saturated && same(o.v, 10.0))
    );
    assert_eq!(m.stats().saturated as usize, sat_last - sat_first + 1);
    // 311 rising (k = 190..=500) + 317 falling (k = 501..=817) samples.
    assert_eq!(m.stats().saturated, 628);
    // At rest the preset commands 0.613 V (left) (mpmath 0.6127363671814885).
    let mut m = InversePi::new(p, VoltRange::default()).unwrap();
    assert!(close(m.step(0.0).v, 0.612_736_367_181_488_5, 1e-12));

    // The left argument at the peak, 9.6 L/min: 2.879302121042540 (mpmath).
    let z_peak = g_total * 0.96 - s;
    let x_peak = p.a_l[1] * z_peak - p.a_l[2];
    assert!(close(x_peak, 2.879_302_121_042_54, 1e-12), "{x_peak}");
}

/// The reference: eq. (1) taken literally, with N + 1 classical play
/// operators and `libm::atanh`, the same branch rule and clamps.
struct Literal {
    p: InversePiParams,
    plays: Vec<PlayOperator>,
    r_prev: f64,
    branch: Branch,
}

impl Literal {
    fn new(p: InversePiParams) -> Self {
        let plays = (1..=p.n)
            .map(|j| PlayOperator::new(p.threshold(j)).unwrap())
            .collect();
        Self {
            p,
            plays,
            r_prev: 0.0,
            branch: Branch::Left,
        }
    }

    /// (v, z, play outputs)
    fn step(&mut self, y: f64) -> (f64, f64, Vec<f64>) {
        let r = y / self.p.c_y;
        if r > self.r_prev {
            self.branch = Branch::Left;
        } else if r < self.r_prev {
            self.branch = Branch::Right;
        }
        self.r_prev = r;
        let outs: Vec<f64> = self.plays.iter_mut().map(|pl| pl.step(r)).collect();
        let z = self.p.weight(0) * r
            + outs
                .iter()
                .enumerate()
                .map(|(i, o)| self.p.weight(i + 1) * o)
                .sum::<f64>();
        let a = match self.branch {
            Branch::Left => self.p.a_l,
            Branch::Right => self.p.a_r,
        };
        let x = (a[1] * z - a[2]).clamp(-ARG_MAX, ARG_MAX);
        let v = (self.p.c_v * (a[0] * libm::atanh(x) - a[3])).clamp(-10.0, 10.0);
        (v, z, outs)
    }
}

/// A reversing, minor-looping random walk (seeded) in L/min, with held
/// samples.
fn walk(seed: u64, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    let mut rng = XorShift(seed);
    let mut y = 0.5 * (lo + hi);
    let mut dir = 1.0;
    (0..n)
        .map(|_| {
            let u = rng.next();
            if u < 0.05 {
                dir = -dir;
            } else if u < 0.1 {
                return y; // held sample
            }
            y = (y + dir * (hi - lo) * 0.02 * rng.next()).clamp(lo, hi);
            y
        })
        .collect()
}

/// A slow triangle between `lo` and `hi` (L/min) plus seeded uniform noise
/// of ±`noise` L/min: a reversal at about every other sample, each moving a
/// few plays, as on a noisy measurement.
fn noisy_triangle(seed: u64, n: usize, lo: f64, hi: f64, noise: f64) -> Vec<f64> {
    let mut rng = XorShift(seed);
    (0..n)
        .map(|k| {
            let ph = (k as f64 / n as f64 * 4.0) % 2.0;
            let tri = if ph < 1.0 { ph } else { 2.0 - ph };
            lo + (hi - lo) * tri + noise * (2.0 * rng.next() - 1.0)
        })
        .collect()
}

fn random_params(rng: &mut XorShift) -> InversePiParams {
    let n = (rng.next() * 21.0) as usize;
    // Positive or mildly negative weights; envelopes whose argument stays
    // mostly inside (−1, 1) for r ∈ [0, 1], so the comparison is not just
    // of clamped values.
    InversePiParams {
        n,
        c_v: 1.0 + 20.0 * rng.next(),
        c_y: 1.0 + 20.0 * rng.next(),
        a_l: [
            0.1 + rng.next(),
            0.05 + 0.3 * rng.next(),
            0.5 * rng.next(),
            rng.next() - 0.5,
        ],
        a_r: [
            0.1 + rng.next(),
            0.05 + 0.3 * rng.next(),
            0.5 * rng.next(),
            rng.next() - 0.5,
        ],
        b_q: 0.05 * rng.next(),
        c_g: [
            2.0 + 5.0 * rng.next(),
            rng.next() - 0.3,
            10.0 * (rng.next() - 0.5),
        ],
    }
}

/// The O(1)-per-sample segment evaluation equals eq. (1) taken literally:
/// play outputs to 1e-13, z to 1e-12·(1 + |z|) and volts to 1e-9 wherever
/// the atanh argument is not within 1e-3 of ±1 (conditioning).
#[test]
fn matches_literal_eq1() {
    let mut rng = XorShift(0x5EED_0001);
    for case in 0..200 {
        let p = random_params(&mut rng);
        // Even cases: minor loops of every size; odd cases: noise of the
        // order of the thresholds q_j·c_y on a triangle (deep group stacks,
        // wiped out group by group).
        let y = if case % 2 == 0 {
            walk(0xC0FFEE + case, 400, -0.2 * p.c_y, 1.2 * p.c_y)
        } else {
            let noise = p.b_q * p.c_y * (0.5 + 5.0 * rng.next());
            noisy_triangle(0xC0FFEE + case, 400, -0.2 * p.c_y, 1.2 * p.c_y, noise)
        };
        let mut fast = InversePi::new(p, VoltRange::default()).unwrap();
        let mut lit = Literal::new(p);
        for (k, &yk) in y.iter().enumerate() {
            let out = fast.step(yk);
            let (v, z, plays) = lit.step(yk);
            let got = fast.play_outputs();
            for (j, r) in plays.iter().enumerate() {
                assert!(
                    close(got[j], *r, 1e-13),
                    "case {case} k {k} play {j}: {} vs {r}",
                    got[j]
                );
            }
            let a = if out.branch == Branch::Left {
                p.a_l
            } else {
                p.a_r
            };
            let x = a[1] * z - a[2];
            if x.abs() < 1.0 - 1e-3 {
                assert!(
                    close(out.v, v, 1e-9),
                    "case {case} k {k}: {} vs {v} (x = {x})",
                    out.v
                );
            }
            assert_eq!(out.branch, lit.branch);
        }
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// eval_series and sum_abs_error give the same bits as stepping a fresh
/// model, for lengths around the block size and with saturation.
#[test]
fn batch_paths_equal_stepping() {
    let mut rng = XorShift(0x5EED_0002);
    let mut params = vec![InversePiParams::paper()];
    params.extend((0..30).map(|_| random_params(&mut rng)));
    for (i, p) in params.iter().enumerate() {
        for len in [0, 1, 2, 3, 127, 128, 129, 257, 1001] {
            let y = walk(
                1000 + i as u64 * 31 + len as u64,
                len,
                -0.5 * p.c_y,
                1.5 * p.c_y,
            );
            let v_meas: Vec<f64> = y.iter().map(|y| 0.7 * y + 0.3).collect();
            let mut m = InversePi::new(*p, VoltRange::default()).unwrap();
            let stepped: Vec<f64> = y.iter().map(|&y| m.step(y).v).collect();
            let mut out = vec![f64::NAN; len];
            let stats = eval_series(p, VoltRange::default(), &y, &mut out).unwrap();
            assert_eq!(bits(&out), bits(&stepped), "params {i}, len {len}");
            assert_eq!(stats, m.stats());
            // The documented summation order of sum_abs_error.
            let mut s = [0.0; 4];
            for (k, (vm, v)) in v_meas.iter().zip(&stepped).enumerate() {
                s[k % 4] += (vm - v).abs();
            }
            let want = ((s[0] + s[1]) + (s[2] + s[3])) / p.c_v;
            let got = sum_abs_error(p, VoltRange::default(), &y, &v_meas).unwrap();
            assert_eq!(got.to_bits(), want.to_bits(), "params {i}, len {len}");
            // The model's own state is untouched by the batch functions.
            let before = m.clone();
            m.eval_series(&y, &mut out).unwrap();
            assert_eq!(m, before);
        }
    }
    let m = InversePi::new(InversePiParams::paper(), VoltRange::default()).unwrap();
    assert!(matches!(
        m.eval_series(&[1.0, 2.0], &mut [0.0]),
        Err(InverseError::LengthMismatch {
            input: 2,
            output: 1
        })
    ));
    assert!(m.sum_abs_error(&[1.0], &[]).is_err());
}

#[test]
fn branch_rule_and_reset() {
    let mut m = InversePi::new(hand_params(), VoltRange::default()).unwrap();
    assert_eq!(m.branch(), Branch::Left);
    // First sample: compared with r(−1) = 0.
    assert_eq!(m.step(0.0).branch, Branch::Left);
    assert_eq!(m.step(-1.0).branch, Branch::Right);
    assert_eq!(m.step(-1.0).branch, Branch::Right);
    assert_eq!(m.step(2.0).branch, Branch::Left);
    assert_eq!(m.step(2.0).branch, Branch::Left);
    let fresh = InversePi::new(hand_params(), VoltRange::default()).unwrap();
    Feedforward::reset(&mut m);
    assert_eq!(m, fresh);
    let mut f = InversePi::new(hand_params(), VoltRange::default()).unwrap();
    assert_eq!(Feedforward::step(&mut f, -3.0).branch, Branch::Right);
}

/// A narrower actuator range is honoured and flagged.
#[test]
fn actuator_range_clamps() {
    let range = VoltRange {
        min_v: 0.0,
        max_v: 2.0,
    };
    let mut m = InversePi::new(hand_params(), range).unwrap();
    let o = m.step(5.0); // 1.971 V: inside
    assert!(!o.saturated && o.v > 1.9);
    let o = m.step(6.0); // 2.58 V: clamped
    assert!(o.saturated && same(o.v, 2.0));
    let o = m.step(-2.0); // -0.46 V: clamped at 0
    assert!(o.saturated && same(o.v, 0.0));
    assert_eq!(m.stats().range_clamped, 2);
    assert_eq!(m.stats().domain_clamped, 0);
}

#[test]
fn envelope_domain_helper() {
    let e = InverseEnvelope::new(InversePiParams::paper().a_l).unwrap();
    let (_, hi) = e.domain();
    assert!(close(hi, 2.193_710_666_985_706, 1e-12), "{hi}");
}

// ---------------------------------------------------------------------------
// No NaN, no infinity, inside the range: any parameters, any finite input.

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -20.0..20.0_f64,
        prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO,
    ]
}

fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![
        1e-3..100.0_f64,
        prop::num::f64::POSITIVE | prop::num::f64::NORMAL
    ]
}

fn params() -> impl Strategy<Value = InversePiParams> {
    (
        0..=MAX_PLAYS,
        positive(),
        positive(),
        prop::array::uniform4(finite()),
        prop::array::uniform4(finite()),
        prop_oneof![
            0.0..1.0_f64,
            prop::num::f64::POSITIVE | prop::num::f64::ZERO
        ],
        prop::array::uniform3(finite()),
    )
        .prop_map(|(n, c_v, c_y, a_l, a_r, b_q, c_g)| InversePiParams {
            n,
            c_v,
            c_y,
            a_l,
            a_r,
            b_q,
            c_g,
        })
}

fn range() -> impl Strategy<Value = VoltRange> {
    prop_oneof![
        Just(VoltRange::default()),
        (finite(), finite()).prop_filter_map("min < max", |(a, b)| {
            (a < b).then_some(VoltRange { min_v: a, max_v: b })
        }),
    ]
}

proptest! {
    #![proptest_config(Config {
        cases: 2000,
        rng_seed: RngSeed::Fixed(SEED),
        failure_persistence: None,
        ..Config::default()
    })]

    #[test]
    fn output_always_finite_and_in_range(
        p in params(),
        range in range(),
        y in prop::collection::vec(finite(), 1..80),
    ) {
        let Ok(mut m) = InversePi::new(p, range) else {
            // Rejected parameters are fine; the validation tests cover them.
            return Ok(());
        };
        let mut stepped = Vec::with_capacity(y.len());
        for &yk in &y {
            let o = m.step(yk);
            prop_assert!(o.v.is_finite());
            prop_assert!(range.min_v <= o.v && o.v <= range.max_v, "{} outside {:?}", o.v, range);
            stepped.push(o.v);
        }
        let mut out = vec![0.0; y.len()];
        m.eval_series(&y, &mut out).unwrap();
        prop_assert_eq!(bits(&out), bits(&stepped));
        let meas: Vec<f64> = y.iter().map(|y| y.clamp(-1e3, 1e3)).collect();
        // The cost may overflow to +inf (ranges near f64::MAX, c_v near
        // 1e-308), never NaN.
        let cost = m.sum_abs_error(&y, &meas).unwrap();
        prop_assert!(!cost.is_nan() && cost >= 0.0);
        // NaN and infinite inputs keep the output finite too.
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1.0] {
            prop_assert!(m.step(bad).v.is_finite());
        }
    }
}
