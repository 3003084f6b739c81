//! Bad input on the binary, case by case (issue #18): every refusal is
//! status 2, names where the bad value came from (a file given on the
//! command line, or a flag), and shows no number in hundreds of digits;
//! the parsing rules (array lengths, repeated CSV columns, a JSON BOM,
//! repeated JSON keys) and clap's whole message pointing to the
//! subcommand's own help.
//!
//! The files are written here by hand: the paper's inverse model (eqs.
//! 7-10), gains (Section 4) and plant (eq. 13), and small CSV files.

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

fn ehvs(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ehvs"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run ehvs")
}

const INVERSE: &str = "[inverse]
n = 10
c_v = 10.0
c_y = 10.0
a_l = [0.461584, 0.860918, 0.888605, -0.714533]
a_r = [0.376703, 1.079503, 0.863578, -0.554349]
b_q = 0.000403
c_g = [13.204966, -0.866600, -0.000001]
";

/// A CSV file `name` with a header and `rows` rows of `f(i)`.
fn csv(dir: &Path, name: &str, header: &str, rows: usize, f: impl Fn(usize) -> String) {
    let mut s = format!("{header}\n");
    for i in 0..rows {
        s.push_str(&format!("{},{}\n", i as f64 / 10.0, f(i)));
    }
    fs::write(dir.join(name), s).unwrap();
}

fn files(dir: &Path) {
    fs::write(dir.join("inverse.toml"), INVERSE).unwrap();
    fs::write(
        dir.join("pid.toml"),
        "[pid]\nkp = 0.011537\nki = 3.67703857\nkd = 9.18e-6\n",
    )
    .unwrap();
    fs::write(
        dir.join("big_pid.toml"),
        "[pid]\nkp = 1e308\nki = 1\nkd = 0\n",
    )
    .unwrap();
    // A PRBS-like record that excites the model, and one whose r is flat.
    csv(dir, "prbs.csv", "t,r,y", 200, |i| {
        let r = if (i * 7 + i / 3) % 5 < 2 { 1.0 } else { 8.0 };
        format!("{r},{}", r * 0.9)
    });
    csv(dir, "flat_r.csv", "t,r,y", 200, |i| {
        format!("1.5,{}", 1.0 + 0.01 * (i % 3) as f64)
    });
    csv(dir, "flat_e.csv", "t,e", 300, |_| "0.5".to_owned());
    csv(dir, "tri.csv", "t,v", 100, |i| {
        format!("{}", (i % 50) as f64 / 10.0)
    });
    csv(dir, "dup_col.csv", "t,v,y,y", 100, |i| format!("{i},1,2"));
    // A flat rising branch (a_l's first value 0): the feedforward slope is 0.
    fs::write(
        dir.join("flat_inverse.toml"),
        INVERSE.replace("a_l = [0.461584", "a_l = [0"),
    )
    .unwrap();
}

/// Status 2, and the message names a
/// flag (`--x`) or one of the files of the command line; no number of 18
/// or more digits.
fn assert_named(dir: &Path, args: &[&str]) -> String {
    let o = ehvs(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    // One line, or clap's whole message (naming the flags in its body).
    let first = err.as_str();
    let names_file = args
        .iter()
        .filter(|a| !a.starts_with('-') && a.contains('.'))
        .any(|f| first.contains(f));
    assert!(
        first.contains("--") || names_file,
        "{args:?}: names neither a flag nor a file: {first}"
    );
    let longest_digits = err
        .split(|c: char| !c.is_ascii_digit() && c != '.')
        .map(|t| t.bytes().filter(u8::is_ascii_digit).count())
        .max()
        .unwrap_or(0);
    assert!(longest_digits < 18, "{args:?}: a long number: {err}");
    err
}

#[test]
fn every_refusal_names_its_source() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    files(dir);
    let cases: &[&[&str]] = &[
        // The examples.
        &["analyze", "--pid", "big_pid.toml"],
        &["analyze", "--kp", "1e308", "--ki", "1", "--kd", "0"],
        &[
            "identify",
            "dynamics",
            "--data",
            "prbs.csv",
            "flat_r.csv",
            "--out",
            "p.toml",
        ],
        &["design", "cutoff", "--data", "flat_e.csv"],
        &["design", "pid", "--num", "1", "--den", "1", "-1"],
        &[
            "simulate",
            "--inverse",
            "flat_inverse.toml",
            "--duration",
            "5",
        ],
        // Sampling and signal parameters.
        &[
            "analyze", "--kp", "1", "--ki", "1", "--kd", "0", "--ts", "1e300",
        ],
        &["signal", "triangle", "--freq-hz", "1e308", "--out", "x.csv"],
        &["signal", "triangle", "--ts", "1e300", "--out", "x.csv"],
        &["signal", "prbs", "--bits", "40", "--out", "x.csv"],
        &["signal", "sine", "--ts", "0", "--out", "x.csv"],
        &["simulate", "--ts", "1e-300"],
        &["simulate", "--duration", "1e300"],
        &["simulate", "--kv", "-1"],
        &["experiment", "--signal", "missing.csv", "--out", "x.csv"],
        // Parsing.
        &[
            "identify",
            "hysteresis",
            "--data",
            "dup_col.csv",
            "--out",
            "i.toml",
        ],
        &["hinf", "--num", "1", "--den", "0", "0"],
        // clap's own.
        &["identify", "hysteresis"],
        &["simulate", "--structur", "ff"],
        &["signal", "sine", "--preset", "cutof", "--out", "x.csv"],
    ];
    for args in cases {
        assert_named(dir, args);
    }
}

#[test]
fn an_inverse_array_of_another_length_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    // One extra value in c_g (it used to be dropped: a different model).
    let long = INVERSE.replace("c_g = [", "c_g = [0.5, ");
    fs::write(dir.join("long.toml"), long).unwrap();
    let err = assert_named(dir, &["simulate", "--inverse", "long.toml"]);
    assert_eq!(
        err,
        "error: long.toml:8: inverse.c_g: 4 values, expected 3\n"
    );
}

#[test]
fn a_repeated_csv_column_is_refused() {
    let d = tempfile::tempdir().unwrap();
    files(d.path());
    let err = assert_named(d.path(), &["design", "cutoff", "--data", "dup_col.csv"]);
    assert_eq!(
        err,
        "error: dup_col.csv:1: column 'y' appears more than once in the header\n"
    );
}

#[test]
fn json_takes_a_bom_and_refuses_repeated_keys() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    // 1/(s+1) as a state-space system: ‖G‖∞ = 1 at 0 rad/s.
    fs::write(
        dir.join("bom.json"),
        "\u{feff}{\"a\":[[-1]],\"b\":[[1]],\"c\":[[1]],\"d\":[[0]]}",
    )
    .unwrap();
    let o = ehvs(dir, &["hinf", "--ss", "bom.json", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    fs::write(
        dir.join("dup.json"),
        "{\"a\":[[-1]],\"b\":[[1]],\"c\":[[1]],\"d\":[[0]],\n\"a\":[[-2]]}",
    )
    .unwrap();
    let err = assert_named(dir, &["hinf", "--ss", "dup.json"]);
    assert!(
        err.contains("dup.json") && err.contains("duplicate key `a` at line 2"),
        "{err}"
    );
}

#[test]
fn clap_errors_are_whole_and_point_to_the_subcommand_help() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let missing = assert_named(dir, &["identify", "hysteresis"]);
    assert!(
        missing.contains("--data <FILE>") && missing.contains("--out <FILE>"),
        "{missing}"
    );
    assert!(
        missing.ends_with("For more information, try 'ehvs identify hysteresis --help'.\n"),
        "{missing}"
    );
    let similar = assert_named(dir, &["simulate", "--structur", "ff"]);
    assert!(
        similar.contains("a similar argument exists: '--structure'"),
        "{similar}"
    );
    let values = assert_named(
        dir,
        &["signal", "sine", "--preset", "cutof", "--out", "x.csv"],
    );
    assert!(
        values.contains("[possible values: validation, cutoff]"),
        "{values}"
    );
    assert!(values.contains("try 'ehvs signal sine --help'"), "{values}");
}

#[test]
fn signal_takes_the_flag_spellings_of_simulate() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    for args in [
        [
            "signal",
            "triangle",
            "--duration",
            "50",
            "--ts",
            "0.5",
            "--out",
            "a.csv",
        ],
        [
            "signal",
            "triangle",
            "--duration-s",
            "50",
            "--ts-s",
            "0.5",
            "--out",
            "b.csv",
        ],
    ] {
        let o = ehvs(dir, &args);
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // 50 s at 0.5 s, both ends sampled: 101 rows and the header.
    let a = fs::read_to_string(dir.join("a.csv")).unwrap();
    assert_eq!(a.lines().count(), 102);
    assert_eq!(a, fs::read_to_string(dir.join("b.csv")).unwrap());
    // The old spellings stay out of the help.
    let help = ehvs(dir, &["signal", "triangle", "--help"]);
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("--duration <S>") && !help.contains("duration-s"),
        "{help}"
    );
}
