//! `ehvs design cutoff --data err.csv`: the amplitude spectrum of the
//! compensation error (`e`, or `r − y`) and the cutoff rule of
//! [`ehvs::design::cutoff`] (Figure 12).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::data::csv::{ColumnSpec, read_measurement};
use ehvs::design::cutoff::{
    CutoffChoice, CutoffRule, DEFAULT_POWER_SHARE, Harmonic, estimate_fundamental, select_cutoff,
};
use ehvs::design::spectrum::{AmplitudeSpectrum, amplitude_spectrum};
use serde::Serialize;

use crate::args::number;
use crate::output::{Layout, Out, outln};

/// Arguments of `ehvs design cutoff`.
#[derive(Debug, Args)]
pub struct CutoffArgs {
    /// Measurement CSV with columns t and e (the compensation error), or t, r and y (e = r - y).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Share of the harmonic power the dominant harmonics must hold.
    #[arg(long, value_name = "P", default_value_t = DEFAULT_POWER_SHARE,
          allow_negative_numbers = true, value_parser = number)]
    share: f64,
    /// Fundamental frequency, Hz. Default: the peak of the spectrum of r if the file has r, else of e.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, value_parser = number)]
    fundamental_hz: Option<f64>,
    /// Print JSON (with the spectrum) instead of text.
    #[arg(long)]
    json: bool,
}

/// The compensation error of a cutoff file.
struct ErrorSignal {
    /// `e` (or `r − y`).
    e: Vec<f64>,
    /// Sample time, s.
    ts_s: f64,
    /// The reference, if the file has it (its frequency is the fundamental).
    r: Option<Vec<f64>>,
    /// `"e"` or `"r - y"`.
    source: &'static str,
}

fn error_signal(path: &Path) -> Result<ErrorSignal> {
    let m = read_measurement(path, &ColumnSpec::new().keep_all_columns().min_samples(8))?;
    let ts_s = m.ts_s();
    let r = m.column("r").map(<[f64]>::to_vec);
    if let Some(e) = m.column("e") {
        return Ok(ErrorSignal {
            e: e.to_vec(),
            ts_s,
            r,
            source: "e",
        });
    }
    match (m.column("r"), m.column("y")) {
        (Some(rr), Some(y)) => Ok(ErrorSignal {
            e: rr.iter().zip(y).map(|(r, y)| r - y).collect(),
            ts_s,
            r,
            source: "r - y",
        }),
        _ => bail!(
            "{}:1: needs a column 'e' (the compensation error) or columns 'r' and 'y'; columns found: {}",
            path.display(),
            m.table().names().join(", ")
        ),
    }
}

/// The JSON of `design cutoff`.
#[derive(Debug, Serialize)]
struct CutoffJson<'a> {
    cutoff_hz: f64,
    cutoff_rad_s: f64,
    fundamental_hz: f64,
    fundamental_from: &'a str,
    error_signal: &'a str,
    power_share: f64,
    dominant: usize,
    dominant_share: f64,
    interval_hz: (f64, f64),
    window_bins: usize,
    harmonics: &'a [Harmonic],
    spectrum: SpectrumJson<'a>,
}

/// The spectrum with its bin spacing.
#[derive(Debug, Serialize)]
struct SpectrumJson<'a> {
    #[serde(flatten)]
    spectrum: &'a AmplitudeSpectrum,
    df_hz: f64,
}

/// Runs `ehvs design cutoff`.
pub fn run(a: &CutoffArgs, out: &mut Out) -> Result<()> {
    let ErrorSignal {
        e,
        ts_s: ts,
        r,
        source,
    } = error_signal(&a.data)?;
    let spectrum = amplitude_spectrum(&e, ts).with_context(|| a.data.display().to_string())?;
    let (f0, f0_from) = match (a.fundamental_hz, &r) {
        (Some(f), _) => (Some(f), "--fundamental-hz"),
        (None, Some(r)) => (
            estimate_fundamental(r, ts).with_context(|| a.data.display().to_string())?,
            "the peak of r's spectrum",
        ),
        (None, None) => (
            estimate_fundamental(&e, ts).with_context(|| a.data.display().to_string())?,
            "the peak of e's spectrum",
        ),
    };
    let rule = CutoffRule {
        power_share: a.share,
        fundamental_hz: f0,
    };
    let c = select_cutoff(&spectrum, &rule).with_context(|| a.data.display().to_string())?;
    if a.json {
        let doc = CutoffJson {
            cutoff_hz: c.cutoff_hz,
            cutoff_rad_s: c.cutoff_rad_s,
            fundamental_hz: c.fundamental_hz,
            fundamental_from: f0_from,
            error_signal: source,
            power_share: c.power_share,
            dominant: c.dominant,
            dominant_share: c.dominant_share,
            interval_hz: c.interval_hz,
            window_bins: c.window_bins,
            harmonics: &c.harmonics,
            spectrum: SpectrumJson {
                spectrum: &spectrum,
                df_hz: spectrum.df_hz(),
            },
        };
        out.json(&doc, Layout::Pretty)
    } else {
        print_cutoff(out, &a.data, &c, &spectrum, source, f0_from);
        Ok(())
    }
}

fn print_cutoff(
    out: &mut Out,
    path: &Path,
    c: &CutoffChoice,
    s: &AmplitudeSpectrum,
    source: &str,
    f0_from: &str,
) {
    outln!(
        out,
        "Cutoff from the compensation-error spectrum ({}, e = {source})",
        path.display()
    );
    outln!(
        out,
        "  {} samples at {} s: bins every {:.6} Hz up to {} Hz (single-sided amplitude, no window)",
        s.n_samples,
        s.ts_s,
        s.df_hz(),
        s.nyquist_hz()
    );
    outln!(
        out,
        "  fundamental f0 = {:.6} Hz (from {f0_from})",
        c.fundamental_hz
    );
    outln!(out);
    outln!(
        out,
        "  {:>3}  {:>10}  {:>12}  {:>12}  {:>10}",
        "h",
        "f (Hz)",
        "amplitude",
        "power",
        "cum. share"
    );
    for h in &c.harmonics {
        let mark = if h.order <= c.dominant { "*" } else { " " };
        outln!(
            out,
            "  {:>3}  {:>10.4}  {:>12.6}  {:>12.6e}  {:>9.2} %{mark}",
            h.order,
            h.freq_hz,
            h.amplitude,
            h.power,
            100.0 * h.cumulative_share
        );
    }
    outln!(out);
    outln!(
        out,
        "  dominant harmonics (*): the first {} hold {:.2} % of the harmonic power (rule: >= {:.0} %)",
        c.dominant,
        100.0 * c.dominant_share,
        100.0 * c.power_share
    );
    outln!(
        out,
        "  cutoff: the simplest number in ({:.4}, {:.4}) Hz = {} Hz, wc = {:.6} rad/s",
        c.interval_hz.0,
        c.interval_hz.1,
        c.cutoff_hz,
        c.cutoff_rad_s
    );
}
