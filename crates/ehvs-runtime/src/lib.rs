//! # ehvs-runtime
//!
//! Runs the parallel feedforward-plus-feedback controller of ehvs-core in
//! real time against a rig, through a transport trait ([`io::Io`]).
//!
//! | module | what |
//! |---|---|
//! | [`control_loop`] | the fixed-rate loop (absolute deadlines, faults, safe command, stop) |
//! | [`session`] | a real-time run over Modbus TCP or RTU through any profile: connect, timing check, signals (and their cause), log, loop, report |
//! | [`io`] | the transport trait between the loop and a rig, typed errors |
//! | [`modbus_client`] | Modbus TCP / RTU backend for any device profile (TCP_NODELAY, per-call timeout, echo check, reconnect) |
//! | [`profile`] | device profiles (`device.toml`): registers, types, scaling, safety |
//! | [`codec`] | a raw value as one or two registers (i16, u16, i32, u32, f32; word order) |
//! | [`linear_map`] | the two-point raw ↔ physical map, exact rounding rules |
//! | [`virtual_io`] | the virtual rig in-process, in lockstep with the loop |
//! | [`server`] | the virtual rig as a Modbus TCP / RTU server through any profile, on its own clock |
//! | [`server_event`] | what the server reports (connections, refusals, watchdog, timeouts) |
//! | [`register_map`] | ehvs's own register map: the native profile and the device information |
//! | [`rig_model`] | what the server and the in-process backend need of a rig |
//! | [`log`] | the CSV log, one row per cycle, written as it goes |
//! | [`tracking`] | the series a run's tracking metrics are computed from |
//! | [`pacer`] | absolute-deadline waits (sleep, then spin) |
//! | [`realtime`] | SCHED_FIFO for the loop and the rig clock, when allowed |
//! | [`stats`] | percentiles of timings |
//! | [`stop`] | stop flag, Ctrl-C / SIGTERM |
//!
//! The library never prints; the `ehvs run` and `ehvs rig-server`
//! subcommands do.

pub mod codec;
pub mod control_loop;
pub mod io;
pub mod linear_map;
pub mod log;
pub mod modbus_client;
pub mod pacer;
pub mod profile;
pub mod realtime;
pub mod register_map;
pub mod rig_model;
pub mod server;
pub mod server_event;
pub mod session;
pub mod stats;
pub mod stop;
pub mod tracking;
pub mod virtual_io;
