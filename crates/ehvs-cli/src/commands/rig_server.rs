//! `ehvs rig-server`: the virtual rig as a Modbus TCP server for
//! hardware-in-the-loop runs (`ehvs run --modbus ADDR`). The register map is
//! [`ehvs_runtime::register_map`] (valve command: holding register 0, i16
//! counts over ±10 V; flow: input register 0, i16 counts over the sensor's
//! ±40 L/min; status, 32-bit sample counter, device information), or that
//! of any device profile (`--profile device.toml`: its registers, types,
//! word orders, tables, unit id and scaling), so that `ehvs run --device`
//! can be tried against it. A `protocol = "tcp"` profile is served on
//! `--listen` (its `address` is the client's, not used here); a `protocol =
//! "rtu"` profile is served over Modbus RTU on its own `serial` line (baud,
//! parity and stop bits as written; `--listen` is refused), e.g. one side
//! of a null-modem cable or of a pseudo-terminal pair whose other side the
//! client opens.
//!
//! Safety ([`ehvs_runtime::server`]): a command watchdog (`--watchdog-ms`,
//! default ten rig steps, at least 100 ms; 0: off) applies the profile's
//! safe command when no valid write came within that time; during a session
//! only the connection that wrote first may write (others get exception 06);
//! at most `--max-connections` connections, idle ones closed after 30 s, a
//! begun frame after 500 ms. Every such event is one line on stderr
//! (`rig-server: …`), and so is each connection opened or closed.
//!
//! The rig steps on its own clock every T_s / time-scale of wall time,
//! starting at the first command write, until Ctrl-C or SIGTERM. It listens
//! on loopback (127.0.0.1:5020) unless told otherwise; port 0 picks a free
//! port. The first line of output names the address actually bound:
//! `ehvs rig-server: listening on 127.0.0.1:PORT` (over RTU: `ehvs
//! rig-server: serving Modbus RTU on PATH`).

use std::net::SocketAddr;
use std::time::Duration;

use anyhow::{Result, anyhow, bail};
use clap::Args;
use ehvs::rig::VirtualRig;
use ehvs_runtime::profile::{DeviceProfile, Link, Parity};
use ehvs_runtime::register_map::native_profile;
use ehvs_runtime::rig_model::check_servable;
use ehvs_runtime::server::{
    DEFAULT_LISTEN, DEFAULT_MAX_CONNECTIONS, RigServer, SerialLine, ServerConfig, Watchdog,
};
use ehvs_runtime::stop::{StopFlag, stop_on_signals};

use crate::args::{RigArgs, address, at_least_one, positive};
use crate::output::{Out, outln};

/// Arguments of `ehvs rig-server`.
#[derive(Debug, Args)]
pub struct RigServerArgs {
    /// Address to listen on, IP:PORT (port 0: any free port) [default: 127.0.0.1:5020; not with an RTU profile].
    #[arg(long, value_name = "ADDR", value_parser = address)]
    listen: Option<SocketAddr>,
    #[command(flatten)]
    rig: RigArgs,
    /// Rig seconds per wall second (50: fifty times faster than real time).
    #[arg(long, value_name = "X", default_value_t = 1.0, allow_negative_numbers = true,
          value_parser = positive)]
    time_scale: f64,
    /// Serve through this device profile's register map (device.toml) instead of ehvs's own; protocol = "rtu": over Modbus RTU on its serial line.
    #[arg(long, value_name = "FILE")]
    profile: Option<std::path::PathBuf>,
    /// Command watchdog: no valid command write for this long applies the safe command (0: off) [default: ten rig steps, at least 100 ms].
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u64))]
    watchdog_ms: Option<u64>,
    /// Most connections open at once.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MAX_CONNECTIONS, value_parser = at_least_one::<usize>)]
    max_connections: usize,
}

/// Runs `ehvs rig-server` until Ctrl-C or SIGTERM.
///
/// # Errors
/// A bad flag or file, or a socket that cannot be bound, as one line.
pub fn run(args: &RigServerArgs, out: &mut Out) -> Result<()> {
    let time_scale = args.time_scale;
    let seed = args.rig.seed();
    let config = args.rig.config()?;
    let rig = VirtualRig::new(&config, seed)?;
    check_servable(&rig)?;
    let stop = StopFlag::new();
    stop_on_signals(stop.clone()).map_err(|e| anyhow!("signal handlers: {e}"))?;
    let profile = match &args.profile {
        Some(path) => DeviceProfile::read(path)?,
        None => native_profile(),
    };
    let serial = match &profile.link {
        Link::Rtu(serial) => Some(serial.clone()),
        Link::Tcp { .. } => None,
    };
    if serial.is_some()
        && let Some(listen) = args.listen
    {
        bail!(
            "--listen {listen}: {} is an RTU profile, served on its serial line; drop --listen or use a tcp profile",
            args.profile
                .as_ref()
                .map_or_else(String::new, |p| p.display().to_string())
        );
    }
    let listen = match args.listen {
        Some(a) => a,
        None => address(DEFAULT_LISTEN).map_err(|e| anyhow!("--listen: {e}"))?,
    };
    let watchdog = match args.watchdog_ms {
        None => Watchdog::Auto,
        Some(0) => Watchdog::Off,
        Some(ms) => Watchdog::After(Duration::from_millis(ms)),
    };
    let config = ServerConfig {
        listen,
        time_scale,
        profile,
        watchdog,
        max_connections: args.max_connections,
        ..ServerConfig::default()
    };
    let event = |event| eprintln!("rig-server: {event}");
    let server = match &serial {
        Some(line) => RigServer::start_rtu(rig, &config, SerialLine::Path(line.clone()), event)?,
        None => RigServer::start_with_events(rig, &config, event)?,
    };
    let info = server.device_info();
    match &serial {
        Some(line) => outln!(
            out,
            "ehvs rig-server: serving Modbus RTU on {} ({} baud, parity {}, {} stop bits, unit id {})",
            line.path,
            line.baud,
            match line.parity {
                Parity::None => "none",
                Parity::Even => "even",
                Parity::Odd => "odd",
            },
            line.stop_bits,
            server.profile().unit_id
        ),
        None => outln!(out, "ehvs rig-server: listening on {}", server.local_addr()),
    }
    // Whoever started the server reads the address here; the rest is
    // information, and a closed stdout must not stop the rig.
    out.check()?;
    outln!(
        out,
        "rig: T_s {} s, one step every {} ms of wall time (time scale {time_scale}), seed {seed}; \
         flow full scale ±{} L/min, command ±{} V; starts at the first command write",
        info.rig_ts_s,
        info.tick_s * 1e3,
        info.flow_full_scale_lpm,
        info.command_full_scale_v
    );
    outln!(
        out,
        "map: {}; watchdog {}; at most {} connections",
        args.profile
            .as_ref()
            .map_or_else(|| "ehvs native".to_owned(), |p| p.display().to_string()),
        server
            .watchdog()
            .map_or_else(|| "off".to_owned(), |d| format!("{} ms", d.as_millis())),
        args.max_connections
    );
    while !stop.is_requested() {
        std::thread::sleep(Duration::from_millis(50));
    }
    let scheduling = server.scheduling();
    let stats = server.shutdown();
    outln!(
        out,
        "ehvs rig-server: stopped after {} steps ({} late), {} command writes, {} requests refused \
         ({} writes from a second writer), {} watchdog trips, {} sessions, {} connections \
         ({} refused, {} accept errors); rig clock {}",
        stats.ticks,
        stats.late_ticks,
        stats.writes,
        stats.rejected,
        stats.refused_writes,
        stats.watchdog_trips,
        stats.sessions,
        stats.connections,
        stats.refused_connections,
        stats.accept_errors,
        scheduling.map_or_else(|| "not started".to_owned(), |s| s.to_string())
    );
    Ok(())
}
