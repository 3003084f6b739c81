//! Issue 14 item 5: the controller file defines the controller that runs.
//! `design pid --ts --kv --out` writes the sample time and k_v; `run`
//! refuses another sample time before it touches the rig; `simulate`
//! runs the file's k_v. Expectations from the rules.

#![allow(clippy::float_cmp)] // values written and read back exactly

mod runtime_support;

use ehvs::data::controller_file::ControllerFile;
use ehvs::data::toml::Artefact;
use runtime_support::{controller_files, ehvs};

#[test]
fn design_writes_ts_and_kv_and_run_refuses_another_sample_time() {
    let dir = tempfile::tempdir().unwrap();
    let (inv, _pid) = controller_files(dir.path());
    let ctrl = dir.path().join("controller.toml");
    let o = ehvs()
        .args(["design", "pid", "--ts", "0.05", "--kv", "0.7", "--out"])
        .arg(&ctrl)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let file = ControllerFile::read(&ctrl).unwrap();
    assert_eq!(file.ts_s, Some(0.05));
    let s = file.structure.unwrap();
    assert_eq!(s.kv_v_per_lpm, Some(0.7));
    assert!(file.certificate.is_some());

    // Another sample time: exit 2 before any connection (nothing listens
    // on port 9 of loopback; a refusal there would be a different error).
    let o = ehvs()
        .args(["run", "--modbus", "127.0.0.1:9", "--ts", "0.1", "--inverse"])
        .arg(&inv)
        .arg("--pid")
        .arg(&ctrl)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--ts 0.1"), "{stderr}");
    assert!(stderr.contains("ts_s = 0.05"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");

    // simulate takes the file's sample time and k_v.
    let o = ehvs()
        .args(["simulate", "--json", "--inverse"])
        .arg(&inv)
        .arg("--pid")
        .arg(&ctrl)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["kv_v_per_lpm"], 0.7);
    assert_eq!(v["ts_s"], 0.05);
}
