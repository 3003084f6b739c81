//! One module per subcommand: its arguments and a `run` that calls the
//! library and writes through [`crate::output::Out`]. Shared argument
//! groups are in [`crate::args`], shared presentations in
//! [`crate::format`] and [`crate::view`]; no subcommand uses another's.

pub mod analyze;
pub mod completions;
pub mod demo;
pub mod design;
pub mod device;
pub mod experiment;
pub mod hinf;
pub mod identify;
pub mod man;
pub mod rig_server;
pub mod run;
pub mod signal;
pub mod simulate;
pub mod validate;
