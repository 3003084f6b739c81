//! # ehvs-demo
//!
//! `ehvs demo`: the paper's whole procedure, in order, on the built-in
//! virtual rig, as plain functions returning data ([`run`] → [`DemoRun`]),
//! then a report folder of every figure, a paper-vs-run table, the
//! experiments' CSV files and the artefacts to go on with
//! ([`write_report`]).
//!
//! | stage ([`Stage`]) | paper | file |
//! |---|---|---|
//! | triangle experiment, eq. (6) fit | §2.2, Figures 3, 5 | [`section2`] |
//! | compensation check | §2.2, Figure 6 | [`section2`] |
//! | PRBS repetitions, eq. (12) fits, nominal | §3, Figures 7–9 | [`section3`] |
//! | validation | §3, Figure 10 | [`section3`] |
//! | sine experiment, spectrum, cutoff | §4, Figure 12 | [`section4`] |
//! | weights, PID tuning (23)–(25) | §4, eqs. (19)–(25), Figure 13 | [`section4`] |
//! | the paper's gains and P_n | §4 | [`section4`] |
//! | cascade vs parallel, robustness | §5, Figures 15–17 | [`section5`] |
//! | the chain on the realistic rig | beyond the paper | [`mismatch`] |
//!
//! Independent stages run in parallel (rayon): the paper case beside
//! Section 2; the compensation check, the PRBS fits and the sine
//! experiment side by side once the inverse model is known; the ten fits
//! and the four Section 5 runs among themselves. Every random source is
//! seeded from one master seed ([`seeds`]), and no result depends on the
//! thread count, so the same seed gives the same numbers; only the
//! wall-clock times in [`DemoRun::timings`] vary.
//!
//! The library never prints: progress goes to a [`DemoObserver`].
//!
//! # Modules besides the stages
//! | module | what |
//! |---|---|
//! | [`seeds`] | every stage's seed, derived from the master seed |
//! | [`paper`] | the numbers the paper prints, as printed |
//! | [`comparison`] | the paper-vs-run table as data, with verdicts |
//! | [`figures`] | every figure of the report as [`ehvs_report::Figure`] data |
//! | [`report`] | the report document: sections mirroring the paper |
//! | [`results`] | `results.json`: every number of the run |
//! | [`files`] | the artefacts (`inverse.toml`, `plant.toml`, `pid.toml`, `rig.toml`) and the CSV files of the report folder |
//!
//! Every failure is a [`DemoError`] naming its stage or file.

pub mod comparison;
mod error;
pub mod figures;
pub mod files;
pub mod mismatch;
pub mod paper;
pub mod report;
pub mod results;
pub mod section2;
pub mod section3;
pub mod section4;
pub mod section5;
pub mod seeds;

use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;

pub use error::DemoError;
pub use seeds::StageSeeds;

use ehvs::rig::RigConfig;
use ehvs_report::{WrittenReport, write_report_dir};

use ehvs::optim::DEFAULT_SEED;

/// How to run the demo.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DemoOptions {
    /// Master seed of every random source.
    pub seed: u64,
    /// Smaller swarms, fewer iterations and fewer PRBS repetitions (CI);
    /// every figure is still produced.
    pub quick: bool,
}

impl Default for DemoOptions {
    fn default() -> Self {
        Self {
            seed: DEFAULT_SEED,
            quick: false,
        }
    }
}

impl DemoOptions {
    /// The optimiser budget of these options.
    #[must_use]
    pub fn budget(&self) -> Budget {
        if self.quick {
            Budget::QUICK
        } else {
            Budget::FULL
        }
    }
}

/// Sizes of the experiments and optimisers. Everything not listed uses
/// the library's defaults: the eq. (12) fits those of
/// [`ehvs::ident::DynamicsFit::new`], the PID tuning those of
/// [`ehvs::design::tuning::TuningOptions::default`] (both are cheap, and
/// smaller swarms were seen to land in a wrong local minimum of eq. (12),
/// poles at −160 and −17 rad/s instead of −21.5 and −0.4, or to miss the
/// thin feasible set of (24)–(25)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Budget {
    /// PRBS repetitions of Section 3 (the paper: 10).
    pub prbs_repetitions: usize,
    /// The eq. (6) fit; `None`: [`ehvs::ident::HysteresisFit::new`]'s
    /// defaults.
    pub hysteresis: Option<HysteresisBudget>,
}

/// A reduced eq. (6) fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct HysteresisBudget {
    /// Independent swarm runs.
    pub runs: u32,
    /// Particles per swarm.
    pub swarm: usize,
    /// Iteration cap per run.
    pub max_iterations: u64,
    /// Stop after this many iterations without improvement.
    pub stall: u64,
    /// Nelder–Mead restarts.
    pub polish_restarts: u32,
    /// Iterations per Nelder–Mead run.
    pub polish_max_iter: u64,
}

impl Budget {
    /// The full run: the paper's ten repetitions and every fit's library
    /// defaults.
    pub const FULL: Self = Self {
        prbs_repetitions: 10,
        hysteresis: None,
    };

    /// `--quick`: four PRBS repetitions instead of ten and smaller swarm
    /// runs for the inverse-model fit (the bulk of a full run's time). Three
    /// runs are kept: with one, 3 master seeds of 16 ended in the
    /// "collapsed plays" local minimum of eq. (6) (all thresholds near 0,
    /// L ≈ 32 instead of ≈ 9 on the noisy triangle record).
    pub const QUICK: Self = Self {
        prbs_repetitions: 4,
        hysteresis: Some(HysteresisBudget {
            runs: 3,
            swarm: 20,
            max_iterations: 150,
            stall: 40,
            polish_restarts: 1,
            polish_max_iter: 800,
        }),
    };
}

/// The stages, in the order the report shows them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Triangle experiment and eq. (6) fit.
    InverseModel,
    /// Figure 6.
    Compensation,
    /// PRBS repetitions, eq. (12) fits, nominal.
    LinearDynamics,
    /// Figure 10.
    Validation,
    /// Sine experiment, spectrum, cutoff.
    Cutoff,
    /// Weights and tuning on the identified nominal.
    PidTuning,
    /// The paper's gains and tuning on P_n.
    PaperCase,
    /// Cascade vs parallel, robustness.
    ClosedLoop,
    /// The chain on the realistic rig.
    ModelMismatch,
    /// Figures, HTML and files.
    Report,
}

impl Stage {
    /// Every stage, in report order.
    pub const ALL: [Self; 10] = [
        Self::InverseModel,
        Self::Compensation,
        Self::LinearDynamics,
        Self::Validation,
        Self::Cutoff,
        Self::PidTuning,
        Self::PaperCase,
        Self::ClosedLoop,
        Self::ModelMismatch,
        Self::Report,
    ];

    /// A short key (results.json).
    #[must_use]
    pub fn key(self) -> &'static str {
        match self {
            Self::InverseModel => "inverse_model",
            Self::Compensation => "compensation",
            Self::LinearDynamics => "linear_dynamics",
            Self::Validation => "validation",
            Self::Cutoff => "cutoff",
            Self::PidTuning => "pid_tuning",
            Self::PaperCase => "paper_case",
            Self::ClosedLoop => "closed_loop",
            Self::ModelMismatch => "model_mismatch",
            Self::Report => "report",
        }
    }

    /// What the stage does, for a progress line.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::InverseModel => "§2 triangle experiment, inverse-model fit (6)",
            Self::Compensation => "§2 compensation check (Fig. 6)",
            Self::LinearDynamics => "§3 PRBS repetitions, fits (12), nominal model",
            Self::Validation => "§3 validation of the nominal model (Fig. 10)",
            Self::Cutoff => "§4 sine experiment, error spectrum, cutoff",
            Self::PidTuning => "§4 weights, robust PID tuning (23)-(25)",
            Self::PaperCase => "§4 paper's gains and tuning on P_n (13)",
            Self::ClosedLoop => "§5 cascade vs parallel, disturbance, noise",
            Self::ModelMismatch => {
                "model mismatch: identify, validate, design, run on the realistic rig"
            }
            Self::Report => "report: figures, index.html, files",
        }
    }
}

/// Receives stage events (a progress display). Called from worker threads.
pub trait DemoObserver: Sync {
    /// A stage has started.
    fn started(&self, _stage: Stage) {}
    /// A stage has finished after `elapsed`.
    fn finished(&self, _stage: Stage, _elapsed: Duration) {}
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoProgress;

impl DemoObserver for NoProgress {}

/// The wall-clock time of a stage (not reproducible).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageTiming {
    /// The compute stage timed.
    pub stage: Stage,
    /// Its wall-clock time.
    pub elapsed: Duration,
}

/// Everything a demo run computed.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoRun {
    /// The seed and budget options the run was made with.
    pub options: DemoOptions,
    /// The budget used.
    pub budget: Budget,
    /// Every stage's seed.
    pub seeds: StageSeeds,
    /// The virtual rig (the built-in default).
    pub rig: RigConfig,
    /// Section 2.2: triangle experiment, eq. (6) fit.
    pub section2: section2::Section2,
    /// The feedforward-only compensation check (Figure 6).
    pub compensation: section2::Compensation,
    /// Section 3: PRBS repetitions and identification.
    pub section3: section3::Section3,
    /// The nominal model against a fresh PRBS record (Figure 10).
    pub validation: section3::Validation,
    /// The sine experiment's compensation-error spectrum and cutoff
    /// (Figure 12).
    pub spectrum: section4::Spectrum,
    /// The PID design on the identified nominal (Figure 13).
    pub design: section4::Design,
    /// The paper's gains and P_n.
    pub paper_case: section4::PaperCase,
    /// The §5 controller on every identified model, continuous and sampled.
    pub model_set: section4::ModelSetCheck,
    /// Section 5: cascade vs parallel, step disturbance, white noise.
    pub section5: section5::Section5,
    /// The identification chain on the realistic rig (model mismatch).
    pub mismatch: mismatch::Mismatch,
    /// Wall-clock time of each compute stage, in [`Stage::ALL`] order.
    pub timings: Vec<StageTiming>,
    /// Wall-clock time of the whole computation.
    pub total: Duration,
}

/// Runs `f` as `stage`, telling `observer`.
fn timed<T>(
    observer: &dyn DemoObserver,
    stage: Stage,
    f: impl FnOnce() -> Result<T, DemoError>,
) -> Result<(T, StageTiming), DemoError> {
    observer.started(stage);
    let start = Instant::now();
    let out = f()?;
    let elapsed = start.elapsed();
    observer.finished(stage, elapsed);
    Ok((out, StageTiming { stage, elapsed }))
}

/// Runs the whole procedure on the built-in rig (module docs).
///
/// # Errors
/// The first [`DemoError`] of any stage.
pub fn run(options: &DemoOptions, observer: &dyn DemoObserver) -> Result<DemoRun, DemoError> {
    let start = Instant::now();
    let budget = options.budget();
    let seeds = StageSeeds::new(options.seed, budget.prbs_repetitions);
    let rig = RigConfig::default();
    let (paper_case, section2) = rayon::join(
        || timed(observer, Stage::PaperCase, || section4::paper_case(&seeds)),
        || {
            timed(observer, Stage::InverseModel, || {
                section2::run(&rig, &seeds, &budget)
            })
        },
    );
    let (section2, t_inverse) = section2?;
    let (paper_case, t_paper) = paper_case?;
    let inverse = section2.fit.params;
    let (compensation, (section3, spectrum)) = rayon::join(
        || {
            timed(observer, Stage::Compensation, || {
                section2::run_compensation(&rig, &inverse, seeds.compensation_rig)
            })
        },
        || {
            rayon::join(
                || {
                    timed(observer, Stage::LinearDynamics, || {
                        section3::run(&rig, &inverse, &seeds, &budget)
                    })
                },
                || {
                    timed(observer, Stage::Cutoff, || {
                        section4::run_spectrum(&rig, &inverse, seeds.sine_rig)
                    })
                },
            )
        },
    );
    let (compensation, t_comp) = compensation?;
    let (section3, t_dyn) = section3?;
    let (spectrum, t_cut) = spectrum?;
    let plant = section3.ident.nominal().plant.clone();
    let cutoff = spectrum.cutoff.clone();
    let (validation, design) = rayon::join(
        || {
            timed(observer, Stage::Validation, || {
                section3::validate(&rig, &inverse, &section3, seeds.validation_rig)
            })
        },
        || {
            timed(observer, Stage::PidTuning, || {
                section4::design(&plant, &cutoff, &seeds)
            })
        },
    );
    let (validation, t_val) = validation?;
    let (design, t_pid) = design?;
    let gains = design.tuning.gains;
    let (section5, t_s5) = timed(observer, Stage::ClosedLoop, || {
        section5::run(
            &rig,
            &inverse,
            &design.plant,
            &gains,
            design.cutoff_hz(),
            seeds.section5_rig,
        )
    })?;
    let (mismatch, t_mis) = timed(observer, Stage::ModelMismatch, || {
        mismatch::run(&inverse, &seeds, &design)
    })?;
    let candidates: Vec<_> = section3
        .ident
        .candidates
        .iter()
        .map(|c| c.plant.clone())
        .collect();
    let model_set = section4::model_set_check(&design, &candidates, seeds.pid_tuning)?;
    Ok(DemoRun {
        mismatch,
        model_set,
        options: *options,
        budget,
        seeds,
        rig,
        section2,
        compensation,
        section3,
        validation,
        spectrum,
        design,
        paper_case,
        section5,
        timings: vec![
            t_inverse, t_comp, t_dyn, t_val, t_cut, t_pid, t_paper, t_s5, t_mis,
        ],
        total: start.elapsed(),
    })
}

/// Writes the report folder of `run` to `out_dir` (all at once or not at
/// all, see [`write_report_dir`]): `index.html`, one SVG per figure,
/// `results.json`, the CSV of every experiment under `data/`, and the
/// artefacts `inverse.toml`, `plant.toml`, `pid.toml`, `rig.toml`.
///
/// # Errors
/// [`DemoError`] for a file that cannot be encoded or written.
pub fn write_report(
    run: &DemoRun,
    out_dir: &Path,
    observer: &dyn DemoObserver,
) -> Result<WrittenReport, DemoError> {
    let (written, _) = timed(observer, Stage::Report, || {
        let figures = figures::all(run);
        let rows = comparison::rows(run);
        let doc = report::build(run, &rows);
        let mut extra = vec![(
            "results.json".to_owned(),
            results::to_json(&results::Results::new(run, &rows))?,
        )];
        extra.extend(files::artefacts(run)?);
        extra.extend(files::csv_files(run)?);
        Ok(write_report_dir(&doc, &figures, &extra, out_dir)?)
    })?;
    Ok(written)
}
