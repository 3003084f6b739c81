//! `ehvs`: the command-line program. One module per subcommand
//! ([`commands`]), each thin over the `ehvs` library; the argument groups
//! they share ([`args`]); one stdout sink and one JSON path ([`output`]).
//! Every error is printed as one line on stderr and exits with status 2.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod args;
mod commands;
mod format;
mod output;
mod paths;
mod realtime;
mod view;

use commands::{
    analyze, demo, design, experiment, hinf, identify, rig_server, run, signal, simulate,
};

/// Precise flow control of electro-hydraulic valve systems.
#[derive(Debug, Parser)]
#[command(name = "ehvs", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// The paper end to end on the virtual rig: an HTML report of every figure and a paper-vs-run table.
    Demo(demo::DemoArgs),
    /// H-infinity norm and peak frequency of a transfer function or state-space system.
    Hinf(hinf::HinfArgs),
    /// Closed-loop run of a controller structure on the virtual rig (Section 5).
    Simulate(simulate::SimulateArgs),
    /// The virtual rig as a Modbus TCP server, on its own clock (hardware in the loop).
    RigServer(rig_server::RigServerArgs),
    /// The controller in real time against a rig over Modbus TCP.
    Run(run::RunArgs),
    /// Write an excitation file: triangle, PRBS or sine (paper defaults).
    Signal(signal::SignalArgs),
    /// Run an excitation file on the virtual rig (or a rig over Modbus TCP) and write the measurement.
    Experiment(experiment::ExperimentArgs),
    /// Identify the inverse hysteresis model (eq. 6) or the linear dynamics (eq. 12).
    Identify(identify::IdentifyArgs),
    /// Section 4: cutoff from the compensation-error spectrum, robust PID under H-infinity constraints.
    Design(design::DesignArgs),
    /// Norms, poles, margins and the sampled-data check of given PID gains (e.g. the paper's).
    Analyze(analyze::AnalyzeArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return output::usage_error(&e),
    };
    let mut out = output::Out::new();
    let o = &mut out;
    let result = match &cli.command {
        Command::Demo(args) => demo::run(args, o),
        Command::Hinf(args) => hinf::run(args, o),
        Command::Simulate(args) => simulate::run(args, o),
        Command::RigServer(args) => rig_server::run(args, o),
        Command::Run(args) => run::run(args, o),
        Command::Signal(args) => signal::run(args, o),
        Command::Experiment(args) => experiment::run(args, o),
        Command::Identify(args) => identify::run(args, o),
        Command::Design(args) => design::run(args, o),
        Command::Analyze(args) => analyze::run(args, o),
    };
    output::finish(out, result)
}
