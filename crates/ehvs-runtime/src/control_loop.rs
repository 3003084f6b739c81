//! The real-time loop: a fixed-rate executor that runs a core controller
//! against a rig through an [`Io`], one cycle per reference sample.
//!
//! ```text
//! cycle k, due at t₀ + k·P  (P = ts_s / time_scale, wall clock; absolute, no drift)
//!   wait for the deadline (sleep, then spin the last 200 µs)
//!   link down?  → reconnect if the backoff allows (then write the safe command)
//!   read flow   → validated reading y(k), or a fault
//!   controller.step(y_d(k), y(k))          (on a fault: step(y_d(k), NaN): the
//!                                          feedforward follows y_d, the PID holds)
//!   write v(k)  → the controller's command, or safe_v on a fault
//!   hand the cycle's record to the observer (the CSV log writes and flushes it)
//! ```
//!
//! Only [`run_loop`] runs the loop (argmin's executor); what happens to each
//! cycle's [`CycleRecord`] is an observer's business ([`CycleObserver`]):
//! [`crate::log::CsvLog`] writes it, [`crate::tracking::TrackingRecorder`]
//! keeps what the tracking metrics need, [`Records`] keeps every record.
//!
//! # Faults
//! A read or write that fails, times out (the backend's timeout is below P)
//! or returns an out-of-range value makes the cycle a fault row:
//! `io_error = 1`, `safe = 1`, and the command of the cycle is `safe_v`,
//! written if the link is still up. A dropped link is reopened with
//! exponential backoff ([`Backoff`]: first retry one period later, doubling
//! to at most 0.5 s) without blocking the loop: every attempt is bounded
//! by the backend's timeout, and a cycle without a link is still a row. The
//! first thing written after a reconnect is the safe command; control
//! resumes on the next cycle. No cycle is ever skipped, so the log has one
//! row per sample whatever happens; a late cycle runs at once and is
//! flagged if it overruns.
//!
//! # Deadline miss
//! Cycle k misses its deadline when its command was not written (its I/O and
//! compute not finished) before cycle k+1 was due, t₀ + (k+1)·P.
//!
//! # Scheduling
//! The cycles run on a thread of their own that asks for SCHED_FIFO
//! ([`crate::realtime`]); [`LoopReport::scheduling`] says what it got.
//! Each wait spins at most a quarter of the period.
//!
//! # Stop
//! When the [`StopFlag`] is set (Ctrl-C / SIGTERM through
//! [`crate::stop::stop_on_signals`]) the loop ends after the current cycle.
//! At every exit (all cycles done, stop, observer failure) the safe command
//! is written, reconnecting once if needed; [`LoopReport::final_safe_written`]
//! says whether it got through.
//!
//! # Sample alignment
//! The loop checks every good reading against the previous cycle, with
//! what the device reports: its sample counter (if it has one) must be the
//! previous reading's plus one (modulo the counter's width), and the
//! command it applied over that step (if it reports it) must be the one the
//! loop sent in the previous cycle. A cycle failing either check is a
//! sample slip ([`CycleRecord::slip`], [`LoopReport::sample_slips`]): the
//! device and the loop were not in step (different periods, or a stall of
//! about half a period on either side). In lockstep
//! ([`crate::virtual_io::VirtualIo`]) there are none. A device with neither
//! register gives the loop nothing to check: see
//! [`crate::modbus_client`] for what the log can and cannot show then.
//!
//! # Commanded and confirmed
//! Each record carries the command of the cycle ([`CycleRecord::v_v`]) and
//! the one the device confirmed holding after it
//! ([`CycleRecord::confirmed_v`]: the FC 06 echo or a read-back), `None`
//! when nothing was confirmed: no write got through (the device then holds
//! whatever it held before, or its own safe value) or the device confirms
//! nothing (FC 16 without read-back).

use std::time::{Duration, Instant};

use ehvs_core::structure::{ControlOutput, Controller};

use crate::io::{FlowReading, Io, IoError, IoOp, WriteAck};
use crate::pacer::{DEFAULT_SPIN, Pacer, PeriodError, period_from_s};
use crate::realtime::{self, DEFAULT_RT_PRIORITY, Scheduling};
use crate::stats::Quantiles;
use crate::stop::StopFlag;

/// Reconnection backoff (wall clock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backoff {
    /// Wait before the first attempt after the link drops.
    pub initial: Duration,
    /// Longest wait between attempts.
    pub max: Duration,
    /// Growth of the wait after each failed attempt (≥ 1).
    pub factor: f64,
}

impl Backoff {
    /// First retry one period after the drop, doubling up to
    /// max(period, 0.5 s).
    #[must_use]
    pub fn for_period(period: Duration) -> Self {
        Self {
            initial: period,
            max: period.max(Duration::from_millis(500)),
            factor: 2.0,
        }
    }

    fn grow(&self, d: Duration) -> Duration {
        d.mul_f64(self.factor.max(1.0)).min(self.max)
    }
}

/// How the loop runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopConfig {
    /// Controller sample time, s (rig time; the log's t is k·ts_s).
    pub ts_s: f64,
    /// Rig seconds per wall second: the wall period is ts_s / time_scale.
    pub time_scale: f64,
    /// The command on a fault and at exit, V (within the device's
    /// [`Io::command_range_v`]).
    pub safe_v: f64,
    /// Spin before each deadline (at most a quarter of the period is used).
    pub spin: Duration,
    /// Reconnection backoff; `None`: [`Backoff::for_period`].
    pub backoff: Option<Backoff>,
    /// SCHED_FIFO priority of the loop thread; `None`: normal scheduling.
    pub realtime_priority: Option<u8>,
}

impl LoopConfig {
    /// Sample time `ts_s`, time scale `time_scale`, safe command `safe_v`,
    /// default spin and backoff, SCHED_FIFO at [`DEFAULT_RT_PRIORITY`] if
    /// allowed.
    #[must_use]
    pub fn new(ts_s: f64, time_scale: f64, safe_v: f64) -> Self {
        Self {
            ts_s,
            time_scale,
            safe_v,
            spin: DEFAULT_SPIN,
            backoff: None,
            realtime_priority: Some(DEFAULT_RT_PRIORITY),
        }
    }

    /// The wall-clock period ts_s / time_scale.
    ///
    /// # Errors
    /// [`LoopError::Config`] for a non-positive sample time or time scale or
    /// a period outside 100 µs..=1 day.
    pub fn period(&self) -> Result<Duration, LoopError> {
        for (field, value) in [("ts_s", self.ts_s), ("time_scale", self.time_scale)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(LoopError::Config {
                    field,
                    value,
                    requirement: "finite and > 0",
                });
            }
        }
        period_from_s(self.ts_s / self.time_scale).map_err(|PeriodError { period_s }| {
            LoopError::Config {
                field: "ts_s / time_scale",
                value: period_s,
                requirement: "a wall period between 100 µs and one day",
            }
        })
    }
}

/// Why the loop could not run or stopped early.
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    /// A configuration value.
    #[error("{field} = {value}: must be {requirement}")]
    Config {
        /// The field of [`LoopConfig`] (`ts_s`, `safe_v`).
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// What the value must be, in words (`finite and > 0`).
        requirement: &'static str,
    },
    /// A reference sample is not finite.
    #[error("reference sample {k} = {value} is not finite")]
    Reference {
        /// 0-based sample index.
        k: usize,
        /// The rejected sample (NaN or ±inf).
        value: f64,
    },
    /// The loop thread could not be created (nothing was run).
    #[error("loop thread")]
    Thread {
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The first connection failed (nothing was run).
    #[error(transparent)]
    Connect(IoError),
    /// An observer (the log) failed at cycle `k`; the loop wrote the safe
    /// command and stopped.
    #[error("cycle {k}: log")]
    Observer {
        /// The cycle.
        k: usize,
        /// The observer's error.
        #[source]
        source: std::io::Error,
        /// The loop's report up to and including cycle k.
        report: Box<LoopReport>,
    },
}

/// One cycle, as observers see it.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRecord {
    /// Cycle (sample) index k.
    pub k: usize,
    /// Sample time t = k·ts_s, s (rig time).
    pub t_s: f64,
    /// Desired flow y_d(k), L/min.
    pub y_d_lpm: f64,
    /// The validated reading the controller used; `None` on a fault.
    pub reading: Option<FlowReading>,
    /// What the controller computed (from a NaN measurement on a fault).
    pub control: ControlOutput,
    /// The command of the cycle, V: the controller's, or `safe_v` on a fault.
    pub v_v: f64,
    /// The command the device confirmed holding after this cycle's write,
    /// V (echo or read-back); `None` if nothing was confirmed.
    pub confirmed_v: Option<f64>,
    /// The reading is out of step with the previous cycle (see the
    /// [module docs](self), "Sample alignment").
    pub slip: bool,
    /// The command is the safe value because of a fault.
    pub safe: bool,
    /// The first I/O error of the cycle (`None`: a clean cycle).
    pub io_error: Option<IoError>,
    /// The command was not out before the next cycle was due.
    pub deadline_miss: bool,
    /// Start time minus deadline, s (wall clock, ≥ 0).
    pub start_error_s: f64,
    /// Start to command written, s (wall clock).
    pub busy_s: f64,
}

/// Receives every cycle, in order.
pub trait CycleObserver {
    /// Called once per cycle, after the command was written.
    ///
    /// # Errors
    /// An I/O error stops the loop (after the safe command).
    fn observe(&mut self, record: &CycleRecord) -> std::io::Result<()>;
}

impl<T: CycleObserver + ?Sized> CycleObserver for &mut T {
    fn observe(&mut self, record: &CycleRecord) -> std::io::Result<()> {
        (**self).observe(record)
    }
}

impl<A: CycleObserver, B: CycleObserver> CycleObserver for (A, B) {
    fn observe(&mut self, record: &CycleRecord) -> std::io::Result<()> {
        self.0.observe(record)?;
        self.1.observe(record)
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl CycleObserver for NoObserver {
    fn observe(&mut self, _record: &CycleRecord) -> std::io::Result<()> {
        Ok(())
    }
}

/// An observer that keeps every record, in order (for checks on a whole
/// run: conformance, tests; a long run is better logged by
/// [`crate::log::CsvLog`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Records(pub Vec<CycleRecord>);

impl CycleObserver for Records {
    fn observe(&mut self, record: &CycleRecord) -> std::io::Result<()> {
        self.0.push(record.clone());
        Ok(())
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopReport {
    /// Cycles run (rows logged).
    pub cycles: usize,
    /// Cycles planned (reference samples).
    pub planned: usize,
    /// The run ended on a stop request.
    pub stopped: bool,
    /// The wall-clock period, s.
    pub period_s: f64,
    /// How the loop thread was scheduled.
    pub scheduling: Scheduling,
    /// Cycles that missed their deadline.
    pub deadline_misses: u64,
    /// Cycles with an I/O error (fault rows).
    pub io_error_cycles: u64,
    /// Cycles that commanded the safe value.
    pub safe_cycles: u64,
    /// Successful reconnections.
    pub reconnects: u64,
    /// Failed connection attempts.
    pub failed_connects: u64,
    /// Cycles whose reading was out of step with the previous cycle's
    /// (counter not +1, or another applied command).
    pub sample_slips: u64,
    /// Cycle start error (start − deadline), s.
    pub start_error_s: Quantiles,
    /// Busy time per cycle (start to command written), s.
    pub busy_s: Quantiles,
    /// The safe command was written at exit (and its echo checked).
    pub final_safe_written: bool,
    /// The error of the final safe write, if it failed.
    pub final_safe_error: Option<IoError>,
    /// The first I/O error of the run.
    pub first_error: Option<IoError>,
    /// The last I/O error of the run.
    pub last_error: Option<IoError>,
}

/// Outcome of a reconnection attempt.
enum Reconnect {
    /// The backoff has not elapsed.
    NotYet,
    /// Connected, and the safe command written.
    SafeWritten,
    /// The attempt (or the safe write after it) failed.
    Failed(IoError),
}

/// What one cycle did.
struct Cycle {
    reading: Option<FlowReading>,
    control: ControlOutput,
    v_v: f64,
    confirmed_v: Option<f64>,
    safe: bool,
    slip: bool,
    error: Option<IoError>,
}

/// The sample number after `prev` of a `bits`-wide counter: +1, wrapping.
fn next_sample(prev: u32, bits: u8) -> u32 {
    if bits == 16 {
        prev.wrapping_add(1) & 0xFFFF
    } else {
        prev.wrapping_add(1)
    }
}

/// The state kept between cycles.
struct Runner<'a, C: ?Sized, I: ?Sized> {
    controller: &'a mut C,
    io: &'a mut I,
    safe_v: f64,
    backoff: Backoff,
    /// Wait before the next connection attempt.
    wait: Duration,
    /// Earliest next attempt.
    next_connect: Instant,
    last_sample: Option<u32>,
    /// The command sent in the previous cycle (its last successful write).
    last_written: Option<f64>,
    /// The command sent in this cycle so far, and its confirmation.
    written: Option<WriteAck>,
    report: LoopReport,
}

impl<C: Controller + ?Sized, I: Io + ?Sized> Runner<'_, C, I> {
    fn note(&mut self, e: &IoError) {
        if self.report.first_error.is_none() {
            self.report.first_error = Some(e.clone());
        }
        self.report.last_error = Some(e.clone());
    }

    /// After an operation: if the link dropped, schedule the reconnection.
    fn after_op(&mut self, now: Instant) {
        if !self.io.is_connected() && self.next_connect <= now {
            self.wait = self.backoff.initial;
            self.next_connect = now + self.wait;
        }
    }

    /// Tries to reopen the link, if the backoff allows.
    fn reconnect(&mut self, start: Instant, half_period: Duration) -> Reconnect {
        if start + half_period < self.next_connect {
            return Reconnect::NotYet;
        }
        match self.io.connect() {
            Ok(()) => {
                self.report.reconnects += 1;
                self.wait = self.backoff.initial;
                // The first command after a reconnect is the safe one.
                match self.write(self.safe_v) {
                    Ok(_) => Reconnect::SafeWritten,
                    Err(e) => {
                        self.after_op(Instant::now());
                        Reconnect::Failed(e)
                    }
                }
            }
            Err(e) => {
                self.report.failed_connects += 1;
                self.wait = self.backoff.grow(self.wait);
                self.next_connect = Instant::now() + self.wait;
                Reconnect::Failed(e)
            }
        }
    }

    /// Writes `v_v`, remembering what was sent for the alignment check.
    fn write(&mut self, v_v: f64) -> Result<WriteAck, IoError> {
        let ack = self.io.write_command(v_v)?;
        self.written = Some(ack);
        Ok(ack)
    }

    /// One cycle's I/O and compute.
    fn cycle(&mut self, y_d: f64, start: Instant, half_period: Duration) -> Cycle {
        let mut error = None;
        let mut reading = None;
        let mut safe_written = false;
        self.written = None;
        if self.io.is_connected() {
            match self.io.read_flow() {
                Ok(r) => reading = Some(r),
                Err(e) => {
                    self.after_op(Instant::now());
                    error = Some(e);
                }
            }
        } else {
            let no_link = IoError::NotConnected { op: IoOp::Read };
            error = Some(match self.reconnect(start, half_period) {
                Reconnect::NotYet => no_link,
                Reconnect::SafeWritten => {
                    safe_written = true;
                    no_link
                }
                Reconnect::Failed(e) => e,
            });
        }
        let control = self
            .controller
            .step(y_d, reading.map_or(f64::NAN, |r| r.y_lpm));
        let (mut v_v, mut safe) = match reading {
            Some(_) => (control.v, false),
            None => (self.safe_v, true),
        };
        if self.io.is_connected()
            && !safe_written
            && let Err(e) = self.write(v_v)
        {
            self.after_op(Instant::now());
            if !safe {
                // The controller's command did not get through: fall back
                // to the safe one while the link is up.
                v_v = self.safe_v;
                safe = true;
                if self.io.is_connected() && self.write(self.safe_v).is_err() {
                    self.after_op(Instant::now());
                }
            }
            error.get_or_insert(e);
        }
        let mut slip = false;
        match reading {
            Some(r) => {
                let counter_jump = match (self.last_sample, r.sample) {
                    (Some(prev), Some(now)) => now != next_sample(prev, r.sample_bits),
                    _ => false,
                };
                let other_command = match (self.last_written, r.applied_v) {
                    (Some(sent), Some(applied)) => sent.to_bits() != applied.to_bits(),
                    _ => false,
                };
                slip = counter_jump || other_command;
                self.report.sample_slips += u64::from(slip);
                self.last_sample = r.sample;
            }
            None => self.last_sample = None,
        }
        self.last_written = self.written.map(|a| a.sent_v);
        if let Some(e) = &error {
            self.note(e);
        }
        Cycle {
            reading,
            control,
            v_v,
            confirmed_v: self.written.and_then(|a| a.confirmed_v),
            safe,
            slip,
            error,
        }
    }

    fn final_safe(&mut self) -> Result<(), IoError> {
        if !self.io.is_connected() {
            self.io.connect()?;
        }
        let out = self.io.write_command(self.safe_v).map(|_| ());
        self.io.disconnect();
        out
    }
}

/// Runs `controller` against `io`, one cycle per sample of `reference_lpm`
/// (see the [module docs](self)), handing each cycle to `observer`.
///
/// Connects first if `io` is not connected; the first write is cycle 0's
/// command. The cycles run on a scoped thread (`ehvs-loop`) that asks for
/// SCHED_FIFO at [`LoopConfig::realtime_priority`] ([`crate::realtime`]);
/// the caller blocks until the run ends.
///
/// # Errors
/// [`LoopError::Config`] / [`LoopError::Reference`] before anything runs;
/// [`LoopError::Connect`] if the first connection fails;
/// [`LoopError::Observer`] if the observer fails (after the safe command).
pub fn run_loop<C, I, O>(
    controller: &mut C,
    io: &mut I,
    reference_lpm: &[f64],
    config: &LoopConfig,
    observer: &mut O,
    stop: &StopFlag,
) -> Result<LoopReport, LoopError>
where
    C: Controller + Send + ?Sized,
    I: Io + Send + ?Sized,
    O: CycleObserver + Send + ?Sized,
{
    let period = config.period()?;
    let (min_v, max_v) = io.command_range_v();
    if !(config.safe_v.is_finite() && config.safe_v >= min_v && config.safe_v <= max_v) {
        return Err(LoopError::Config {
            field: "safe_v",
            value: config.safe_v,
            requirement: "finite and within the device's command range",
        });
    }
    if let Some((k, &value)) = reference_lpm
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
    {
        return Err(LoopError::Reference { k, value });
    }
    if !io.is_connected() {
        io.connect().map_err(LoopError::Connect)?;
    }
    // The cycles run on a thread of their own, so that its scheduling
    // (SCHED_FIFO) is the loop's alone and ends with it.
    std::thread::scope(|s| {
        let worker = std::thread::Builder::new()
            .name("ehvs-loop".into())
            .spawn_scoped(s, || {
                let scheduling = realtime::request(config.realtime_priority);
                cycles(
                    controller,
                    io,
                    reference_lpm,
                    config,
                    period,
                    scheduling,
                    observer,
                    stop,
                )
            });
        match worker {
            Ok(handle) => handle
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            Err(source) => Err(LoopError::Thread { source }),
        }
    })
}

/// The cycles of [`run_loop`], on the loop thread.
#[allow(clippy::too_many_arguments)]
fn cycles<C, I, O>(
    controller: &mut C,
    io: &mut I,
    reference_lpm: &[f64],
    config: &LoopConfig,
    period: Duration,
    scheduling: Scheduling,
    observer: &mut O,
    stop: &StopFlag,
) -> Result<LoopReport, LoopError>
where
    C: Controller + ?Sized,
    I: Io + ?Sized,
    O: CycleObserver + ?Sized,
{
    let n = reference_lpm.len();
    let backoff = config
        .backoff
        .unwrap_or_else(|| Backoff::for_period(period));
    let half_period = period / 2;
    let mut start_errors = Vec::with_capacity(n);
    let mut busy = Vec::with_capacity(n);
    let pacer = Pacer::new(Instant::now(), period, config.spin.min(period / 4));
    let mut r = Runner {
        controller,
        io,
        safe_v: config.safe_v,
        backoff,
        wait: backoff.initial,
        next_connect: pacer.t0(),
        last_sample: None,
        last_written: None,
        written: None,

        report: LoopReport {
            cycles: 0,
            planned: n,
            stopped: false,
            period_s: period.as_secs_f64(),
            scheduling,
            deadline_misses: 0,
            io_error_cycles: 0,
            safe_cycles: 0,
            reconnects: 0,
            failed_connects: 0,
            sample_slips: 0,
            start_error_s: Quantiles::default(),
            busy_s: Quantiles::default(),
            final_safe_written: false,
            final_safe_error: None,
            first_error: None,
            last_error: None,
        },
    };
    let mut failure = None;
    for (k, &y_d) in reference_lpm.iter().enumerate() {
        let deadline = pacer.deadline(k as u64);
        let Some(start) = pacer.wait_until(deadline, Some(stop)) else {
            r.report.stopped = true;
            break;
        };
        let c = r.cycle(y_d, start, half_period);
        let end = Instant::now();
        let record = CycleRecord {
            k,
            t_s: k as f64 * config.ts_s,
            y_d_lpm: y_d,
            reading: c.reading,
            control: c.control,
            v_v: c.v_v,
            confirmed_v: c.confirmed_v,
            slip: c.slip,
            safe: c.safe,
            deadline_miss: end > pacer.deadline(k as u64 + 1),
            io_error: c.error,
            start_error_s: (start - deadline).as_secs_f64(),
            busy_s: (end - start).as_secs_f64(),
        };
        start_errors.push(record.start_error_s);
        busy.push(record.busy_s);
        let rep = &mut r.report;
        rep.cycles += 1;
        rep.deadline_misses += u64::from(record.deadline_miss);
        rep.io_error_cycles += u64::from(record.io_error.is_some());
        rep.safe_cycles += u64::from(record.safe);
        if let Err(e) = observer.observe(&record) {
            failure = Some((k, e));
            break;
        }
        if stop.is_requested() {
            r.report.stopped = true;
            break;
        }
    }
    match r.final_safe() {
        Ok(()) => r.report.final_safe_written = true,
        Err(e) => r.report.final_safe_error = Some(e),
    }
    r.report.start_error_s = Quantiles::of(&mut start_errors);
    r.report.busy_s = Quantiles::of(&mut busy);
    match failure {
        None => Ok(r.report),
        Some((k, source)) => Err(LoopError::Observer {
            k,
            source,
            report: Box::new(r.report),
        }),
    }
}
