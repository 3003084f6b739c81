//! A real-time session of `ehvs run` and `ehvs experiment --modbus|--device`:
//! the session of [`ehvs_runtime::session`] built from the shared flags
//! (`--modbus ADDR` for ehvs's own map, `--device FILE` for any profile),
//! the fault and slip limits, the live progress line on a terminal, the live
//! view of `--dashboard`, the summary of a run however it ended, and the
//! exit status that says how it ended:
//!
//! | status | the run |
//! |---|---|
//! | 0 | completed (faults and slips within the limits) |
//! | 130 / 143 | stopped by SIGINT / SIGTERM, after the safe command was written |
//! | 2 | bad input, a device that cannot be reached or whose timing is not the loop's, or the safe command could not be written at exit |
//! | 3 | stopped at once when the faulted cycles or the sample slips went above `--max-faults` / `--max-slips` (after the safe command) |

use std::io::IsTerminal as _;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use anyhow::{Context as _, Result};
use ehvs::core::structure::Controller;
use ehvs_live::{Dashboard, DashboardConfig, LiveRecord, Publisher};
use ehvs_runtime::control_loop::{CycleObserver, CycleRecord};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::register_map::native_profile;
use ehvs_runtime::session::{Session, SessionReport};
use ehvs_runtime::stop::{StopCause, StopFlag};

use crate::args::RealtimeArgs;
use crate::output::Status;

/// The device a real-time run talks to.
#[derive(Debug, Clone, Copy)]
pub enum Target<'a> {
    /// ehvs's own register map at `HOST:PORT` (`--modbus`).
    Modbus(&'a str),
    /// The device of a profile (`--device`), as read from that file.
    Device(&'a Path, &'a DeviceProfile),
}

impl Target<'_> {
    /// The commands the device takes, `(min_v, max_v)`, V: the profile's
    /// (the controller is limited to them), ±10 V for ehvs's own map.
    #[must_use]
    pub fn command_range_v(&self) -> (f64, f64) {
        let native;
        let command = match self {
            Self::Modbus(_) => {
                native = native_profile();
                &native.command
            }
            Self::Device(_, profile) => &profile.command,
        };
        (command.min_v, command.max_v)
    }
}

/// The fault and slip limits a command applies when the flags do not say.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Faulted cycles allowed (`None`: any number).
    pub max_faults: Option<u64>,
    /// Sample slips allowed (`None`: any number).
    pub max_slips: Option<u64>,
}

/// What the live view shows beside the charts.
#[derive(Debug, Clone)]
pub struct LiveInfo {
    /// The page's title.
    pub title: String,
    /// The controller, as its files hold it.
    pub controller: serde_json::Value,
}

/// What a real-time run is asked to do, besides its controller and
/// reference.
#[derive(Debug, Clone)]
pub struct Plan<'a> {
    /// The device.
    pub target: Target<'a>,
    /// The sample time, s.
    pub ts_s: f64,
    /// The shared flags.
    pub flags: &'a RealtimeArgs,
    /// The command's default limits (the flags override them).
    pub limits: Limits,
    /// What `--dashboard` shows beside the charts.
    pub live: LiveInfo,
}

/// Runs `controller` over `reference` as `plan` says, Ctrl-C and SIGTERM
/// ending it after the current cycle, and hands the report to `summary`
/// (which returns the metrics for the live view), also when the run ended
/// badly after its loop ran (the log failed, the safe command did not get
/// through at exit), before that error is returned. A run stopped by a
/// signal or by a limit is an error carrying its exit status ([`Status`])
/// after its summary.
///
/// # Errors
/// The session's, as one line; [`Status`] 130, 143 or 3.
pub fn run_session<C: Controller + Send>(
    plan: Plan<'_>,
    controller: &mut C,
    reference: &[f64],
    summary: impl FnOnce(&SessionReport) -> serde_json::Value,
) -> Result<SessionReport> {
    let Plan {
        target,
        ts_s,
        flags,
        limits,
        live,
    } = plan;
    let mut builder = match target {
        Target::Modbus(addr) => Session::native(addr, ts_s),
        Target::Device(_, profile) => Session::for_profile(profile.clone(), ts_s),
    };
    if let Some(x) = flags.time_scale {
        builder = builder.time_scale(x);
    }
    if let Some(v) = flags.safe_v {
        builder = builder.safe_v(v);
    }
    builder = builder.stop_on_signals();
    if let Some(path) = &flags.log {
        builder = builder.log(path);
    }
    let session = builder.build()?;
    let limits = Limits {
        max_faults: flags.max_faults.or(limits.max_faults),
        max_slips: flags.max_slips.or(limits.max_slips),
    };
    let dashboard = match flags.dashboard {
        Some(addr) => Some(start_dashboard(addr, live, reference.len())?),
        None => None,
    };
    let (dashboard, publisher) = dashboard.unzip();
    let counts = Arc::new(Counts::default());
    let mut watch = Watch {
        limits,
        counts: Arc::clone(&counts),
        publisher,
        stop: session.stop_flag().clone(),
    };
    let progress = std::io::stderr()
        .is_terminal()
        .then(|| Progress::start(Arc::clone(&counts), reference.len()));
    let result = session.run_with(controller, reference, &mut watch, |_| ());
    if let Some(p) = progress {
        p.finish();
    }
    let report = match &result {
        Ok(report) => Some(report),
        Err(e) => e.report(),
    };
    let metrics = report.map(summary);
    if let Some(publisher) = watch.publisher.take() {
        publisher.finish(metrics.unwrap_or(serde_json::Value::Null));
    }
    if let Some(d) = dashboard {
        d.shutdown();
    }
    let report = result?;
    let device = session.device();
    let status = |code: u8, message: String| Err(Status { code, message }.into());
    match (session.stop_flag().cause(), counts.exceeded(limits)) {
        (Some(StopCause::Interrupt), _) => status(
            130,
            format!("{device}: stopped by SIGINT; the safe command was written"),
        ),
        (Some(StopCause::Terminate), _) => status(
            143,
            format!("{device}: stopped by SIGTERM; the safe command was written"),
        ),
        (_, Some(what)) => status(
            3,
            format!("{device}: {what}; stopped after writing the safe command"),
        ),
        _ => Ok(report),
    }
}

/// `--dashboard ADDR`: the live view, its address on stderr (with a
/// warning when it is not loopback: anyone who can reach it can watch).
fn start_dashboard(
    addr: SocketAddr,
    live: LiveInfo,
    cycles: usize,
) -> Result<(Dashboard, Publisher)> {
    let config = DashboardConfig::new(addr)
        .with_title(live.title)
        .with_controller(live.controller)
        .with_planned_cycles(u64::try_from(cycles).unwrap_or(u64::MAX));
    let (dashboard, publisher) =
        Dashboard::start(config).with_context(|| format!("--dashboard {addr}"))?;
    if !dashboard.is_loopback() {
        eprintln!(
            "warning: the dashboard listens on {}, not loopback: anyone who can reach it can watch the run",
            dashboard.local_addr()
        );
    }
    eprintln!("dashboard: {}", dashboard.url());
    Ok((dashboard, publisher))
}

/// Cycles, faulted cycles and slips so far (the loop counts, the progress
/// line reads).
#[derive(Debug, Default)]
struct Counts {
    cycles: AtomicU64,
    faults: AtomicU64,
    slips: AtomicU64,
}

impl Counts {
    /// The limit passed, if one was.
    fn exceeded(&self, limits: Limits) -> Option<String> {
        let over = |n: u64, max: Option<u64>| max.filter(|&m| n > m);
        let (faults, slips) = (
            self.faults.load(Ordering::Relaxed),
            self.slips.load(Ordering::Relaxed),
        );
        if let Some(m) = over(faults, limits.max_faults) {
            Some(format!(
                "{faults} faulted cycles, more than --max-faults {m}"
            ))
        } else {
            over(slips, limits.max_slips)
                .map(|m| format!("{slips} sample slips, more than --max-slips {m}"))
        }
    }
}

/// The observer the command adds to the session's: counts, limits, and the
/// live view's record (a non-blocking `try_send`; the loop never waits).
struct Watch {
    limits: Limits,
    counts: Arc<Counts>,
    publisher: Option<Publisher>,
    stop: StopFlag,
}

impl CycleObserver for Watch {
    fn observe(&mut self, r: &CycleRecord) -> std::io::Result<()> {
        let c = &self.counts;
        c.cycles.fetch_add(1, Ordering::Relaxed);
        if r.io_error.is_some() {
            c.faults.fetch_add(1, Ordering::Relaxed);
        }
        if r.slip {
            c.slips.fetch_add(1, Ordering::Relaxed);
        }
        if c.exceeded(self.limits).is_some() {
            self.stop.request();
        }
        if let Some(p) = &mut self.publisher {
            p.publish(&LiveRecord {
                k: r.k as u64,
                t_s: r.t_s,
                y_d_lpm: r.y_d_lpm,
                y_lpm: r.reading.map(|x| x.y_lpm),
                v_v: r.v_v,
                u_ff_v: r.control.u_ff,
                u_fb_lpm: r.control.u_fb,
                fault: r.io_error.is_some(),
                slip: r.slip,
            });
        }
        Ok(())
    }
}

/// The progress line on a terminal (stderr): elapsed / total cycles, rate,
/// faults, slips. It is drawn by a thread of its own every 100 ms, so the
/// loop never writes to the terminal.
struct Progress {
    stop: StopFlag,
    thread: std::thread::JoinHandle<()>,
}

impl Progress {
    fn start(counts: Arc<Counts>, total: usize) -> Self {
        let stop = StopFlag::new();
        let done = stop.clone();
        let thread = std::thread::spawn(move || {
            let bar = indicatif::ProgressBar::new(total as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:30}] {pos}/{len} cycles, {per_sec}, {msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            while !done.is_requested() {
                let load = |a: &AtomicU64| a.load(Ordering::Relaxed);
                bar.set_position(load(&counts.cycles));
                bar.set_message(format!(
                    "faults {}, slips {}",
                    load(&counts.faults),
                    load(&counts.slips)
                ));
                std::thread::sleep(Duration::from_millis(100));
            }
            bar.finish_and_clear();
        });
        Self { stop, thread }
    }

    fn finish(self) {
        self.stop.request();
        let _ = self.thread.join();
    }
}
