//! `plant.toml`: the nominal linear plant `P(s)` (and, optionally, the
//! candidate models it was selected from).
//!
//! ```toml
//! [plant]
//! num = [21.620760, 14.488049]          # highest power of s first
//! den = [1.0, 22.163734, 13.738445]
//! delay_s = 0.0                         # optional input delay, s (default 0)
//!
//! [[candidates]]                        # optional, any number
//! num = [21.5, 14.4]
//! den = [1.0, 22.0, 13.7]
//! delay_s = 0.0                         # optional, as above
//! objective = 3.25                      # the fit's eq. (12) value
//! ```
//!
//! The model is P(s)·e^{−s·delay_s}: any proper num/den and a pure input
//! delay. Files without `delay_s` (all files before it existed) read as
//! delay 0, and a zero delay is not written, so such files round-trip
//! unchanged.
//!
//! Rules: unknown keys are rejected; every coefficient is a finite number;
//! `den` is non-empty, its first (leading) coefficient is nonzero and
//! `deg num <= deg den` (proper); `num` is non-empty; `delay_s` is finite
//! and `>= 0`; `objective` is finite and `>= 0`. Every problem is one [`ArtefactError`] line naming the file,
//! the line, the field and what is wrong, e.g.
//!
//! ```text
//! plant.toml:3: plant.den: leading coefficient is 0 (the first entry is the highest power of s)
//! ```
//!
//! Reading and writing go through [`Artefact`] (`PlantFile::read`,
//! `file.write(path, comment)`, …), which, as for the other artefacts,
//! puts the `comment` lines (the provenance) above the tables.
//!
//! ```
//! use ehvs::data::plant_file::PlantFile;
//! use ehvs::data::toml::Artefact;
//! let f = PlantFile::parse("plant.toml", "[plant]\nnum = [21.62076, 14.488049]\nden = [1.0, 22.163734, 13.738445]\n")?;
//! assert_eq!(f.plant.order(), 2);
//! let e = PlantFile::parse("plant.toml", "[plant]\nnum = [1.0]\nden = [0.0, 1.0]\n").unwrap_err();
//! assert_eq!(e.to_string(), "plant.toml:3: plant.den: leading coefficient is 0 (the first entry is the highest power of s)");
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use ehvs_lti::Tf;
use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::toml::{Artefact, ArtefactError, parse_error};

/// The contents of a `plant.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantFile {
    /// The nominal plant `P(s)` (continuous time).
    pub plant: Tf,
    /// The nominal plant's input delay, s (`>= 0`; 0 when the file has none).
    pub delay_s: f64,
    /// The candidate models and their fit objectives, in file order.
    pub candidates: Vec<PlantCandidate>,
}

/// One candidate model of a `plant.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantCandidate {
    /// The model (continuous time).
    pub plant: Tf,
    /// Its input delay, s (`>= 0`; 0 when the file has none).
    pub delay_s: f64,
    /// Its fit objective (eq. 12), `>= 0`.
    pub objective: f64,
}

impl PlantFile {
    /// A file holding only the nominal plant, without delay.
    #[must_use]
    pub fn new(plant: Tf) -> Self {
        Self {
            plant,
            delay_s: 0.0,
            candidates: Vec::new(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    plant: RawTf,
    #[serde(default)]
    candidates: Vec<RawCandidate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTf {
    num: Spanned<Vec<f64>>,
    den: Spanned<Vec<f64>>,
    #[serde(default)]
    delay_s: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCandidate {
    num: Spanned<Vec<f64>>,
    den: Spanned<Vec<f64>>,
    #[serde(default)]
    delay_s: Option<Spanned<f64>>,
    objective: Spanned<f64>,
}

#[derive(Serialize)]
struct OutFile<'a> {
    plant: OutTf<'a>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    candidates: Vec<OutCandidate<'a>>,
}

#[derive(Serialize)]
struct OutTf<'a> {
    num: &'a [f64],
    den: &'a [f64],
    #[serde(skip_serializing_if = "is_zero")]
    delay_s: f64,
}

/// A zero delay is not written (old files round-trip unchanged).
#[allow(clippy::trivially_copy_pass_by_ref)]
fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

#[derive(Serialize)]
struct OutCandidate<'a> {
    num: &'a [f64],
    den: &'a [f64],
    #[serde(skip_serializing_if = "is_zero")]
    delay_s: f64,
    objective: f64,
}

/// `plant.toml`; see the [module docs](self).
impl Artefact for PlantFile {
    const TABLE: &'static str = "plant";

    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError> {
        let raw: RawFile = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
        let plant = to_tf(file, text, "plant", &raw.plant.num, &raw.plant.den)?;
        let delay_s = to_delay(file, text, "plant", raw.plant.delay_s.as_ref())?;
        let mut candidates = Vec::with_capacity(raw.candidates.len());
        for (i, c) in raw.candidates.iter().enumerate() {
            let name = format!("candidates[{i}]");
            let plant = to_tf(file, text, &name, &c.num, &c.den)?;
            let delay_s = to_delay(file, text, &name, c.delay_s.as_ref())?;
            let objective = *c.objective.get_ref();
            if !(objective.is_finite() && objective >= 0.0) {
                return Err(ArtefactError::invalid(
                    file,
                    text,
                    Some(c.objective.span().start),
                    format!("{name}.objective"),
                    format!("{objective} must be finite and >= 0"),
                ));
            }
            candidates.push(PlantCandidate {
                plant,
                delay_s,
                objective,
            });
        }
        Ok(PlantFile {
            plant,
            delay_s,
            candidates,
        })
    }

    fn check_writable(&self, file: &str) -> Result<(), ArtefactError> {
        let continuous = |name: String, tf: &Tf| {
            if tf.is_discrete() {
                Err(ArtefactError::unwritable(
                    file,
                    name,
                    "a plant file holds continuous-time models only",
                ))
            } else {
                Ok(())
            }
        };
        let delay = |name: String, d: f64| {
            if d.is_finite() && d >= 0.0 {
                Ok(())
            } else {
                Err(ArtefactError::unwritable(
                    file,
                    name,
                    "delay_s must be finite and >= 0",
                ))
            }
        };
        continuous("plant".to_owned(), &self.plant)?;
        delay("plant.delay_s".to_owned(), self.delay_s)?;
        for (i, c) in self.candidates.iter().enumerate() {
            continuous(format!("candidates[{i}]"), &c.plant)?;
            delay(format!("candidates[{i}].delay_s"), c.delay_s)?;
            if !(c.objective.is_finite() && c.objective >= 0.0) {
                return Err(ArtefactError::unwritable(
                    file,
                    format!("candidates[{i}].objective"),
                    "must be finite and >= 0",
                ));
            }
        }
        Ok(())
    }

    fn document(&self) -> impl Serialize {
        OutFile {
            plant: OutTf {
                num: self.plant.num().coeffs(),
                den: self.plant.den().coeffs(),
                delay_s: self.delay_s,
            },
            candidates: self
                .candidates
                .iter()
                .map(|c| OutCandidate {
                    num: c.plant.num().coeffs(),
                    den: c.plant.den().coeffs(),
                    delay_s: c.delay_s,
                    objective: c.objective,
                })
                .collect(),
        }
    }
}

/// The optional `delay_s` of table `table`: 0 when absent, else finite
/// and `>= 0`.
fn to_delay(
    file: &str,
    text: &str,
    table: &str,
    delay: Option<&Spanned<f64>>,
) -> Result<f64, ArtefactError> {
    let Some(d) = delay else {
        return Ok(0.0);
    };
    let x = *d.get_ref();
    if x.is_finite() && x >= 0.0 {
        Ok(x)
    } else {
        Err(ArtefactError::invalid(
            file,
            text,
            Some(d.span().start),
            format!("{table}.delay_s"),
            format!("{x} must be finite and >= 0 (seconds of input delay)"),
        ))
    }
}

/// Validates `num`/`den` and builds the transfer function.
fn to_tf(
    file: &str,
    text: &str,
    table: &str,
    num: &Spanned<Vec<f64>>,
    den: &Spanned<Vec<f64>>,
) -> Result<Tf, ArtefactError> {
    let invalid = |key: &str, span: std::ops::Range<usize>, message: String| {
        ArtefactError::invalid(
            file,
            text,
            Some(span.start),
            format!("{table}.{key}"),
            message,
        )
    };
    for (key, v) in [("num", num), ("den", den)] {
        if v.get_ref().is_empty() {
            return Err(invalid(key, v.span(), "is empty".to_owned()));
        }
        if let Some((i, x)) = v.get_ref().iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(invalid(
                key,
                v.span(),
                format!("entry {i} is {x}, not a finite number"),
            ));
        }
    }
    let d = den.get_ref();
    if d[0] == 0.0 {
        return Err(invalid(
            "den",
            den.span(),
            "leading coefficient is 0 (the first entry is the highest power of s)".to_owned(),
        ));
    }
    let n = num.get_ref();
    let n_deg = n
        .iter()
        .position(|&c| c != 0.0)
        .map_or(0, |i| n.len() - 1 - i);
    if n_deg > d.len() - 1 {
        return Err(invalid(
            "num",
            num.span(),
            format!(
                "degree {n_deg} exceeds the denominator degree {}: the plant must be proper",
                d.len() - 1
            ),
        ));
    }
    Tf::new(n.clone(), d.clone()).map_err(|e| invalid("den", den.span(), e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str =
        "[plant]\nnum = [21.620760, 14.488049]\nden = [1.0, 22.163734, 13.738445]\n";

    #[test]
    fn reads_the_paper_plant() {
        let f = PlantFile::parse("p.toml", PAPER).unwrap();
        assert_eq!(f.plant.num().coeffs(), &[21.620760, 14.488049]);
        assert_eq!(f.plant.den().coeffs(), &[1.0, 22.163734, 13.738445]);
        assert!(f.candidates.is_empty());
    }

    #[test]
    fn round_trips_with_candidates() {
        let mut f =
            PlantFile::new(Tf::new([21.620760, 14.488049], [1.0, 22.163734, 13.738445]).unwrap());
        f.candidates.push(PlantCandidate {
            plant: Tf::new([1.0 / 3.0], [1.0, 0.1, 1e-7]).unwrap(),
            delay_s: 0.0,
            objective: 2.5e-3,
        });
        let text = f.encode(&[]).unwrap();
        assert_eq!(PlantFile::parse("x", &text).unwrap(), f);
        assert!(text.contains("[[candidates]]"));
        // No delay, no key: files from before `delay_s` round-trip unchanged.
        assert!(!text.contains("delay_s"), "{text}");
        f.delay_s = 0.03;
        f.candidates[0].delay_s = 0.002;
        let text = f.encode(&[]).unwrap();
        assert_eq!(PlantFile::parse("x", &text).unwrap(), f);
        assert_eq!(text.matches("delay_s").count(), 2, "{text}");
    }

    #[test]
    fn reads_delays_and_rejects_bad_ones() {
        let f = PlantFile::parse("p", &format!("{PAPER}delay_s = 0.05\n")).unwrap();
        assert!((f.delay_s - 0.05).abs() < 1e-15);
        assert!((PlantFile::parse("p", PAPER).unwrap().delay_s).abs() < f64::MIN_POSITIVE);
        for (bad, line) in [("-0.1", 4), ("nan", 4), ("inf", 4)] {
            let e = PlantFile::parse("p.toml", &format!("{PAPER}delay_s = {bad}\n"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with(&format!("p.toml:{line}: plant.delay_s: ")),
                "{e}"
            );
        }
        let mut f = PlantFile::parse("p", PAPER).unwrap();
        f.delay_s = -1.0;
        assert!(f.encode(&[]).is_err());
    }

    #[test]
    fn errors_name_line_and_field() {
        let cases = [
            (
                "[plant]\nnum = [1.0]\nden = [1.0, 2.0]\nextra = 1\n",
                "p.toml:4: unknown field `extra`",
            ),
            ("[plant]\nnum = [1.0]\n", "p.toml:1: missing field `den`"),
            (
                "[plant]\nnum = []\nden = [1.0]\n",
                "p.toml:2: plant.num: is empty",
            ),
            (
                "[plant]\nnum = [1.0, 2.0, 3.0]\nden = [1.0, 2.0]\n",
                "p.toml:2: plant.num: degree 2 exceeds the denominator degree 1: the plant must be proper",
            ),
            (
                "[plant]\nnum = [1.0]\nden = [1.0, nan]\n",
                "p.toml:3: plant.den: entry 1 is NaN, not a finite number",
            ),
            (
                "[plant]\nnum = [1.0]\nden = [1.0]\n[[candidates]]\nnum = [1.0]\nden = [1.0]\nobjective = -1.0\n",
                "p.toml:7: candidates[0].objective: -1 must be finite and >= 0",
            ),
            (
                "[plant]\nnum = [1.0]\nden = \"x\"\n",
                "p.toml:3: invalid type: string \"x\", expected a sequence",
            ),
        ];
        for (text, want) in cases {
            let got = PlantFile::parse("p.toml", text).unwrap_err().to_string();
            assert!(got.starts_with(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "{got}");
        }
    }

    #[test]
    fn writes_atomically_and_reports_io_errors() {
        let dir = std::env::temp_dir().join(format!("ehvs-plant-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("plant.toml");
        let f = PlantFile::parse("p", PAPER).unwrap();
        f.write(&p, &[]).unwrap();
        assert_eq!(PlantFile::read(&p).unwrap(), f);
        std::fs::remove_dir_all(&dir).unwrap();
        let missing =
            PlantFile::read(std::path::Path::new("/nonexistent-ehvs/plant.toml")).unwrap_err();
        assert!(
            missing
                .to_string()
                .starts_with("/nonexistent-ehvs/plant.toml: ")
        );
    }
}
