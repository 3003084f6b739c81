//! The argument groups several subcommands share, flattened into their
//! argument structs, and the value parsers of every number flag.
//!
//! A parser checks its value when clap reads it and says what is wrong in
//! a few words (`` `x` is not a number``, `0: must be finite and > 0`); the
//! error line names the flag (`error: --ts: 0: must be finite and > 0`,
//! see [`crate::output`]). Number flags take negative values
//! (`allow_negative_numbers`), so `--margin -0.1` reaches its parser
//! instead of being read as a flag `-0`.

use std::net::SocketAddr;
use std::path::PathBuf;

use anyhow::{Context, Result, anyhow};
use clap::{Args, ValueEnum};
use ehvs::core::pid::Integrator;
use ehvs::core::structure::StructureKind;
use ehvs::data::plant_file::PlantFile;
use ehvs::data::toml::Artefact;
use ehvs::design::check::DEFAULT_MARGIN;
use ehvs::design::closed_loop::paper_plant;
use ehvs::design::robust::ModelSet;
use ehvs::design::sampled::MAX_DELAY_SAMPLES;
use ehvs::design::weights::{WeightBounds, Weights};
use ehvs::lti::Tf;
use ehvs::rig::RigConfig;
use ehvs::signal::ReferenceSpec;
use ehvs::sim::ReferenceError;
use ehvs_runtime::register_map::COMMAND_FULL_SCALE_V;

use crate::format::num;

pub use ehvs::optim::DEFAULT_SEED;

// ---------------------------------------------------------------- parsers

/// A number (blanks around it allowed).
pub fn number(text: &str) -> Result<f64, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a number"))
}

/// A finite number > 0.
pub fn positive(text: &str) -> Result<f64, String> {
    let x = number(text)?;
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{}: must be finite and > 0", num(x)))
    }
}

/// A finite number >= 0.
pub fn non_negative(text: &str) -> Result<f64, String> {
    let x = number(text)?;
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(format!("{}: must be finite and >= 0", num(x)))
    }
}

/// A number in the open interval (0, 1).
pub fn unit_interval(text: &str) -> Result<f64, String> {
    let x = number(text)?;
    if x.is_finite() && x > 0.0 && x < 1.0 {
        Ok(x)
    } else {
        Err(format!("{}: must be in (0, 1)", num(x)))
    }
}

/// A valve command within the command full scale, V.
pub fn command_v(text: &str) -> Result<f64, String> {
    let v = number(text)?;
    if v.is_finite() && v.abs() <= COMMAND_FULL_SCALE_V {
        Ok(v)
    } else {
        Err(format!(
            "{}: must be within ±{} V",
            num(v),
            num(COMMAND_FULL_SCALE_V)
        ))
    }
}

/// A polynomial coefficient (one value of `--num`/`--den`).
pub fn coefficient(text: &str) -> Result<f64, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number"))
}

/// An unsigned whole number of type `T` (a count, an index, a seed).
pub fn whole<T: Whole>(text: &str) -> Result<T, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("`{text}` is not an integer in 0..={}", T::MAX))
}

/// A random seed: 0..=2^64 − 1.
pub fn seed(text: &str) -> Result<u64, String> {
    whole(text)
}

/// A whole number >= 1.
pub fn at_least_one<T: Whole>(text: &str) -> Result<T, String> {
    let n: T = whole(text)?;
    if n >= T::ONE {
        Ok(n)
    } else {
        Err(format!("{n}: must be at least 1"))
    }
}

/// An `IP:PORT` address.
pub fn address(text: &str) -> Result<SocketAddr, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("`{text}` is not an address IP:PORT (e.g. 127.0.0.1:5020)"))
}

/// The unsigned integer types of the number flags.
pub trait Whole:
    std::str::FromStr + std::fmt::Display + PartialOrd + Copy + Send + Sync + 'static
{
    /// The largest value.
    const MAX: Self;
    /// One.
    const ONE: Self;
}

macro_rules! whole {
    ($($t:ty),*) => {$(
        impl Whole for $t {
            const MAX: Self = <$t>::MAX;
            const ONE: Self = 1;
        }
    )*};
}
whole!(u32, u64, usize);

/// `--structure`: ff, fb, cascade or parallel.
pub fn structure(text: &str) -> Result<StructureKind> {
    text.parse()
        .map_err(|e| anyhow!("--structure `{text}`: {e}"))
}

// ---------------------------------------------------------------- groups

/// `--integrator`: how the PID's integral is discretised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum)]
pub enum IntegratorArg {
    // Plain comments: doc comments on the values would switch clap's help
    // to the long layout. Trapezoid, as the LabVIEW PID VIs of the paper's
    // rig; I(k) = I(k−1) + ki·T·e(k); I(k) = I(k−1) + ki·T·e(k−1)
    // (Simulink's default).
    #[default]
    Tustin,
    BackwardEuler,
    ForwardEuler,
}

impl From<IntegratorArg> for Integrator {
    fn from(a: IntegratorArg) -> Self {
        match a {
            IntegratorArg::Tustin => Self::Tustin,
            IntegratorArg::BackwardEuler => Self::BackwardEuler,
            IntegratorArg::ForwardEuler => Self::ForwardEuler,
        }
    }
}

/// The plant: a file, coefficients, or the paper's P_n (eq. 13).
#[derive(Debug, Args)]
pub struct PlantArgs {
    /// Plant file with `[plant] num/den` (as `ehvs identify dynamics` writes it). Default: the paper's P_n, eq. (13).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["num", "den"])]
    plant: Option<PathBuf>,
    /// Plant numerator coefficients, highest power of s first (spaces or commas).
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true,
          value_name = "COEF", requires = "den", value_parser = coefficient)]
    num: Option<Vec<f64>>,
    /// Plant denominator coefficients, highest power of s first.
    #[arg(long, num_args = 1.., value_delimiter = ',', allow_negative_numbers = true,
          value_name = "COEF", requires = "num", value_parser = coefficient)]
    den: Option<Vec<f64>>,
}

impl PlantArgs {
    /// The plant file, if one is given.
    pub fn file(&self) -> Option<&std::path::Path> {
        self.plant.as_deref()
    }

    /// The plant and where it came from.
    pub fn load(&self) -> Result<(Tf, String)> {
        if let Some(path) = &self.plant {
            let f = PlantFile::read(path)?;
            return Ok((f.plant, path.display().to_string()));
        }
        match (&self.num, &self.den) {
            (Some(n), Some(d)) => {
                let tf = Tf::new(n.clone(), d.clone()).context("--num/--den")?;
                Ok((tf, "--num/--den".to_owned()))
            }
            _ => Ok((paper_plant(), "the paper's P_n, eq. (13)".to_owned())),
        }
    }

    /// The plant, its file's `[[candidates]]` models (none without a
    /// file), each with its plant file's `delay_s` (0 without a file), and
    /// where they came from (`--robust`).
    pub fn load_with_delays(&self) -> Result<DelayedPlants> {
        if let Some(path) = &self.plant {
            let f = PlantFile::read(path)?;
            let candidates = f
                .candidates
                .into_iter()
                .map(|c| (c.plant, c.delay_s))
                .collect();
            return Ok(DelayedPlants {
                plant: f.plant,
                delay_s: f.delay_s,
                candidates,
                from: path.display().to_string(),
            });
        }
        let (plant, from) = self.load()?;
        Ok(DelayedPlants {
            plant,
            delay_s: 0.0,
            candidates: Vec::new(),
            from,
        })
    }
}

/// The nominal plant and the candidates, each with its `delay_s` (s).
#[derive(Debug)]
pub struct DelayedPlants {
    /// The nominal plant's rational part.
    pub plant: Tf,
    /// Its delay, s.
    pub delay_s: f64,
    /// `[[candidates]]`: rational part and delay, s.
    pub candidates: Vec<(Tf, f64)>,
    /// Where the plant came from.
    pub from: String,
}

impl DelayedPlants {
    /// Without `--ts`, a model with `delay_s > 0` is refused: the continuous
    /// certificate (the level set on a rational `P(s)`) cannot include a pure
    /// delay exactly, and a Padé approximant would certify another loop; the
    /// sampled loop treats it exactly (`z^-K`). Only the nominal model counts
    /// unless `robust`.
    pub fn refuse_continuous(&self, robust: bool) -> Result<()> {
        let delayed = if robust {
            self.first_delayed()
        } else {
            (self.delay_s > 0.0).then(|| ("model 0 (nominal)".to_owned(), self.delay_s))
        };
        if let Some((label, d)) = delayed {
            anyhow::bail!(
                "{}: {label}: delay_s = {d} s: the continuous-time certificate cannot include a pure delay; give --ts T (the sampled loop treats it exactly as z^-K, K = delay_s/T)",
                self.from
            );
        }
        Ok(())
    }

    /// The first model with a delay: its name ("model 0 (nominal)", …)
    /// and `delay_s`.
    pub fn first_delayed(&self) -> Option<(String, f64)> {
        std::iter::once(("model 0 (nominal)".to_owned(), self.delay_s))
            .chain(self.candidates.iter().enumerate().map(|(i, c)| {
                (
                    format!("model {} ([[candidates]] entry {})", i + 1, i + 1),
                    c.1,
                )
            }))
            .find(|(_, d)| *d > 0.0)
    }

    /// Each model's delay in whole samples of `ts_s`, nominal first, by
    /// the conversion of `ehvs validate dynamics`
    /// ([`ehvs::ident::model_structure::LinearModel::from_tf`]: a whole
    /// number within 1e-9 relative); one error line naming the file, the
    /// model and the value otherwise.
    pub fn delay_samples(&self, ts_s: f64) -> Result<(u32, Vec<u32>)> {
        use ehvs::ident::model_structure::LinearModel;
        let k = |tf: &Tf, delay_s: f64, label: &str| -> Result<u32> {
            let m = LinearModel::from_tf(tf, delay_s, ts_s).with_context(|| {
                format!(
                    "{}: {label}: delay_s = {delay_s} s at --ts {ts_s} s",
                    self.from
                )
            })?;
            u32::try_from(m.delay_samples).map_err(|_| {
                anyhow!(
                    "{}: {label}: delay_s = {delay_s} s is too many samples of --ts {ts_s} s",
                    self.from
                )
            })
        };
        let nominal = k(&self.plant, self.delay_s, "model 0 (nominal)")?;
        let candidates = self
            .candidates
            .iter()
            .enumerate()
            .map(|(i, (tf, d))| {
                k(
                    tf,
                    *d,
                    &format!("model {} ([[candidates]] entry {})", i + 1, i + 1),
                )
            })
            .collect::<Result<Vec<_>>>()?;
        Ok((nominal, candidates))
    }

    /// [`delay_samples`](Self::delay_samples), each model's total with
    /// `extra_samples` (`--delay-samples`) checked against
    /// [`MAX_DELAY_SAMPLES`]: one error line naming the file otherwise.
    pub fn delay_samples_with(&self, ts_s: f64, extra_samples: u32) -> Result<(u32, Vec<u32>)> {
        let (k0, ks) = self.delay_samples(ts_s)?;
        if let Some(k) = std::iter::once(k0)
            .chain(ks.iter().copied())
            .find(|&k| k.saturating_add(extra_samples) > MAX_DELAY_SAMPLES)
        {
            anyhow::bail!(
                "{}: a model's delay_s of {k} samples plus --delay-samples {extra_samples} exceeds {MAX_DELAY_SAMPLES} samples",
                self.from
            );
        }
        Ok((k0, ks))
    }

    /// The model set: the nominal plant with delay `k0` and the
    /// candidates with theirs (`ks`, in file order), no sampled loop yet.
    pub fn model_set(&self, k0: u32, ks: Vec<u32>) -> ModelSet {
        ModelSet::with_delayed_candidates(
            self.plant.clone(),
            k0,
            self.candidates.iter().map(|c| &c.0).zip(ks),
        )
    }
}

/// The weights of eqs. (19)-(20) and the constraint margin.
#[derive(Debug, Args)]
pub struct WeightArgs {
    /// Cutoff frequency of the weighting functions, Hz (wc = 2*pi*f).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true, default_value_t = 1.0,
          value_parser = positive)]
    cutoff_hz: f64,
    /// M1: high-frequency gain of W_S (eq. 19).
    #[arg(long, value_name = "M1", allow_negative_numbers = true,
          default_value_t = WeightBounds::PAPER.m1, value_parser = number)]
    m1: f64,
    /// N1: W_S is M1/N1 at low frequency.
    #[arg(long, value_name = "N1", allow_negative_numbers = true,
          default_value_t = WeightBounds::PAPER.n1, value_parser = number)]
    n1: f64,
    /// M2: low-frequency gain of W_T (eq. 20).
    #[arg(long, value_name = "M2", allow_negative_numbers = true,
          default_value_t = WeightBounds::PAPER.m2, value_parser = number)]
    m2: f64,
    /// N2: W_T is M2/N2^2 at high frequency.
    #[arg(long, value_name = "N2", allow_negative_numbers = true,
          default_value_t = WeightBounds::PAPER.n2, value_parser = number)]
    n2: f64,
    /// Constraint margin, in (0, 1): feasible means both norms certified <= 1 - margin.
    #[arg(long, value_name = "MARGIN", allow_negative_numbers = true,
          default_value_t = DEFAULT_MARGIN, value_parser = unit_interval)]
    pub margin: f64,
}

impl WeightArgs {
    /// The weights.
    pub fn weights(&self) -> Result<Weights> {
        let b = WeightBounds {
            m1: self.m1,
            n1: self.n1,
            m2: self.m2,
            n2: self.n2,
        };
        Weights::from_hz(self.cutoff_hz, b).context("weights")
    }
}

/// The desired flow and its sampling (`ehvs simulate`, `ehvs run`).
#[derive(Debug, Args)]
pub struct ReferenceArgs {
    // Desired flow (the help text holds brackets rustdoc would read as links).
    #[arg(
        long,
        value_name = "SPEC|FILE.csv",
        help = "Desired flow y_d (L/min): triangle[:FREQ_HZ[:AMPLITUDE[:OFFSET]]], sine:…, prbs:… or a CSV file with columns t and y_d [default: triangle:0.01:9.6]"
    )]
    pub reference: Option<ReferenceSpec>,
    /// Duration of a signal reference, s [default: 100].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = non_negative)]
    pub duration: Option<f64>,
    /// Sample time, s [default: the rig's, 0.1].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = positive)]
    pub ts: Option<f64>,
}

/// A reference that could not be resolved, in the words of the flags.
pub fn reference_error(e: ReferenceError) -> anyhow::Error {
    match e {
        ReferenceError::DurationWithFile { path } => anyhow!(
            "--duration applies to signal references only; {} sets its own length",
            path.display()
        ),
        ReferenceError::SampleTimeMismatch {
            path,
            file_ts_s,
            requested_ts_s,
        } => anyhow!(
            "{}: sample time {} s differs from --ts {} s",
            path.display(),
            num(file_ts_s),
            num(requested_ts_s)
        ),
        ReferenceError::Signal(e) => anyhow!("--reference/--duration/--ts: {e}"),
        e => e.into(),
    }
}

/// The virtual rig: its configuration and the seed of its noise sources.
#[derive(Debug, Args)]
pub struct RigArgs {
    /// Rig configuration (rig.toml); default: the built-in rig.
    #[arg(long, value_name = "FILE")]
    pub rig: Option<PathBuf>,
    /// Random seed of every noise source of the rig [default: 1].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = seed)]
    pub seed: Option<u64>,
}

impl RigArgs {
    /// The rig configuration: the file's, or the built-in rig.
    pub fn config(&self) -> Result<RigConfig> {
        Ok(match &self.rig {
            Some(path) => RigConfig::read(path)?,
            None => RigConfig::default(),
        })
    }

    /// The seed, [`DEFAULT_SEED`] if not given.
    pub fn seed(&self) -> u64 {
        self.seed.unwrap_or(DEFAULT_SEED)
    }
}

/// A real-time run (`ehvs run`, `ehvs experiment --modbus`).
#[derive(Debug, Args)]
pub struct RealtimeArgs {
    /// Rig seconds per wall second; must match the rig server's [default: 1].
    #[arg(long, value_name = "X", allow_negative_numbers = true, value_parser = positive)]
    pub time_scale: Option<f64>,
    /// Valve command on a fault and at exit, V [default: the profile's safe_v; 0 with --modbus].
    #[arg(long, value_name = "V", allow_negative_numbers = true, value_parser = command_v)]
    pub safe_v: Option<f64>,
    /// Write one CSV row per cycle to this file, as the run goes.
    #[arg(long, value_name = "FILE")]
    pub log: Option<PathBuf>,
    /// Device profile (device.toml) of any Modbus TCP or RTU device, instead of --modbus.
    #[arg(long, value_name = "FILE", conflicts_with = "modbus")]
    pub device: Option<PathBuf>,
    /// Stop (exit status 3) once more than N cycles faulted.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64))]
    pub max_faults: Option<u64>,
    /// Stop (exit status 3) once more than N sample slips were seen.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64))]
    pub max_slips: Option<u64>,
    /// Serve a live view of the run at http://ADDR/ (IP:PORT; 127.0.0.1:0: any free port).
    #[arg(long, value_name = "ADDR", value_parser = address)]
    pub dashboard: Option<SocketAddr>,
    /// Replace an existing --log file (a log is a measurement: refused otherwise).
    #[arg(long, requires = "log")]
    pub force: bool,
}

/// A Modbus TCP address `HOST:PORT` (a host name is resolved at connect).
///
/// # Errors
/// No `:PORT`, a port that is not 1..=65535, or an empty host.
pub fn host_port(text: &str) -> Result<String, String> {
    let text = text.trim();
    let bad = || format!("`{text}` is not HOST:PORT (e.g. 127.0.0.1:5020 or localhost:5020)");
    let (host, port) = text.rsplit_once(':').ok_or_else(bad)?;
    match port.parse::<u16>() {
        Ok(p) if p > 0 && !host.is_empty() => Ok(text.to_owned()),
        _ => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parsers_accept_and_refuse_with_the_reason() {
        assert_eq!(number(" -0.5 ").map(f64::to_bits), Ok((-0.5f64).to_bits()));
        assert_eq!(number("x"), Err("`x` is not a number".to_owned()));
        assert_eq!(positive("0"), Err("0: must be finite and > 0".to_owned()));
        assert_eq!(
            positive("inf"),
            Err("inf: must be finite and > 0".to_owned())
        );
        assert_eq!(
            non_negative("-0.1"),
            Err("-0.1: must be finite and >= 0".to_owned())
        );
        assert!(non_negative("0").is_ok());
        assert_eq!(
            unit_interval("-0.1"),
            Err("-0.1: must be in (0, 1)".to_owned())
        );
        assert_eq!(unit_interval("1"), Err("1: must be in (0, 1)".to_owned()));
        assert!(unit_interval("1e-9").is_ok());
        assert_eq!(command_v("11"), Err("11: must be within ±10 V".to_owned()));
        assert!(command_v("-10").is_ok());
        assert_eq!(
            positive("-1e300"),
            Err("-1e300: must be finite and > 0".to_owned())
        );
        assert_eq!(
            command_v("1e200"),
            Err("1e200: must be within ±10 V".to_owned())
        );
        assert_eq!(coefficient("y"), Err("\"y\" is not a number".to_owned()));
        assert_eq!(
            seed("-3"),
            Err("`-3` is not an integer in 0..=18446744073709551615".to_owned())
        );
        assert_eq!(whole::<u32>("7"), Ok(7));
        assert_eq!(
            at_least_one::<u64>("0"),
            Err("0: must be at least 1".to_owned())
        );
        assert!(
            address("localhost")
                .unwrap_err()
                .contains("is not an address")
        );
        assert!(
            structure("series")
                .unwrap_err()
                .to_string()
                .starts_with("--structure `series`: unknown structure")
        );
    }
}
