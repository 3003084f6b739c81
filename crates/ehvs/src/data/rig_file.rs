//! `rig.toml`: the virtual rig's configuration ([`RigConfig`], tables and
//! defaults documented in [`crate::rig::config`]).
//!
//! Rules: every table and key is optional (an empty file is the default
//! rig), unknown keys are rejected, and the values are checked by
//! [`RigConfig::validate`]. Every problem is one [`ArtefactError`] line
//! naming the file, the line and the field, e.g.
//!
//! ```text
//! rig.toml:7: sensor.noise_std_lpm: -0.1: must be finite and >= 0
//! rig.toml:3: unknown field `nois_std_lpm`, expected one of `noise_std_lpm`, …
//! rig.toml:12: dynamics.den: G(s) is not asymptotically stable (a pole has real part >= 0)
//! ```
//!
//! (A field left at its default has no line; an error about it names the
//! line of its table, or none.) Reading and writing go through
//! [`Artefact`] (`RigConfig::read`, `config.write(path, comment)`, …).
//! Floats are written in shortest round-trip form, so reading a written
//! file gives the same configuration.
//!
//! ```
//! use ehvs::data::toml::Artefact;
//! use ehvs::rig::RigConfig;
//! let rig = RigConfig::parse("rig.toml", "[sensor]\nnoise_std_lpm = 0.02\n")?;
//! assert_eq!(rig.sensor.noise_std_lpm, 0.02);
//! assert_eq!(rig.ts_s, 0.1); // the default
//! let e = RigConfig::parse("rig.toml", "ts_s = 0.1\n[sensor]\nnoise_std_lpm = -1\n").unwrap_err();
//! assert_eq!(e.to_string(), "rig.toml:3: sensor.noise_std_lpm: -1: must be finite and >= 0");
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use serde::Serialize;
use toml::de::{DeTable, DeValue};

use super::toml::{Artefact, ArtefactError, parse_error};
use crate::rig::{RigConfig, RigError};

/// `rig.toml`; see the [module docs](self).
impl Artefact for RigConfig {
    const TABLE: &'static str = "rig";

    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError> {
        let config: RigConfig = toml::from_str(text).map_err(|e| parse_error(file, text, &e))?;
        config.validate().map_err(|e| match e {
            RigError::Invalid { field, message } => {
                let at = field_offset(text, &field);
                ArtefactError::invalid(file, text, at, field, message)
            }
            other => ArtefactError::Parse {
                file: file.to_owned(),
                line: 0,
                message: other.to_string(),
            },
        })?;
        Ok(config)
    }

    fn check_writable(&self, file: &str) -> Result<(), ArtefactError> {
        self.validate().map_err(|e| match e {
            RigError::Invalid { field, message } => ArtefactError::unwritable(file, field, message),
            other => ArtefactError::unwritable(file, Self::TABLE, other.to_string()),
        })
    }

    fn document(&self) -> impl Serialize {
        self
    }
}

/// Byte offset of the dotted field `a.b[i].c` in the document, or of the
/// deepest part of it that is in the document (its table, for a key left
/// at its default); `None` if not even the first part is.
fn field_offset(text: &str, field: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = doc.get_ref();
    let mut found = None;
    for part in field.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((n, rest)) => (n, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some((key, value)) = table.iter().find(|(k, _)| k.get_ref().as_ref() == name) else {
            return found;
        };
        found = Some(value.span().start.min(key.span().start));
        match (value.get_ref(), index) {
            (DeValue::Array(items), Some(i)) => {
                if let Some(item) = items.get(i) {
                    found = Some(item.span().start);
                }
                return found;
            }
            (DeValue::Table(t), None) => table = t,
            _ => return found,
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rig::DisturbanceSpec;

    #[test]
    fn empty_file_is_the_default_rig() {
        assert_eq!(RigConfig::parse("r", "").unwrap(), RigConfig::default());
    }

    #[test]
    fn round_trip_is_exact() {
        let mut c = RigConfig::default();
        c.sensor.noise_std_lpm = 0.047_123_456_789_012_3;
        c.input_disturbance = DisturbanceSpec::section5_step();
        c.output_noise = DisturbanceSpec::BandLimited {
            start_s: 5.0,
            std: 0.1,
            cutoff_hz: 2.0,
        };
        let text = c.encode(&["ehvs demo".to_owned()]).unwrap();
        assert!(text.starts_with("# ehvs demo\nts_s = 0.1\n"), "{text}");
        assert_eq!(RigConfig::parse("r", &text).unwrap(), c);
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let cases = [
            (
                "[sensor]\nnois_std_lpm = 1.0\n",
                "r:2: unknown field `nois_std_lpm`",
            ),
            ("ts_s = -0.1\n", "r:1: ts_s: -0.1: must be finite and > 0"),
            (
                "[dynamics]\nnum = [1.0]\nden = [1.0, -2.0]\n",
                "r:3: dynamics.den: G(s) is not asymptotically stable",
            ),
            (
                "[dynamics]\nnum = [1.0]\nden = [1.0, nan]\n",
                "r:3: dynamics.den[1]: NaN is not a finite number",
            ),
            (
                "[valve.hysteresis]\nplays = 0\n",
                "r:2: valve.hysteresis.plays: 0 must be between 1 and 64",
            ),
            (
                "[output_noise]\nkind = \"white\"\nstart_s = 10.0\nstd = -1.0\n",
                "r:4: output_noise.std: -1: must be finite and >= 0",
            ),
            (
                "[input_disturbance]\nkind = \"ramp\"\n",
                "r:2: unknown variant `ramp`",
            ),
            (
                // A default-valued field: the line of its table.
                "[input_disturbance]\nkind = \"sine\"\nstart_s = 0.0\namplitude = 1.0\nfreq_hz = 7.0\n",
                "r:5: input_disturbance.freq_hz: 7 Hz: must be below the Nyquist frequency 5 Hz",
            ),
        ];
        for (text, want) in cases {
            let got = RigConfig::parse("r", text).unwrap_err().to_string();
            assert!(got.starts_with(want), "{text:?}\n got: {got}\nwant: {want}");
            assert!(!got.contains('\n'), "{got}");
        }
    }
}
