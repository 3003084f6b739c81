//! `ehvs device check --device device.toml [--write-safe]`: reads a device
//! once through its profile ([`ehvs_runtime::profile`]) and prints every
//! item raw and scaled, the reading the loop would take, and the profile's
//! scaling at its landmarks (min_v, safe_v, max_v through the rounding of a
//! command and back; the flow at its raw points), so that a profile can be
//! checked against the module's manual before a run. It writes nothing
//! unless given `--write-safe`, which writes the profile's safe command
//! once (and the watchdog register, if the profile has one) and prints what
//! the device confirmed.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use ehvs_runtime::io::Io as _;
use ehvs_runtime::modbus_client::{ModbusConfig, ModbusIo};
use ehvs_runtime::profile::{DeviceProfile, Link};

use crate::output::{Out, outln};

/// Arguments of `ehvs device`.
#[derive(Debug, Args)]
pub struct DeviceArgs {
    #[command(subcommand)]
    command: DeviceCommand,
}

/// The subcommands of `ehvs device`.
#[derive(Debug, Subcommand)]
enum DeviceCommand {
    /// Read the device once through its profile: raw and scaled values, and a check of the scaling.
    Check(CheckArgs),
}

/// Arguments of `ehvs device check`.
#[derive(Debug, Args)]
struct CheckArgs {
    /// Device profile (device.toml).
    #[arg(long, value_name = "FILE")]
    device: PathBuf,
    /// Also write the profile's safe command once (nothing is written without it).
    #[arg(long)]
    write_safe: bool,
}

/// Runs `ehvs device`.
///
/// # Errors
/// A bad profile, a device that cannot be reached or read, a scaling point
/// that does not round-trip, or a safe write that failed, as one line.
pub fn run(args: &DeviceArgs, out: &mut Out) -> Result<()> {
    match &args.command {
        DeviceCommand::Check(a) => check(a, out),
    }
}

fn check(args: &CheckArgs, out: &mut Out) -> Result<()> {
    let profile = DeviceProfile::read(&args.device)?;
    let file = args.device.display().to_string();
    let link = match &profile.link {
        Link::Tcp { address } => format!("Modbus TCP {address}"),
        Link::Rtu(s) => format!(
            "Modbus RTU {} at {} baud, parity {:?}, {} stop bit(s)",
            s.path, s.baud, s.parity, s.stop_bits
        ),
    };
    outln!(
        out,
        "{file}: {link}, unit id {}, timeout {} ms",
        profile.unit_id,
        profile.timeout.as_millis()
    );
    let mut io = ModbusIo::new(ModbusConfig::from_profile(profile.clone()))?;
    io.connect().map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
    if let Some(info) = io.device_info() {
        outln!(
            out,
            "device information: T_s {} s, one step every {} ms of wall time, flow full scale ±{} L/min, command ±{} V",
            info.rig_ts_s,
            info.tick_s * 1e3,
            info.flow_full_scale_lpm,
            info.command_full_scale_v
        );
    }
    let snapshot = io.snapshot().map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
    outln!(
        out,
        "item            table    reg  words            raw             value"
    );
    for item in &snapshot.items {
        let words = item
            .words
            .iter()
            .map(|w| format!("0x{w:04x}"))
            .collect::<Vec<_>>()
            .join(" ");
        let show = |x: Option<f64>| x.map_or_else(|| "-".to_owned(), |x| x.to_string());
        outln!(
            out,
            "{:<15} {:<8} {:>4}  {:<16} {:<15} {} {}",
            item.name,
            item.table.name(),
            item.register,
            if words.is_empty() {
                "(unreadable)".to_owned()
            } else {
                words
            },
            show(item.raw),
            show(item.value),
            if item.value.is_some() { item.unit } else { "" }
        );
    }
    match &snapshot.reading {
        Ok(r) => outln!(
            out,
            "reading: flow {} L/min (raw {}){}{}",
            r.y_lpm,
            r.raw,
            r.sample
                .map_or_else(String::new, |s| format!(", sample {s}")),
            r.applied_v
                .map_or_else(String::new, |v| format!(", applied command {v} V"))
        ),
        Err(e) => outln!(out, "reading: refused by the loop: {e}"),
    }
    outln!(out, "scaling (physical -> raw -> physical):");
    let points = profile.scaling_points();
    for p in &points {
        outln!(
            out,
            "  {:<7} {:<13} {} {} -> {} -> {} {}  {}",
            p.item,
            p.what,
            p.physical,
            p.unit,
            p.raw,
            p.back,
            p.unit,
            if p.ok { "ok" } else { "MISMATCH" }
        );
    }
    if args.write_safe {
        let safe_v = profile.command.safe_v;
        let ack = io
            .write_command(safe_v)
            .map_err(|e| anyhow::anyhow!("{file}: the safe command {safe_v} V: {e}"))?;
        outln!(
            out,
            "wrote the safe command {} V; the device confirmed {}",
            ack.sent_v,
            ack.confirmed_v.map_or_else(
                || "nothing (no echo or read-back)".to_owned(),
                |v| format!("{v} V")
            )
        );
    } else {
        outln!(
            out,
            "nothing written (--write-safe writes the safe command once)"
        );
    }
    io.disconnect();
    if let Some(p) = points.iter().find(|p| !p.ok) {
        bail!(
            "{file}: the {} scaling does not round-trip at {} ({} {} -> {} -> {} {})",
            p.item,
            p.what,
            p.physical,
            p.unit,
            p.raw,
            p.back,
            p.unit
        );
    }
    Ok(())
}
