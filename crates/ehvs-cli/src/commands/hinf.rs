//! `ehvs hinf`: the H∞ norm and its peak frequency of a transfer function
//! (`--num/--den [--dt]`), a state-space file (`--ss`) or a batch file of
//! either (`--batch`).
//!
//! Output with `--json` (and always for `--batch`, as an array in input
//! order): `{"hinf": <number or null>, "peak_rad_s": <number or null>,
//! "stable": <bool>, "stability": "stable" | "unstable" | "undecided"}`.
//! `hinf` is null when the norm is infinite (unstable system, or a pole on
//! the stability boundary) and when stability cannot be certified in double
//! precision (`"undecided"`: the text says so); `peak_rad_s` is null then
//! too, and also when a finite norm is the limit as ω → ∞ (continuous
//! time, `D ≠ 0`). Stability of a transfer function is decided without
//! computed roots ([`Tf::stability`]).

use std::fmt;
use std::hint::black_box;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use ehvs::lti::{DMatrix, HinfNorm, HinfOptions, LtiError, Ss, Tf, hinf_norm, hinf_norm_tf};
use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::args::{at_least_one, coefficient};
use crate::output::{Layout, Out, outln};

/// Arguments of `ehvs hinf`.
#[derive(Debug, clap::Args)]
#[command(group(
    clap::ArgGroup::new("input").required(true).args(["num", "ss", "batch"])
))]
pub struct HinfArgs {
    /// Numerator coefficients of a transfer function, highest power first.
    #[arg(long, num_args = 1.., allow_negative_numbers = true, value_name = "COEF",
          requires = "den", value_parser = coefficient)]
    num: Option<Vec<f64>>,
    /// Denominator coefficients, highest power first.
    #[arg(long, num_args = 1.., allow_negative_numbers = true, value_name = "COEF",
          requires = "num", value_parser = coefficient)]
    den: Option<Vec<f64>>,
    /// Sample time in seconds: makes `--num/--den` a discrete-time G(z).
    // Read like the coefficients; the transfer function checks its range.
    #[arg(long, value_name = "SECONDS", requires = "num", allow_negative_numbers = true,
          value_parser = coefficient)]
    dt: Option<f64>,
    /// A state-space JSON file {"a":[[..]],"b":[[..]],"c":[[..]],"d":[[..]]}
    /// (rows of numbers; optional "dt" in seconds).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["num", "batch"])]
    ss: Option<PathBuf>,
    /// A JSON array whose items are {"num":[..],"den":[..]} or
    /// {"a":..,"b":..,"c":..,"d":..} (each with an optional "dt"); prints a
    /// JSON array of results in the same order.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["num", "ss"])]
    batch: Option<PathBuf>,
    /// Print {"hinf": .., "peak_rad_s": .., "stable": ..} instead of text.
    #[arg(long)]
    json: bool,
    /// Recompute each norm N times before printing (for timing from outside).
    #[arg(long, value_name = "N", default_value_t = 1, allow_negative_numbers = true,
          value_parser = at_least_one::<u64>)]
    repeat: u64,
}

/// One system of an input file.
#[derive(Debug)]
enum SysSpec {
    Tf {
        num: Vec<f64>,
        den: Vec<f64>,
        dt: Option<f64>,
    },
    Ss {
        a: Vec<Vec<f64>>,
        b: Vec<Vec<f64>>,
        c: Vec<Vec<f64>>,
        d: Vec<Vec<f64>>,
        dt: Option<f64>,
    },
}

impl<'de> Deserialize<'de> for SysSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_map(SysVisitor)
    }
}

struct SysVisitor;

impl<'de> Visitor<'de> for SysVisitor {
    type Value = SysSpec;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(r#"an object {"num":[..],"den":[..]} or {"a":..,"b":..,"c":..,"d":..}"#)
    }

    fn visit_map<M: MapAccess<'de>>(self, mut map: M) -> Result<SysSpec, M::Error> {
        let (mut num, mut den, mut dt) = (None, None, None);
        let (mut a, mut b, mut c, mut d) = (None, None, None, None);
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "num" => num = Some(map.next_value::<Vec<f64>>()?),
                "den" => den = Some(map.next_value::<Vec<f64>>()?),
                "dt" => dt = Some(map.next_value::<f64>()?),
                "a" => a = Some(map.next_value::<Vec<Vec<f64>>>()?),
                "b" => b = Some(map.next_value::<Vec<Vec<f64>>>()?),
                "c" => c = Some(map.next_value::<Vec<Vec<f64>>>()?),
                "d" => d = Some(map.next_value::<Vec<Vec<f64>>>()?),
                other => {
                    return Err(de::Error::unknown_field(
                        other,
                        &["num", "den", "dt", "a", "b", "c", "d"],
                    ));
                }
            }
        }
        let is_tf = num.is_some() || den.is_some();
        let is_ss = a.is_some() || b.is_some() || c.is_some() || d.is_some();
        match (is_tf, is_ss) {
            (true, true) => Err(de::Error::custom(
                "an item has both transfer-function (num/den) and state-space (a/b/c/d) fields",
            )),
            (true, false) => Ok(SysSpec::Tf {
                num: num.ok_or_else(|| de::Error::missing_field("num"))?,
                den: den.ok_or_else(|| de::Error::missing_field("den"))?,
                dt,
            }),
            (false, true) => Ok(SysSpec::Ss {
                a: a.ok_or_else(|| de::Error::missing_field("a"))?,
                b: b.ok_or_else(|| de::Error::missing_field("b"))?,
                c: c.ok_or_else(|| de::Error::missing_field("c"))?,
                d: d.ok_or_else(|| de::Error::missing_field("d"))?,
                dt,
            }),
            (false, false) => Err(de::Error::custom(
                r#"expected {"num":[..],"den":[..]} or {"a":..,"b":..,"c":..,"d":..}"#,
            )),
        }
    }
}

/// A built system.
enum System {
    Tf(Tf),
    Ss(Ss),
}

/// The result printed for one system.
struct Outcome {
    norm: Option<HinfNorm>,
    /// Why the norm is infinite, if it is.
    infinite_because: Option<LtiError>,
    /// Why there is no norm: stability cannot be certified in double
    /// precision.
    undecided_because: Option<LtiError>,
}

fn matrix(field: &str, rows: &[Vec<f64>], cols_if_empty: usize) -> Result<DMatrix<f64>> {
    let nr = rows.len();
    let nc = rows.first().map_or(cols_if_empty, Vec::len);
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            bail!(
                "field \"{field}\": row {} has {} entries, expected {nc} (all rows must have equal length)",
                i + 1,
                r.len()
            );
        }
    }
    Ok(DMatrix::from_fn(nr, nc, |i, j| rows[i][j]))
}

fn build(spec: SysSpec) -> Result<System> {
    match spec {
        SysSpec::Tf { num, den, dt } => Ok(System::Tf(Tf::with_dt(num, den, dt)?)),
        SysSpec::Ss { a, b, c, d, dt } => {
            // Empty matrices: take the missing dimension from the others.
            let n = a.len();
            let m = d.first().map_or(b.first().map_or(0, Vec::len), Vec::len);
            let am = matrix("a", &a, n)?;
            let bm = matrix("b", &b, m)?;
            let cm = matrix("c", &c, n)?;
            let dm = matrix("d", &d, m)?;
            Ok(System::Ss(Ss::with_dt(am, bm, cm, dm, dt)?))
        }
    }
}

fn compute(sys: &System, repeat: u64) -> Result<Outcome> {
    let opts = HinfOptions::default();
    let mut last = None;
    for _ in 0..repeat {
        last = Some(match sys {
            System::Tf(g) => hinf_norm_tf(black_box(g), &opts),
            System::Ss(g) => hinf_norm(black_box(g), &opts),
        });
    }
    match last.unwrap_or(Err(LtiError::NotConverged {
        iterations: 0,
        lower_bound: 0.0,
    })) {
        Ok(n) => Ok(Outcome {
            norm: Some(n),
            infinite_because: None,
            undecided_because: None,
        }),
        Err(e @ (LtiError::Unstable { .. } | LtiError::PoleOnBoundary { .. })) => Ok(Outcome {
            norm: None,
            infinite_because: Some(e),
            undecided_because: None,
        }),
        Err(e @ LtiError::StabilityUndecided { .. }) => Ok(Outcome {
            norm: None,
            infinite_because: None,
            undecided_because: Some(e),
        }),
        Err(e) => Err(anyhow!(e).context("H-infinity norm")),
    }
}

/// The JSON of one result.
#[derive(Debug, Serialize)]
struct HinfJson {
    hinf: Option<f64>,
    peak_rad_s: Option<f64>,
    stable: bool,
    /// `"stable"`, `"unstable"` or `"undecided"` (stability cannot be
    /// certified in double precision; `hinf` is then null and unknown).
    stability: &'static str,
}

fn json_of(o: &Outcome) -> HinfJson {
    HinfJson {
        hinf: o.norm.map(|n| n.value),
        peak_rad_s: o.norm.map(|n| n.peak_rad_s),
        stable: o.norm.is_some(),
        stability: if o.norm.is_some() {
            "stable"
        } else if o.undecided_because.is_some() {
            "undecided"
        } else {
            "unstable"
        },
    }
}

fn text_of(o: &Outcome) -> String {
    if let Some(e) = &o.undecided_because {
        return format!("hinf = unknown ({e})");
    }
    match (&o.norm, &o.infinite_because) {
        (Some(n), _) if n.peak_rad_s.is_finite() => {
            format!("hinf = {} at {} rad/s", n.value, n.peak_rad_s)
        }
        (Some(n), _) => format!("hinf = {} as w -> infinity", n.value),
        (None, Some(e)) => format!("hinf = infinity ({e})"),
        (None, None) => "hinf = infinity".to_string(),
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Runs `ehvs hinf`.
///
/// # Errors
/// Bad input (numbers, shapes, files) and solver failures, as one-line
/// messages naming the file, item and field where there is one.
pub fn run(args: &HinfArgs, out: &mut Out) -> Result<()> {
    if let Some(path) = &args.batch {
        let text = read(path)?;
        let specs: Vec<SysSpec> = crate::json_input::parse(&text)
            .with_context(|| format!("{}: not a JSON array of systems", path.display()))?;
        let total = specs.len();
        let mut results = Vec::with_capacity(total);
        for (i, spec) in specs.into_iter().enumerate() {
            let item = || format!("{}: item {} of {total}", path.display(), i + 1);
            let sys = build(spec).with_context(item)?;
            results.push(json_of(&compute(&sys, args.repeat).with_context(item)?));
        }
        return out.json(&results, Layout::Line);
    }
    let sys = if let Some(path) = &args.ss {
        let text = read(path)?;
        let spec: SysSpec = crate::json_input::parse(&text)
            .with_context(|| format!("{}: not a system object", path.display()))?;
        build(spec).with_context(|| path.display().to_string())?
    } else {
        let (Some(num), Some(den)) = (&args.num, &args.den) else {
            bail!("give --num and --den, or --ss FILE, or --batch FILE");
        };
        System::Tf(Tf::with_dt(num.clone(), den.clone(), args.dt).context("--num/--den")?)
    };
    let outcome = compute(&sys, args.repeat).with_context(|| match &args.ss {
        Some(p) => p.display().to_string(),
        None => "--num/--den".to_owned(),
    })?;
    if args.json {
        out.json(&json_of(&outcome), Layout::Line)
    } else {
        outln!(out, "{}", text_of(&outcome));
        Ok(())
    }
}
