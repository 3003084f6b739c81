//! `ehvs identify dynamics --data prbs1.csv [prbs2.csv ...] --out
//! plant.toml`: one eq. (12) fit per PRBS record (columns t, r, y), then
//! the nominal model.
//!
//! With `--poles N --zeros M --delay-samples K` any structure (N ≤ 4,
//! M < N, K whole samples) is fitted instead ([`StructureFit`]);
//! `--delay-samples auto` chooses K, and `--order auto` chooses N, M and K,
//! by cross-validation across the records (fit on one, validate on the
//! others; [`cross_validate`]). `--joint` also fits one model to all
//! records at once, and makes it the nominal. The delay goes into
//! plant.toml as `delay_s` = K·T_s.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use ehvs::data::csv::{Measurement, read_measurement};
use ehvs::data::plant_file::{PlantCandidate, PlantFile};
use ehvs::data::toml::Artefact;
use ehvs::ident::model_structure::{
    DEFAULT_MARGIN_PERCENT, IoRecord, ModelStructure, StructureSelection, cross_validate,
};
use ehvs::ident::{
    DynamicsFit, DynamicsRecord, InitialState, PlantIdentification, SearchBlocks, StructureFit,
    StructureFitResult, identify_plant, select_nominal,
};
use ehvs::lti::Tf;
use ehvs::optim::DEFAULT_SEED;
use indicatif::ProgressBar;
use serde::Serialize;

use super::{Columns, column};
use crate::args::{at_least_one, non_negative, seed, whole};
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
    /// Poles N of the model (1..=4); the paper's eq. (11) has 2.
    #[arg(long, default_value_t = 2, allow_negative_numbers = true, value_parser = whole::<usize>)]
    poles: usize,
    /// Zeros M of the model (M < N); the paper's eq. (11) has 1.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole::<usize>)]
    zeros: usize,
    /// Input delay in whole samples, or `auto` (chosen by cross-validation
    /// over 0..=--max-delay-samples).
    #[arg(long, value_name = "K|auto", default_value = "0", value_parser = delay)]
    delay_samples: Delay,
    /// `paper` (the --poles/--zeros given) or `auto`: poles, zeros and delay
    /// chosen by cross-validation across the records (needs 2 or more).
    #[arg(long, value_enum, default_value_t = Order::Paper)]
    order: Order,
    /// Largest N tried by --order auto.
    #[arg(long, default_value_t = 4, allow_negative_numbers = true, value_parser = whole::<usize>)]
    max_poles: usize,
    /// Largest K tried by --order auto and --delay-samples auto.
    #[arg(long, default_value_t = 5, allow_negative_numbers = true, value_parser = whole::<usize>)]
    max_delay_samples: usize,
    /// Parsimony margin of the cross-validation, percentage points of fit:
    /// a structure with more parameters must validate better by more.
    #[arg(long, default_value_t = DEFAULT_MARGIN_PERCENT, allow_negative_numbers = true, value_parser = non_negative)]
    margin: f64,
    /// Also fit one model to all records at once; it becomes the nominal.
    #[arg(long)]
    joint: bool,
    /// The swarm searches on block sums of M samples (`auto`: at least 250
    /// blocks, the block rate 4 times the fastest fitted pole), then
    /// the polish runs on every sample; `off` searches on every sample.
    /// Paper structure only.
    #[arg(long, value_name = "M|auto|off", default_value = "auto", value_parser = search_blocks)]
    search_blocks: SearchBlocks,
    #[command(flatten)]
    columns: Columns,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
}

/// `--delay-samples`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Delay {
    Fixed(usize),
    Auto,
}

fn delay(text: &str) -> Result<Delay, String> {
    if text == "auto" {
        return Ok(Delay::Auto);
    }
    whole::<usize>(text).map(Delay::Fixed)
}

fn search_blocks(text: &str) -> Result<SearchBlocks, String> {
    match text {
        "auto" => Ok(SearchBlocks::Auto),
        "off" => Ok(SearchBlocks::Off),
        _ => at_least_one::<usize>(text).map(SearchBlocks::Samples),
    }
}

/// `--order`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Order {
    /// The structure of --poles, --zeros and --delay-samples.
    Paper,
    /// Chosen by cross-validation.
    Auto,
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
    let general = a.order == Order::Auto
        || a.joint
        || a.delay_samples != Delay::Fixed(0)
        || (a.poles, a.zeros) != (2, 1);
    if general {
        return run_structure(a, x0, out);
    }
    let fit = DynamicsFit::new()
        .with_seed(a.seed)
        .with_initial_state(x0)
        .with_runs(a.runs)?
        .with_search_blocks(a.search_blocks)?;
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
    id.plant_file().write(&a.out, &[])?;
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
    /// The swarm's block length (1: every sample).
    search_block_samples: usize,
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
                    search_block_samples: c.search_block_samples,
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

/// The records' columns, read strictly.
fn read_files(a: &DynamicsArgs, min_samples: usize) -> Result<Vec<Measurement>> {
    let spec = a.columns.spec("r", min_samples);
    Ok(a.data
        .iter()
        .map(|p| read_measurement(p, &spec))
        .collect::<Result<_, _>>()?)
}

/// One fitted model in the JSON of the general path.
#[derive(Debug, Serialize)]
struct ModelJson<'a> {
    file: Option<String>,
    num: &'a [f64],
    den: &'a [f64],
    delay_samples: usize,
    delay_s: f64,
    objective: f64,
    mean_abs_err_lpm: f64,
    initial_states: Vec<&'static str>,
    seed: u64,
    evaluations: u64,
}

impl<'a> ModelJson<'a> {
    fn new(f: &'a StructureFitResult, file: Option<&Path>, ts_s: f64) -> Self {
        Self {
            file: file.map(|p| p.display().to_string()),
            num: &f.model.num,
            den: &f.model.den,
            delay_samples: f.model.delay_samples,
            delay_s: f.model.delay_samples as f64 * ts_s,
            objective: f.objective,
            mean_abs_err_lpm: f.mean_abs_err_lpm,
            initial_states: f.initial_states.iter().map(|x| x.name()).collect(),
            seed: f.seed,
            evaluations: f.evaluations,
        }
    }
}

/// One row of the cross-validation table.
#[derive(Debug, Serialize)]
struct ScoreJson {
    poles: usize,
    zeros: usize,
    delay_samples: usize,
    mean_fit_percent: Option<f64>,
    min_fit_percent: Option<f64>,
    failures: usize,
}

/// The JSON of the general path.
#[derive(Debug, Serialize)]
struct StructureJson<'a> {
    structure: ModelStructure,
    nominal: ModelJson<'a>,
    nominal_index: Option<usize>,
    candidates: Vec<ModelJson<'a>>,
    joint: Option<ModelJson<'a>>,
    selection: Option<Vec<ScoreJson>>,
    chosen: Option<usize>,
    margin_percent: f64,
    seconds: f64,
    out: String,
}

/// `identify dynamics` with any structure, chosen or given.
fn run_structure(a: &DynamicsArgs, x0: InitialState, out: &mut Out) -> Result<()> {
    let start = std::time::Instant::now();
    let fixed = |k: usize| ModelStructure::new(a.poles, a.zeros, k);
    let candidates: Option<Vec<ModelStructure>> = match (a.order, a.delay_samples) {
        (Order::Auto, _) => Some(
            ModelStructure::all_up_to(a.max_poles, a.max_delay_samples).context("--max-poles")?,
        ),
        (Order::Paper, Delay::Auto) => Some(
            (0..=a.max_delay_samples)
                .map(fixed)
                .collect::<Result<_, _>>()
                .context("--poles/--zeros")?,
        ),
        (Order::Paper, Delay::Fixed(_)) => None,
    };
    // Each fit checks that its record is long enough for its structure.
    let files = read_files(a, DynamicsFit::MIN_SAMPLES)?;
    let mut records = Vec::with_capacity(files.len());
    for m in &files {
        records.push(IoRecord {
            r: column(m, "r")?,
            y: column(m, "y")?,
            ts_s: m.ts_s(),
        });
    }
    let fit = StructureFit::new()
        .with_seed(a.seed)
        .with_initial_state(x0)
        .with_runs(a.runs)?;
    let spinner = std::io::stderr().is_terminal().then(|| {
        let pb = ProgressBar::new_spinner();
        pb.set_message(format!("structure fits of {} records", records.len()));
        pb.enable_steady_tick(std::time::Duration::from_millis(100));
        pb
    });
    let mut selection: Option<StructureSelection> = None;
    let structure = match &candidates {
        None => match a.delay_samples {
            Delay::Fixed(k) => fixed(k).context("--poles/--zeros")?,
            Delay::Auto => unreachable!("auto delay has candidates"),
        },
        Some(c) => {
            if records.len() < 2 {
                anyhow::bail!(
                    "{}: choosing a structure by cross-validation needs 2 or more records (--data), got 1",
                    if a.order == Order::Auto {
                        "--order auto"
                    } else {
                        "--delay-samples auto"
                    }
                );
            }
            let sel = cross_validate(&records, c, a.margin, |s, rec| {
                fit.run(s, std::slice::from_ref(rec)).map(|f| f.model)
            })
            .context("cross-validation failed")?;
            let s = sel.chosen_structure();
            selection = Some(sel);
            s
        }
    };
    let per_record: Vec<StructureFitResult> = records
        .iter()
        .enumerate()
        .map(|(i, rec)| {
            fit.clone()
                .with_seed(a.seed.wrapping_add(i as u64))
                .run(&structure, std::slice::from_ref(rec))
                .with_context(|| format!("{}: identification failed", a.data[i].display()))
        })
        .collect::<Result<_>>()?;
    let joint = if a.joint {
        if let Some(m) = files
            .iter()
            .find(|m| (m.ts_s() - files[0].ts_s()).abs() > 1e-9 * files[0].ts_s())
        {
            anyhow::bail!(
                "--joint: {} is sampled every {} s but {} every {} s (a joint model needs one sample time)",
                m.source(),
                m.ts_s(),
                files[0].source(),
                files[0].ts_s()
            );
        }
        Some(
            fit.run(&structure, &records)
                .context("joint identification failed")?,
        )
    } else {
        None
    };
    if let Some(pb) = &spinner {
        pb.finish_and_clear();
    }
    let ts: Vec<f64> = records.iter().map(|r| r.ts_s).collect();
    let tfs: Vec<Tf> = per_record
        .iter()
        .map(|f| f.model.tf())
        .collect::<Result<_, _>>()?;
    // The delay is common to the candidates, so the rule's relative
    // distances |P_j − P_i|/|P_i| are those of the delayed models too.
    let band = {
        let t_rec = records
            .iter()
            .map(|r| r.ts_s * r.r.len().saturating_sub(1).max(1) as f64)
            .fold(0.0, f64::max);
        let t_s = ts.iter().copied().fold(f64::INFINITY, f64::min);
        (
            2.0 * std::f64::consts::PI / t_rec,
            std::f64::consts::PI / t_s,
        )
    };
    let objectives: Vec<f64> = per_record.iter().map(|f| f.objective).collect();
    let nominal_sel = select_nominal(&tfs, &objectives, band)?;
    let (nominal, nominal_ts, nominal_index) = match &joint {
        Some(j) => (j, ts[0], None),
        None => (
            &per_record[nominal_sel.index],
            ts[nominal_sel.index],
            Some(nominal_sel.index),
        ),
    };
    let file = PlantFile {
        plant: nominal.model.tf()?,
        delay_s: nominal.model.delay_samples as f64 * nominal_ts,
        candidates: per_record
            .iter()
            .zip(&tfs)
            .zip(&ts)
            .map(|((f, tf), t)| PlantCandidate {
                plant: tf.clone(),
                delay_s: f.model.delay_samples as f64 * t,
                objective: f.objective,
            })
            .collect(),
    };
    file.write(&a.out, &[])?;
    let seconds = start.elapsed().as_secs_f64();
    if a.json {
        let doc = StructureJson {
            structure,
            nominal: ModelJson::new(nominal, None, nominal_ts),
            nominal_index,
            candidates: per_record
                .iter()
                .zip(&a.data)
                .zip(&ts)
                .map(|((f, p), t)| ModelJson::new(f, Some(p), *t))
                .collect(),
            joint: joint.as_ref().map(|j| ModelJson::new(j, None, ts[0])),
            selection: selection.as_ref().map(|s| {
                s.table
                    .iter()
                    .map(|row| ScoreJson {
                        poles: row.structure.poles,
                        zeros: row.structure.zeros,
                        delay_samples: row.structure.delay_samples,
                        mean_fit_percent: row.mean_fit_percent,
                        min_fit_percent: row.min_fit_percent,
                        failures: row.failures.len(),
                    })
                    .collect()
            }),
            chosen: selection.as_ref().map(|s| s.chosen),
            margin_percent: a.margin,
            seconds,
            out: a.out.display().to_string(),
        };
        return out.json(&doc, Layout::Line);
    }
    if let Some(sel) = &selection {
        outln!(
            out,
            "cross-validation over {} records (fit on one, validate on the others), margin {} points:",
            records.len(),
            sel.margin_percent
        );
        outln!(
            out,
            "  {:>5} {:>5} {:>5} {:>10} {:>10} {:>8}",
            "poles",
            "zeros",
            "delay",
            "mean fit %",
            "min fit %",
            "failures"
        );
        let pct = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.3}"));
        for (i, row) in sel.table.iter().enumerate() {
            outln!(
                out,
                "{} {:>5} {:>5} {:>5} {:>10} {:>10} {:>8}",
                if i == sel.chosen { "*" } else { " " },
                row.structure.poles,
                row.structure.zeros,
                row.structure.delay_samples,
                pct(row.mean_fit_percent),
                pct(row.min_fit_percent),
                row.failures.len()
            );
        }
        outln!(
            out,
            "chosen (*): the fewest parameters within the margin of the best mean fit ({} poles, {} zeros, {} samples of delay)",
            structure.poles,
            structure.zeros,
            structure.delay_samples
        );
    }
    outln!(
        out,
        "{} candidate model{} with {} poles, {} zeros, {} samples of delay, written to {}",
        per_record.len(),
        if per_record.len() == 1 { "" } else { "s" },
        structure.poles,
        structure.zeros,
        structure.delay_samples,
        a.out.display()
    );
    for (i, (f, p)) in per_record.iter().zip(&a.data).enumerate() {
        outln!(
            out,
            "{} {:>3}  num {:?} den {:?}  objective {:.6}  mean {:.5} L/min  {}",
            if nominal_index == Some(i) { "*" } else { " " },
            i,
            f.model.num,
            f.model.den,
            f.objective,
            f.mean_abs_err_lpm,
            p.display()
        );
    }
    if let Some(j) = &joint {
        outln!(
            out,
            "joint model (nominal): num {:?} den {:?}  objective {:.6}  mean {:.5} L/min over {} records",
            j.model.num,
            j.model.den,
            j.objective,
            j.mean_abs_err_lpm,
            records.len()
        );
    } else {
        outln!(
            out,
            "nominal #{} by the smallest worst-case relative distance over {:.4}..{:.4} rad/s",
            nominal_sel.index,
            band.0,
            band.1
        );
    }
    outln!(
        out,
        "delay_s = {} s; seeds {}..{}, {:.2} s",
        file.delay_s,
        a.seed,
        a.seed.wrapping_add(records.len() as u64 - 1),
        seconds
    );
    Ok(())
}
