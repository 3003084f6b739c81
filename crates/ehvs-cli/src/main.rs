//! `ehvs`: the command-line program. One module per subcommand
//! ([`commands`]), each thin over the `ehvs` library; the argument groups
//! they share ([`args`]); one stdout sink and one JSON path ([`output`]).
//! Every error is printed as one line on stderr and exits with status 2.

use std::process::ExitCode;

use clap::{CommandFactory as _, Parser, Subcommand};

mod args;
mod commands;
mod format;
mod json_input;
mod output;
mod paths;
mod realtime;
mod view;

use commands::{
    analyze, completions, demo, design, device, experiment, hinf, identify, man, rig_server, run,
    signal, simulate, validate,
};

/// The workflow, under the top-level help.
const WORKFLOW: &str = "\
Workflow: excite the valve (signal, experiment), identify its hysteresis and dynamics (identify),
design the cutoff and the PID (design, analyze), then run the loop (simulate, or run on a rig).

`ehvs demo` does it all on the virtual rig; `ehvs <command> --help` shows each command's example.";

/// Precise flow control of electro-hydraulic valve systems.
#[derive(Debug, Parser)]
#[command(
    name = "ehvs",
    version,
    about = "Precise flow control of electro-hydraulic valve systems: identify, design, run",
    long_about = None,
    after_help = WORKFLOW
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
enum Command {
    /// The paper end to end on the virtual rig: an HTML report of every figure and a paper-vs-run table.
    #[command(after_help = "Example: ehvs demo --quick --out ehvs-report")]
    Demo(demo::DemoArgs),
    /// H-infinity norm and peak frequency of a transfer function or state-space system.
    #[command(after_help = "Example: ehvs hinf --num 1 2 --den 1 3 2")]
    Hinf(hinf::HinfArgs),
    /// Closed-loop run of a controller structure on the virtual rig (Section 5).
    #[command(after_help = "Example: ehvs simulate --inverse inverse.toml --pid pid.toml --json")]
    Simulate(simulate::SimulateArgs),
    /// The virtual rig as a Modbus TCP server, on its own clock (hardware in the loop).
    #[command(after_help = "Example: ehvs rig-server --listen 127.0.0.1:5020")]
    RigServer(rig_server::RigServerArgs),
    /// The controller in real time against a rig over Modbus TCP or RTU (--modbus or --device).
    #[command(
        after_help = "Example: ehvs run --modbus 127.0.0.1:5020 --inverse inverse.toml --pid controller.toml --log run.csv"
    )]
    Run(run::RunArgs),
    /// Check a device profile against its device: read once, raw and scaled values.
    Device(device::DeviceArgs),
    /// Write an excitation file: triangle, PRBS or sine (paper defaults).
    #[command(after_help = "Example: ehvs signal triangle --out tri.csv")]
    Signal(signal::SignalArgs),
    /// Run an excitation file on the virtual rig (or a rig over Modbus TCP) and write the measurement.
    #[command(after_help = "Example: ehvs experiment --signal tri.csv --out tri_run.csv")]
    Experiment(experiment::ExperimentArgs),
    /// Identify the inverse hysteresis model (eq. 6) or the linear dynamics (eq. 12).
    #[command(
        after_help = "Example: ehvs identify hysteresis --data tri_run.csv --out inverse.toml"
    )]
    Identify(identify::IdentifyArgs),
    /// Validate identified models on records: NRMSE fit and residual tests (dynamics), eq. (6) error (hysteresis).
    Validate(validate::ValidateArgs),
    /// Section 4: cutoff from the compensation-error spectrum, robust PID under H-infinity constraints.
    #[command(after_help = "Example: ehvs design pid --plant plant.toml --out pid.toml")]
    Design(design::DesignArgs),
    /// Norms, poles, margins and the sampled-data check of given PID gains (e.g. the paper's).
    #[command(after_help = "Example: ehvs analyze --kp 0.01153700 --ki 3.67703857 --kd 0.00000918")]
    Analyze(analyze::AnalyzeArgs),
    /// Shell completion script on stdout (bash, elvish, fish, powershell, zsh).
    #[command(
        after_help = "Example: ehvs completions bash > ~/.local/share/bash-completion/completions/ehvs"
    )]
    Completions(completions::CompletionsArgs),
    /// The manual page (roff) on stdout, or one page per command into a folder.
    #[command(after_help = "Example: ehvs man --dir man/man1")]
    Man(man::ManArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let args: Vec<String> = std::env::args().skip(1).collect();
            let path = output::command_path(&Cli::command(), &args);
            return output::usage_error(&e, &path);
        }
    };
    let mut out = output::Out::new();
    let o = &mut out;
    let result = match &cli.command {
        Command::Demo(args) => demo::run(args, o),
        Command::Hinf(args) => hinf::run(args, o),
        Command::Simulate(args) => simulate::run(args, o),
        Command::RigServer(args) => rig_server::run(args, o),
        Command::Run(args) => run::run(args, o),
        Command::Device(args) => device::run(args, o),
        Command::Signal(args) => signal::run(args, o),
        Command::Experiment(args) => experiment::run(args, o),
        Command::Identify(args) => identify::run(args, o),
        Command::Validate(args) => validate::run(args, o),
        Command::Design(args) => design::run(args, o),
        Command::Analyze(args) => analyze::run(args, o),
        Command::Completions(args) => completions::run(args, &mut Cli::command(), o),
        Command::Man(args) => man::run(args, Cli::command(), o),
    };
    output::finish(out, result)
}
