//! `ehvs identify hysteresis --data tri.csv --out inverse.toml`: the eq. (6)
//! fit of the inverse model to a triangle experiment (columns t, v, y).

use std::io::IsTerminal;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use ehvs::core::inverse::InversePiParams;
use ehvs::data::csv::{Measurement, read_measurement};
use ehvs::data::toml::Artefact;
use ehvs::ident::compress::{CompressOptions, auto_resolution, estimate_noise_std};
use ehvs::ident::{HysteresisFit, HysteresisFitResult};
use ehvs::optim::DEFAULT_SEED;
use ehvs::optim::{Progress, StopReason};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use super::{Columns, column};
use crate::args::{non_negative, number, seed, whole};
use crate::output::{Layout, Out, outln};

#[derive(Debug, Args)]
pub struct HysteresisArgs {
    /// Triangle-experiment CSV (columns t, v, y).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Output inverse-model TOML (the [inverse] table).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Number of play operators N.
    #[arg(long, default_value_t = 10, allow_negative_numbers = true, value_parser = whole::<usize>)]
    n: usize,
    /// Voltage scaling c_v, V (v = c_v·u).
    #[arg(long = "c-v", default_value_t = 10.0, allow_negative_numbers = true, value_parser = number)]
    c_v: f64,
    /// Flow scaling c_y, L/min (r = y/c_y).
    #[arg(long = "c-y", default_value_t = 10.0, allow_negative_numbers = true, value_parser = number)]
    c_y: f64,
    /// Random seed of the swarm (reported).
    #[arg(long, default_value_t = DEFAULT_SEED, allow_negative_numbers = true, value_parser = seed)]
    seed: u64,
    /// Independent swarm runs (the best is kept).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = whole::<u32>)]
    runs: u32,
    /// Iteration cap of each run.
    #[arg(long, default_value_t = 300, allow_negative_numbers = true, value_parser = whole::<u64>)]
    iterations: u64,
    /// Particles per swarm.
    #[arg(long, default_value_t = 40, allow_negative_numbers = true, value_parser = whole::<usize>)]
    swarm: usize,
    /// Do not seed the swarm with the paper's values (7)–(10).
    #[arg(long)]
    no_paper_seed: bool,
    /// Fit every sample instead of the compressed record (extrema kept
    /// exactly, monotone stretches pooled at --resolution-lpm/--resolution-v).
    #[arg(long)]
    no_compress: bool,
    /// Deadband of the compression, L/min, or `auto` (10 times the noise σ
    /// estimated from the first differences): noisy records are fitted on
    /// their trend, at a cost independent of the sampling rate. 0 (default)
    /// keeps every reversal, exact for the model's memory.
    #[arg(long, value_name = "LPM|auto", default_value = "0", value_parser = deadband)]
    deadband_lpm: Deadband,
    /// Flow resolution of the compression's bins, L/min, or `auto`
    /// (default): 0.005 without a deadband, 0.2·deadband with one.
    #[arg(long, value_name = "LPM|auto", default_value = "auto", value_parser = resolution)]
    resolution_lpm: Resolution,
    /// Voltage resolution of the compression's bins, V, or `auto`
    /// (default): 0.005 without a deadband, with one the flow resolution
    /// times span(v)/span(y).
    #[arg(long, value_name = "V|auto", default_value = "auto", value_parser = resolution)]
    resolution_v: Resolution,
    #[command(flatten)]
    columns: Columns,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
}

/// `--deadband-lpm`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Deadband {
    Lpm(f64),
    Auto,
}

fn deadband(text: &str) -> Result<Deadband, String> {
    if text == "auto" {
        return Ok(Deadband::Auto);
    }
    non_negative(text).map(Deadband::Lpm)
}

/// `--resolution-lpm`, `--resolution-v`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Resolution {
    Fixed(f64),
    Auto,
}

fn resolution(text: &str) -> Result<Resolution, String> {
    if text == "auto" {
        return Ok(Resolution::Auto);
    }
    non_negative(text).map(Resolution::Fixed)
}

/// How many noise σ the `auto` deadband is.
const AUTO_DEADBAND_SIGMAS: f64 = 10.0;

/// A progress bar on stderr, or nothing when stderr is not a terminal.
fn bar(len: u64, what: &str) -> Option<ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let pb = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} iterations, best L = {prefix}",
    ) {
        pb.set_style(style);
    }
    pb.set_message(what.to_owned());
    Some(pb)
}

/// Runs `ehvs identify hysteresis`.
pub fn run(a: &HysteresisArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--data", &a.data)
        .output("--out", &a.out)
        .clean_on_signals(true)
        .check()?;
    let fit = HysteresisFit::new()
        .with_n(a.n)?
        .with_scaling(a.c_v, a.c_y)?
        .with_seed(a.seed)
        .with_runs(a.runs)?
        .with_max_iterations(a.iterations)?
        .with_swarm_size(a.swarm)?
        .with_paper_seed(!a.no_paper_seed);
    let m = read_measurement(&a.data, &a.columns.spec("v", HysteresisFit::MIN_SAMPLES))?;
    let (v, y) = (column(&m, "v")?, column(&m, "y")?);
    let compression = if a.no_compress {
        None
    } else {
        let delta = match a.deadband_lpm {
            Deadband::Lpm(x) => x,
            Deadband::Auto => AUTO_DEADBAND_SIGMAS * estimate_noise_std(y),
        };
        let (auto_lpm, auto_v) = auto_resolution(delta, v, y);
        let pick = |r: Resolution, auto: f64| match r {
            Resolution::Fixed(x) => x,
            Resolution::Auto => auto,
        };
        Some(
            CompressOptions::new()
                .with_deadband_lpm(delta)
                .context("--deadband-lpm")?
                .with_resolution(
                    pick(a.resolution_lpm, auto_lpm),
                    pick(a.resolution_v, auto_v),
                )
                .context("--resolution-lpm/--resolution-v")?,
        )
    };
    let fit = fit.with_compression(compression);

    let pb = bar(
        u64::from(fit.runs()) * (fit.max_iterations() + 1),
        "eq. (6) fit",
    );
    // Each run reports its own best; the bar shows the best of all runs.
    let mut best = f64::INFINITY;
    let mut observer = |p: &Progress| {
        best = best.min(p.best_cost);
        if let Some(pb) = &pb {
            pb.set_position(p.iteration);
            pb.set_prefix(format!("{best:.6}"));
        }
        ControlFlow::Continue(())
    };
    let result = fit
        .run_observed(v, y, &mut observer)
        .with_context(|| format!("{}: identification failed", a.data.display()))?;
    if let Some(pb) = &pb {
        pb.finish_and_clear();
    }

    let comment = vec![
        format!(
            "identified by `ehvs identify hysteresis` from {}",
            a.data.display()
        ),
        format!(
            "eq. (6) objective {} (mean |v - v_model| = {} V), seed {}",
            result.objective, result.mean_abs_err_v, result.seed
        ),
        "normalised: g0 + sum g_j = 1 (the scale redundancy), a2 > 0".to_owned(),
    ];
    result.params.write(&a.out, &comment)?;

    if a.json {
        out.json(
            &HysteresisJson::new(&result, &a.data, &a.out, compression),
            Layout::Line,
        )
    } else {
        print_hysteresis(out, &result, &m, &a.out);
        Ok(())
    }
}

/// The JSON of `identify hysteresis`.
#[derive(Debug, Serialize)]
struct HysteresisJson<'a> {
    objective: f64,
    mean_abs_err_v: f64,
    params: &'a InversePiParams,
    seed: u64,
    evaluations: u64,
    seconds: f64,
    trend_objective: Option<f64>,
    compressed_points: Option<usize>,
    deadband_lpm: Option<f64>,
    /// The compression's (flow, voltage) resolutions, (L/min, V).
    resolution: Option<(f64, f64)>,
    max_abs_arg: f64,
    saturated_samples: u64,
    best_run: usize,
    runs: Vec<RunJson>,
    data: String,
    out: String,
}

/// One swarm run.
#[derive(Debug, Serialize)]
struct RunJson {
    seed: u64,
    swarm_objective: f64,
    objective: f64,
    iterations: u64,
    evaluations: u64,
    stop_reason: StopReason,
}

impl<'a> HysteresisJson<'a> {
    fn new(
        r: &'a HysteresisFitResult,
        data: &Path,
        out: &Path,
        compression: Option<CompressOptions>,
    ) -> Self {
        Self {
            trend_objective: r.trend_objective,
            compressed_points: r.compressed_points,
            deadband_lpm: compression.map(|c| c.deadband_lpm()),
            resolution: compression.map(|c| c.resolution()),
            objective: r.objective,
            mean_abs_err_v: r.mean_abs_err_v,
            params: &r.params,
            seed: r.seed,
            evaluations: r.evaluations,
            seconds: r.elapsed.as_secs_f64(),
            max_abs_arg: r.max_abs_arg,
            saturated_samples: r.stats.saturated,
            best_run: r.best_run,
            runs: r
                .runs
                .iter()
                .map(|run| RunJson {
                    seed: run.seed,
                    swarm_objective: run.swarm_objective,
                    objective: run.objective,
                    iterations: run.iterations,
                    evaluations: run.evaluations,
                    stop_reason: run.stop_reason,
                })
                .collect(),
            data: data.display().to_string(),
            out: out.display().to_string(),
        }
    }
}

fn print_hysteresis(o: &mut Out, r: &HysteresisFitResult, m: &Measurement, out: &Path) {
    let p = &r.params;
    outln!(
        o,
        "inverse model of {} ({} samples, Ts = {} s) written to {}",
        m.source(),
        m.len(),
        m.ts_s(),
        out.display()
    );
    outln!(o, "  n    = {}", p.n);
    outln!(o, "  c_v  = {}   c_y = {}", p.c_v, p.c_y);
    outln!(
        o,
        "  a_l  = [{:.6}, {:.6}, {:.6}, {:.6}]",
        p.a_l[0],
        p.a_l[1],
        p.a_l[2],
        p.a_l[3]
    );
    outln!(
        o,
        "  a_r  = [{:.6}, {:.6}, {:.6}, {:.6}]",
        p.a_r[0],
        p.a_r[1],
        p.a_r[2],
        p.a_r[3]
    );
    outln!(o, "  b_q  = {:.6e}", p.b_q);
    outln!(
        o,
        "  c_g  = [{:.6}, {:.6}, {:.6}]",
        p.c_g[0],
        p.c_g[1],
        p.c_g[2]
    );
    outln!(o, "objective (eq. 6)     {:.6}", r.objective);
    if let (Some(t), Some(n)) = (r.trend_objective, r.compressed_points) {
        outln!(
            o,
            "fitted on {n} compressed points; objective on the trend {t:.6}"
        );
    }
    outln!(o, "mean |v - v_model|    {:.4} V", r.mean_abs_err_v);
    outln!(
        o,
        "max |a2 z - a3|       {:.6} (inside the atanh domain over the data)",
        r.max_abs_arg
    );
    outln!(
        o,
        "seed {} ({} runs, best: run index {}), {} evaluations, {:.2} s",
        r.seed,
        r.runs.len(),
        r.best_run,
        r.evaluations,
        r.elapsed.as_secs_f64()
    );
}
