//! `ehvs run`: the controller in real time against a rig over Modbus TCP
//! (the rig server of `ehvs rig-server`, or any device with its register
//! map), one cycle per sample with absolute deadlines.
//!
//! Each cycle reads the flow, steps the controller (the same core code as
//! `ehvs simulate`, built the same way: the inverse model and PID gains
//! from their files, k_v from the inverse model over 40–60 % of the
//! reference range) and writes the valve command. A failed, timed-out
//! (timeout 0.4 of the wall period) or out-of-range read or write commands
//! the safe value and flags the row; the link is reopened with backoff while
//! the loop keeps its rate. Ctrl-C or SIGTERM ends the run after the current
//! cycle; the safe command is written at every exit. The session is
//! [`ehvs_runtime::session`]'s.
//!
//! `--log` rows: `t,y_d,y,u_ff,u_fb,v,deadline_miss,io_error,safe`, one per
//! cycle, written as the run goes ([`ehvs_runtime::log`]). At the end it
//! prints the cycle start jitter (p50, p99, max), deadline misses, I/O
//! errors, sample slips and the tracking metrics of `ehvs simulate`.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use ehvs::data::inverse_file::read_inverse_file;
use ehvs::data::pid_file::read_pid_file;
use ehvs::signal::min_max;
use ehvs::sim::{ControllerSpec, Metrics, MetricsConfig, Scenario, Series, sample_reference};
use ehvs_runtime::register_map::COMMAND_FULL_SCALE_V;
use ehvs_runtime::session::SessionReport;

use crate::args::{
    IntegratorArg, RealtimeArgs, ReferenceArgs, address, reference_error, structure,
};
use crate::output::{Out, outln};
use crate::realtime::run_session;
use crate::view::metrics::print_metrics;

/// Arguments of `ehvs run`.
#[derive(Debug, Args)]
#[command(mut_arg("ts", |a| a.help("Sample time, s [default: 0.1]")))]
pub struct RunArgs {
    /// Modbus TCP address of the rig, IP:PORT (e.g. 127.0.0.1:5020).
    #[arg(long, value_name = "ADDR", value_parser = address)]
    modbus: SocketAddr,
    /// Inverse model (inverse.toml).
    #[arg(long, value_name = "FILE")]
    inverse: PathBuf,
    /// PID gains (pid.toml).
    #[arg(long, value_name = "FILE")]
    pid: PathBuf,
    /// Controller structure: ff, fb, cascade or parallel.
    #[arg(long, value_name = "KIND", default_value = "parallel")]
    structure: String,
    /// Discretisation of the PID's integral: tustin, backward-euler or forward-euler.
    #[arg(long, value_enum, default_value_t = IntegratorArg::Tustin)]
    integrator: IntegratorArg,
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
        .input("--reference", &args.reference.reference)
        .log("--log", &args.realtime.log, args.realtime.force)
        .check()?;
    let structure = structure(&args.structure)?;
    let default = Scenario::section5_tracking();
    let spec = args
        .reference
        .reference
        .clone()
        .unwrap_or(ehvs::signal::ReferenceSpec::Signal(default.reference));
    let reference = sample_reference(
        &spec,
        args.reference.ts,
        args.reference.duration,
        (default.ts_s, default.duration_s),
    )
    .map_err(reference_error)?;
    let (y_d, ts) = (reference.y_d_lpm, reference.ts_s);
    let spec = ControllerSpec {
        structure,
        inverse: read_inverse_file(&args.inverse)?,
        gains: read_pid_file(&args.pid)?,
        integrator: args.integrator.into(),
        kv_v_per_lpm: None,
    };
    let (mut controller, _kv) = spec
        .build(ts, COMMAND_FULL_SCALE_V, min_max(&y_d))
        .with_context(|| {
            format!(
                "--inverse {}, --pid {}",
                args.inverse.display(),
                args.pid.display()
            )
        })?;
    run_session(
        args.modbus,
        ts,
        &args.realtime,
        &mut controller,
        &y_d,
        |report| print_summary(out, report),
    )?;
    Ok(())
}

fn print_summary(out: &mut Out, r: &SessionReport) {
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
        if report.stopped {
            ", stopped by signal"
        } else {
            ""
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
        }
        Err(e) => outln!(out, "metrics: none ({e})"),
    }
}
