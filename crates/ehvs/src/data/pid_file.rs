//! `pid.toml`: the gains of the PID controller of eq. (14),
//! `K(s) = kp + ki/s + kd·s`.
//!
//! ```toml
//! [pid]
//! kp = 0.011537   # dimensionless (L/min per L/min)
//! ki = 3.67703857 # 1/s
//! kd = 9.18e-6    # s
//! ```
//!
//! Rules: the table `[pid]` with the keys `kp`, `ki`, `kd`, each a finite
//! number; a `controller.toml` ([`super::controller_file`]) reads too, as
//! its gains; unknown keys are rejected. Comments are free; the writer
//! puts the provenance of the gains (norms, seed) in comment lines above the
//! table. Errors are one [`ArtefactError`] line naming file, line and field.
//!
//! Reading and writing go through [`Artefact`] (`PidGains::read`,
//! `gains.write(path, comment)`, …).
//!
//! ```
//! use ehvs::core::pid::PidGains;
//! use ehvs::data::toml::Artefact;
//! let g = PidGains::parse("pid.toml", "[pid]\nkp = 0.011537\nki = 3.67703857\nkd = 9.18e-6\n")?;
//! assert_eq!(g.ki, 3.67703857);
//! let e = PidGains::parse("pid.toml", "[pid]\nkp = 1.0\nki = inf\nkd = 0.0\n").unwrap_err();
//! assert_eq!(e.to_string(), "pid.toml:3: pid.ki: inf is not a finite number");
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use ehvs_core::pid::PidGains;
use serde::Serialize;

use super::controller_file::ControllerFile;
use super::toml::{Artefact, ArtefactError};

#[derive(Serialize)]
struct OutFile {
    pid: OutPid,
}

#[derive(Serialize)]
struct OutPid {
    kp: f64,
    ki: f64,
    kd: f64,
}

/// `pid.toml`; see the [module docs](self).
impl Artefact for PidGains {
    const TABLE: &'static str = "pid";

    /// Any controller file reads as its gains (a `pid.toml` is a
    /// `controller.toml` with the defaults, see
    /// [`super::controller_file`]).
    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError> {
        ControllerFile::parse(file, text).map(|c| c.gains)
    }

    fn check_writable(&self, file: &str) -> Result<(), ArtefactError> {
        for (key, x) in [("kp", self.kp), ("ki", self.ki), ("kd", self.kd)] {
            if !x.is_finite() {
                return Err(ArtefactError::unwritable(
                    file,
                    format!("pid.{key}"),
                    format!("{x} is not finite"),
                ));
            }
        }
        Ok(())
    }

    fn document(&self) -> impl Serialize {
        OutFile {
            pid: OutPid {
                kp: self.kp,
                ki: self.ki,
                kd: self.kd,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_is_exact() {
        let g = PidGains {
            kp: 0.011_554_189_9,
            ki: 3.677_182_899_126_162_6,
            kd: 9.252_249_999e-6,
        };
        let text = g
            .encode(&["ehvs design pid".to_owned(), "seed 1\nfeasible".to_owned()])
            .unwrap();
        assert!(
            text.starts_with("# ehvs design pid\n# seed 1\n# feasible\n[pid]\n"),
            "{text}"
        );
        let back = PidGains::parse("x", &text).unwrap();
        assert_eq!(back.kp.to_bits(), g.kp.to_bits());
        assert_eq!(back.ki.to_bits(), g.ki.to_bits());
        assert_eq!(back.kd.to_bits(), g.kd.to_bits());
    }

    #[test]
    fn errors_are_one_line_with_position() {
        let cases = [
            ("[pid]\nkp = 1.0\nki = 2.0\n", "p:1: missing field `kd`"),
            (
                "[pid]\nkp = 1.0\nki = 2.0\nkd = 0.0\nkf = 1.0\n",
                "p:5: unknown field `kf`",
            ),
            (
                "[pid]\nkp = 1.0\nki = 2.0\nkd = \"a\"\n",
                "p:4: invalid type: string \"a\", expected f64",
            ),
            (
                "[pid]\nkp = nan\nki = 2.0\nkd = 0.0\n",
                "p:2: pid.kp: NaN is not a finite number",
            ),
            ("[gains]\nkp = 1.0\n", "p:1: unknown field `gains`"),
        ];
        for (text, want) in cases {
            let got = PidGains::parse("p", text).unwrap_err().to_string();
            assert!(got.starts_with(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'));
        }
        let g = PidGains {
            kp: f64::NAN,
            ki: 0.0,
            kd: 0.0,
        };
        assert!(g.encode(&[]).is_err());
    }
}
