//! The eq. (6) objective of a long record at a cost set by its extrema and
//! its flow range, not by its sampling rate.
//!
//! # Why it can be done
//! The inverse P–I model Φ̂⁻¹ is rate independent: its output at a sample
//! depends on the sequence of input values (the flow y), not on when they
//! came. On a monotone stretch of input every play operator is either
//! frozen or dragged at y/c_y ∓ q_j, and dragging is idempotent
//! (max(r₂ − q, max(r₁ − q, P)) = max(r₂ − q, P) for r₂ ≥ r₁), so the
//! state after the stretch depends only on the state before it and the
//! value it ends at, and along the stretch the output is a function
//! f_seg(y) of the input value alone (the branch is fixed by the
//! direction). Equal consecutive inputs change nothing (eq. (1) keeps the
//! branch, the plays do not move).
//!
//! # What [`compress`] keeps
//! 1. **Trend.** With a deadband δ > 0 (noisy data), the flow is first
//!    replaced by its trend ŷ ([`trend`]): turning points are confirmed only
//!    once y has moved back by more than δ from its running extremum (a
//!    zigzag filter; the first move of more than δ sets the first
//!    stretch's direction), and each stretch between confirmed turning
//!    points is replaced by its least-squares monotone fit in that
//!    direction (isotonic regression, pool-adjacent-violators). With
//!    δ = 0, ŷ = y.
//! 2. **Extrema, exactly.** Every turning point of ŷ is kept at its exact
//!    value (with the samples of its plateau), and so is sample 0 (with
//!    the samples equal to it before the first move, which keep the
//!    branch the model takes from rest). A plateau is split where v moves
//!    by more than `resolution_v`, every piece at the same exact flow. So
//!    the model's memory (plays and branch) at every kept point is exactly
//!    what it is on the full ŷ.
//! 3. **Bins.** Between extrema, consecutive samples are pooled while their
//!    ŷ stays within `resolution_lpm` and their v within `resolution_v` of
//!    the bin's first sample; a bin is kept as one point at the means
//!    (ȳ_b, v̄_b) with weight n_b, the samples it stands for. ȳ_b is held
//!    within the bin's range (a rounded mean one ulp past a neighbour would
//!    be a reversal), so the points of a monotone stretch are monotone and
//!    the compressed input takes the same path as ŷ, changing direction
//!    exactly where ŷ does.
//!
//! The compressed objective is L_c = (1/c_v) Σ_b n_b |v̄_b − Φ̂⁻¹[ȳ](b)|,
//! evaluated with the same model code as the fit ([`InversePi::eval_series`]).
//!
//! # What is exact, what is approximated
//! - **Exact** (up to rounding): the model's output at every kept point is
//!   f_seg(ȳ_b) of the full ŷ's stretch, and its state after every
//!   extremum is the full record's. With `resolution_lpm` and
//!   `resolution_v` at 0 and δ = 0 nothing is pooled but samples with
//!   identical (y, v) in a row, and L_c = L (tested to 10⁻¹²).
//! - **Approximated: the pooling.** Replacing n_b samples by one point
//!   changes the objective by at most, per bin,
//!   Σ_{k∈b} | |v_k − f(ŷ_k)| − |v̄_b − f(ȳ_b)| | ≤ S_v,b + L_b·S_y,b,
//!   S_v,b = Σ_{k∈b} |v_k − v̄_b| (V), S_y,b = Σ_{k∈b} |ŷ_k − ȳ_b| (L/min),
//!   where L_b bounds |df/dy| over the bin:
//!
//!   ```text
//!   |df/dy| = (c_v/c_y) · |A_m| · |a₁a₂| / (1 − x²),   x = a₂z − a₃ (the atanh argument),
//!   L_b = (c_v/c_y) · max_m |A_m| · |a₁a₂| / (1 − x_b²),
//!   x_b = min(1 − ε, |a₂ z_b − a₃| + |a₂| · max_m |A_m| · D_b / c_y),
//!   ```
//!
//!   with A_m = g₀ + … + g_m the slope of z over r = y/c_y on a stretch
//!   where plays 1..m are dragged, (a₁, a₂, a₃) the envelope of the bin's
//!   branch, z_b the model's z at the bin's point, D_b = max_{k∈b} |ŷ_k −
//!   ȳ_b| and ε = [`DOMAIN_EPS`] (beyond the atanh clamp, and where the
//!   voltage clamps to the actuator range, f is flat). Hence
//!
//!   ```text
//!   |L_c − L(ŷ)| ≤ (1/c_v) Σ_b (S_v,b + L_b S_y,b)      ([`CompressedRecord::error_bound`]).
//!   ```
//!
//!   The bound is first order in the resolutions (S ≤ n·resolution); the
//!   actual error is usually second order, since the terms cancel within a
//!   bin wherever v_k − f(ŷ_k) keeps its sign (1 kHz rig triangle, default
//!   inverse: error 2·10⁻⁵ of L, bound 6 %). Near the atanh domain edge
//!   (|x| → 1) f is steep and the bound becomes useless; a model from
//!   `HysteresisFit` keeps |x| ≤ tanh τ_max on the data.
//! - **Changed, with δ > 0: the input itself.** L(ŷ) is the objective on
//!   the trend, not on the noisy y. Two things differ. (a) The plays see ŷ
//!   instead of y: the play operator is 1-Lipschitz in the sup norm, so z
//!   moves by at most Σ_j |g_j| · max_k |y_k − ŷ_k| / c_y
//!   ([`CompressedRecord::trend_max_dev_lpm`]). (b) Eq. (1) picks the
//!   envelope by the sign of y(k) − y(k−1): on noisy data it switches at
//!   every noise reversal, ŷ does not. The samples that go against the
//!   trend ([`CompressedRecord::against_trend`]) are evaluated on the other
//!   envelope by L(y); each of them can differ by up to the loop width.
//!   So |L(y) − L(ŷ)| is not small when noise dominates the sample-to-sample
//!   change (at 1 kHz on a 0.01 Hz triangle with σ = 0.05 L/min about half
//!   the samples go against the trend): the deadband turns eq. (6) into
//!   the objective of the trend, which is what a feedforward model is
//!   driven by (a smooth reference), and which is independent of the
//!   sampling rate. With δ = 0 nothing is changed and little is pooled on
//!   noisy data (every noise reversal is an extremum).
//!
//!   Measured on one period of that record (10⁵ samples, `HysteresisFit`
//!   with one run of 100 iterations, test
//!   `ident_compress::fit_on_raw_and_on_compressed_data`): fitted to the
//!   raw y the model reaches L(y) = 1033 but L(ŷ) = 966; fitted to the
//!   compressed record it reaches L(ŷ) = 384 (a mean error of 0.038 V
//!   against 0.097 V) and L(y) = 3656. The raw fit spends its parameters
//!   on the chatter; judge a compressed fit by L(ŷ), not by L(y).
//!
//! # Cost
//! [`compress`] is O(K) in the record length K (one pass for the zigzag,
//! one for the monotone fits, one for the bins). [`CompressedRecord::objective`]
//! is O(P) for P kept points: P ≈ 2·(extrema) + Σ_stretches (flow span /
//! resolution_lpm + voltage span / resolution_v), independent of the
//! sampling rate once the rate resolves the resolution. With a deadband,
//! `ehvs identify hysteresis` pools at [`auto_resolution`] (2σ̂ for
//! δ = 10σ̂): on one period of the 1 kHz rig triangle 251 points instead of
//! 10⁵, and the fit's L(ŷ) within 0.24 % of the fit on every sample of the
//! trend (test `ident_hysteresis_compressed::auto_resolution_fit_reaches_the_full_trend_fit`).
//!
//! # For a fit driver
//! ```
//! use ehvs::core::actuator::VoltRange;
//! use ehvs::core::inverse::{InversePi, InversePiParams};
//! use ehvs::ident::compress::{CompressOptions, compress};
//! let y: Vec<f64> = (0..20_001).map(|k| 9.0 * (1.0 - (k as f64 - 10_000.0).abs() / 10_000.0)).collect();
//! let v: Vec<f64> = y.iter().map(|y| 0.8 * y + 0.5).collect();
//! let c = compress(&v, &y, &CompressOptions::default())?;
//! assert!(c.len() < 5_000);
//! let model = InversePi::new(InversePiParams::paper(), VoltRange::default())?;
//! let full = model.sum_abs_error(&y, &v)?;
//! let fast = c.objective(&model)?;
//! assert!((fast - full).abs() <= c.error_bound(&model)? + 1e-9 * full);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use ehvs_core::feedforward::Branch;
use ehvs_core::inverse::{DOMAIN_EPS, InversePi, MAX_PLAYS};

use super::{IdentError, abs_dev_sum_max, check_signal};

/// Default `resolution_lpm`: 0.005 L/min, 1/2000 of the paper's 10 L/min
/// span.
pub const DEFAULT_RESOLUTION_LPM: f64 = 0.005;
/// Default `resolution_v`: 0.005 V, 1/1500 of the paper's 7.5 V span.
pub const DEFAULT_RESOLUTION_V: f64 = 0.005;

/// The options of [`compress`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompressOptions {
    deadband_lpm: f64,
    resolution_lpm: f64,
    resolution_v: f64,
}

impl Default for CompressOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl CompressOptions {
    /// δ = 0 (exact memory, no trend), [`DEFAULT_RESOLUTION_LPM`],
    /// [`DEFAULT_RESOLUTION_V`].
    #[must_use]
    pub fn new() -> Self {
        Self {
            deadband_lpm: 0.0,
            resolution_lpm: DEFAULT_RESOLUTION_LPM,
            resolution_v: DEFAULT_RESOLUTION_V,
        }
    }

    /// Sets the deadband δ of the turning points, L/min; defaults to 0.
    /// Choose it above the noise's peak-to-peak excursions (about 10σ for
    /// white noise, see [`estimate_noise_std`]) and below the smallest
    /// reversal the record means to make.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless finite and ≥ 0.
    pub fn with_deadband_lpm(mut self, deadband_lpm: f64) -> Result<Self, IdentError> {
        if !(deadband_lpm.is_finite() && deadband_lpm >= 0.0) {
            return Err(IdentError::InvalidOption {
                name: "deadband (L/min)",
                value: deadband_lpm,
                requirement: "finite and >= 0",
            });
        }
        self.deadband_lpm = deadband_lpm;
        Ok(self)
    }

    /// Sets the bin widths in flow (L/min) and voltage (V); 0 pools only
    /// repeated samples.
    ///
    /// # Errors
    /// [`IdentError::InvalidOption`] unless both are finite and ≥ 0.
    pub fn with_resolution(mut self, flow_lpm: f64, voltage_v: f64) -> Result<Self, IdentError> {
        for (name, value) in [
            ("resolution (L/min)", flow_lpm),
            ("resolution (V)", voltage_v),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(IdentError::InvalidOption {
                    name,
                    value,
                    requirement: "finite and >= 0",
                });
            }
        }
        self.resolution_lpm = flow_lpm;
        self.resolution_v = voltage_v;
        Ok(self)
    }

    /// δ, L/min.
    #[must_use]
    pub fn deadband_lpm(&self) -> f64 {
        self.deadband_lpm
    }

    /// (flow, voltage) resolutions, (L/min, V).
    #[must_use]
    pub fn resolution(&self) -> (f64, f64) {
        (self.resolution_lpm, self.resolution_v)
    }
}

/// A compressed triangle record: weighted points whose eq. (6) objective
/// approximates the full record's (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CompressedRecord {
    y_lpm: Vec<f64>,
    v_v: Vec<f64>,
    weight: Vec<f64>,
    /// Per point: Σ |ŷ_k − ȳ_b| (L/min), Σ |v_k − v̄_b| (V), max |ŷ_k − ȳ_b|.
    spread: Vec<[f64; 3]>,
    samples: usize,
    extrema: usize,
    against_trend: usize,
    trend_max_dev_lpm: f64,
    trend_mean_abs_dev_lpm: f64,
    options: CompressOptions,
}

impl CompressedRecord {
    /// Kept points P.
    #[must_use]
    pub fn len(&self) -> usize {
        self.y_lpm.len()
    }

    /// True for a record without samples (never: [`compress`] needs one).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.y_lpm.is_empty()
    }

    /// The flows of the kept points, L/min: the model's input sequence.
    #[must_use]
    pub fn y_lpm(&self) -> &[f64] {
        &self.y_lpm
    }

    /// The (mean) measured voltages of the kept points, V.
    #[must_use]
    pub fn v_v(&self) -> &[f64] {
        &self.v_v
    }

    /// The samples each point stands for (whole numbers, as f64).
    #[must_use]
    pub fn weights(&self) -> &[f64] {
        &self.weight
    }

    /// Samples of the full record K (= Σ weights).
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Turning points of the trend (kept exactly).
    #[must_use]
    pub fn extrema(&self) -> usize {
        self.extrema
    }

    /// Samples whose own step y(k) − y(k−1) goes against the trend's
    /// direction: the full objective evaluates them on the other envelope
    /// (0 when δ = 0).
    #[must_use]
    pub fn against_trend(&self) -> usize {
        self.against_trend
    }

    /// max_k |y_k − ŷ_k|, L/min (0 when δ = 0).
    #[must_use]
    pub fn trend_max_dev_lpm(&self) -> f64 {
        self.trend_max_dev_lpm
    }

    /// mean_k |y_k − ŷ_k|, L/min (0 when δ = 0).
    #[must_use]
    pub fn trend_mean_abs_dev_lpm(&self) -> f64 {
        self.trend_mean_abs_dev_lpm
    }

    /// The options used.
    #[must_use]
    pub fn options(&self) -> CompressOptions {
        self.options
    }

    /// The compressed eq. (6) objective L_c = (1/c_v) Σ_b n_b |v̄_b −
    /// Φ̂⁻¹[ȳ](b)| of `model` (from rest, its clamps included).
    ///
    /// # Errors
    /// [`IdentError::Inverse`] (cannot happen for a built model).
    pub fn objective(&self, model: &InversePi) -> Result<f64, IdentError> {
        let mut buf = Vec::new();
        self.objective_with(model, &mut buf)
    }

    /// [`objective`](Self::objective) with a caller's buffer (resized to
    /// [`len`](Self::len); no allocation once it is large enough).
    ///
    /// # Errors
    /// As [`objective`](Self::objective).
    pub fn objective_with(&self, model: &InversePi, buf: &mut Vec<f64>) -> Result<f64, IdentError> {
        buf.resize(self.len(), 0.0);
        model.eval_series(&self.y_lpm, buf)?;
        let mut sums = [0.0; 4];
        for (i, ((m, v), w)) in buf.iter().zip(&self.v_v).zip(&self.weight).enumerate() {
            sums[i % 4] += w * (v - m).abs();
        }
        Ok(((sums[0] + sums[1]) + (sums[2] + sums[3])) / model.params().c_v)
    }

    /// The guaranteed bound on |L_c − L(ŷ)| for `model` (module docs): L(ŷ)
    /// is the full objective of the trend, which is the record itself when
    /// δ = 0.
    ///
    /// # Errors
    /// As [`objective`](Self::objective).
    pub fn error_bound(&self, model: &InversePi) -> Result<f64, IdentError> {
        let p = *model.params();
        let mut m = InversePi::new(p, model.range())?;
        let n = p.n.min(MAX_PLAYS);
        let weights: Vec<f64> = (0..=n).map(|j| p.weight(j)).collect();
        let mut a = 0.0_f64;
        let mut a_max = 0.0_f64;
        for g in &weights {
            a += g;
            a_max = a_max.max(a.abs());
        }
        let scale = p.c_v / p.c_y;
        let edge = 1.0 - DOMAIN_EPS;
        let mut total = 0.0;
        for (y, s) in self.y_lpm.iter().zip(&self.spread) {
            let out = m.step(*y);
            let plays = m.play_outputs();
            let r = y / p.c_y;
            let z = weights[0] * r
                + plays[..n]
                    .iter()
                    .zip(&weights[1..])
                    .map(|(rj, g)| g * rj)
                    .sum::<f64>();
            let env = if out.branch == Branch::Left {
                p.a_l
            } else {
                p.a_r
            };
            let x = ((env[1] * z - env[2]).abs() + env[1].abs() * a_max * s[2] / p.c_y).min(edge);
            let slope = scale * a_max * (env[0] * env[1]).abs() / (1.0 - x * x);
            total += s[1] + slope * s[0];
        }
        Ok(total / p.c_v)
    }

    /// The unweighted record with the same eq. (6) objective: every point
    /// repeated as often as its weight (a repeated input changes neither
    /// branch nor plays). For fitters without weights and for tests; it is
    /// as long as the original.
    #[must_use]
    pub fn expand(&self) -> (Vec<f64>, Vec<f64>) {
        let mut v = Vec::with_capacity(self.samples);
        let mut y = Vec::with_capacity(self.samples);
        for ((yi, vi), w) in self.y_lpm.iter().zip(&self.v_v).zip(&self.weight) {
            for _ in 0..(*w as usize) {
                y.push(*yi);
                v.push(*vi);
            }
        }
        (v, y)
    }
}

/// Compresses a triangle record of valve voltages `v_v` (V) and flows
/// `y_lpm` (L/min) for the eq. (6) objective (module docs). The sample
/// times are not needed: the objective does not depend on them.
///
/// # Errors
/// [`IdentError::LengthMismatch`], [`IdentError::TooFewSamples`] (none),
/// [`IdentError::NotFinite`].
pub fn compress(
    v_v: &[f64],
    y_lpm: &[f64],
    options: &CompressOptions,
) -> Result<CompressedRecord, IdentError> {
    if v_v.len() != y_lpm.len() {
        return Err(IdentError::LengthMismatch {
            input: "v",
            input_len: v_v.len(),
            output: "y",
            output_len: y_lpm.len(),
        });
    }
    check_signal("v", v_v, 1)?;
    check_signal("y", y_lpm, 1)?;
    let (trend, against_trend) = if options.deadband_lpm > 0.0 {
        trend_counted(y_lpm, options.deadband_lpm)
    } else {
        (y_lpm.to_vec(), 0)
    };
    let (dev_sum, dev_max) = if options.deadband_lpm > 0.0 {
        abs_dev_sum_max(y_lpm.iter().copied().zip(trend.iter().copied()))
    } else {
        (0.0, 0.0)
    };
    let mut out = CompressedRecord {
        y_lpm: Vec::new(),
        v_v: Vec::new(),
        weight: Vec::new(),
        spread: Vec::new(),
        samples: y_lpm.len(),
        extrema: 0,
        against_trend,
        trend_max_dev_lpm: dev_max,
        trend_mean_abs_dev_lpm: dev_sum / y_lpm.len() as f64,
        options: *options,
    };
    pool(&trend, v_v, options, &mut out);
    Ok(out)
}

/// Pools ŷ (`y`) and v into `out` (steps 2 and 3 of the module docs).
fn pool(y: &[f64], v: &[f64], o: &CompressOptions, out: &mut CompressedRecord) {
    let mut emit = |a: usize, b: usize| {
        let n = (b - a) as f64;
        // The mean within the bin's range, so that equal values keep their
        // exact value and consecutive bins of a stretch stay monotone
        // (a rounded mean 1 ulp past a neighbour would be a reversal).
        let (lo, hi) = y[a..b]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
                (l.min(x), h.max(x))
            });
        let ym = (y[a..b].iter().sum::<f64>() / n).clamp(lo, hi);
        let vm = v[a..b].iter().sum::<f64>() / n;
        let (sy, dy) = abs_dev_sum_max(y[a..b].iter().map(|&x| (x, ym)));
        let (sv, _) = abs_dev_sum_max(v[a..b].iter().map(|&x| (x, vm)));
        out.y_lpm.push(ym);
        out.v_v.push(vm);
        out.weight.push(n);
        out.spread.push([sy, sv, dy]);
    };
    // Sample 0 and the samples equal to it up to the first move are
    // points at their exact value: they keep the branch the model takes
    // from rest.
    let mut dir = 0i8;
    let mut start = 0;
    let (mut v_lo, mut v_hi) = (v[0], v[0]);
    let mut extrema = 0;
    // Invariant: the open bin is [start, k), non-empty.
    for k in 1..y.len() {
        let d = sign(y[k] - y[k - 1]);
        if dir == 0 {
            // The first stretch has not moved yet: split on v only.
            let (lo, hi) = (v_lo.min(v[k]), v_hi.max(v[k]));
            if d != 0 || hi - lo > o.resolution_v {
                emit(start, k);
                dir = d;
                start = k;
                (v_lo, v_hi) = (v[k], v[k]);
            } else {
                (v_lo, v_hi) = (lo, hi);
            }
            continue;
        }
        if d == -dir {
            // y[k − 1] is an extremum: its plateau (within the open bin) is
            // a point of its own, at its exact value.
            let mut p = k - 1;
            while p > start && sign(y[p - 1] - y[k - 1]) == 0 {
                p -= 1;
            }
            if p > start {
                emit(start, p);
            }
            // The plateau, split where v moves by more than resolution_v
            // (all at the same exact flow: still exact for the model).
            let mut a = p;
            let (mut lo, mut hi) = (v[p], v[p]);
            for (j, &vj) in v.iter().enumerate().take(k).skip(p + 1) {
                (lo, hi) = (lo.min(vj), hi.max(vj));
                if hi - lo > o.resolution_v {
                    emit(a, j);
                    a = j;
                    (lo, hi) = (vj, vj);
                }
            }
            emit(a, k);
            extrema += 1;
            dir = d;
            start = k;
            (v_lo, v_hi) = (v[k], v[k]);
            continue;
        }
        let (lo, hi) = (v_lo.min(v[k]), v_hi.max(v[k]));
        if (y[k] - y[start]).abs() > o.resolution_lpm || hi - lo > o.resolution_v {
            emit(start, k);
            start = k;
            (v_lo, v_hi) = (v[k], v[k]);
        } else {
            (v_lo, v_hi) = (lo, hi);
        }
    }
    emit(start, y.len());
    out.extrema = extrema;
}

fn sign(x: f64) -> i8 {
    if x > 0.0 {
        1
    } else if x < 0.0 {
        -1
    } else {
        0
    }
}

/// The trend ŷ of `y` with deadband `delta_lpm` (module docs, step 1):
/// the input [`compress`] pools, so that
/// `model.sum_abs_error(&trend(y, δ), v)` is the L(ŷ) of
/// [`CompressedRecord::error_bound`]. `y` itself when δ = 0.
#[must_use]
pub fn trend(y_lpm: &[f64], delta_lpm: f64) -> Vec<f64> {
    if delta_lpm > 0.0 && !y_lpm.is_empty() {
        trend_counted(y_lpm, delta_lpm).0
    } else {
        y_lpm.to_vec()
    }
}

/// The trend and the number of samples whose own step goes against ŷ's
/// stretch direction.
fn trend_counted(y: &[f64], delta: f64) -> (Vec<f64>, usize) {
    let (turns, first) = turning_points(y, delta);
    let mut out = Vec::with_capacity(y.len());
    let mut against = 0;
    let mut begin = 0;
    let mut rising = first.unwrap_or(true);
    let ends = turns
        .iter()
        .map(|&(i, _)| i + 1)
        .chain(std::iter::once(y.len()));
    for end in ends {
        let seg = &y[begin..end];
        let fitted = if rising {
            isotonic(seg)
        } else {
            let neg: Vec<f64> = seg.iter().map(|v| -v).collect();
            isotonic(&neg).into_iter().map(|v| -v).collect()
        };
        for k in begin.max(1)..end {
            let step = y[k] - y[k - 1];
            if (rising && step < 0.0) || (!rising && step > 0.0) {
                against += 1;
            }
        }
        out.extend(fitted);
        begin = end;
        rising = !rising;
    }
    (out, against)
}

/// Confirmed turning points (index, is a maximum) of the zigzag filter
/// with deadband `delta`, and whether the first stretch rises (`None` if
/// y never moves by more than δ). The first move of more than δ sets the
/// first stretch's direction; the dip or peak it started from is noise
/// (had y moved back by more than δ before it, that move would have come
/// first) and is not a turning point.
fn turning_points(y: &[f64], delta: f64) -> (Vec<(usize, bool)>, Option<bool>) {
    let mut turns = Vec::new();
    let (mut hi, mut lo) = (0usize, 0usize);
    let mut dir = 0i8;
    let mut first = None;
    for k in 1..y.len() {
        match dir {
            0 => {
                if y[k] > y[hi] {
                    hi = k;
                }
                if y[k] < y[lo] {
                    lo = k;
                }
                if y[k] - y[lo] > delta {
                    dir = 1;
                    hi = k;
                    first = Some(true);
                } else if y[hi] - y[k] > delta {
                    dir = -1;
                    lo = k;
                    first = Some(false);
                }
            }
            1 => {
                if y[k] > y[hi] {
                    hi = k;
                } else if y[hi] - y[k] > delta {
                    turns.push((hi, true));
                    dir = -1;
                    lo = k;
                }
            }
            _ => {
                if y[k] < y[lo] {
                    lo = k;
                } else if y[k] - y[lo] > delta {
                    turns.push((lo, false));
                    dir = 1;
                    hi = k;
                }
            }
        }
    }
    (turns, first)
}

/// The least-squares non-decreasing fit of `y` (pool adjacent violators).
fn isotonic(y: &[f64]) -> Vec<f64> {
    // Blocks (sum, count), merged while a block's mean is below the one
    // before it.
    let mut blocks: Vec<(f64, usize)> = Vec::new();
    for &x in y {
        blocks.push((x, 1));
        while blocks.len() > 1 {
            let (s1, n1) = blocks[blocks.len() - 1];
            let (s0, n0) = blocks[blocks.len() - 2];
            if s0 * n1 as f64 > s1 * n0 as f64 {
                blocks.pop();
                let last = blocks.len() - 1;
                blocks[last] = (s0 + s1, n0 + n1);
            } else {
                break;
            }
        }
    }
    // The block means, made non-decreasing to the last bit: the merge test
    // compares cross products, and s/n can round one ulp below the mean
    // before it, which would be a reversal of the trend.
    let mut out = Vec::with_capacity(y.len());
    let mut floor = f64::NEG_INFINITY;
    for (s, n) in blocks {
        let m = (s / n as f64).max(floor);
        floor = m;
        out.extend(std::iter::repeat_n(m, n));
    }
    out
}

/// The flow resolution of [`auto_resolution`] per L/min of deadband: with
/// δ = 10σ̂ it pools at 2σ̂.
pub const AUTO_RESOLUTION_PER_DEADBAND: f64 = 0.2;

/// Resolutions (flow L/min, voltage V) for a record compressed with
/// deadband `deadband_lpm` (`ehvs identify hysteresis --resolution-lpm
/// auto`): with δ = 0 the defaults [`DEFAULT_RESOLUTION_LPM`],
/// [`DEFAULT_RESOLUTION_V`] (exact memory, fine bins); with δ > 0 the
/// flow resolution [`AUTO_RESOLUTION_PER_DEADBAND`]·δ (never below the
/// default) and the voltage resolution that corresponds to it along the
/// record, times span(v)/span(y). The trend ŷ is only known to about the
/// noise σ, and bins of a few σ leave the fitted objective within the
/// fit's own spread: on a 10⁶-sample 1 kHz rig triangle (σ = 0.05 L/min,
/// δ = 10σ̂) the compressed fit's L(ŷ) was 4387 at 0.05 and at 0.1 L/min,
/// 4438 at 0.005 and 4468 at 0.2 (`ehvs identify hysteresis --deadband-lpm auto`
/// with the default search, seed 1; the spread of the search is about 1 %).
#[must_use]
pub fn auto_resolution(deadband_lpm: f64, v_v: &[f64], y_lpm: &[f64]) -> (f64, f64) {
    if deadband_lpm.is_nan() || deadband_lpm <= 0.0 {
        return (DEFAULT_RESOLUTION_LPM, DEFAULT_RESOLUTION_V);
    }
    let flow = (AUTO_RESOLUTION_PER_DEADBAND * deadband_lpm).max(DEFAULT_RESOLUTION_LPM);
    let (v_lo, v_hi) = crate::signal::min_max(v_v);
    let (y_lo, y_hi) = crate::signal::min_max(y_lpm);
    let ratio = (v_hi - v_lo) / (y_hi - y_lo);
    let volt = if ratio.is_finite() && ratio > 0.0 {
        (flow * ratio).max(DEFAULT_RESOLUTION_V)
    } else {
        DEFAULT_RESOLUTION_V
    };
    (flow, volt)
}

/// A robust estimate of the white-noise σ of `y`: the median absolute
/// first difference / (√2 · 0.6745), insensitive to a slow trend (the
/// first difference of white noise of σ has σ√2, and the median absolute
/// value of a normal variable is 0.6745σ). 0 for fewer than 2 samples.
#[must_use]
pub fn estimate_noise_std(y: &[f64]) -> f64 {
    if y.len() < 2 {
        return 0.0;
    }
    let mut d: Vec<f64> = y.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, f64::total_cmp);
    *m / (std::f64::consts::SQRT_2 * 0.674_489_75)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_is_the_monotone_least_squares_fit() {
        // PAVA on a classic example: [1, 3, 2, 4, 3.5, 5] pools (3, 2) and
        // (4, 3.5).
        let f = isotonic(&[1.0, 3.0, 2.0, 4.0, 3.5, 5.0]);
        let want = [1.0, 2.5, 2.5, 3.75, 3.75, 5.0];
        for (a, b) in f.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{f:?}");
        }
        // Block sums are kept, so the means of the data are.
        assert!((f.iter().sum::<f64>() - 18.5).abs() < 1e-12);
        // The merge test passes this one (0.72242709436292670·3 ≤ the sum of
        // the other three), yet the pooled mean rounds one ulp below it;
        // the fit must not step down (found by a random search).
        let y = [
            0.722_427_094_362_926_7,
            0.749_251_168_527_859_6,
            0.721_463_457_486_967_3,
            0.696_566_657_073_953_2,
        ];
        let f = isotonic(&y);
        assert!(f.windows(2).all(|w| w[0] <= w[1]));
    }

    #[test]
    fn zigzag_ignores_small_reversals() {
        let y = [0.0, 1.0, 0.8, 2.0, 3.0, 1.0, 1.2, 0.5, 2.5];
        assert_eq!(
            turning_points(&y, 0.5),
            (vec![(4, true), (7, false)], Some(true))
        );
        assert_eq!(turning_points(&y, 0.0).0.len(), 6);
        // A record that starts by falling.
        let y = [5.0, 4.0, 3.0, 4.0, 5.0];
        assert_eq!(turning_points(&y, 0.5), (vec![(2, false)], Some(false)));
        // A dip within δ before the first rise is not a turning point.
        let y = [0.1, -0.2, 0.0, 1.0, 2.0];
        assert_eq!(turning_points(&y, 0.5), (vec![], Some(true)));
        assert_eq!(turning_points(&[1.0, 1.1, 0.9], 0.5), (vec![], None));
    }

    #[test]
    fn extrema_are_kept_exactly_and_bins_are_monotone() {
        let y: Vec<f64> = (0..2001)
            .map(|k| 9.0 * (1.0 - (f64::from(k) - 1000.0).abs() / 1000.0))
            .collect();
        let v: Vec<f64> = y.iter().map(|x| 0.7 * x).collect();
        let c = compress(&v, &y, &CompressOptions::new()).unwrap();
        assert_eq!(c.extrema(), 1);
        assert!(c.y_lpm().iter().any(|x| x.to_bits() == 9f64.to_bits()));
        assert!((c.weights().iter().sum::<f64>() - 2001.0).abs() < 1e-12);
        let top = c
            .y_lpm()
            .iter()
            .position(|x| x.to_bits() == 9f64.to_bits())
            .unwrap();
        assert!(c.y_lpm()[..=top].windows(2).all(|w| w[0] <= w[1]));
        assert!(c.y_lpm()[top..].windows(2).all(|w| w[0] >= w[1]));
        // 9 L/min up and down at 0.005 L/min resolution: about 3600 bins.
        assert!(c.len() < 4000, "{}", c.len());
    }

    #[test]
    fn noise_estimate() {
        let mut s = 0x2545_F491_4F6C_DD1D_u64;
        let y: Vec<f64> = (0..100_000)
            .map(|k| {
                // Sum of 12 uniforms − 6: unit variance, near normal.
                let mut g = -6.0;
                for _ in 0..12 {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    g += (s >> 11) as f64 / (1u64 << 53) as f64;
                }
                1e-4 * f64::from(k) + 0.05 * g
            })
            .collect();
        let sigma = estimate_noise_std(&y);
        assert!((sigma / 0.05 - 1.0).abs() < 0.02, "{sigma}");
    }
}
