//! `ehvs identify dynamics --data prbs1.csv [prbs2.csv ...] --out
//! plant.toml`: one eq. (12) fit per PRBS record (columns t, r, y), then
//! the nominal model.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use ehvs::data::csv::{Measurement, read_measurement};
use ehvs::data::plant_file::write_plant_file;
use ehvs::ident::{DynamicsFit, DynamicsRecord, InitialState, PlantIdentification, identify_plant};
use ehvs::optim::DEFAULT_SEED;
use indicatif::ProgressBar;
use serde::Serialize;

use super::{Columns, column};
use crate::args::{at_least_one, seed};
use crate::format::TfJson;
use crate::output::{Layout, Out, outln};

/// How the initial state of the simulated P(s) is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum X0 {
    /// Steady state if y(0) is nearer r(0) than 0, else zero.
    Auto,
    /// Start from zero.
    Zero,
    /// Start from the steady state of r(0).
    Steady,
}

#[derive(Debug, Args)]
pub struct DynamicsArgs {
    /// PRBS-experiment CSV files (columns t, r, y), one candidate each.
    #[arg(long, value_name = "FILE", num_args = 1.., required = true)]
    data: Vec<PathBuf>,
    /// Output plant TOML (nominal [plant] and every [[candidates]]).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Random seed; record i uses SEED + i (reported).
    #[arg(long, default_value_t = DEFAULT_SEED, allow_negative_numbers = true, value_parser = seed)]
    seed: u64,
    /// Initial state of the simulated model.
    #[arg(long, value_enum, default_value_t = X0::Auto)]
    initial_state: X0,
    /// Independent swarm runs per record (the best is polished and kept).
    #[arg(long, default_value_t = 3, allow_negative_numbers = true, value_parser = at_least_one::<u32>)]
    runs: u32,
    #[command(flatten)]
    columns: Columns,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
}

/// Runs `ehvs identify dynamics`.
pub fn run(a: &DynamicsArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--data", &a.data)
        .output("--out", &a.out)
        .clean_on_signals(true)
        .check()?;
    let x0 = match a.initial_state {
        X0::Auto => InitialState::Auto,
        X0::Zero => InitialState::Zero,
        X0::Steady => InitialState::SteadyState,
    };
    let fit = DynamicsFit::new()
        .with_seed(a.seed)
        .with_initial_state(x0)
        .with_runs(a.runs)?;
    let spec = a.columns.spec("r", DynamicsFit::MIN_SAMPLES);
    let files: Vec<Measurement> = a
        .data
        .iter()
        .map(|p| read_measurement(p, &spec))
        .collect::<Result<_, _>>()?;
    let mut records = Vec::with_capacity(files.len());
    for (m, path) in files.iter().zip(&a.data) {
        // The fit's own check would not say which of several files is flat.
        for name in ["r", "y"] {
            let c = column(m, name)?;
            if c.iter().all(|x| x.to_bits() == c[0].to_bits()) {
                anyhow::bail!(
                    "{}: {name} is constant ({}): the experiment does not excite the model",
                    path.display(),
                    crate::format::num(c[0])
                );
            }
        }
        records.push(DynamicsRecord {
            r: column(m, "r")?,
            y: column(m, "y")?,
            ts_s: m.ts_s(),
        });
    }
    let spinner = std::io::stderr().is_terminal().then(|| {
        let pb = ProgressBar::new_spinner();
        pb.set_message(format!("eq. (12) fits of {} records", records.len()));
        pb.enable_steady_tick(std::time::Duration::from_millis(100));
        pb
    });
    let id = identify_plant(&records, &fit, None);
    if let Some(pb) = &spinner {
        pb.finish_and_clear();
    }
    let id = id.with_context(|| {
        let names: Vec<_> = a.data.iter().map(|p| p.display().to_string()).collect();
        format!("identification from --data {} failed", names.join(" "))
    })?;
    write_plant_file(&a.out, &id.plant_file())?;
    if a.json {
        out.json(&DynamicsJson::new(&id, &a.data, &a.out), Layout::Line)
    } else {
        print_dynamics(out, &id, &a.data, &a.out);
        Ok(())
    }
}

/// The JSON of `identify dynamics`.
#[derive(Debug, Serialize)]
struct DynamicsJson<'a> {
    nominal: NominalJson<'a>,
    candidates: Vec<CandidateJson<'a>>,
    rule: &'static str,
    band_rad_s: (f64, f64),
    seconds: f64,
    out: String,
}

/// The nominal model.
#[derive(Debug, Serialize)]
struct NominalJson<'a> {
    index: usize,
    #[serde(flatten)]
    plant: TfJson<'a>,
    x_model: [f64; 4],
    objective: f64,
}

/// One record's fit.
#[derive(Debug, Serialize)]
struct CandidateJson<'a> {
    file: String,
    #[serde(flatten)]
    plant: TfJson<'a>,
    x_model: [f64; 4],
    objective: f64,
    mean_abs_err_lpm: f64,
    initial_state: &'static str,
    seed: u64,
    evaluations: u64,
    /// Infinite (`null`) when no other candidate is finite there.
    worst_relative_distance: f64,
}

impl<'a> DynamicsJson<'a> {
    fn new(id: &'a PlantIdentification, data: &[PathBuf], out: &Path) -> Self {
        let nominal = id.nominal();
        Self {
            nominal: NominalJson {
                index: id.nominal_index(),
                plant: (&nominal.plant).into(),
                x_model: nominal.x_model(),
                objective: nominal.objective,
            },
            candidates: id
                .candidates
                .iter()
                .zip(data)
                .zip(&id.selection.worst_distance)
                .map(|((c, file), worst)| CandidateJson {
                    file: file.display().to_string(),
                    plant: (&c.plant).into(),
                    x_model: c.x_model(),
                    objective: c.objective,
                    mean_abs_err_lpm: c.mean_abs_err_lpm,
                    initial_state: c.initial_state.name(),
                    seed: c.seed,
                    evaluations: c.evaluations,
                    worst_relative_distance: *worst,
                })
                .collect(),
            rule: "minimax relative frequency-response distance",
            band_rad_s: id.selection.band_rad_s,
            seconds: id.elapsed.as_secs_f64(),
            out: out.display().to_string(),
        }
    }
}

fn print_dynamics(o: &mut Out, id: &PlantIdentification, data: &[PathBuf], out: &Path) {
    outln!(
        o,
        "{} candidate model{} of P(s) = (b1 s + b2)/(s^2 + a1 s + a2), written to {}",
        id.candidates.len(),
        if id.candidates.len() == 1 { "" } else { "s" },
        out.display()
    );
    outln!(
        o,
        "  {:>3}  {:>12} {:>12} {:>12} {:>12}  {:>12} {:>10} {:>10}  file",
        "#",
        "alpha1",
        "alpha2",
        "beta1",
        "beta2",
        "objective",
        "mean L/min",
        "radius"
    );
    for (i, (c, file)) in id.candidates.iter().zip(data).enumerate() {
        let x = c.x_model();
        outln!(
            o,
            "{} {:>3}  {:>12.6} {:>12.6} {:>12.6} {:>12.6}  {:>12.6} {:>10.5} {:>10.4}  {}",
            if i == id.nominal_index() { "*" } else { " " },
            i,
            x[0],
            x[1],
            x[2],
            x[3],
            c.objective,
            c.mean_abs_err_lpm,
            id.selection.worst_distance[i],
            file.display()
        );
    }
    let n = id.nominal();
    outln!(
        o,
        "nominal #{}: P_n(s) = ({:.6} s + {:.6})/(s^2 + {:.6} s + {:.6})",
        id.nominal_index(),
        n.beta[0],
        n.beta[1],
        n.alpha[0],
        n.alpha[1]
    );
    outln!(
        o,
        "rule: smallest worst-case relative distance |P_j - P_i|/|P_i| over {:.4}..{:.4} rad/s (radius column)",
        id.selection.band_rad_s.0,
        id.selection.band_rad_s.1
    );
    outln!(
        o,
        "seeds {}..{}, {:.2} s",
        id.candidates.first().map_or(0, |c| c.seed),
        id.candidates.last().map_or(0, |c| c.seed),
        id.elapsed.as_secs_f64()
    );
}
