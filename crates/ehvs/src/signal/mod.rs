//! Excitation and reference signals: triangle, PRBS and sine, sampled
//! uniformly, plus the `--reference` spec grammar ([`ReferenceSpec`]).
//!
//! | signal | paper use | preset |
//! |---|---|---|
//! | [`Triangle`] | §2.2 identification input, 0.01 Hz, 0–7.5 V, 100 s | [`Triangle::section2_identification`] |
//! | [`Triangle`] | §2.2 / §5.1 reference, 0.01 Hz, 0–9.6 L/min, 100 s | [`Triangle::section5_reference`] |
//! | [`Prbs`] | §3 identification of P(s), 25 s | [`Prbs::section3_identification`] |
//! | [`Sine`] | §3 validation, 4.8 + 4 sin(0.4πt − π/2), 40 s | [`Sine::section3_validation`] |
//! | [`Sine`] | §4 cutoff spectrum, 4.8 + 4.8 sin(0.8πt − π/2), 30 s | [`Sine::section4_cutoff`] |
//!
//! Every signal is sampled at `t_k = k·Ts` ([`Sampling`]) and can be
//! produced whole ([`Signal::samples`], [`Signal::times_s`]) or evaluated
//! one sample at a time ([`Signal::value_at`]) by the real-time loop, with
//! identical values. `value_at` is defined for every k: the periodic
//! signals continue past their duration.
//!
//! Units: a signal's values are in the unit of its use, volts for a valve
//! excitation and L/min for a flow reference.

mod error;
mod prbs;
mod sampling;
mod sine;
mod spec;
mod triangle;

pub use error::SignalError;
pub use prbs::{MAX_REGISTER_BITS, MIN_REGISTER_BITS, Prbs};
pub use sampling::Sampling;
pub use sine::Sine;
pub use spec::{ReferenceSpec, SignalSpec, SpecError};
pub use triangle::Triangle;

/// (min, max) of the samples `x`; (+∞, −∞) for an empty slice, and NaN
/// samples are skipped (`f64::min`/`f64::max`).
#[must_use]
pub fn min_max(x: &[f64]) -> (f64, f64) {
    x.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        })
}

/// A uniformly sampled signal.
pub trait Signal {
    /// The sampling.
    fn sampling(&self) -> Sampling;

    /// The value at sample `k` (t = k·Ts); defined for every k.
    fn value_at(&self, k: usize) -> f64;

    /// Number of samples over the duration.
    fn len(&self) -> usize {
        self.sampling().len()
    }

    /// Always false: a signal has at least its sample at t = 0.
    fn is_empty(&self) -> bool {
        false
    }

    /// All samples over the duration; element k equals `value_at(k)`.
    fn samples(&self) -> Vec<f64> {
        (0..self.len()).map(|k| self.value_at(k)).collect()
    }

    /// The sample times, s.
    fn times_s(&self) -> Vec<f64> {
        self.sampling().times_s()
    }
}

/// Any of the signals, as built from a [`SignalSpec`].
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// See [`Triangle`].
    Triangle(Triangle),
    /// See [`Sine`].
    Sine(Sine),
    /// See [`Prbs`].
    Prbs(Prbs),
}

impl Signal for Reference {
    fn sampling(&self) -> Sampling {
        match self {
            Self::Triangle(s) => s.sampling(),
            Self::Sine(s) => s.sampling(),
            Self::Prbs(s) => s.sampling(),
        }
    }

    fn value_at(&self, k: usize) -> f64 {
        match self {
            Self::Triangle(s) => s.value_at(k),
            Self::Sine(s) => s.value_at(k),
            Self::Prbs(s) => s.value_at(k),
        }
    }

    fn samples(&self) -> Vec<f64> {
        match self {
            Self::Triangle(s) => s.samples(),
            Self::Sine(s) => s.samples(),
            Self::Prbs(s) => s.samples(),
        }
    }
}

/// The fraction of a period elapsed at sample k, in [0, 1).
///
/// When a period is an integer number P of samples (to 10⁻⁹), the phase is
/// `(k mod P)/P`, exact at the period's rational points and free of the
/// precision loss of `f·k·Ts` for large k; otherwise `frac(f·Ts·k)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Phase {
    cycles_per_sample: f64,
    period_samples: Option<u64>,
}

impl Phase {
    fn new(freq_hz: f64, ts_s: f64) -> Self {
        let cycles_per_sample = freq_hz * ts_s;
        let p = 1.0 / cycles_per_sample;
        let rounded = p.round();
        let period_samples = ((p - rounded).abs() <= 1e-9 * rounded
            && (1.0..1e15).contains(&rounded))
        .then_some(rounded as u64);
        Self {
            cycles_per_sample,
            period_samples,
        }
    }

    /// The unit triangle 0 → 1 → 0 over one period: `2φ` for φ ≤ ½, else
    /// `2(1 − φ)`. With an integer period P it is `2·min(m, P − m)/P`,
    /// m = k mod P, exactly symmetric and correctly rounded.
    fn triangle_at(&self, k: usize) -> f64 {
        match self.period_samples {
            Some(p) => {
                let m = k as u64 % p;
                (2 * m.min(p - m)) as f64 / p as f64
            }
            None => {
                let phi = self.at(k);
                if phi <= 0.5 {
                    2.0 * phi
                } else {
                    2.0 * (1.0 - phi)
                }
            }
        }
    }

    fn at(&self, k: usize) -> f64 {
        match self.period_samples {
            Some(p) => (k as u64 % p) as f64 / p as f64,
            None => {
                let c = self.cycles_per_sample * k as f64;
                let f = c - c.floor();
                // c − ⌊c⌋ can round up to 1.0 for c just below an integer.
                if f < 1.0 { f } else { 0.0 }
            }
        }
    }
}

/// Checks a frequency: finite, > 0 and below the Nyquist frequency.
fn check_freq(signal: &'static str, freq_hz: f64, sampling: Sampling) -> Result<(), SignalError> {
    check_positive(signal, "freq_hz", freq_hz)?;
    if freq_hz >= sampling.nyquist_hz() {
        return Err(SignalError::AboveNyquist {
            signal,
            freq_hz,
            nyquist_hz: sampling.nyquist_hz(),
            ts_s: sampling.ts_s(),
        });
    }
    Ok(())
}

fn check_positive(
    signal: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), SignalError> {
    require(
        value.is_finite() && value > 0.0,
        signal,
        field,
        value,
        "finite and > 0",
    )
}

fn check_non_negative(
    signal: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), SignalError> {
    require(
        value.is_finite() && value >= 0.0,
        signal,
        field,
        value,
        "finite and >= 0",
    )
}

fn check_finite(signal: &'static str, field: &'static str, value: f64) -> Result<(), SignalError> {
    require(value.is_finite(), signal, field, value, "finite")
}

/// `Ok` if `ok`, else the one invalid-parameter error naming the signal,
/// the field, the value and `requirement`.
fn require(
    ok: bool,
    signal: &'static str,
    field: &'static str,
    value: f64,
    requirement: &'static str,
) -> Result<(), SignalError> {
    if ok {
        Ok(())
    } else {
        Err(SignalError::InvalidParameter {
            signal,
            field,
            value,
            requirement,
        })
    }
}
