//! `ehvs validate dynamics|hysteresis`: identified models checked on
//! records they may not have been fitted to, thin over
//! [`ehvs::ident::validate`].
//!
//! - `dynamics --plant plant.toml --data rec.csv [...] [--model nominal|N]`:
//!   the model (with its `delay_s`, whole samples of the record) simulated
//!   from each record's r; NRMSE fit, VAF, max |y − ŷ| and the residual
//!   tests (MATLAB `compare` and `resid`).
//! - `hysteresis --inverse inverse.toml --data tri.csv [...]`: the eq. (6)
//!   objective, mean and max |v − Φ̂⁻¹[y]|, and for a record with an r
//!   column the compensation error y − r.
//!
//! One row (or JSON object) per file. Exit status 0 when every file was
//! validated, 2 on bad input (one error line naming file, line, field or
//! flag); the metrics themselves never fail the command.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use ehvs::core::actuator::VoltRange;
use ehvs::core::inverse::InversePiParams;
use ehvs::data::csv::{ColumnSpec, Measurement, read_measurement};
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::ident::InitialState;
use ehvs::ident::model_structure::LinearModel;
use ehvs::ident::validate::{
    CompensationError, DynamicsMetrics, MAX_LAG, validate_dynamics, validate_hysteresis,
};
use ehvs::lti::Tf;
use serde::Serialize;

use crate::output::{Layout, Out, outln};

/// Arguments of `ehvs validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    #[command(subcommand)]
    step: Step,
}

#[derive(Debug, Subcommand)]
enum Step {
    /// Simulate a plant.toml model from each record's r and compare with y:
    /// NRMSE fit, VAF, max error, residual whiteness and input–residual
    /// correlation (lags 0–25, 99 % band).
    Dynamics(DynamicsArgs),
    /// The eq. (6) error of an inverse model on triangle records (v, y),
    /// and the compensation error y − r of records with an r column.
    Hysteresis(HysteresisArgs),
}

/// Which model of a plant.toml.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Which {
    Nominal,
    Candidate(usize),
}

fn which(text: &str) -> Result<Which, String> {
    if text == "nominal" {
        return Ok(Which::Nominal);
    }
    text.parse::<usize>()
        .map(Which::Candidate)
        .map_err(|_| format!("{text}: must be `nominal` or a candidate index (0, 1, ...)"))
}

/// How the initial state of the simulated model is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum X0 {
    /// Steady state if y(0) is nearer r(0) than 0, else zero (as `identify dynamics`).
    Auto,
    /// Start from zero.
    Zero,
    /// Start from the steady state of r(0).
    Steady,
}

#[derive(Debug, Args)]
struct DynamicsArgs {
    /// Plant TOML (from `identify dynamics`).
    #[arg(long, value_name = "FILE")]
    plant: PathBuf,
    /// Record CSV files (columns t, r, y), each validated on its own.
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// The nominal [plant] or candidate N (0-based, file order).
    #[arg(long, value_name = "nominal|N", default_value = "nominal", value_parser = which)]
    model: Which,
    /// Initial state of the simulated model.
    #[arg(long, value_enum, default_value_t = X0::Auto)]
    initial_state: X0,
    /// Name of the time column (s).
    #[arg(long, value_name = "NAME", default_value = "t")]
    time_col: String,
    /// Name of the excitation column r.
    #[arg(long, value_name = "NAME", default_value = "r")]
    input_col: String,
    /// Name of the output column (flow y in L/min).
    #[arg(long, value_name = "NAME", default_value = "y")]
    output_col: String,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct HysteresisArgs {
    /// Inverse-model TOML (from `identify hysteresis`).
    #[arg(long, value_name = "FILE")]
    inverse: PathBuf,
    /// Record CSV files (columns t, v, y, and optionally r).
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// Name of the time column (s).
    #[arg(long, value_name = "NAME", default_value = "t")]
    time_col: String,
    /// Name of the valve-voltage column v (V).
    #[arg(long, value_name = "NAME", default_value = "v")]
    input_col: String,
    /// Name of the output column (flow y in L/min).
    #[arg(long, value_name = "NAME", default_value = "y")]
    output_col: String,
    /// Name of the reference column r (L/min) of a feedforward record; used
    /// when the file has it (and required when given).
    #[arg(long, value_name = "NAME")]
    reference_col: Option<String>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    json: bool,
}

/// Runs `ehvs validate`.
///
/// # Errors
/// Bad files (file, line, column named), bad options.
pub fn run(args: &ValidateArgs, out: &mut Out) -> Result<()> {
    match &args.step {
        Step::Dynamics(a) => dynamics(a, out),
        Step::Hysteresis(a) => hysteresis(a, out),
    }
}

fn column<'a>(m: &'a Measurement, name: &str) -> Result<&'a [f64]> {
    m.column(name)
        .with_context(|| format!("{}: column '{name}' missing after reading", m.source()))
}

/// One file's dynamics metrics.
#[derive(Debug, Serialize)]
struct DynamicsRow {
    file: String,
    #[serde(flatten)]
    metrics: DynamicsMetrics,
    mean_abs_err: f64,
    rms_err: f64,
    band: f64,
    lags: usize,
    delay_samples: usize,
    initial_state: &'static str,
}

/// The JSON of `validate dynamics`.
#[derive(Debug, Serialize)]
struct DynamicsJson<'a> {
    plant: String,
    model: String,
    num: &'a [f64],
    den: &'a [f64],
    delay_s: f64,
    records: Vec<DynamicsRow>,
}

fn dynamics(a: &DynamicsArgs, out: &mut Out) -> Result<()> {
    let file = PlantFile::read(&a.plant)?;
    let (tf, delay_s, label): (&Tf, f64, String) = match a.model {
        Which::Nominal => (&file.plant, file.delay_s, "nominal".to_owned()),
        Which::Candidate(i) => match file.candidates.get(i) {
            Some(c) => (&c.plant, c.delay_s, format!("candidate {i}")),
            None => bail!(
                "--model: {i}: {} has {} candidate{} (indices from 0)",
                a.plant.display(),
                file.candidates.len(),
                if file.candidates.len() == 1 { "" } else { "s" }
            ),
        },
    };
    let x0 = match a.initial_state {
        X0::Auto => InitialState::Auto,
        X0::Zero => InitialState::Zero,
        X0::Steady => InitialState::SteadyState,
    };
    let spec = ColumnSpec::new()
        .require("r")
        .require("y")
        .remap(ColumnSpec::TIME, &a.time_col)
        .remap("r", &a.input_col)
        .remap("y", &a.output_col);
    let mut rows = Vec::with_capacity(a.data.len());
    for path in &a.data {
        let m = read_measurement(path, &spec)?;
        let (r, y) = (column(&m, "r")?, column(&m, "y")?);
        let model = LinearModel::from_tf(tf, delay_s, m.ts_s()).with_context(|| {
            format!(
                "{}: {label} of {}: delay_s = {delay_s} s at the record's sample time {} s",
                path.display(),
                a.plant.display(),
                m.ts_s()
            )
        })?;
        let v = validate_dynamics(&model, r, y, m.ts_s(), x0)
            .with_context(|| format!("{}: validation failed", path.display()))?;
        rows.push(DynamicsRow {
            file: path.display().to_string(),
            metrics: v.metrics,
            mean_abs_err: v.mean_abs_err,
            rms_err: v.rms_err,
            band: v.band,
            lags: v.residual_autocorr.len() - 1,
            delay_samples: model.delay_samples,
            initial_state: v.initial_state.name(),
        });
    }
    if a.json {
        return out.json(
            &DynamicsJson {
                plant: a.plant.display().to_string(),
                model: label,
                num: tf.num().coeffs(),
                den: tf.den().coeffs(),
                delay_s,
                records: rows,
            },
            Layout::Line,
        );
    }
    outln!(
        out,
        "{label} model of {} (delay {delay_s} s) on {} record{}",
        a.plant.display(),
        rows.len(),
        if rows.len() == 1 { "" } else { "s" }
    );
    outln!(
        out,
        "  {:>8} {:>8} {:>10} {:>10} {:>9} {:>9} {:>8} {:>6}  file",
        "fit %",
        "VAF %",
        "max|e|",
        "mean|e|",
        "autocorr",
        "crosscor",
        "n",
        "x0"
    );
    for r in &rows {
        outln!(
            out,
            "  {:>8.2} {:>8.2} {:>10.4} {:>10.4} {:>9} {:>9} {:>8} {:>6}  {}",
            r.metrics.fit_percent,
            r.metrics.vaf_percent,
            r.metrics.max_abs_err,
            r.mean_abs_err,
            format!("{}/{}", r.metrics.residual_autocorr_outside, r.lags),
            format!("{}/{}", r.metrics.cross_corr_outside, r.lags + 1),
            r.metrics.n,
            r.initial_state,
            r.file
        );
    }
    outln!(
        out,
        "fit = 100(1 - |y - yhat|/|y - mean y|); autocorr/crosscor: lags outside the 99 % band 2.576/sqrt(n) (residual lags 1..{MAX_LAG}, input-residual lags 0..{MAX_LAG}); a white residual leaves about 1 %"
    );
    Ok(())
}

/// One file's hysteresis metrics.
#[derive(Debug, Serialize)]
struct HysteresisRow {
    file: String,
    objective: f64,
    mean_abs_err_v: f64,
    max_abs_err_v: f64,
    n: usize,
    domain_clamped: u64,
    range_clamped: u64,
    compensation: Option<CompensationError>,
}

/// The JSON of `validate hysteresis`.
#[derive(Debug, Serialize)]
struct HysteresisJson<'a> {
    inverse: String,
    params: &'a InversePiParams,
    records: Vec<HysteresisRow>,
}

fn hysteresis(a: &HysteresisArgs, out: &mut Out) -> Result<()> {
    let params = InversePiParams::read(&a.inverse)?;
    let spec = ColumnSpec::new()
        .require("v")
        .require("y")
        .remap(ColumnSpec::TIME, &a.time_col)
        .remap("v", &a.input_col)
        .remap("y", &a.output_col);
    let spec = match &a.reference_col {
        Some(name) => spec.remap("r", name),
        None => spec.keep_all_columns(),
    };
    let mut rows = Vec::with_capacity(a.data.len());
    for path in &a.data {
        let m = read_measurement(path, &spec)?;
        let (v, y) = (column(&m, "v")?, column(&m, "y")?);
        let r = m.column("r");
        let h = validate_hysteresis(&params, VoltRange::default(), v, y, r)
            .with_context(|| format!("{}: validation failed", path.display()))?;
        rows.push(HysteresisRow {
            file: path.display().to_string(),
            objective: h.objective,
            mean_abs_err_v: h.mean_abs_err_v,
            max_abs_err_v: h.max_abs_err_v,
            n: h.n,
            domain_clamped: h.stats.domain_clamped,
            range_clamped: h.stats.range_clamped,
            compensation: h.compensation,
        });
    }
    if a.json {
        return out.json(
            &HysteresisJson {
                inverse: a.inverse.display().to_string(),
                params: &params,
                records: rows,
            },
            Layout::Line,
        );
    }
    print_hysteresis(out, &a.inverse, &rows);
    Ok(())
}

fn print_hysteresis(out: &mut Out, inverse: &Path, rows: &[HysteresisRow]) {
    outln!(
        out,
        "inverse model {} on {} record{}",
        inverse.display(),
        rows.len(),
        if rows.len() == 1 { "" } else { "s" }
    );
    outln!(
        out,
        "  {:>12} {:>10} {:>10} {:>8} {:>11} {:>11}  file",
        "eq.(6) L",
        "mean|e| V",
        "max|e| V",
        "n",
        "comp mean",
        "comp max"
    );
    for r in rows {
        let (cm, cx) = r
            .compensation
            .map_or(("-".to_owned(), "-".to_owned()), |c| {
                (
                    format!("{:.4}", c.mean_abs_err_lpm),
                    format!("{:.4}", c.max_abs_err_lpm),
                )
            });
        outln!(
            out,
            "  {:>12.6} {:>10.5} {:>10.5} {:>8} {:>11} {:>11}  {}",
            r.objective,
            r.mean_abs_err_v,
            r.max_abs_err_v,
            r.n,
            cm,
            cx,
            r.file
        );
    }
    outln!(
        out,
        "e = v - inverse(y); comp = |y - r| in L/min for records with an r column"
    );
}
