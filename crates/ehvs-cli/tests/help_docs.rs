//! The help a new user meets: the workflow under the top-level help, one
//! example under each subcommand's, shell completions and manual pages.

use std::process::{Command, Output};

fn ehvs(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .args(args)
        .output()
        .expect("run ehvs")
}

fn stdout(args: &[&str]) -> String {
    let o = ehvs(args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

const SUBCOMMANDS: [&str; 12] = [
    "demo",
    "hinf",
    "simulate",
    "rig-server",
    "run",
    "signal",
    "experiment",
    "identify",
    "design",
    "analyze",
    "completions",
    "man",
];

#[test]
fn the_top_help_tells_the_workflow_and_each_subcommand_has_an_example() {
    let top = stdout(&["--help"]);
    assert!(top.contains("Workflow: excite the valve"), "{top}");
    assert!(!top.contains("The ehvs command-line program"), "{top}");
    for sub in SUBCOMMANDS {
        let help = stdout(&[sub, "--help"]);
        assert!(
            help.contains(&format!("Example: ehvs {sub}")),
            "{sub}: {help}"
        );
    }
}

#[test]
fn completions_and_manual_pages() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let script = stdout(&["completions", shell]);
        assert!(
            script.contains("ehvs") && script.contains("identify"),
            "{shell}"
        );
    }
    let page = stdout(&["man"]);
    assert!(page.contains(".TH ehvs 1"), "{page}");
    assert!(page.contains("Workflow"), "{page}");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("man1");
    stdout(&["man", "--dir", out.to_str().unwrap()]);
    for name in [
        "ehvs.1",
        "ehvs-signal-triangle.1",
        "ehvs-identify-dynamics.1",
    ] {
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        assert!(text.starts_with(".ie"), "{name}");
    }
}
