//! The rig server through device profiles, over TCP on loopback: the loop
//! against the server for every register type, word order, table and a
//! spread of unit ids; profiles that carry the native map's information
//! give the simulation bit for bit; host names resolve.

mod common;

use std::time::Duration;

use common::covering_specs;
use ehvs_runtime::control_loop::{LoopConfig, LoopReport, Records, run_loop};
use ehvs_runtime::io::Io;
use ehvs_runtime::modbus_client::{ModbusConfig, ModbusIo};
use ehvs_runtime::profile::DeviceProfile;
use ehvs_runtime::register_map::native_profile;
use ehvs_runtime::server::{RigServer, ServerConfig};
use ehvs_runtime::stop::StopFlag;

const N: usize = 151;
/// Rig seconds per wall second: 10 ms per cycle.
const TIME_SCALE: f64 = 10.0;

/// One run of the loop against a fresh server through `server_profile`,
/// the client using `client_profile` (its address replaced).
fn run_once(
    server_profile: &DeviceProfile,
    client_profile: &DeviceProfile,
    reference: &[f64],
) -> (LoopReport, Records) {
    let srv = RigServer::start(
        common::rig(),
        &ServerConfig {
            listen: "127.0.0.1:0".parse().unwrap(),
            time_scale: TIME_SCALE,
            realtime_priority: Some(40),
            profile: server_profile.clone(),
            ..ServerConfig::default()
        },
    )
    .unwrap();
    let period = Duration::from_secs_f64(common::TS / TIME_SCALE);
    let profile = client_profile
        .clone()
        .with_tcp_address(srv.local_addr().to_string())
        .with_timeout(period.mul_f64(0.4));
    let mut io = ModbusIo::new(ModbusConfig::from_profile(profile)).unwrap();
    let mut records = Records::default();
    let report = run_loop(
        &mut common::controller(reference),
        &mut io,
        reference,
        &LoopConfig::new(common::TS, TIME_SCALE, 0.0),
        &mut records,
        &StopFlag::new(),
    )
    .unwrap();
    let stats = srv.shutdown();
    // Every cycle writes once; a write that timed out on a loaded machine
    // is a faulted cycle (the caller retries those runs).
    let faulted = report.io_error_cycles;
    assert!(
        stats.writes + faulted >= report.cycles as u64,
        "{stats:?} {report:?}"
    );
    (report, records)
}

/// Runs up to three times until a run has no I/O fault and no slip (a
/// loaded machine can stall either thread for half a period).
fn run(profile: &DeviceProfile, reference: &[f64]) -> (LoopReport, Records) {
    let mut out = run_once(profile, profile, reference);
    for attempt in 2..=3 {
        if out.0.io_error_cycles == 0 && out.0.sample_slips == 0 {
            break;
        }
        eprintln!(
            "{}: run {} had {} faulted cycles ({:?}) and {} slips, again ({attempt} of 3)",
            profile.source,
            attempt - 1,
            out.0.io_error_cycles,
            out.0.first_error,
            out.0.sample_slips
        );
        out = run_once(profile, profile, reference);
    }
    out
}

#[test]
fn every_type_word_order_table_and_unit_id() {
    let reference = common::reference(N);
    let sim = common::simulation(&reference);
    for (name, spec, same_information) in covering_specs() {
        let profile = common::profile("127.0.0.1:1", &spec);
        let (report, rec) = run(&profile, &reference);
        assert_eq!(report.cycles, N, "{name}");
        assert!(report.final_safe_written, "{name}");
        assert_eq!(
            report.io_error_cycles, 0,
            "{name}: {:?}",
            report.first_error
        );
        let confirmed = rec.0.iter().filter(|r| r.confirmed_v.is_some()).count();
        // FC 06 echoes confirm 16-bit commands; FC 16 confirms nothing.
        let fc06 = profile.command.location.format.registers() == 1;
        assert_eq!(confirmed, if fc06 { N } else { 0 }, "{name}");
        if same_information && report.sample_slips == 0 {
            // Bit for bit: the profile carries the native counts.
            for (k, r) in rec.0.iter().enumerate() {
                let y = r.reading.unwrap().y_lpm;
                assert_eq!(y.to_bits(), sim.y_lpm[k].to_bits(), "{name}: y at {k}");
                assert_eq!(r.v_v.to_bits(), sim.v_v[k].to_bits(), "{name}: v at {k}");
            }
        } else {
            // f32 volts and L/min round each value to 24 bits, and a slip
            // perturbs a few samples: the tracking agrees closely.
            let dy = rec
                .0
                .iter()
                .zip(&sim.y_lpm)
                .map(|(r, y)| (r.reading.unwrap().y_lpm - y).abs())
                .fold(0.0, f64::max);
            let allowed = if report.sample_slips == 0 { 0.02 } else { 1.0 };
            assert!(dy <= allowed, "{name}: max |y - y_sim| = {dy}");
        }
    }
}

#[test]
fn native_profile_against_a_differently_written_same_map() {
    // The server serves the native map; a client profile written another
    // way (no identity block, no status) reads it the same.
    let reference = common::reference(N);
    let sim = common::simulation(&reference);
    let server = native_profile();
    let mut client = native_profile();
    client.identity = None;
    client.status = None;
    let mut out = run_once(&server, &client, &reference);
    for _ in 2..=3 {
        if out.0.io_error_cycles == 0 && out.0.sample_slips == 0 {
            break;
        }
        out = run_once(&server, &client, &reference);
    }
    let (report, rec) = out;
    assert_eq!(report.io_error_cycles, 0, "{:?}", report.first_error);
    if report.sample_slips == 0 {
        for (k, r) in rec.0.iter().enumerate() {
            assert_eq!(
                r.reading.unwrap().y_lpm.to_bits(),
                sim.y_lpm[k].to_bits(),
                "y at {k}"
            );
        }
    }
}

#[test]
fn host_names_resolve() {
    let srv = RigServer::start(
        common::rig(),
        &ServerConfig {
            listen: "127.0.0.1:0".parse().unwrap(),
            time_scale: 100.0,
            realtime_priority: None,
            ..ServerConfig::default()
        },
    )
    .unwrap();
    let address = format!("localhost:{}", srv.local_addr().port());
    let mut io = ModbusIo::new(ModbusConfig::native(&address, Duration::from_millis(500))).unwrap();
    io.connect().unwrap();
    // localhost may resolve to ::1 first; the server listens on 127.0.0.1.
    assert_eq!(io.peer(), Some(srv.local_addr().to_string().as_str()));
    assert_eq!(io.read_flow().unwrap().sample, Some(0));
    let mut bad = ModbusIo::new(ModbusConfig::native(
        "no-such-host.invalid:502",
        Duration::from_millis(500),
    ))
    .unwrap();
    // Refused (or timed out, if the resolver waits), never a panic.
    let e = bad.connect().unwrap_err().to_string();
    assert!(e.starts_with("connect: "), "{e}");
}
