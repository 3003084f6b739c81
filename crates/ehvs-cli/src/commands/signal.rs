//! `ehvs signal triangle|prbs|sine ... --out file.csv`: writes an excitation
//! file (columns `t` and the signal) from the generators of
//! [`ehvs::signal`]. Every default is the paper's.

use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use clap::{Args, Subcommand, ValueEnum};
use ehvs::data::csv::write_csv;
use ehvs::signal::{Prbs, Sampling, Signal, SignalError, SignalSpec, Sine, Triangle, min_max};

use crate::args::{number, whole};
use crate::format::{num, short};
use crate::output::{Out, outln};

/// Arguments of `ehvs signal`.
#[derive(Debug, Args)]
pub struct SignalArgs {
    #[command(subcommand)]
    kind: Kind,
}

/// The signal kinds.
#[derive(Debug, Subcommand)]
enum Kind {
    /// Triangle from OFFSET up to OFFSET + AMPLITUDE and back (Section 2.2:
    /// 0.01 Hz, 0–7.5 V, 100 s at 0.1 s).
    Triangle(TriangleArgs),
    /// Pseudo-random binary sequence OFFSET ± AMPLITUDE from a maximal-length
    /// LFSR (Section 3: 25 s at 0.1 s).
    Prbs(PrbsArgs),
    /// OFFSET + AMPLITUDE·sin(2π·FREQ·t + PHASE) (Sections 3 and 4).
    Sine(SineArgs),
}

/// Sampling and output, common to every kind.
#[derive(Debug, Args)]
struct Output {
    /// Output CSV file (written atomically).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Name of the signal column (default: v for triangle, r otherwise).
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    /// Sample time, s.
    #[arg(long = "ts", alias = "ts-s", value_name = "S", default_value_t = Sampling::PAPER_TS_S, allow_negative_numbers = true, value_parser = number)]
    ts_s: f64,
}

#[derive(Debug, Args)]
struct TriangleArgs {
    /// Frequency, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 0.01,
        allow_negative_numbers = true,
        value_parser = number
    )]
    freq_hz: f64,
    /// Peak-to-peak height above the offset (V for a valve input).
    #[arg(long, default_value_t = 7.5, allow_negative_numbers = true, value_parser = number)]
    amplitude: f64,
    /// Minimum of the wave.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = number)]
    offset: f64,
    /// Duration, s (both ends sampled).
    #[arg(
        long = "duration",
        alias = "duration-s",
        value_name = "S",
        default_value_t = 100.0,
        allow_negative_numbers = true,
        value_parser = number
    )]
    duration_s: f64,
    #[command(flatten)]
    output: Output,
}

#[derive(Debug, Args)]
struct PrbsArgs {
    /// Mean of the two levels.
    #[arg(long, default_value_t = 4.8, allow_negative_numbers = true, value_parser = number)]
    offset: f64,
    /// The levels are OFFSET ± AMPLITUDE.
    #[arg(long, default_value_t = 4.0, allow_negative_numbers = true, value_parser = number)]
    amplitude: f64,
    /// LFSR register length n (period 2^n − 1 bits), 2..=32.
    #[arg(long, default_value_t = Prbs::DEFAULT_REGISTER_BITS, allow_negative_numbers = true,
          value_parser = whole::<u32>)]
    bits: u32,
    /// Samples per bit.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<u32>)]
    clock: u32,
    /// Initial register state, decimal or 0x-hex, nonzero, below 2^bits
    /// (default: all ones).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_prbs_seed)]
    seed: Option<u32>,
    /// Duration, s (both ends sampled).
    #[arg(
        long = "duration",
        alias = "duration-s",
        value_name = "S",
        default_value_t = 25.0,
        allow_negative_numbers = true,
        value_parser = number
    )]
    duration_s: f64,
    #[command(flatten)]
    output: Output,
}

/// The paper's two sines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SinePreset {
    /// Section 3 validation: 4.8 + 4 sin(0.4πt − π/2), 40 s.
    Validation,
    /// Section 4 cutoff spectrum: 4.8 + 4.8 sin(0.8πt − π/2), 30 s.
    Cutoff,
}

#[derive(Debug, Args)]
struct SineArgs {
    /// Paper preset the other options start from.
    #[arg(long, value_enum, default_value_t = SinePreset::Validation)]
    preset: SinePreset,
    /// Mean (preset: 4.8).
    #[arg(long, allow_negative_numbers = true, value_parser = number)]
    offset: Option<f64>,
    /// Half the peak-to-peak height (preset: 4 or 4.8).
    #[arg(long, allow_negative_numbers = true, value_parser = number)]
    amplitude: Option<f64>,
    /// Frequency, Hz (preset: 0.2 or 0.4).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = number)]
    freq_hz: Option<f64>,
    /// Phase at t = 0, rad; also `-pi/2`, `0.5pi`, `3*pi/4` (preset: −π/2).
    #[arg(long, value_name = "RAD", value_parser = parse_phase, allow_hyphen_values = true)]
    phase_rad: Option<f64>,
    /// Duration, s (preset: 40 or 30).
    #[arg(long = "duration", alias = "duration-s", value_name = "S", allow_negative_numbers = true, value_parser = number)]
    duration_s: Option<f64>,
    #[command(flatten)]
    output: Output,
}

/// A phase in the spec grammar of [`ehvs::signal::SignalSpec`].
fn parse_phase(text: &str) -> Result<f64, String> {
    match format!("sine::::{text}").parse::<SignalSpec>() {
        Ok(SignalSpec::Sine { phase_rad, .. }) => Ok(phase_rad),
        _ => Err(format!(
            "`{text}` is not a phase (a number of radians, or e.g. -pi/2)"
        )),
    }
}

/// A PRBS seed in the spec grammar (decimal or 0x-hex).
fn parse_prbs_seed(text: &str) -> Result<u32, String> {
    match format!("prbs:::32:1:{text}").parse::<SignalSpec>() {
        Ok(SignalSpec::Prbs { seed: Some(s), .. }) => Ok(s),
        _ => Err(format!(
            "`{text}` is not a nonzero 32-bit integer (decimal or 0x-hex)"
        )),
    }
}

/// A rejected parameter in the words of the flags (`--freq-hz: 1e308: at
/// or above …`), the library naming its spec field.
fn flags(e: SignalError) -> anyhow::Error {
    let flag = |field: &str| format!("--{}", field.replace('_', "-"));
    match e {
        SignalError::InvalidParameter {
            field,
            value,
            requirement,
            ..
        } => anyhow!("{}: {}: must be {requirement}", flag(field), num(value)),
        SignalError::InvalidInteger {
            field,
            value,
            requirement,
            ..
        } => anyhow!("{}: {value}: must be {requirement}", flag(field)),
        SignalError::AboveNyquist {
            freq_hz,
            nyquist_hz,
            ts_s,
            ..
        } => anyhow!(
            "--freq-hz: {}: at or above the Nyquist frequency {} Hz of --ts {} s",
            num(freq_hz),
            num(nyquist_hz),
            num(ts_s)
        ),
        SignalError::InvalidSampling {
            ts_s,
            duration_s,
            reason,
        } => anyhow!(
            "--ts {} s, --duration {} s: {reason}",
            num(ts_s),
            num(duration_s)
        ),
    }
}

/// Runs `ehvs signal`.
///
/// # Errors
/// Invalid parameters (named), or the file cannot be written.
pub fn run(args: &SignalArgs, out: &mut Out) -> Result<()> {
    let (kind, default_column, values, times, output) = match &args.kind {
        Kind::Triangle(a) => {
            let s = Triangle::new(
                a.freq_hz,
                a.amplitude,
                Sampling::new(a.output.ts_s, a.duration_s).map_err(flags)?,
            )
            .map_err(flags)?
            .with_offset(a.offset)
            .map_err(flags)?;
            ("triangle", "v", s.samples(), s.times_s(), &a.output)
        }
        Kind::Prbs(a) => {
            let mut s = Prbs::new(
                a.offset,
                a.amplitude,
                Sampling::new(a.output.ts_s, a.duration_s).map_err(flags)?,
            )
            .map_err(flags)?
            .with_register_bits(a.bits)
            .map_err(flags)?
            .with_clock_samples(a.clock)
            .map_err(flags)?;
            if let Some(seed) = a.seed {
                s = s.with_seed(seed).map_err(flags)?;
            }
            ("prbs", "r", s.samples(), s.times_s(), &a.output)
        }
        Kind::Sine(a) => {
            let preset = match a.preset {
                SinePreset::Validation => Sine::section3_validation(),
                SinePreset::Cutoff => Sine::section4_cutoff(),
            };
            let duration_s = a.duration_s.unwrap_or(preset.sampling().duration_s());
            let s = Sine::new(
                a.offset.unwrap_or(preset.offset()),
                a.amplitude.unwrap_or(preset.amplitude()),
                a.freq_hz.unwrap_or(preset.freq_hz()),
                a.phase_rad.unwrap_or(preset.phase_rad()),
                Sampling::new(a.output.ts_s, duration_s).map_err(flags)?,
            )
            .map_err(flags)?;
            ("sine", "r", s.samples(), s.times_s(), &a.output)
        }
    };
    crate::paths::Files::new()
        .output("--out", &output.out)
        .clean_on_signals(true)
        .check()?;
    let column = output.column.as_deref().unwrap_or(default_column);
    write_csv(&output.out, &[("t", &times), (column, &values)])
        .with_context(|| format!("writing the {kind} signal"))?;
    let (lo, hi) = min_max(&values);
    outln!(
        out,
        "wrote {}: {kind}, {} samples, t = 0 .. {} s, {column} in [{}, {}]",
        output.out.display(),
        values.len(),
        short(times.last().copied().unwrap_or(0.0)),
        short(lo),
        short(hi),
    );
    Ok(())
}
