//! A real-time session against a rig over Modbus TCP or RTU, through any
//! device profile: what `ehvs run` and `ehvs experiment --modbus|--device`
//! do around the loop.
//!
//! ```text
//! Session::builder(addr, ts_s)            ehvs's own map at addr (--modbus)
//! Session::for_profile(profile, ts_s)     any device profile (--device)
//!   .time_scale(x).safe_v(v).log(path).stop_on_signals().build()?
//!   .run(&mut controller, &reference, |event| …)?     (run_with: one more observer)
//!
//!   connect (per-call timeout: the profile's, at most 0.4 of the wall period)
//!   device check: a device that publishes its timing (the native map's
//!     identity block) must have the loop's sample time and step period,
//!     else SessionError::Timing before anything is written
//!   Ctrl-C / SIGTERM → stop flag, its cause kept (only if asked: the handlers are process-wide)
//!   create the log, then the loop (control_loop::run_loop), one row per cycle
//!   the safe command at exit (the loop's); a run that could not write it is an error
//! ```
//!
//! The session takes a controller already built and the reference as
//! samples, so it needs nothing of the identification or simulation stack.
//! It never prints: what the caller may want to tell the user arrives as a
//! [`SessionEvent`], and the outcome as a [`SessionReport`]. A run that
//! ended badly after its loop ran (the log failed, the safe command did not
//! get through) is an error that still carries its report
//! ([`SessionError::report`]), so the caller can summarise it.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;

use ehvs_core::structure::Controller;

use crate::control_loop::{CycleObserver, LoopConfig, LoopError, LoopReport, NoObserver, run_loop};
use crate::io::{Io as _, IoError};
use crate::log::CsvLog;
use crate::modbus_client::{ModbusConfig, ModbusIo};
use crate::profile::{DeviceProfile, Link};
use crate::register_map::{DeviceInfo, native_profile};
use crate::stop::{StopCause, StopFlag, stop_on_signals};
use crate::tracking::TrackingRecorder;

/// The per-call I/O timeout as a fraction of the wall period: a read and a
/// write that both time out still end within the cycle.
pub const TIMEOUT_FRACTION: f64 = 0.4;

/// What a session tells its caller as it goes.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum SessionEvent {
    /// Connected; the device information the rig published.
    Connected {
        /// The rig's device information block, if it has one.
        device: Option<DeviceInfo>,
    },
    /// The loop starts: the log (if any) is created.
    Started {
        /// Cycles planned.
        cycles: usize,
        /// The wall period, s.
        period_s: f64,
    },
}

/// What a session did.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionReport {
    /// The loop's own report (cycles, timing, faults, the final safe
    /// command).
    pub loop_report: LoopReport,
    /// The loop's configuration (sample time, time scale, safe command).
    pub config: LoopConfig,
    /// y_d, y, v, branch and saturation of every cycle with a reading.
    pub tracking: TrackingRecorder,
    /// Why the run was stopped before its last cycle, if it was.
    pub stop: Option<StopCause>,
}

/// Why a session could not run, or ended badly.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    /// The configuration (sample time, time scale, safe command) or the
    /// reference; nothing was run.
    #[error("{0}")]
    Config(LoopError),
    /// The Modbus client could not be created (its runtime).
    #[error("modbus client: {0}")]
    Client(std::io::Error),
    /// The rig could not be reached; nothing was run.
    #[error("{device}: {error}")]
    Connect {
        /// The rig's address (TCP) or serial line (RTU).
        device: String,
        /// The connection's error.
        error: IoError,
    },
    /// The device publishes a sample time or step period that is not the
    /// loop's: its samples would not align with the cycles. Nothing was
    /// written.
    #[error(
        "{device}: the device's {what} is {device_s} s, the loop's {loop_s} s{hint}",
        hint = if *what == "step period" { " (pass the rig server's --time-scale)" } else { " (pass the device's --ts)" }
    )]
    Timing {
        /// The rig's address or serial line.
        device: String,
        /// `sample time` or `step period` (wall time between steps).
        what: &'static str,
        /// What the device publishes, s.
        device_s: f64,
        /// The loop's, s.
        loop_s: f64,
    },
    /// The signal handlers could not be installed; nothing was run.
    #[error("signal handlers: {0}")]
    Signals(std::io::Error),
    /// The log could not be created; nothing was run.
    #[error("{}: {error}", path.display())]
    LogCreate {
        /// The log file.
        path: PathBuf,
        /// The file's error.
        error: std::io::Error,
    },
    /// The log failed at cycle `k`; the loop wrote the safe command and
    /// stopped.
    #[error("{}: cycle {k}: {error}; stopped after writing the safe command", path.display())]
    LogWrite {
        /// The log file.
        path: PathBuf,
        /// The cycle.
        k: usize,
        /// The file's error.
        error: std::io::Error,
        /// The run up to and including cycle `k`.
        report: Box<SessionReport>,
    },
    /// The run ended, but the safe command could not be written at exit.
    #[error("{device}: the safe command {safe_v} V could not be written at exit")]
    SafeNotWritten {
        /// The rig's address or serial line.
        device: String,
        /// The safe command, V.
        safe_v: f64,
        /// The run.
        report: Box<SessionReport>,
    },
    /// The loop could not run (its thread).
    #[error("{0}")]
    Loop(LoopError),
}

impl SessionError {
    /// The report of a run that ended badly after its loop ran.
    #[must_use]
    pub fn report(&self) -> Option<&SessionReport> {
        match self {
            Self::LogWrite { report, .. } | Self::SafeNotWritten { report, .. } => Some(report),
            _ => None,
        }
    }
}

/// Builds a [`Session`].
#[derive(Debug, Clone)]
pub struct SessionBuilder {
    profile: DeviceProfile,
    /// The timeout is the loop's (0.4 of the period), not the profile's.
    loop_timeout: bool,
    ts_s: f64,
    time_scale: f64,
    safe_v: Option<f64>,
    log: Option<PathBuf>,
    stop: StopFlag,
    signals: bool,
}

impl SessionBuilder {
    /// Rig seconds per wall second (default 1); must match the rig's.
    #[must_use]
    pub fn time_scale(mut self, time_scale: f64) -> Self {
        self.time_scale = time_scale;
        self
    }

    /// The command on a fault and at exit, V (default: the profile's
    /// `safe_v`; 0 V for the native map).
    #[must_use]
    pub fn safe_v(mut self, safe_v: f64) -> Self {
        self.safe_v = Some(safe_v);
        self
    }

    /// Writes one CSV row per cycle to `path` ([`crate::log`]).
    #[must_use]
    pub fn log(mut self, path: impl Into<PathBuf>) -> Self {
        self.log = Some(path.into());
        self
    }

    /// The stop flag the loop polls (default: a flag of its own, which only
    /// [`stop_on_signals`](Self::stop_on_signals) sets).
    #[must_use]
    pub fn stop_flag(mut self, stop: StopFlag) -> Self {
        self.stop = stop;
        self
    }

    /// Ctrl-C and SIGTERM end the run after the current cycle. The handlers
    /// are the process's, installed when the session runs; from then on
    /// the signals no longer terminate the process ([`stop_on_signals`]).
    #[must_use]
    pub fn stop_on_signals(mut self) -> Self {
        self.signals = true;
        self
    }

    /// The session.
    ///
    /// # Errors
    /// [`SessionError::Config`] for a sample time or time scale that is not
    /// finite and > 0 or a wall period outside 100 µs..=1 day, or a safe
    /// command outside the profile's `[min_v, max_v]` (±10 V for the
    /// native map).
    pub fn build(self) -> Result<Session, SessionError> {
        let command = &self.profile.command;
        let safe_v = self.safe_v.unwrap_or(command.safe_v);
        let config = LoopConfig::new(self.ts_s, self.time_scale, safe_v);
        let period = config.period().map_err(SessionError::Config)?;
        if !(safe_v.is_finite() && safe_v >= command.min_v && safe_v <= command.max_v) {
            return Err(SessionError::Config(LoopError::Config {
                field: "safe_v",
                value: safe_v,
                requirement: "finite and within the device's [min_v, max_v]",
            }));
        }
        let loop_timeout = period.mul_f64(TIMEOUT_FRACTION);
        let timeout = if self.loop_timeout {
            loop_timeout
        } else {
            self.profile.timeout.min(loop_timeout)
        };
        Ok(Session {
            profile: self.profile.with_timeout(timeout),
            config,
            period,
            log: self.log,
            stop: self.stop,
            signals: self.signals,
        })
    }
}

/// A real-time run against the rig at one address (see the [module
/// docs](self)).
#[derive(Debug, Clone)]
pub struct Session {
    profile: DeviceProfile,
    config: LoopConfig,
    period: Duration,
    log: Option<PathBuf>,
    stop: StopFlag,
    signals: bool,
}

impl Session {
    /// A session against ehvs's own register map at `addr` at sample time
    /// `ts_s` (s), each call bounded by 0.4 of the wall period.
    #[must_use]
    pub fn builder(addr: SocketAddr, ts_s: f64) -> SessionBuilder {
        Self::native(addr.to_string(), ts_s)
    }

    /// As [`builder`](Self::builder) at `HOST:PORT` (a host name is
    /// resolved at each connect: `localhost:5020`).
    #[must_use]
    pub fn native(address: impl Into<String>, ts_s: f64) -> SessionBuilder {
        let mut b = Self::for_profile(native_profile().with_tcp_address(address), ts_s);
        b.loop_timeout = true;
        b
    }

    /// A session against the device of `profile` (TCP or RTU) at sample
    /// time `ts_s` (s); each call is bounded by the profile's timeout, at
    /// most 0.4 of the wall period.
    #[must_use]
    pub fn for_profile(profile: DeviceProfile, ts_s: f64) -> SessionBuilder {
        SessionBuilder {
            profile,
            loop_timeout: false,
            ts_s,
            time_scale: 1.0,
            safe_v: None,
            log: None,
            stop: StopFlag::new(),
            signals: false,
        }
    }

    /// The device: `HOST:PORT` (TCP) or the serial line (RTU).
    #[must_use]
    pub fn device(&self) -> String {
        match &self.profile.link {
            Link::Tcp { address } => address.clone(),
            Link::Rtu(serial) => serial.path.clone(),
        }
    }

    /// The profile the session uses (with the timeout it applies).
    #[must_use]
    pub fn profile(&self) -> &DeviceProfile {
        &self.profile
    }

    /// The stop flag the loop polls (its [`StopFlag::cause`] says whether
    /// a signal ended the run).
    #[must_use]
    pub fn stop_flag(&self) -> &StopFlag {
        &self.stop
    }

    /// The loop's configuration.
    #[must_use]
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// The log file, if any.
    #[must_use]
    pub fn log_path(&self) -> Option<&Path> {
        self.log.as_deref()
    }

    /// Connects, checks the device, and runs `controller` over
    /// `reference_lpm` in real time, one cycle per sample, telling
    /// `on_event` what it finds.
    ///
    /// # Errors
    /// Before anything runs: [`SessionError::Client`],
    /// [`SessionError::Connect`], [`SessionError::Signals`],
    /// [`SessionError::LogCreate`], [`SessionError::Config`] (a reference
    /// sample that is not finite), [`SessionError::Loop`]. After the loop
    /// ran, with its report: [`SessionError::LogWrite`],
    /// [`SessionError::SafeNotWritten`].
    pub fn run<C: Controller + Send + ?Sized>(
        &self,
        controller: &mut C,
        reference_lpm: &[f64],
        on_event: impl FnMut(&SessionEvent),
    ) -> Result<SessionReport, SessionError> {
        self.run_with(controller, reference_lpm, &mut NoObserver, on_event)
    }

    /// As [`run`](Self::run), handing every cycle to `observer` too (after
    /// the log and the tracking series; a progress line, a live view). An
    /// observer's error stops the loop like the log's
    /// ([`SessionError::LogWrite`]).
    ///
    /// # Errors
    /// As [`run`](Self::run), and [`SessionError::Timing`] before anything
    /// runs.
    pub fn run_with<C: Controller + Send + ?Sized>(
        &self,
        controller: &mut C,
        reference_lpm: &[f64],
        observer: &mut (dyn CycleObserver + Send),
        mut on_event: impl FnMut(&SessionEvent),
    ) -> Result<SessionReport, SessionError> {
        let name = self.device();
        let mut io = ModbusIo::new(ModbusConfig::from_profile(self.profile.clone()))
            .map_err(SessionError::Client)?;
        io.connect().map_err(|error| SessionError::Connect {
            device: name.clone(),
            error,
        })?;
        let device = io.device_info();
        on_event(&SessionEvent::Connected { device });
        if let Some(e) = device.and_then(|d| self.device_check(&d)) {
            // Leave the device as it was found: nothing was written.
            return Err(e);
        }
        if self.signals {
            stop_on_signals(self.stop.clone()).map_err(SessionError::Signals)?;
        }
        let mut tracking = TrackingRecorder::with_capacity(reference_lpm.len());
        let log = match &self.log {
            Some(path) => Some(
                CsvLog::create(path).map_err(|error| SessionError::LogCreate {
                    path: path.clone(),
                    error,
                })?,
            ),
            None => None,
        };
        on_event(&SessionEvent::Started {
            cycles: reference_lpm.len(),
            period_s: self.period.as_secs_f64(),
        });
        let config = &self.config;
        let result = match log {
            Some(mut log) => run_loop(
                controller,
                &mut io,
                reference_lpm,
                config,
                &mut ((&mut log, &mut tracking), observer),
                &self.stop,
            ),
            None => run_loop(
                controller,
                &mut io,
                reference_lpm,
                config,
                &mut (&mut tracking, observer),
                &self.stop,
            ),
        };
        let report = |loop_report: LoopReport, tracking: TrackingRecorder| SessionReport {
            stop: self.stop.cause().filter(|_| loop_report.stopped),
            loop_report,
            config: *config,
            tracking,
        };
        match result {
            Ok(r) if r.final_safe_written => Ok(report(r, tracking)),
            Ok(r) => Err(SessionError::SafeNotWritten {
                device: name,
                safe_v: config.safe_v,
                report: Box::new(report(r, tracking)),
            }),
            Err(LoopError::Observer {
                k,
                source,
                report: r,
            }) => Err(SessionError::LogWrite {
                path: self.log.clone().unwrap_or_default(),
                k,
                error: source,
                report: Box::new(report(*r, tracking)),
            }),
            Err(e @ (LoopError::Config { .. } | LoopError::Reference { .. })) => {
                Err(SessionError::Config(e))
            }
            Err(e) => Err(SessionError::Loop(e)),
        }
    }

    /// A mismatch between the rig's published timing and the loop's.
    fn device_check(&self, info: &DeviceInfo) -> Option<SessionError> {
        let ts_s = self.config.ts_s;
        let period_s = self.period.as_secs_f64();
        // The device publishes whole µs.
        let off = |a: f64, b: f64| (a - b).abs() > 1e-6 * b.max(1e-9) + 1e-6;
        let timing = |what, device_s, loop_s| SessionError::Timing {
            device: self.device(),
            what,
            device_s,
            loop_s,
        };
        if off(info.rig_ts_s, ts_s) {
            Some(timing("sample time", info.rig_ts_s, ts_s))
        } else if off(Duration::from_secs_f64(info.tick_s).as_secs_f64(), period_s) {
            Some(timing("step period", info.tick_s, period_s))
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::server::{RigServer, ServerConfig};
    use ehvs_core::structure::ControlOutput;
    use ehvs_rig::{RigConfig, VirtualRig};

    /// Commands 1 V whatever it reads.
    struct Constant;

    impl Controller for Constant {
        fn step(&mut self, _y_d: f64, _y: f64) -> ControlOutput {
            ControlOutput {
                v: 1.0,
                u_ff: 1.0,
                u_fb: 0.0,
                branch: None,
                saturated: false,
                input_fault: false,
            }
        }

        fn reset(&mut self) {}
    }

    fn server(time_scale: f64) -> RigServer {
        let rig = VirtualRig::new(&RigConfig::default(), 3).unwrap();
        RigServer::start(
            rig,
            &ServerConfig {
                listen: "127.0.0.1:0".parse().unwrap(),
                time_scale,
                realtime_priority: None,
                ..ServerConfig::default()
            },
        )
        .unwrap()
    }

    #[test]
    fn builder_refuses_a_bad_configuration() {
        let addr: SocketAddr = "127.0.0.1:1".parse().unwrap();
        for b in [
            Session::builder(addr, 0.0),
            Session::builder(addr, 0.1).time_scale(-1.0),
            Session::builder(addr, 0.1).safe_v(11.0),
            Session::builder(addr, 0.1).safe_v(f64::NAN),
        ] {
            let e = b.build().unwrap_err();
            assert!(matches!(e, SessionError::Config(_)), "{e}");
        }
    }

    #[test]
    fn a_closed_port_is_a_connect_error_before_anything_runs() {
        let closed = std::net::TcpListener::bind("127.0.0.1:0")
            .unwrap()
            .local_addr()
            .unwrap();
        let session = Session::builder(closed, 0.1).build().unwrap();
        let mut events = Vec::new();
        let e = session
            .run(&mut Constant, &[0.0; 3], |e| events.push(e.clone()))
            .unwrap_err();
        assert!(matches!(e, SessionError::Connect { .. }), "{e}");
        assert!(
            e.to_string().starts_with(&format!("{closed}: connect")),
            "{e}"
        );
        assert!(e.report().is_none() && events.is_empty());
    }

    #[test]
    fn another_time_scale_or_sample_time_is_an_error_before_any_write() {
        let srv = server(20.0);
        // The loop at time scale 10 against a rig at 20: the step periods
        // differ (5 ms and 10 ms of wall time).
        let session = Session::builder(srv.local_addr(), 0.1)
            .time_scale(10.0)
            .build()
            .unwrap();
        let e = session.run(&mut Constant, &[1.0; 20], |_| ()).unwrap_err();
        assert!(
            matches!(e, SessionError::Timing { what: "step period", device_s, loop_s, .. }
                if (device_s - 0.005).abs() < 1e-9 && (loop_s - 0.01).abs() < 1e-9),
            "{e}"
        );
        let session = Session::builder(srv.local_addr(), 0.01)
            .time_scale(2.0)
            .build()
            .unwrap();
        let e = session.run(&mut Constant, &[1.0; 20], |_| ()).unwrap_err();
        assert!(
            matches!(
                e,
                SessionError::Timing {
                    what: "sample time",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("--ts"), "{e}");
        assert_eq!(srv.shutdown().writes, 0, "nothing was written");
    }

    #[test]
    fn a_run_logs_every_cycle_and_reports_the_device() {
        // Time scale 5: 20 ms cycles, 8 ms per Modbus call (a loaded
        // machine missed the 2 ms of time scale 20).
        let srv = server(5.0);
        let dir = std::env::temp_dir().join(format!("ehvs-session-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let log = dir.join("run.csv");
        let session = Session::builder(srv.local_addr(), 0.1)
            .time_scale(5.0)
            .safe_v(0.5)
            .log(&log)
            .build()
            .unwrap();
        let mut events = Vec::new();
        let r = session
            .run(&mut Constant, &[1.0; 20], |e| events.push(e.clone()))
            .unwrap();
        assert!(matches!(
            events[0],
            SessionEvent::Connected { device: Some(_) }
        ));
        assert!(matches!(
            events[1],
            SessionEvent::Started { cycles: 20, .. }
        ));
        assert_eq!((r.loop_report.cycles, r.loop_report.planned), (20, 20));
        assert!(r.loop_report.final_safe_written);
        assert_eq!(r.config.safe_v.to_bits(), 0.5f64.to_bits());
        assert!(r.tracking.len() <= 20);
        let text = std::fs::read_to_string(&log).unwrap();
        assert_eq!(text.lines().count(), 21, "header and one row per cycle");
        std::fs::remove_dir_all(&dir).unwrap();
        srv.shutdown();
    }
}
