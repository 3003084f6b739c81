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

use crate::args::{PlantArgs, number, positive};
use crate::format::sig;
use crate::output::{Layout, Out, outln};
use ehvs::design::cutoff_scan::{
    CutoffPoint, default_candidates, feasible_window, harmonic_gaps_hz, nearest_feasible,
    scan_cutoffs,
};
use ehvs::design::robust::RobustOptions;
use ehvs::design::sampled::SampledSpec;
use ehvs::design::weights::WeightBounds;

/// Arguments of `ehvs design cutoff`.
#[derive(Debug, Args)]
pub struct CutoffArgs {
    /// Measurement CSV with columns t and e (the compensation error), or t, r and y (e = r - y).
    #[arg(long, value_name = "FILE", required_unless_present = "scan")]
    data: Option<PathBuf>,
    /// List, for candidate cutoffs (a 0.1-10 Hz log grid and, with --data, each gap between harmonics), the smallest achievable worst norm gamma* and the feasible window.
    #[arg(long)]
    scan: bool,
    #[command(flatten)]
    plant: PlantArgs,
    /// With --scan: constrain every model of the plant file.
    #[arg(long, requires = "scan")]
    robust: bool,
    /// With --scan: the constraints hold on the sampled loop at this sample time too, s.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = positive,
          requires = "scan")]
    ts: Option<f64>,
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
    next: &'a str,
}

/// The spectrum with its bin spacing.
#[derive(Debug, Serialize)]
struct SpectrumJson<'a> {
    #[serde(flatten)]
    spectrum: &'a AmplitudeSpectrum,
    df_hz: f64,
}

/// `--plant FILE` for a suggested command, if a file was given.
fn plant_flag(a: &CutoffArgs) -> String {
    a.plant
        .file()
        .map_or(String::new(), |p| format!(" --plant {}", p.display()))
}

/// The JSON of `design cutoff --scan`.
#[derive(Debug, Serialize)]
struct ScanJson<'a> {
    scan: &'a [CutoffPoint],
    feasible_window_hz: Option<(f64, f64)>,
    rule_cutoff_hz: Option<f64>,
    next: Option<String>,
    seed: u64,
}

fn run_scan(a: &CutoffArgs, out: &mut Out) -> Result<()> {
    // Each model with its own delay_s in samples of --ts (exact z^-K);
    // without --ts a delayed model is refused, as by design pid.
    let mut plants = a.plant.load_with_delays()?;
    if !a.robust {
        plants.candidates.clear();
    }
    let spec = a.ts.map(SampledSpec::new);
    let (k0, ks) = match spec {
        Some(s) => plants.delay_samples(s.ts_s)?,
        None => {
            plants.refuse_continuous(a.robust)?;
            (0, vec![0; plants.candidates.len()])
        }
    };
    let from = plants.from.clone();
    let set = plants.model_set(k0, ks).with_sampled(spec);
    let (gaps, rule) = match &a.data {
        Some(path) => {
            let c = choice(a, path)?.0;
            (harmonic_gaps_hz(&c.harmonics), Some(c.cutoff_hz))
        }
        None => (Vec::new(), None),
    };
    let opts = RobustOptions::default();
    let points = scan_cutoffs(
        &set,
        WeightBounds::PAPER,
        &default_candidates(),
        &gaps,
        &opts,
    )?;
    let window = feasible_window(&points);
    let target = rule.unwrap_or(1.0);
    let next = nearest_feasible(&points, target).map(|p| {
        format!(
            "ehvs design pid{}{}{} --cutoff-hz {}",
            plant_flag(a),
            if a.robust { " --robust" } else { "" },
            a.ts.map_or(String::new(), |t| format!(" --ts {t}")),
            sig(p.cutoff_hz, 4)
        )
    });
    if a.json {
        return out.json(
            &ScanJson {
                scan: &points,
                feasible_window_hz: window,
                rule_cutoff_hz: rule,
                next,
                seed: opts.seed,
            },
            Layout::Pretty,
        );
    }
    outln!(
        out,
        "Cutoff scan: the smallest worst norm gamma* (min-max gains, certified) at each candidate cutoff; plant {from}, {} model(s){}, M1 = 0.6, N1 = 0.01, M2 = 0.5, N2 = 0.01, seed {}",
        set.models.len(),
        a.ts.map_or(String::new(), |t| format!(", sampled at T = {t} s")),
        opts.seed
    );
    outln!(out, "  {:>10}  {:>16}  {}", "fc (Hz)", "gamma*", "");
    for p in &points {
        outln!(
            out,
            "  {:>10.4}  {:>16.10}  {}{}",
            p.cutoff_hz,
            p.gamma_upper_bound,
            if p.feasible { "feasible" } else { "-" },
            if p.harmonic_gap {
                "  (gap between harmonics)"
            } else {
                ""
            }
        );
    }
    match window {
        Some((lo, hi)) => outln!(
            out,
            "  feasible window: {} Hz to {} Hz (of the cutoffs scanned)",
            sig(lo, 4),
            sig(hi, 4)
        ),
        None => outln!(out, "  no cutoff scanned is feasible with these bounds"),
    }
    if let Some(n) = &next {
        outln!(out, "  next: {n}");
    }
    Ok(())
}

/// The spectrum and the rule's cutoff of `path`.
fn choice(
    a: &CutoffArgs,
    path: &Path,
) -> Result<(CutoffChoice, AmplitudeSpectrum, &'static str, &'static str)> {
    let ErrorSignal {
        e,
        ts_s: ts,
        r,
        source,
    } = error_signal(path)?;
    let spectrum = amplitude_spectrum(&e, ts).with_context(|| path.display().to_string())?;
    let (f0, f0_from) = match (a.fundamental_hz, &r) {
        (Some(f), _) => (Some(f), "--fundamental-hz"),
        (None, Some(r)) => (
            estimate_fundamental(r, ts).with_context(|| path.display().to_string())?,
            "the peak of r's spectrum",
        ),
        (None, None) => (
            estimate_fundamental(&e, ts).with_context(|| path.display().to_string())?,
            "the peak of e's spectrum",
        ),
    };
    let rule = CutoffRule {
        power_share: a.share,
        fundamental_hz: f0,
    };
    let c = select_cutoff(&spectrum, &rule).with_context(|| path.display().to_string())?;
    Ok((c, spectrum, source, f0_from))
}

/// Runs `ehvs design cutoff`.
pub fn run(a: &CutoffArgs, out: &mut Out) -> Result<()> {
    if a.scan {
        return run_scan(a, out);
    }
    let Some(data) = &a.data else {
        bail!("--data: needed without --scan");
    };
    let (c, spectrum, source, f0_from) = choice(a, data)?;
    let next = format!(
        "ehvs design pid{} --cutoff-hz {}",
        plant_flag(a),
        c.cutoff_hz
    );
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
            next: &next,
        };
        out.json(&doc, Layout::Pretty)
    } else {
        print_cutoff(out, data, &c, &spectrum, source, f0_from);
        outln!(out, "  next: {next}");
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
