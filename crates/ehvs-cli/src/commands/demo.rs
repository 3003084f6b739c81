//! `ehvs demo`: the paper's whole procedure on the built-in virtual rig,
//! written as a report folder (index.html, one SVG per figure,
//! results.json, the CSV of every experiment, and inverse.toml,
//! plant.toml, pid.toml, rig.toml for the other subcommands).
//!
//! Progress (one line per stage with its wall-clock time) goes to stderr
//! when it is a terminal; a final summary line with the report path and
//! the master seed goes to stdout.

use std::collections::HashMap;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use ehvs::optim::DEFAULT_SEED;
use ehvs_demo::comparison::Verdict;
use ehvs_demo::{
    DemoObserver, DemoOptions, NoProgress, Stage, figures, run as run_demo, write_report,
};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use crate::args::seed;
use crate::output::{Out, outln};

/// Arguments of `ehvs demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Report folder to write (an earlier ehvs report there is replaced; any other existing folder is refused).
    #[arg(long, value_name = "DIR", default_value = "ehvs-report")]
    out: PathBuf,
    /// Master seed of every random source (each stage's seed derives from it).
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SEED, allow_negative_numbers = true,
          value_parser = seed)]
    seed: u64,
    /// Smaller optimiser budgets and 4 PRBS repetitions instead of 10 (for CI); every figure is still produced.
    #[arg(long)]
    quick: bool,
}

/// Stage lines on a terminal.
struct Terminal {
    multi: MultiProgress,
    running: ProgressStyle,
    done: ProgressStyle,
    bars: Mutex<HashMap<Stage, ProgressBar>>,
}

impl Terminal {
    fn new() -> Option<Self> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        Some(Self {
            multi: MultiProgress::new(),
            running: ProgressStyle::with_template("  {spinner} {msg} {elapsed:>4}").ok()?,
            done: ProgressStyle::with_template("  ✓ {msg}").ok()?,
            bars: Mutex::new(HashMap::new()),
        })
    }
}

impl DemoObserver for Terminal {
    fn started(&self, stage: Stage) {
        let pb = self.multi.add(ProgressBar::new_spinner());
        pb.set_style(self.running.clone());
        pb.set_message(stage.label());
        pb.enable_steady_tick(Duration::from_millis(100));
        if let Ok(mut bars) = self.bars.lock() {
            bars.insert(stage, pb);
        }
    }

    fn finished(&self, stage: Stage, elapsed: Duration) {
        let pb = self.bars.lock().ok().and_then(|mut b| b.remove(&stage));
        if let Some(pb) = pb {
            pb.set_style(self.done.clone());
            pb.finish_with_message(format!(
                "{:<50} {:>6.2} s",
                stage.label(),
                elapsed.as_secs_f64()
            ));
        }
    }
}

/// Runs `ehvs demo`.
///
/// # Errors
/// A failed stage, or a report folder that cannot be written.
pub fn run(args: &DemoArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .output("--out", &args.out)
        .clean_on_signals(true)
        .check()?;
    let options = DemoOptions {
        seed: args.seed,
        quick: args.quick,
    };
    let start = Instant::now();
    let terminal = Terminal::new();
    let observer: &dyn DemoObserver = match &terminal {
        Some(t) => {
            let _ = t.multi.println(format!(
                "ehvs demo: the paper end to end on the virtual rig (master seed {}{})",
                options.seed,
                if options.quick { ", --quick" } else { "" }
            ));
            t
        }
        None => &NoProgress,
    };
    let demo = run_demo(&options, observer)?;
    let written = write_report(&demo, &args.out, observer)?;
    let rows = ehvs_demo::comparison::rows(&demo);
    let count = |v| rows.iter().filter(|r| r.verdict == v).count();
    outln!(
        out,
        "wrote {} ({} figures, {} files, {} kB) in {:.1} s, master seed {}{}: {} reproduce, {} differ, {} not comparable",
        written.dir.join("index.html").display(),
        figures::IDS.len(),
        written.files.len(),
        written.bytes.div_ceil(1024),
        start.elapsed().as_secs_f64(),
        options.seed,
        if options.quick { " (--quick)" } else { "" },
        count(Verdict::Reproduces),
        count(Verdict::Differs),
        count(Verdict::NotComparable),
    );
    Ok(())
}
