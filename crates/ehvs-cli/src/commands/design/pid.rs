//! `ehvs design pid [--plant FILE | --num .. --den ..]`: the robust PID of
//! (23)–(25), certified by the H∞ norm; `--out` writes `pid.toml`.
//!
//! `--json` prints `{"kp","ki","kd","ws_s_hinf","wt_t_hinf",
//! "max_pole_re","feasible","seed", …}` (more fields follow those, see
//! [`crate::view::analysis`]).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::data::pid_file::write_pid_file;
use ehvs::design::analysis::{LoopAnalysis, analyze};
use ehvs::design::gain_bounds::GainBounds;
use ehvs::design::tuning::{TuningOptions, TuningResult, tune_pid};
use ehvs::design::weights::Weights;
use ehvs::lti::Tf;
use ehvs::optim::DEFAULT_SEED;
use ehvs::optim::StopReason;
use serde::Serialize;

use crate::args::{PlantArgs, WeightArgs, seed};
use crate::format::{opt_num, sig, tf_string};
use crate::output::{Layout, Out, outln};
use crate::view::analysis::{AnalysisJson, Head, SetupJson, print_analysis};

/// Arguments of `ehvs design pid`.
#[derive(Debug, Args)]
pub struct PidArgs {
    #[command(flatten)]
    plant: PlantArgs,
    #[command(flatten)]
    weights: WeightArgs,
    /// Seed of the CNT-PSO swarm.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SEED,
          allow_negative_numbers = true, value_parser = seed)]
    seed: u64,
    /// Write the tuned gains to this TOML file ([pid] kp/ki/kd); only if they are certified feasible.
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// What `design pid --json` adds to the analysis.
#[derive(Debug, Serialize)]
struct TuningJson<'a> {
    #[serde(flatten)]
    analysis: AnalysisJson,
    #[serde(flatten)]
    setup: SetupJson<'a>,
    margin: f64,
    bounds: &'a GainBounds,
    evaluations: u64,
    swarm_iterations: u64,
    swarm_stop: StopReason,
    swarm_max_pole_re: f64,
    refine_stop: Option<String>,
    refine_iterations: Option<u64>,
    seconds: f64,
}

/// Runs `ehvs design pid`.
pub fn run(a: &PidArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--plant", a.plant.file())
        .output("--out", &a.out)
        .clean_on_signals(true)
        .check()?;
    let (plant, from) = a.plant.load()?;
    let w = a.weights.weights()?;
    let margin = a.weights.margin;
    let opts = TuningOptions {
        seed: a.seed,
        margin,
        ..TuningOptions::default()
    };
    let r = tune_pid(&plant, &w, &opts).with_context(|| format!("plant {from}"))?;
    let an = analyze(&plant, &r.gains, &w, margin).with_context(|| format!("plant {from}"))?;
    if a.json {
        let rest = TuningJson {
            analysis: AnalysisJson::from(&an),
            setup: SetupJson::new(&plant, &w),
            margin: r.margin,
            bounds: &r.bounds,
            evaluations: r.evaluations,
            swarm_iterations: r.swarm.iterations,
            swarm_stop: r.swarm.stop_reason,
            swarm_max_pole_re: r.swarm.best_max_pole_re,
            refine_stop: r.refinement.as_ref().map(|f| f.stop.to_string()),
            refine_iterations: r.refinement.as_ref().map(|f| f.iterations),
            seconds: r.elapsed.as_secs_f64(),
        };
        out.json_headed(
            &Head::new(&an, &r.gains, Some(r.seed)),
            &rest,
            Layout::Pretty,
        )?;
    } else {
        print_pid(out, &r, &an, &plant, &from, &w);
    }
    if !r.feasible {
        bail!(
            "plant {from}, --margin {}: specification infeasible: no stable gains found with both norms <= {} (least-violating gains shown{})",
            crate::format::num(margin),
            crate::format::num(1.0 - margin),
            if a.out.is_some() {
                "; nothing written"
            } else {
                ""
            }
        );
    }
    if let Some(path) = &a.out {
        let comment = vec![
            "ehvs design pid: robust PID of eqs. (23)-(25), certified by the H-infinity level set"
                .to_owned(),
            format!("plant: {} = {}", from, tf_string(&plant)),
            format!(
                "weights: fc = {} Hz, M1 = {}, N1 = {}, M2 = {}, N2 = {}",
                w.cutoff_hz(),
                w.bounds().m1,
                w.bounds().n1,
                w.bounds().m2,
                w.bounds().n2
            ),
            format!(
                "||W_S S||inf = {}, ||W_T T||inf = {}, max Re(pole) = {} rad/s, seed {}",
                opt_num(r.check.ws_s.map(|n| n.value)),
                opt_num(r.check.wt_t.map(|n| n.value)),
                r.check.max_pole_re,
                r.seed
            ),
        ];
        write_pid_file(path, &r.gains, &comment)?;
        if !a.json {
            outln!(out, "wrote {}", path.display());
        }
    }
    Ok(())
}

fn print_pid(
    out: &mut Out,
    r: &TuningResult,
    an: &LoopAnalysis,
    plant: &Tf,
    from: &str,
    w: &Weights,
) {
    let b = w.bounds();
    outln!(out, "Robust PID design, eqs. (23)-(25)");
    outln!(out, "  plant ({from}): P(s) = {}", tf_string(plant));
    outln!(
        out,
        "  weights: fc = {} Hz (wc = {:.6} rad/s), M1 = {}, N1 = {}, M2 = {}, N2 = {}",
        w.cutoff_hz(),
        w.cutoff_rad_s(),
        b.m1,
        b.n1,
        b.m2,
        b.n2
    );
    outln!(out, "    W_S(s) = {}", tf_string(w.ws()));
    outln!(out, "    W_T(s) = {}", tf_string(w.wt()));
    let g = r.bounds;
    outln!(
        out,
        "  search box: kp [{}, {}], ki [{}, {}], kd [{}, {}]",
        sig(g.kp[0], 6),
        sig(g.kp[1], 6),
        sig(g.ki[0], 6),
        sig(g.ki[1], 6),
        sig(g.kd[0], 6),
        sig(g.kd[1], 6)
    );
    outln!(out);
    print_analysis(out, an, &r.gains);
    outln!(out);
    let refine = r.refinement.as_ref().map_or("skipped".to_owned(), |f| {
        format!("{} after {} iterations", f.stop, f.iterations)
    });
    outln!(
        out,
        "  seed {}; swarm: {} iterations ({}), best max Re = {:.12}; refinement: {refine}; {} evaluations in {:.3} s",
        r.seed,
        r.swarm.iterations,
        r.swarm.stop_reason,
        r.swarm.best_max_pole_re,
        r.evaluations,
        r.elapsed.as_secs_f64()
    );
    if r.feasible {
        outln!(
            out,
            "  feasible: yes (both norms certified <= {} by the H-infinity level set; loop stable)",
            r.check.limit
        );
    } else {
        outln!(out, "  feasible: NO (least-violating gains shown)");
    }
}
