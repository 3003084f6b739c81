//! Writes the built-in rig's inverse model and the paper's PID gains (the
//! defaults of `ehvs simulate`) as `inverse.toml` and `pid.toml` into a
//! directory, for timing runs of `ehvs run` (scripts/measure-jitter.sh).
//!
//! ```text
//! cargo run --release -p ehvs-conformance --example controller_files -- DIR
//! ```

use ehvs::data::toml::Artefact;

fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let inv = dir.join("inverse.toml");
    let pid = dir.join("pid.toml");
    if let Err(e) = ehvs::rig::default_inverse()
        .write(&inv, &[])
        .map_err(|e| e.to_string())
        .and_then(|()| {
            ehvs::core::pid::PidGains::PAPER
                .write(&pid, &[])
                .map_err(|e| e.to_string())
        })
    {
        eprintln!("controller_files: {e}");
        std::process::exit(2);
    }
    println!("{}\n{}", inv.display(), pid.display());
}
