//! The cutoff frequency ωc of the weighting functions, chosen from the
//! amplitude spectrum of the feedforward compensation error (Section 4 of
//! the paper, Figure 12).
//!
//! The paper looks at the spectrum of `e = r − y` for a sine reference,
//! sees harmonics of the sine, and sets ωc to 1 Hz "because the harmonics
//! under 1 Hz are dominant". This module makes that judgement a rule that
//! gives the same answer every time:
//!
//! 1. **Fundamental** `f0`: given (the excitation frequency, e.g. from the
//!    signal `r`, see [`estimate_fundamental`]) or, if not, the frequency
//!    of the largest non-DC bin of the error spectrum (within half a bin;
//!    the harmonic windows of step 2 absorb that). The record must hold at least
//!    [`MIN_PERIODS`] periods of `f0`.
//! 2. **Harmonics** `h = 1, 2, …` while `h·f0` lies below the Nyquist
//!    frequency: the power of harmonic `h` is the power `Σ A_k²/2` of the
//!    bins within `±w` bins of `h·f0`, `w = max(1, ⌊f0/(4Δf)⌋)` (a quarter
//!    of the harmonic spacing, so the leakage of an off-bin harmonic is
//!    counted and neighbouring windows never overlap). DC and the noise
//!    between the harmonics do not count.
//! 3. **Dominant harmonics**: the first `h*` harmonics, `h*` the smallest
//!    number whose cumulative power reaches the share `p` (default
//!    [`DEFAULT_POWER_SHARE`] = 0.9) of the total harmonic power. Power,
//!    not amplitude, because the W_S constraint bounds the error's
//!    frequency content in the energy (H∞ / L2-gain) sense.
//! 4. **Cutoff**: the *simplest number* strictly between the last dominant
//!    harmonic and the next one, `h*·f0 < fc < (h*+1)·f0`: the number with
//!    the fewest significant digits in that open interval, the one nearest
//!    the interval's midpoint if there are several ([`simplest_in`]). This
//!    is how the paper rounds: its dominant harmonics are 0.4 and 0.8 Hz,
//!    the next is 1.2 Hz, and 1 Hz is the one-digit number between 0.8 and
//!    1.2. The cutoff separates the harmonics it keeps from those it does
//!    not, so rounding can never move it past a harmonic.
//!
//! `ωc = 2π·fc` rad/s.

use std::f64::consts::PI;

use super::DesignError;
use super::spectrum::AmplitudeSpectrum;
use super::sweep::golden_section;

/// Default share of the harmonic power the dominant harmonics must hold.
pub const DEFAULT_POWER_SHARE: f64 = 0.9;

/// Amplitudes below this fraction of the largest bin (DC included) are
/// rounding noise: a constant signal has no fundamental.
pub const ROUNDING_LEVEL: f64 = 1e-12;

/// Least number of periods of the fundamental in the record.
pub const MIN_PERIODS: usize = 4;

/// The options of the cutoff rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutoffRule {
    /// Share `p ∈ (0, 1]` of the harmonic power the dominant harmonics must
    /// hold; default [`DEFAULT_POWER_SHARE`].
    pub power_share: f64,
    /// The fundamental frequency in Hz, if known (the excitation's); `None`
    /// takes the largest peak of the error spectrum.
    pub fundamental_hz: Option<f64>,
}

impl Default for CutoffRule {
    fn default() -> Self {
        Self {
            power_share: DEFAULT_POWER_SHARE,
            fundamental_hz: None,
        }
    }
}

/// One harmonic of the fundamental.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Harmonic {
    /// Order `h` (1 = fundamental).
    pub order: usize,
    /// Nominal frequency `h·f0`, Hz.
    pub freq_hz: f64,
    /// Largest bin amplitude in the harmonic's window, signal units.
    pub amplitude: f64,
    /// Power `Σ A_k²/2` of the window's bins, signal units squared.
    pub power: f64,
    /// Share of the total harmonic power held by harmonics `1..=h`.
    pub cumulative_share: f64,
}

/// What the rule found.
#[derive(Debug, Clone, PartialEq)]
pub struct CutoffChoice {
    /// The cutoff frequency `fc`, Hz.
    pub cutoff_hz: f64,
    /// `ωc = 2π·fc`, rad/s.
    pub cutoff_rad_s: f64,
    /// The fundamental used, Hz.
    pub fundamental_hz: f64,
    /// Whether the fundamental was given (`true`) or taken from the error
    /// spectrum (`false`).
    pub fundamental_given: bool,
    /// Every harmonic below the Nyquist frequency, in order.
    pub harmonics: Vec<Harmonic>,
    /// Number of dominant harmonics `h*`.
    pub dominant: usize,
    /// Share of the harmonic power they hold.
    pub dominant_share: f64,
    /// The open interval `(h*·f0, (h*+1)·f0)` the cutoff was picked from, Hz.
    pub interval_hz: (f64, f64),
    /// The rule's power share `p`.
    pub power_share: f64,
    /// Half-width `w` of each harmonic's window, bins.
    pub window_bins: usize,
}

/// The fundamental frequency of a uniformly sampled signal `x` (Hz): the
/// frequency `f` of the least-squares fit `x_n ≈ a + b cos(2πf nT) +
/// c sin(2πf nT)` (the maximum-likelihood single-tone estimate in white
/// noise; the offset and the negative-frequency image are part of the
/// model, so neither biases it), searched by golden section within one bin
/// of the largest non-DC bin of the spectrum. The paper's 0.4 Hz sine in
/// 30.1 s (12.04 bins) is found to 1e-9 Hz.
///
/// `Ok(None)` if the signal is constant.
///
/// # Errors
/// As [`amplitude_spectrum`](super::spectrum::amplitude_spectrum).
///
/// # References
/// D. C. Rife, R. R. Boorstyn (1974), "Single-tone parameter estimation
/// from discrete-time observations", *IEEE Trans. Inf. Theory* 20(5),
/// 591–598, <https://doi.org/10.1109/TIT.1974.1055282>.
pub fn estimate_fundamental(x: &[f64], ts_s: f64) -> Result<Option<f64>, DesignError> {
    let spectrum = super::spectrum::amplitude_spectrum(x, ts_s)?;
    let Some(k) = spectrum.peak_bin() else {
        return Ok(None);
    };
    if spectrum.amplitude[k] <= ROUNDING_LEVEL * spectrum.amplitude[0].max(spectrum.amplitude[k]) {
        return Ok(None);
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    // Energy explained by the fit a + b cos + c sin at frequency f.
    let explained = |f: f64| {
        let w = 2.0 * PI * f * ts_s;
        let mut m = [[0.0_f64; 3]; 3];
        let mut v = [0.0_f64; 3];
        for (n, &xn) in x.iter().enumerate() {
            let (s, c) = (w * n as f64).sin_cos();
            let basis = [1.0, c, s];
            let y = xn - mean;
            for i in 0..3 {
                v[i] += basis[i] * y;
                for j in 0..3 {
                    m[i][j] += basis[i] * basis[j];
                }
            }
        }
        solve3(m, v).map_or(0.0, |beta| beta[0] * v[0] + beta[1] * v[1] + beta[2] * v[2])
    };
    let df = spectrum.df_hz();
    let lo = (k as f64 - 1.0).max(0.5) * df;
    let hi = (k as f64 + 1.0).min(spectrum.amplitude.len() as f64 - 1.0) * df;
    let (a, b) = golden_section(explained, lo, hi, f64::NEG_INFINITY, 80).bracket;
    Ok(Some(0.5 * (a + b)))
}

/// Solves a symmetric 3×3 system by Cramer's rule; `None` if singular.
fn solve3(m: [[f64; 3]; 3], v: [f64; 3]) -> Option<[f64; 3]> {
    let det = |a: &[[f64; 3]; 3]| {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    };
    let d = det(&m);
    let scale = m[0][0] * m[1][1] * m[2][2];
    if !d.is_finite() || d.abs() <= 1e-12 * scale.abs() {
        return None;
    }
    let mut out = [0.0; 3];
    for (col, o) in out.iter_mut().enumerate() {
        let mut a = m;
        for row in 0..3 {
            a[row][col] = v[row];
        }
        *o = det(&a) / d;
    }
    Some(out)
}

/// Applies the cutoff rule of the [module docs](self) to the spectrum of
/// the compensation error.
///
/// # Errors
/// [`DesignError::InvalidParameter`] for a power share outside `(0, 1]` or
/// a given fundamental that is not finite and > 0;
/// [`DesignError::RecordTooShort`] if the record holds fewer than
/// [`MIN_PERIODS`] periods of the fundamental;
/// [`DesignError::FundamentalTooHigh`] if the fundamental's window reaches
/// past the Nyquist frequency; [`DesignError::NoHarmonicContent`] if the
/// harmonics hold no power.
///
/// # Example
/// ```
/// use ehvs::design::cutoff::{CutoffRule, select_cutoff};
/// use ehvs::design::spectrum::amplitude_spectrum;
/// use std::f64::consts::PI;
/// // Harmonics of 0.4 Hz with amplitudes 0.6, 0.25, 0.08, 0.04 over 30 s.
/// let e: Vec<f64> = (0..301).map(|k| {
///     let t = k as f64 * 0.1;
///     [0.6, 0.25, 0.08, 0.04].iter().enumerate()
///         .map(|(h, a)| a * (2.0 * PI * 0.4 * (h + 1) as f64 * t).sin()).sum::<f64>()
/// }).collect();
/// let choice = select_cutoff(&amplitude_spectrum(&e, 0.1)?, &CutoffRule::default())?;
/// assert_eq!(choice.dominant, 2); // 0.4 and 0.8 Hz hold 98 % of the power
/// assert_eq!(choice.cutoff_hz.to_bits(), 1.0f64.to_bits());
/// # Ok::<(), ehvs::design::DesignError>(())
/// ```
pub fn select_cutoff(
    spectrum: &AmplitudeSpectrum,
    rule: &CutoffRule,
) -> Result<CutoffChoice, DesignError> {
    let p = rule.power_share;
    if !(p > 0.0 && p <= 1.0) {
        return Err(DesignError::InvalidParameter {
            name: "power share",
            value: p,
            requirement: "in (0, 1]",
        });
    }
    let (f0, given) = match rule.fundamental_hz {
        Some(f) if f.is_finite() && f > 0.0 => (f, true),
        Some(f) => {
            return Err(DesignError::InvalidParameter {
                name: "fundamental frequency (Hz)",
                value: f,
                requirement: "finite and > 0",
            });
        }
        None => {
            let k = spectrum.peak_bin().ok_or(DesignError::NoHarmonicContent)?;
            if spectrum.amplitude[k]
                <= ROUNDING_LEVEL * spectrum.amplitude[0].max(spectrum.amplitude[k])
            {
                return Err(DesignError::NoHarmonicContent);
            }
            (k as f64 * spectrum.df_hz(), false)
        }
    };
    let df = spectrum.df_hz();
    let periods = f0 / df;
    if periods < MIN_PERIODS as f64 {
        return Err(DesignError::RecordTooShort {
            fundamental_hz: f0,
            periods,
            needed: MIN_PERIODS,
        });
    }
    let w = ((f0 / (4.0 * df)).floor() as usize).max(1);
    let last = spectrum.amplitude.len() - 1;
    let nyquist = spectrum.nyquist_hz();
    let mut harmonics = Vec::new();
    for h in 1.. {
        let f = h as f64 * f0;
        let centre = (f / df).round() as usize;
        if f >= nyquist || centre + w > last {
            break;
        }
        let window = &spectrum.amplitude[centre - w..=centre + w];
        harmonics.push(Harmonic {
            order: h,
            freq_hz: f,
            amplitude: window.iter().copied().fold(0.0, f64::max),
            power: window.iter().map(|a| a * a / 2.0).sum(),
            cumulative_share: 0.0,
        });
    }
    if harmonics.is_empty() {
        return Err(DesignError::FundamentalTooHigh {
            fundamental_hz: f0,
            nyquist_hz: nyquist,
        });
    }
    let total: f64 = harmonics.iter().map(|h| h.power).sum();
    let top = spectrum.amplitude.iter().copied().fold(0.0, f64::max);
    if !(total > (ROUNDING_LEVEL * top).powi(2) && total > f64::MIN_POSITIVE) {
        return Err(DesignError::NoHarmonicContent);
    }
    let mut cum = 0.0;
    for h in &mut harmonics {
        cum += h.power;
        h.cumulative_share = cum / total;
    }
    // The last harmonic's share is 1 up to rounding; never run past it.
    let dominant = harmonics
        .iter()
        .position(|h| h.cumulative_share >= p)
        .map_or(harmonics.len(), |i| i + 1);
    let lo = dominant as f64 * f0;
    let hi = (dominant + 1) as f64 * f0;
    let cutoff_hz = simplest_in(lo, hi);
    Ok(CutoffChoice {
        cutoff_hz,
        cutoff_rad_s: 2.0 * PI * cutoff_hz,
        fundamental_hz: f0,
        fundamental_given: given,
        dominant_share: harmonics[dominant - 1].cumulative_share,
        harmonics,
        dominant,
        interval_hz: (lo, hi),
        power_share: p,
        window_bins: w,
    })
}

/// The simplest number strictly inside `(lo, hi)`, `0 <= lo < hi`: the one
/// with the fewest significant decimal digits, and of those the nearest to
/// the midpoint (the smaller of two equally near). Returns the midpoint
/// itself if no number of at most 15 significant digits fits (or the
/// interval is invalid).
///
/// ```
/// use ehvs::design::cutoff::simplest_in;
/// assert_eq!(simplest_in(0.8, 1.2), 1.0);
/// assert_eq!(simplest_in(0.4, 0.8), 0.6);
/// assert_eq!(simplest_in(1.2, 1.6), 1.4);
/// assert_eq!(simplest_in(3.0, 60.0), 30.0); // one digit: 4..9 and 10..50
/// assert_eq!(simplest_in(0.0, 0.08), 0.04);
/// ```
#[must_use]
pub fn simplest_in(lo: f64, hi: f64) -> f64 {
    let mid = 0.5 * (lo + hi);
    if !(lo.is_finite() && hi.is_finite() && lo >= 0.0 && hi > lo) {
        return mid;
    }
    let top = hi.log10().floor() as i32;
    let bottom = if lo > 0.0 {
        lo.log10().floor() as i32
    } else {
        top - 20
    };
    for digits in 1..=15_i32 {
        let m_min = 10f64.powi(digits - 1);
        let m_max = 10f64.powi(digits) - 1.0;
        let mut best: Option<f64> = None;
        // Numbers with `digits` significant digits in decade 10^d are
        // m·10^(d − digits + 1) with m_min <= m <= m_max.
        for decade in bottom..=top {
            let e = decade - digits + 1;
            let unit = pow10_times(1.0, e);
            let mut a = (lo / unit).floor().max(m_min);
            while a <= m_max && pow10_times(a, e) <= lo {
                a += 1.0;
            }
            let mut b = (hi / unit).ceil().min(m_max);
            while b >= a && pow10_times(b, e) >= hi {
                b -= 1.0;
            }
            if b < a {
                continue;
            }
            let m = (mid / unit).round().clamp(a, b);
            for m in [m - 1.0, m, m + 1.0] {
                if m < a || m > b {
                    continue;
                }
                let v = pow10_times(m, e);
                let closer = best.is_none_or(|x| {
                    let (dv, dx) = ((v - mid).abs(), (x - mid).abs());
                    dv < dx || (dv <= dx && v < x)
                });
                if closer {
                    best = Some(v);
                }
            }
        }
        if let Some(v) = best {
            return v;
        }
    }
    mid
}

/// `m·10^e`, exact for integer `m` below 2^53 and `|e| <= 22` (division by
/// an exactly representable power of ten is correctly rounded).
fn pow10_times(m: f64, e: i32) -> f64 {
    if e >= 0 {
        m * 10f64.powi(e)
    } else {
        m / 10f64.powi(-e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplest_numbers() {
        let cases = [
            ((0.8, 1.2), 1.0),
            ((0.797, 1.196), 1.0),
            ((0.4, 0.8), 0.6),
            ((1.2, 1.6), 1.4),
            ((1.6, 2.0), 1.8),
            ((2.0, 2.4), 2.2),
            ((0.0, 0.08), 0.04),
            ((3.0, 60.0), 30.0),
            ((9.5, 10.5), 10.0),
            ((99.0, 101.0), 100.0),
            ((123.4, 123.6), 123.5),
            ((0.3, 0.6), 0.4), // 0.4 and 0.5 tie: the smaller
        ];
        for ((lo, hi), want) in cases {
            let got = simplest_in(lo, hi);
            assert!(got > lo && got < hi, "({lo}, {hi}) -> {got}");
            assert!(
                (got - want).abs() <= 1e-15 * want,
                "({lo}, {hi}) -> {got}, want {want}"
            );
        }
    }

    #[test]
    fn simplest_of_a_tiny_or_bad_interval() {
        let v = simplest_in(1.0, 1.0 + 1e-15);
        assert!(v > 1.0 && v < 1.0 + 1e-15, "{v}");
        assert_eq!(simplest_in(2.0, 1.0).to_bits(), 1.5f64.to_bits());
        assert!(simplest_in(f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn rejects_bad_rules() {
        let s = crate::design::spectrum::amplitude_spectrum(&[0.0, 1.0, 0.0, -1.0], 0.1).unwrap();
        for p in [0.0, -0.5, 1.5, f64::NAN] {
            let rule = CutoffRule {
                power_share: p,
                fundamental_hz: None,
            };
            assert!(matches!(
                select_cutoff(&s, &rule),
                Err(DesignError::InvalidParameter { .. })
            ));
        }
        let rule = CutoffRule {
            fundamental_hz: Some(-1.0),
            ..CutoffRule::default()
        };
        assert!(matches!(
            select_cutoff(&s, &rule),
            Err(DesignError::InvalidParameter { .. })
        ));
    }
}
