//! Measures the loop's timing: the parallel controller of Section 5 against
//! the virtual rig served over Modbus TCP on loopback, at a chosen wall
//! period, through the native map or a 32-bit float profile, and compares
//! the tracking with the in-process simulation of the same seed.
//!
//! ```text
//! cargo run --release -p ehvs-conformance --example jitter -- [CYCLES] [PERIOD_MS] [SPIN_US] [RT_PRIORITY] [native|f32]
//! ```
//! Defaults: 3000 cycles at 10 ms (T_s = 0.1 s at time scale 10), spin
//! 200 µs, SCHED_FIFO priority 40 if allowed (0: normal scheduling), the
//! native map.
//!
//! Printed: the loop jitter (cycle start minus deadline), the per-cycle
//! I/O latency (the read plus the write of the cycle, measured around the
//! client's calls: request, the server's reply, decoding), and the busy
//! time (start to command written), each as p50 / p99 / max.
//!
//! The f32 profile: command f32 volts (FC 16, high word first), flow f32
//! L/min and a u32 sample counter in input registers 0–3 (one read).

use std::time::{Duration, Instant};

use ehvs::rig::{RigConfig, VirtualRig};
use ehvs::signal::{Sampling, Signal, SignalSpec};
use ehvs::sim::{ControllerSpec, Metrics, MetricsConfig, Series, simulate};
use ehvs_core::structure::StructureKind;
use ehvs_runtime::control_loop::{LoopConfig, run_loop};
use ehvs_runtime::io::{FlowReading, Io, IoError, WriteAck};
use ehvs_runtime::modbus_client::{ModbusConfig, ModbusIo};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::server::{RigServer, ServerConfig};
use ehvs_runtime::stats::Quantiles;
use ehvs_runtime::stop::StopFlag;
use ehvs_runtime::tracking::TrackingRecorder;

fn arg(i: usize, default: f64) -> f64 {
    std::env::args()
        .nth(i)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The 32-bit float profile (address and timeout set below).
const F32_PROFILE: &str = r#"[device]
protocol = "tcp"
address = "127.0.0.1:5020"
unit_id = 1
timeout_ms = 50

[command]
register = 0
type = "f32"
word_order = "high-first"
raw = [-10.0, 10.0]
volts = [-10.0, 10.0]
min_v = -10.0
max_v = 10.0
safe_v = 0.0

[flow]
table = "input"
register = 0
type = "f32"
word_order = "high-first"
raw = [-40.0, 40.0]
lpm = [-40.0, 40.0]

[sample_counter]
table = "input"
register = 2
type = "u32"
"#;

/// An [`Io`] that times each cycle's read and write.
struct Timed<I> {
    inner: I,
    cycle_s: f64,
    io_s: Vec<f64>,
}

impl<I: Io> Io for Timed<I> {
    fn connect(&mut self) -> Result<(), IoError> {
        self.inner.connect()
    }
    fn is_connected(&self) -> bool {
        self.inner.is_connected()
    }
    fn read_flow(&mut self) -> Result<FlowReading, IoError> {
        let t = Instant::now();
        let out = self.inner.read_flow();
        self.cycle_s = t.elapsed().as_secs_f64();
        out
    }
    fn write_command(&mut self, v_v: f64) -> Result<WriteAck, IoError> {
        let t = Instant::now();
        let out = self.inner.write_command(v_v);
        self.io_s.push(self.cycle_s + t.elapsed().as_secs_f64());
        self.cycle_s = 0.0;
        out
    }
    fn command_range_v(&self) -> (f64, f64) {
        self.inner.command_range_v()
    }
    fn disconnect(&mut self) {
        self.inner.disconnect();
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let cycles = arg(1, 3000.0) as usize;
    let period_ms = arg(2, 10.0);
    let spin_us = arg(3, 200.0);
    let rt = arg(4, 40.0) as u8;
    let realtime_priority = (rt > 0).then_some(rt);
    let which = std::env::args().nth(5).unwrap_or_else(|| "native".into());
    let profile = match which.as_str() {
        "native" => ehvs_runtime::register_map::native_profile(),
        "f32" => DeviceProfile::parse("f32.toml", F32_PROFILE)?,
        other => return Err(format!("profile `{other}`: native or f32").into()),
    };
    let seed = 1;
    let ts = 0.1;
    let time_scale = ts / (period_ms * 1e-3);
    let duration = (cycles - 1) as f64 * ts;
    let reference = SignalSpec::Triangle {
        freq_hz: 0.01,
        amplitude: 9.6,
        offset: 0.0,
    }
    .build(Sampling::new(ts, duration)?)?
    .samples();
    let spec = ControllerSpec::section5(StructureKind::Parallel);
    let rig_config = RigConfig::default();

    // The in-process simulation.
    let (mut c_sim, _) = spec.build(ts, 10.0, &reference)?;
    let sim = simulate(
        &mut c_sim,
        &mut VirtualRig::new(&rig_config, seed)?,
        &reference,
    );

    // The same over Modbus TCP on loopback.
    let server = RigServer::start(
        VirtualRig::new(&rig_config, seed)?,
        &ServerConfig {
            listen: "127.0.0.1:0".parse()?,
            time_scale,
            spin: Duration::from_micros(spin_us as u64),
            realtime_priority,
            profile: profile.clone(),
            ..ServerConfig::default()
        },
    )?;
    let period = Duration::from_secs_f64(period_ms * 1e-3);
    let client = profile
        .with_tcp_address(server.local_addr().to_string())
        .with_timeout(period.mul_f64(0.4));
    let mut io = Timed {
        inner: ModbusIo::new(ModbusConfig::from_profile(client))?,
        cycle_s: 0.0,
        io_s: Vec::with_capacity(cycles + 2),
    };
    io.connect()?;
    let (mut c, _) = spec.build(ts, 10.0, &reference)?;
    let mut config = LoopConfig::new(ts, time_scale, 0.0);
    config.spin = Duration::from_micros(spin_us as u64);
    config.realtime_priority = realtime_priority;
    let mut rec = TrackingRecorder::with_capacity(cycles);
    let report = run_loop(
        &mut c,
        &mut io,
        &reference,
        &config,
        &mut rec,
        &StopFlag::new(),
    )?;
    let server_scheduling = server.scheduling();
    let stats = server.shutdown();

    let us = |s: f64| s * 1e6;
    println!(
        "{} cycles at {period_ms} ms (time scale {time_scale}), spin {spin_us} us, profile {which}",
        report.cycles
    );
    println!(
        "loop: {}; rig clock: {}",
        report.scheduling,
        server_scheduling.map_or_else(|| "not started".to_owned(), |s| s.to_string())
    );
    let q = report.start_error_s;
    println!(
        "cycle start error: p50 {:.1} us, p99 {:.1} us, max {:.1} us, mean {:.1} us",
        us(q.p50),
        us(q.p99),
        us(q.max),
        us(q.mean)
    );
    let l = Quantiles::of(&mut io.io_s);
    println!(
        "io latency (read+write): p50 {:.1} us, p99 {:.1} us, max {:.1} us (n {})",
        us(l.p50),
        us(l.p99),
        us(l.max),
        l.n
    );
    let b = report.busy_s;
    println!(
        "busy (read+compute+write): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        us(b.p50),
        us(b.p99),
        us(b.max)
    );
    println!(
        "deadline misses {}, io error cycles {}, sample slips {}, server late ticks {}",
        report.deadline_misses, report.io_error_cycles, report.sample_slips, stats.late_ticks
    );
    let series = Series {
        ts_s: ts,
        y_d_lpm: rec.y_d_lpm(),
        y_lpm: rec.y_lpm(),
        v_v: rec.v_v(),
        branch: rec.branch(),
        saturated: rec.saturated(),
        y_true_lpm: None,
    };
    let m = Metrics::compute(&series, &MetricsConfig::default())?;
    let ms = sim.metrics(&MetricsConfig::default())?;
    println!(
        "tracking_rms run {:.6} sim {:.6}; tracking_max run {:.6} sim {:.6}",
        m.tracking_rms_lpm, ms.tracking_rms_lpm, m.tracking_max_lpm, ms.tracking_max_lpm
    );
    if rec.len() == sim.len() {
        let dmax = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        println!(
            "sample by sample: max |y_run - y_sim| {:.3e} L/min, max |v_run - v_sim| {:.3e} V",
            dmax(rec.y_lpm(), &sim.y_lpm),
            dmax(rec.v_v(), &sim.v_v)
        );
    }
    Ok(())
}
