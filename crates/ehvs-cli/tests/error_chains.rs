//! Every library error either prints its cause or returns it as
//! `source()`, never both (thiserror's rule), so the one line `ehvs`
//! prints (`{:#}`: each message of the chain, joined by `: `) holds each
//! cause once. Walks the `source()` chains of representative errors of
//! every crate and checks that no message contains its source's message.

use std::error::Error;
use std::path::Path;

use ehvs::core::inverse::InverseError;
use ehvs::core::pid::{Pid, PidGains};
use ehvs::data::csv::read_table;
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::design::DesignError;
use ehvs::ident::IdentError;
use ehvs::lti::{LtiError, Tf};
use ehvs::optim::OptimError;
use ehvs::rig::{RigConfig, RigError};
use ehvs::signal::ReferenceSpec;
use ehvs::sim::{MetricsError, SimError};
use ehvs_demo::DemoError;
use ehvs_runtime::control_loop::LoopError;
use ehvs_runtime::io::{IoError, IoOp};
use ehvs_runtime::register_map::MapError;
use ehvs_runtime::server::ServerError;

/// Each message of the chain, outermost first.
fn chain(e: &dyn Error) -> Vec<String> {
    let mut out = vec![e.to_string()];
    let mut cur = e.source();
    while let Some(s) = cur {
        out.push(s.to_string());
        cur = s.source();
    }
    out
}

/// No message of the chain contains the message of its source, and none
/// is empty or spans lines.
fn assert_each_cause_once(e: &dyn Error) {
    let msgs = chain(e);
    for m in &msgs {
        assert!(!m.is_empty() && !m.contains('\n'), "{msgs:?}");
    }
    for pair in msgs.windows(2) {
        assert!(
            !pair[0].contains(&pair[1]),
            "{:?} repeats its source {:?}",
            pair[0],
            pair[1]
        );
    }
}

fn map_error() -> MapError {
    MapError::OutOfRange {
        name: "flow",
        address: 0,
        value: 0x8000,
        reason: "-32768 is not a valid count",
    }
}

/// A rejected rig configuration (`ts_s: -1: must be finite and > 0`).
fn rig_error() -> RigError {
    RigConfig {
        ts_s: -1.0,
        ..RigConfig::default()
    }
    .validate()
    .unwrap_err()
}

fn io_error() -> std::io::Error {
    std::io::Error::from(std::io::ErrorKind::AddrInUse)
}

#[test]
fn library_errors_hold_each_cause_once() {
    let rig_error = rig_error();
    let missing = Path::new("/nonexistent-ehvs-error-chains/plant.toml");
    let errors: Vec<Box<dyn Error>> = vec![
        // ehvs::data
        Box::new(PlantFile::read(missing).unwrap_err()),
        Box::new(PlantFile::parse("p.toml", "[plant]\nnum = [1.0]\n").unwrap_err()),
        Box::new(RigConfig::parse("r.toml", "ts_s = -1\n").unwrap_err()),
        Box::new(read_table(&missing.with_extension("csv")).unwrap_err()),
        // ehvs::sim, ehvs::ident, ehvs::design, ehvs::signal
        Box::new(SimError::from(rig_error.clone())),
        Box::new(SimError::from(
            Pid::new(PidGains::PAPER, -1.0).map(|_| ()).unwrap_err(),
        )),
        Box::new(SimError::from(MetricsError::Empty)),
        Box::new(IdentError::from(OptimError::EmptyBounds)),
        Box::new(IdentError::from(LtiError::ZeroDenominator)),
        Box::new(IdentError::from(InverseError::ZeroSlope {
            field: ehvs::core::inverse::ParamField::AL(1),
        })),
        Box::new(DesignError::from(Tf::new([1.0], [0.0]).unwrap_err())),
        Box::new(DesignError::from(OptimError::EmptyBounds)),
        Box::new("triangle:-1".parse::<ReferenceSpec>().unwrap_err()),
        // ehvs-runtime: the causes are sources, left out of the messages.
        Box::new(ServerError::from(map_error())),
        Box::new(ServerError::Io {
            addr: "127.0.0.1:5020".parse().unwrap(),
            source: io_error(),
        }),
        Box::new(IoError::OutOfRange {
            op: IoOp::Read,
            source: map_error(),
        }),
        Box::new(LoopError::Connect(IoError::OutOfRange {
            op: IoOp::Write,
            source: map_error(),
        })),
        Box::new(LoopError::Thread { source: io_error() }),
        // ehvs-demo
        Box::new(DemoError::Sim {
            stage: "section 5",
            error: SimError::from(rig_error),
        }),
        Box::new(DemoError::Artefact {
            file: "plant.toml".to_owned(),
            error: Box::new(PlantFile::read(missing).unwrap_err()),
        }),
    ];
    for e in &errors {
        assert_each_cause_once(e.as_ref());
    }
}

#[test]
fn the_printed_line_names_each_cause_once() {
    let missing = Path::new("/nonexistent-ehvs-error-chains/plant.toml");
    let e = anyhow::Error::new(PlantFile::read(missing).unwrap_err()).context("--plant");
    assert_eq!(
        format!("{e:#}"),
        "--plant: /nonexistent-ehvs-error-chains/plant.toml: No such file or directory (os error 2)"
    );
    // A cause returned as source() is printed by the chain, not the message.
    let e = anyhow::Error::new(ServerError::Io {
        addr: "127.0.0.1:5020".parse().unwrap(),
        source: io_error(),
    });
    assert_eq!(e.to_string(), "listen on 127.0.0.1:5020");
    assert_eq!(
        format!("{e:#}"),
        format!("listen on 127.0.0.1:5020: {}", io_error())
    );
    let e = anyhow::Error::new(LoopError::Connect(IoError::OutOfRange {
        op: IoOp::Write,
        source: map_error(),
    }));
    assert_eq!(format!("{e:#}"), format!("write: {}", map_error()));
    // A cause printed by the message is not also the source.
    let rig = rig_error();
    let e = SimError::from(rig.clone());
    assert!(e.source().is_none());
    assert_eq!(e.to_string(), format!("rig: {rig}"));
}
