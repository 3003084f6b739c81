//! `ehvs experiment --signal FILE.csv --out run.csv`: runs an excitation
//! file of `ehvs signal` on the virtual rig and writes what a rig's logger
//! would: the excitation and the measured flow, in the data format that
//! `ehvs identify` and `ehvs design cutoff` read.
//!
//! The signal column decides the experiment:
//!
//! | column | experiment | paper | output columns |
//! |---|---|---|---|
//! | `v`, valve voltage (V) | open loop: v drives the valve | Section 2.2 triangle (eq. 6) | `t,v,y` |
//! | `r`, flow reference (L/min) | the compensated valve: v = Φ̂⁻¹\[r\] (`--inverse`) | Section 3 PRBS (eq. 12), Section 4 sine (Figure 12) | `t,r,v,y` |
//!
//! `y` is the flow as the rig's sensor reads it (noise, 16-bit ADC), `v`
//! the command sent to the valve. The file's sample time becomes the rig's;
//! `--seed` seeds every noise source (one seed per repetition gives the
//! paper's repeated PRBS runs).
//!
//! With `--modbus ADDR` (ehvs's own register map) or `--device
//! device.toml` (any device through its profile) the experiment runs in
//! real time against that rig instead (the loop of `ehvs run`, row k
//! reading y(k) and writing v(k), as on the virtual rig). A cycle that
//! faulted has no reading and a slipped sample is not the rig's next one,
//! so the limits are strict by default (`--max-faults 0 --max-slips 0`):
//! the first fault or slip stops the run after the safe command, writes no
//! output file (its `--log` keeps every cycle) and exits with status 3
//! ([`crate::realtime`]).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use clap::Args;
use ehvs::core::inverse::InversePiParams;
use ehvs::core::structure::{ControlOutput, Controller};
use ehvs::data::csv::{ColumnSpec, read_measurement, write_csv};
use ehvs::data::toml::Artefact;
use ehvs::rig::{RigConfig, default_inverse};
use ehvs::signal::min_max;
use ehvs::sim::{ControllerSpec, Excitation, SimError, check_commands, run_experiment};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::register_map::COMMAND_FULL_SCALE_V;
use serde::Serialize;

use crate::args::{RealtimeArgs, RigArgs, host_port, non_negative};
use crate::output::{Layout, Out, Status, outln};
use crate::realtime::{Limits, LiveInfo, Plan, Target, run_session};

/// Arguments of `ehvs experiment`.
#[derive(Debug, Args)]
#[command(
    mut_arg("time_scale", |a| a.help("With --modbus: rig seconds per wall second; must match the rig server's [default: 1]")),
    mut_arg("safe_v", |a| a.help("With --modbus: valve command on a fault and at exit, V [default: the profile's safe_v; 0 with --modbus]")),
    mut_arg("log", |a| a.help("With --modbus: one CSV row per cycle (as `ehvs run --log`)")),
    mut_arg("max_faults", |a| a.help("With --modbus: stop (exit status 3) once more than N cycles faulted [default: 0]")),
    mut_arg("max_slips", |a| a.help("With --modbus: stop (exit status 3) once more than N sample slips were seen [default: 0]")),
)]
pub struct ExperimentArgs {
    /// Excitation CSV (from `ehvs signal`): columns t and either v (valve
    /// voltage, V: open loop) or r (flow reference, L/min: through the
    /// inverse model).
    #[arg(long, value_name = "FILE")]
    signal: PathBuf,
    /// Output CSV: t, v, y (open loop) or t, r, v, y (written atomically).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    #[command(flatten)]
    rig: RigArgs,
    /// Inverse model of an r experiment (inverse.toml); default: the
    /// built-in rig's own.
    #[arg(long, value_name = "FILE")]
    inverse: Option<PathBuf>,
    /// Standard deviation of the sensor's white noise, L/min [default: the rig's, 0.05].
    #[arg(long, value_name = "LPM", allow_negative_numbers = true, value_parser = non_negative)]
    noise_std: Option<f64>,
    /// Run against the rig with ehvs's register map at this Modbus TCP
    /// address (HOST:PORT) in real time instead of on the virtual rig.
    #[arg(long, value_name = "ADDR", value_parser = host_port)]
    modbus: Option<String>,
    #[command(flatten)]
    realtime: RealtimeArgs,
    /// Print a JSON summary instead of text.
    #[arg(long)]
    json: bool,
}

/// The valve command straight from the signal: the open-loop "controller"
/// of a `v` experiment against a real rig (the loop's reference is the
/// command in V, checked within the actuator range beforehand).
struct OpenLoop;

impl Controller for OpenLoop {
    fn step(&mut self, v_v: f64, _y_meas_lpm: f64) -> ControlOutput {
        ControlOutput {
            v: v_v,
            u_ff: v_v,
            u_fb: 0.0,
            branch: None,
            saturated: false,
            input_fault: false,
        }
    }

    fn reset(&mut self) {}
}

/// Where the experiment runs.
enum Rig {
    /// The virtual rig with this configuration.
    Virtual(Box<RigConfig>),
    /// The rig with ehvs's map at this Modbus TCP address.
    Modbus(String),
    /// The device of this profile, read from this file.
    Device(PathBuf, Box<DeviceProfile>),
}

/// Which experiment a signal file asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Column `v`: the valve alone.
    OpenLoop,
    /// Column `r`: the valve behind Φ̂⁻¹.
    Compensated,
}

impl Mode {
    fn column(self) -> &'static str {
        match self {
            Self::OpenLoop => "v",
            Self::Compensated => "r",
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::OpenLoop => "open-loop",
            Self::Compensated => "compensated",
        }
    }
}

/// Runs `ehvs experiment`.
///
/// # Errors
/// Any bad file, flag value or run, as one line.
pub fn run(args: &ExperimentArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--signal", &args.signal)
        .input("--rig", &args.rig.rig)
        .input("--inverse", &args.inverse)
        .output("--out", &args.out)
        .log("--log", &args.realtime.log, args.realtime.force)
        .clean_on_signals(args.modbus.is_none())
        .check()?;
    let seed = args.rig.seed();
    let signal = read_measurement(&args.signal, &ColumnSpec::new().keep_all_columns())?;
    let name = args.signal.display();
    let mode = match (signal.column("v"), signal.column("r")) {
        (Some(_), None) => Mode::OpenLoop,
        (None, Some(_)) => Mode::Compensated,
        (Some(_), Some(_)) => bail!(
            "{name}: has both a column 'v' (valve voltage) and a column 'r' (flow reference); keep the one to apply"
        ),
        (None, None) => bail!(
            "{name}: no column 'v' (valve voltage, open loop) or 'r' (flow reference, through the inverse model); columns found: {}",
            signal
                .table()
                .names()
                .iter()
                .map(|c| format!("'{c}'"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    if mode == Mode::OpenLoop && args.inverse.is_some() {
        bail!("--inverse applies to an r (flow reference) signal; {name} holds a valve voltage v");
    }
    let x = signal
        .column(mode.column())
        .ok_or_else(|| anyhow!("{name}: column {}", mode.column()))?;

    // The flags that do not apply to the rig chosen are refused first.
    let realtime = args
        .modbus
        .as_ref()
        .map(|a| format!("the device at {a}"))
        .or_else(|| {
            args.realtime
                .device
                .as_ref()
                .map(|p| format!("the device of {}", p.display()))
        });
    let rig = match realtime {
        Some(place) => {
            refuse(
                [
                    ("--rig", args.rig.rig.is_some()),
                    ("--seed", args.rig.seed.is_some()),
                    ("--noise-std", args.noise_std.is_some()),
                ],
                |flag| format!("{flag} applies to the virtual rig; the rig is {place}"),
            )?;
            match (&args.modbus, &args.realtime.device) {
                (_, Some(path)) => Rig::Device(path.clone(), Box::new(DeviceProfile::read(path)?)),
                (Some(addr), None) => Rig::Modbus(addr.clone()),
                (None, None) => unreachable!("a real-time rig has --modbus or --device"),
            }
        }
        None => {
            let rt = &args.realtime;
            refuse(
                [
                    ("--time-scale", rt.time_scale.is_some()),
                    ("--safe-v", rt.safe_v.is_some()),
                    ("--log", rt.log.is_some()),
                    ("--max-faults", rt.max_faults.is_some()),
                    ("--max-slips", rt.max_slips.is_some()),
                    ("--dashboard", rt.dashboard.is_some()),
                ],
                |flag| format!("{flag} applies to a real-time run (--modbus or --device)"),
            )?;
            let mut rig = args.rig.config()?;
            rig.ts_s = signal.ts_s();
            if let Some(sigma) = args.noise_std {
                rig.sensor.noise_std_lpm = sigma;
            }
            Rig::Virtual(Box::new(rig))
        }
    };
    let full_scale_v = match &rig {
        Rig::Virtual(r) => r.actuator.full_scale_v,
        Rig::Modbus(_) => COMMAND_FULL_SCALE_V,
        Rig::Device(path, profile) => {
            if mode == Mode::OpenLoop {
                check_device_range(x, signal.t_s(), path, profile, &name.to_string())?;
            }
            COMMAND_FULL_SCALE_V
        }
    };
    if mode == Mode::OpenLoop
        && let Err(e) = check_commands(x, full_scale_v)
    {
        match e {
            SimError::CommandOutOfRange {
                sample,
                v_v,
                full_scale_v,
            } => bail!(
                "{name}: v = {v_v} V at t = {} s (sample {sample}) is outside the actuator range ±{full_scale_v} V",
                signal.t_s()[sample]
            ),
            e => bail!("{name}: {e}"),
        }
    }
    let inverse = match &args.inverse {
        Some(path) => InversePiParams::read(path)?,
        None => default_inverse(),
    };
    let run = Run {
        args,
        mode,
        x,
        ts_s: signal.ts_s(),
        inverse,
    };
    let ts_s = run.ts_s;
    let Measured {
        v,
        y,
        place,
        noise_std_lpm,
    } = match &rig {
        Rig::Virtual(rig) => run.on_virtual_rig(rig, seed)?,
        Rig::Modbus(addr) => run.on_device(Target::Modbus(addr))?,
        Rig::Device(path, profile) => run.on_device(Target::Device(path, profile))?,
    };
    let t = signal.t_s();
    match mode {
        Mode::OpenLoop => write_csv(&args.out, &[("t", t), ("v", &v), ("y", &y)])?,
        Mode::Compensated => write_csv(&args.out, &[("t", t), ("r", x), ("v", &v), ("y", &y)])?,
    }

    let (y_lo, y_hi) = min_max(&y);
    if args.json {
        let doc = ExperimentJson {
            out: args.out.display().to_string(),
            experiment: mode.name(),
            rig: match &rig {
                Rig::Virtual(_) => "virtual",
                Rig::Modbus(_) => "modbus",
                Rig::Device(..) => "device",
            },
            samples: y.len(),
            ts_s,
            seed: matches!(rig, Rig::Virtual(_)).then_some(seed),
            noise_std_lpm,
            y_min_lpm: y_lo,
            y_max_lpm: y_hi,
        };
        out.json(&doc, Layout::Line)?;
    } else {
        outln!(
            out,
            "wrote {}: {} experiment on {place}, {} samples at {ts_s} s, y in [{y_lo:.4}, {y_hi:.4}] L/min",
            args.out.display(),
            mode.name(),
            y.len(),
        );
    }
    Ok(())
}

/// The JSON summary of `ehvs experiment`.
#[derive(Debug, Serialize)]
struct ExperimentJson {
    out: String,
    experiment: &'static str,
    rig: &'static str,
    samples: usize,
    ts_s: f64,
    seed: Option<u64>,
    noise_std_lpm: Option<f64>,
    y_min_lpm: f64,
    y_max_lpm: f64,
}

/// Fails on the first command of `v` outside the profile's `[min_v, max_v]`.
fn check_device_range(
    v: &[f64],
    t: &[f64],
    path: &Path,
    profile: &DeviceProfile,
    name: &str,
) -> Result<()> {
    let c = &profile.command;
    match v.iter().position(|&x| !(x >= c.min_v && x <= c.max_v)) {
        Some(k) => bail!(
            "{name}: v = {} V at t = {} s (sample {k}) is outside the command range [{}, {}] V of {}",
            v[k],
            t[k],
            c.min_v,
            c.max_v,
            path.display()
        ),
        None => Ok(()),
    }
}

/// Fails, naming it, on the first of `flags` that was given.
fn refuse<const N: usize>(flags: [(&str, bool); N], why: impl Fn(&str) -> String) -> Result<()> {
    match flags.iter().find(|(_, given)| *given) {
        Some((flag, _)) => bail!(why(flag)),
        None => Ok(()),
    }
}

/// What an experiment measured.
struct Measured {
    /// The command sent, V.
    v: Vec<f64>,
    /// The flow read, L/min.
    y: Vec<f64>,
    /// Where it ran, for the summary line.
    place: String,
    /// The virtual rig's sensor noise, L/min.
    noise_std_lpm: Option<f64>,
}

/// One experiment to run: the signal `x` (V or L/min by `mode`).
struct Run<'a> {
    args: &'a ExperimentArgs,
    mode: Mode,
    x: &'a [f64],
    ts_s: f64,
    /// The inverse model of a flow (`r`) experiment.
    inverse: InversePiParams,
}

impl Run<'_> {
    /// On the virtual rig `rig`, noise seed `seed`.
    fn on_virtual_rig(&self, rig: &RigConfig, seed: u64) -> Result<Measured> {
        let x = self.x;
        let excitation = match self.mode {
            Mode::OpenLoop => Excitation::Voltage(x),
            Mode::Compensated => Excitation::Flow {
                r_lpm: x,
                inverse: &self.inverse,
            },
        };
        let run = run_experiment(excitation, rig, seed)?;
        let place = format!(
            "the virtual rig, seed {seed}, noise σ {} L/min",
            rig.sensor.noise_std_lpm
        );
        Ok(Measured {
            v: run.v_v,
            y: run.y_lpm,
            place,
            noise_std_lpm: Some(rig.sensor.noise_std_lpm),
        })
    }

    /// In real time against the rig of `target`.
    fn on_device(&self, target: Target<'_>) -> Result<Measured> {
        let (args, x) = (self.args, self.x);
        let rt = &args.realtime;
        let strict = Limits {
            max_faults: Some(0),
            max_slips: Some(0),
        };
        let live = |what: &str, controller| LiveInfo {
            title: format!("ehvs experiment: {what} {}", args.signal.display()),
            controller,
        };
        let name = match target {
            Target::Modbus(addr) => addr.to_owned(),
            Target::Device(path, _) => path.display().to_string(),
        };
        let log_note = rt.log.as_ref().map_or_else(String::new, |p| {
            format!(" (every cycle is in {})", p.display())
        });
        let not_written = |e: anyhow::Error| match e.downcast::<Status>() {
            Ok(s) => Status {
                code: s.code,
                message: format!(
                    "{}; {} not written{log_note}",
                    s.message,
                    args.out.display()
                ),
            }
            .into(),
            Err(e) => e,
        };
        let plan = |live| Plan {
            target,
            ts_s: self.ts_s,
            flags: rt,
            limits: strict,
            live,
        };
        let session = match self.mode {
            Mode::OpenLoop => {
                let info = live("open loop", serde_json::json!({"open_loop": true}));
                run_session(plan(info), &mut OpenLoop, x, |_| serde_json::Value::Null)
                    .map_err(not_written)?
            }
            Mode::Compensated => {
                // Φ̂⁻¹[r] limited to the device's [min_v, max_v].
                let spec = ControllerSpec::feedforward(self.inverse);
                let (min_v, max_v) = target.command_range_v();
                let (mut c, _) = spec
                    .build_in_range(self.ts_s, min_v, max_v, x)
                    .map_err(|e| anyhow!(e).context("--inverse"))?;
                let info = live(
                    "compensated",
                    serde_json::json!({"structure": "ff", "inverse": self.inverse}),
                );
                run_session(plan(info), &mut c, x, |_| serde_json::Value::Null)
                    .map_err(not_written)?
            }
        };
        let (report, recorder) = (&session.loop_report, &session.tracking);
        let bad = report.io_error_cycles;
        if bad > 0 || report.stopped || recorder.len() != x.len() {
            // Faults within a --max-faults above 0: no reading for them.
            return Err(Status {
                code: 3,
                message: format!(
                    "{name}: the measurement is incomplete ({} of {} cycles run, {bad} faulted); {} not written{log_note}",
                    report.cycles,
                    report.planned,
                    args.out.display(),
                ),
            }
            .into());
        }
        let place = format!(
            "{name} in real time ({} deadline misses, {} sample slips)",
            report.deadline_misses, report.sample_slips
        );
        Ok(Measured {
            v: recorder.v_v().to_vec(),
            y: recorder.y_lpm().to_vec(),
            place,
            noise_std_lpm: None,
        })
    }
}
