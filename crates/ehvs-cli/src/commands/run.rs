//! `ehvs run`: the controller in real time against a rig over Modbus TCP
//! or RTU, one cycle per sample with absolute deadlines: `--modbus
//! HOST:PORT` for ehvs's own register map (the rig server of `ehvs
//! rig-server`), `--device device.toml` for any device through its profile
//! ([`ehvs_runtime::profile`]).
//!
//! Each cycle reads the flow, steps the controller (the same core code as
//! `ehvs simulate`, built the same way: the inverse model and the
//! controller file (`design pid --out controller.toml`; a pid.toml with
//! only kp/ki/kd reads as one), k_v given by `--kv`, the file, or the
//! inverse model's mean slope along the reference) and writes the valve
//! command, limited to the device's `[min_v, max_v]` (the profile's; ±10 V
//! for ehvs's map: the actuator range, which the anti-windup knows). A controller file designed for another sample time is refused. A failed, timed-out
//! (timeout: the profile's, at most 0.4 of the wall period) or
//! out-of-range read or write commands the safe value and flags the row;
//! the link is reopened with backoff while the loop keeps its rate. Ctrl-C
//! or SIGTERM ends the run after the current cycle; the safe command is
//! written at every exit, whatever happened to stdout. The session is
//! [`ehvs_runtime::session`]'s; the exit statuses, limits, progress line
//! and live view (`--dashboard`) are [`crate::realtime`]'s. `run` has no
//! fault or slip limit unless given one.
//!
//! `--log` rows: `t,y_d,y,u_ff,u_fb,v,v_confirmed,deadline_miss,io_error,safe,slip`,
//! one per cycle, written as the run goes ([`ehvs_runtime::log`]). At the
//! end it prints the cycle start jitter (p50, p99, max), deadline misses,
//! I/O errors, sample slips and the tracking metrics of `ehvs simulate`.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use ehvs::core::inverse::InversePiParams;
use ehvs::core::structure::StructureKind;
use ehvs::data::controller_file::ControllerFile;
use ehvs::data::toml::Artefact;
use ehvs::sim::{ControllerSpec, Metrics, MetricsConfig, Scenario, Series, sample_reference};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::session::SessionReport;
use ehvs_runtime::stop::StopCause;

use crate::args::{
    IntegratorArg, RealtimeArgs, ReferenceArgs, host_port, positive, reference_error, structure,
};
use crate::output::{Out, outln};
use crate::realtime::{Limits, LiveInfo, Plan, Target, run_session};
use crate::view::metrics::print_metrics;

/// Arguments of `ehvs run`.
#[derive(Debug, Args)]
#[command(
    mut_arg("ts", |a| a.help("Sample time, s [default: 0.1]")),
    mut_arg("max_faults", |a| a.help("Stop (exit status 3) once more than N cycles faulted [default: no limit]")),
    mut_arg("max_slips", |a| a.help("Stop (exit status 3) once more than N sample slips were seen [default: no limit]")),
    after_help = "Exit status: 0 completed; 130 / 143 stopped by SIGINT / SIGTERM after the safe command; \
                  2 bad input, an unreachable device, a timing mismatch or a safe command not written at exit; \
                  3 over --max-faults / --max-slips.",
)]
pub struct RunArgs {
    /// Modbus TCP address of a rig with ehvs's register map, HOST:PORT (e.g. 127.0.0.1:5020).
    #[arg(long, value_name = "ADDR", value_parser = host_port, required_unless_present = "device")]
    modbus: Option<String>,
    /// Inverse model (inverse.toml).
    #[arg(long, value_name = "FILE")]
    inverse: PathBuf,
    /// The controller (controller.toml of `design pid --out`, or a pid.toml with kp, ki, kd).
    #[arg(long, value_name = "FILE")]
    pid: PathBuf,
    /// Controller structure: ff, fb, cascade or parallel [default: the file's, else parallel].
    #[arg(long, value_name = "KIND")]
    structure: Option<String>,
    /// Discretisation of the PID's integral: tustin, backward-euler or forward-euler [default: the file's, else tustin].
    #[arg(long, value_enum)]
    integrator: Option<IntegratorArg>,
    /// k_v, V per L/min [default: the file's, else the inverse model's mean slope along the reference].
    #[arg(long, value_name = "V_PER_LPM", value_parser = positive)]
    kv: Option<f64>,
    #[command(flatten)]
    reference: ReferenceArgs,
    #[command(flatten)]
    realtime: RealtimeArgs,
}

/// Runs `ehvs run`.
///
/// # Errors
/// A bad flag or file, a rig that cannot be reached at start, a log that
/// cannot be written, or a safe command that could not be written at exit,
/// as one line.
pub fn run(args: &RunArgs, out: &mut Out) -> Result<()> {
    crate::paths::Files::new()
        .input("--inverse", &args.inverse)
        .input("--pid", &args.pid)
        .input("--device", &args.realtime.device)
        .input("--reference", &args.reference.reference)
        .log("--log", &args.realtime.log, args.realtime.force)
        .check()?;
    let file = ControllerFile::read(&args.pid)?;
    let pid_name = args.pid.display();
    let default = Scenario::section5_tracking();
    let spec = args
        .reference
        .reference
        .clone()
        .unwrap_or(ehvs::signal::ReferenceSpec::Signal(default.reference));
    let reference = sample_reference(
        &spec,
        args.reference.ts.or(file.ts_s),
        args.reference.duration,
        (default.ts_s, default.duration_s),
    )
    .map_err(reference_error)?;
    let (y_d, ts) = (reference.y_d_lpm, reference.ts_s);
    if let Some(file_ts) = file.ts_s
        && (ts - file_ts).abs() > 1e-9 * file_ts
    {
        bail!(
            "--ts {ts}: {pid_name} was designed and certified for ts_s = {file_ts} s; \
             run it at that sample time, or design for {ts} s (ehvs design pid --ts {ts})"
        );
    }
    let mut spec = ControllerSpec {
        inverse: InversePiParams::read(&args.inverse)?,
        ..ControllerSpec::section5(StructureKind::Parallel)
    }
    .with_file(&file)
    .with_context(|| format!("{pid_name}"))?;
    if let Some(s) = &args.structure {
        spec.structure = structure(s)?;
    }
    if let Some(i) = args.integrator {
        spec.integrator = i.into();
    }
    if let Some(kv) = args.kv {
        spec.kv_v_per_lpm = Some(kv);
    }
    let profile = match &args.realtime.device {
        Some(path) => Some((path, DeviceProfile::read(path)?)),
        None => None,
    };
    let target = match (&args.modbus, &profile) {
        (_, Some((path, profile))) => Target::Device(path, profile),
        (Some(addr), None) => Target::Modbus(addr),
        (None, None) => anyhow::bail!("give the rig: --modbus ADDR or --device FILE"),
    };
    // Commands are limited to the device's [min_v, max_v] (the actuator and
    // the anti-windup), not faulted beyond it.
    let (min_v, max_v) = target.command_range_v();
    let (mut controller, kv) = spec
        .build_in_range(ts, min_v, max_v, &y_d)
        .with_context(|| format!("--inverse {}, --pid {pid_name}", args.inverse.display()))?;
    let structure_name = spec.structure.as_str();
    let live = LiveInfo {
        title: format!("ehvs run: {structure_name} controller"),
        controller: serde_json::json!({
            "structure": structure_name,
            "integrator": format!("{:?}", spec.integrator),
            "kv_v_per_lpm": kv,
            "certificate": file.certificate,
            "pid": spec.gains,
            "pid_file": args.pid.display().to_string(),
            "inverse": spec.inverse,
            "inverse_file": args.inverse.display().to_string(),
        }),
    };
    let limits = Limits {
        max_faults: None,
        max_slips: None,
    };
    let plan = Plan {
        target,
        ts_s: ts,
        flags: &args.realtime,
        limits,
        live,
    };
    run_session(plan, &mut controller, &y_d, |report| {
        print_summary(out, report)
    })?;
    Ok(())
}

/// Prints the summary; the tracking metrics for the live view.
fn print_summary(out: &mut Out, r: &SessionReport) -> serde_json::Value {
    let (report, config, recorder) = (&r.loop_report, &r.config, &r.tracking);
    let us = |s: f64| s * 1e6;
    outln!(
        out,
        "ehvs run: {} of {} cycles, period {} ms (T_s {} s, time scale {}){}",
        report.cycles,
        report.planned,
        report.period_s * 1e3,
        config.ts_s,
        config.time_scale,
        match r.stop {
            Some(StopCause::Interrupt) => ", stopped by SIGINT",
            Some(StopCause::Terminate) => ", stopped by SIGTERM",
            Some(StopCause::Requested) => ", stopped at the fault or slip limit",
            None => "",
        }
    );
    let q = report.start_error_s;
    outln!(
        out,
        "cycle start error: p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        us(q.p50),
        us(q.p99),
        us(q.max)
    );
    let b = report.busy_s;
    outln!(
        out,
        "busy (read, compute, write): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        us(b.p50),
        us(b.p99),
        us(b.max)
    );
    outln!(out, "scheduling: {}", report.scheduling);
    outln!(out, "deadline misses: {}", report.deadline_misses);
    outln!(
        out,
        "io errors: {} cycles (safe {}, reconnects {}, failed connects {})",
        report.io_error_cycles,
        report.safe_cycles,
        report.reconnects,
        report.failed_connects
    );
    if let Some(e) = &report.first_error {
        outln!(out, "first io error: {e}");
    }
    outln!(out, "sample slips: {}", report.sample_slips);
    outln!(
        out,
        "final safe command: {}",
        if report.final_safe_written {
            "written"
        } else {
            "NOT written"
        }
    );
    let series = Series {
        ts_s: config.ts_s,
        y_d_lpm: recorder.y_d_lpm(),
        y_lpm: recorder.y_lpm(),
        v_v: recorder.v_v(),
        branch: recorder.branch(),
        saturated: recorder.saturated(),
        y_true_lpm: None,
    };
    match Metrics::compute(&series, &MetricsConfig::default()) {
        Ok(m) => {
            outln!(
                out,
                "metrics over {} cycles with a valid reading:",
                recorder.len()
            );
            print_metrics(out, &m);
            serde_json::to_value(m).unwrap_or(serde_json::Value::Null)
        }
        Err(e) => {
            outln!(out, "metrics: none ({e})");
            serde_json::json!({ "none": e.to_string() })
        }
    }
}
