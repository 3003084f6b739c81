//! What every TOML artefact (`inverse.toml`, `plant.toml`, `pid.toml`,
//! `controller.toml`, `rig.toml`) shares: the [`Artefact`] trait (read, parse, encode, write),
//! its one-line error naming file, line and key, and the conversion of the
//! TOML reader's errors.
//!
//! A type says how its file is parsed and checked ([`Artefact::parse`],
//! [`Artefact::check_writable`], [`Artefact::document`]); the trait does
//! the rest once for all of them: reading with the file named in the error,
//! the `# ` comment header, encoding, and atomic writing.
//!
//! ```
//! use ehvs::core::pid::PidGains;
//! use ehvs::data::toml::Artefact;
//! let text = PidGains::PAPER.encode(&["the paper's gains".to_owned()])?;
//! assert!(text.starts_with("# the paper's gains\n[pid]\nkp = "));
//! assert_eq!(PidGains::parse("pid.toml", &text)?, PidGains::PAPER);
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use std::fmt;
use std::path::Path;

use serde::Serialize;

use super::atomic::write_atomic;

/// The file name in errors of [`Artefact::encode`], which has no file.
const IN_MEMORY: &str = "<toml>";

/// A value held in one TOML file of its own: `inverse.toml`
/// ([`InversePiParams`](ehvs_core::inverse::InversePiParams)),
/// `plant.toml` ([`PlantFile`](super::plant_file::PlantFile)), `pid.toml`
/// ([`PidGains`](ehvs_core::pid::PidGains)), `controller.toml`
/// ([`ControllerFile`](super::controller_file::ControllerFile)) and
/// `rig.toml` ([`RigConfig`](crate::rig::RigConfig)).
///
/// Readers reject unknown keys (`#[serde(deny_unknown_fields)]`) and wrong
/// lengths; writers refuse a value that would not read back, and write
/// floats in shortest round-trip form, so reading a written file gives the
/// same bits.
pub trait Artefact: Sized {
    /// The top-level table, the field named when the TOML encoder itself
    /// fails (`inverse`, `plant`, `pid`, `rig`).
    const TABLE: &'static str;

    /// Parses and validates the text of a file; `file` names it in errors.
    ///
    /// # Errors
    /// [`ArtefactError::Parse`] or [`ArtefactError::Invalid`], naming the
    /// file, the line and the key.
    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError>;

    /// Checks that the value can be written and read back.
    ///
    /// # Errors
    /// [`ArtefactError::Unwritable`] naming `file` and the field.
    fn check_writable(&self, file: &str) -> Result<(), ArtefactError>;

    /// The tables and keys of the file, for the TOML encoder.
    fn document(&self) -> impl Serialize;

    /// Reads and validates a file.
    ///
    /// # Errors
    /// [`ArtefactError::Io`], or an error of [`Artefact::parse`].
    fn read(path: &Path) -> Result<Self, ArtefactError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ArtefactError::Io {
            file: file.clone(),
            error,
        })?;
        Self::parse(&file, &text)
    }

    /// The text of the file: each line of `comment` as a `# ` line, then
    /// the tables.
    ///
    /// # Errors
    /// [`ArtefactError::Unwritable`] (file `<toml>`) if the value would not
    /// read back.
    fn encode(&self, comment: &[String]) -> Result<String, ArtefactError> {
        encode_as(self, comment, IN_MEMORY)
    }

    /// Writes the file atomically
    /// ([`write_atomic`]): a failed write
    /// never leaves a half file.
    ///
    /// # Errors
    /// As [`Artefact::encode`] (naming `path`), plus [`ArtefactError::Io`].
    fn write(&self, path: &Path, comment: &[String]) -> Result<(), ArtefactError> {
        let file = path.display().to_string();
        let text = encode_as(self, comment, &file)?;
        write_atomic(path, text.as_bytes()).map_err(|error| ArtefactError::Io { file, error })
    }
}

/// [`Artefact::encode`] with `file` named in the errors.
fn encode_as<A: Artefact>(
    value: &A,
    comment: &[String],
    file: &str,
) -> Result<String, ArtefactError> {
    value.check_writable(file)?;
    let mut text = String::new();
    for line in comment.iter().flat_map(|c| c.lines()) {
        text.push_str("# ");
        text.push_str(line);
        text.push('\n');
    }
    let body = toml::to_string(&value.document())
        .map_err(|e| ArtefactError::unwritable(file, A::TABLE, e.to_string()))?;
    text.push_str(&body);
    Ok(text)
}

/// Everything that can go wrong reading or writing a TOML artefact.
///
/// `line` is 1-based; 0 means the position is unknown (the message then
/// omits it).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArtefactError {
    /// The file could not be read or written.
    #[error("{file}: {error}")]
    Io {
        /// File name.
        file: String,
        /// The operating system's error (printed in the message, so not a
        /// `source()`).
        error: std::io::Error,
    },
    /// Not valid TOML, or not the expected tables and keys (unknown key,
    /// missing key, wrong type).
    #[error("{}: {message}", Location(file, *line))]
    Parse {
        /// File name.
        file: String,
        /// Line of the problem (0: unknown).
        line: usize,
        /// What the TOML reader reported (one line).
        message: String,
    },
    /// A value parses but is not acceptable.
    #[error("{}: {field}: {message}", Location(file, *line))]
    Invalid {
        /// File name.
        file: String,
        /// Line of the value (0: unknown).
        line: usize,
        /// The key, as a dotted path (`plant.den`, `candidates[2].objective`).
        field: String,
        /// What is wrong, with the rejected value.
        message: String,
    },
    /// The data to write is not representable (e.g. not finite).
    #[error("{file}: cannot write {field}: {message}")]
    Unwritable {
        /// File name (or `<toml>` when encoding in memory).
        file: String,
        /// The key, as a dotted path.
        field: String,
        /// Why it cannot be written.
        message: String,
    },
}

impl ArtefactError {
    /// An [`ArtefactError::Invalid`] at byte offset `at` of `text` (`None`:
    /// line unknown).
    pub(crate) fn invalid(
        file: &str,
        text: &str,
        at: Option<usize>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            file: file.to_owned(),
            line: at.map_or(0, |at| line_of(text, at)),
            field: field.into(),
            message: message.into(),
        }
    }

    /// An [`ArtefactError::Unwritable`].
    pub(crate) fn unwritable(
        file: &str,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Self::Unwritable {
            file: file.to_owned(),
            field: field.into(),
            message: message.into(),
        }
    }
}

/// `file:line` or just `file`.
struct Location<'a>(&'a str, usize);

impl fmt::Display for Location<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.1 == 0 {
            f.write_str(self.0)
        } else {
            write!(f, "{}:{}", self.0, self.1)
        }
    }
}

/// 1-based line of byte offset `at` in `text`.
pub(crate) fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    1 + text.as_bytes()[..at]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// Converts a TOML deserialisation error into a one-line [`ArtefactError`].
pub(crate) fn parse_error(file: &str, text: &str, e: &toml::de::Error) -> ArtefactError {
    let line = e.span().map_or(0, |s| line_of(text, s.start));
    let message = e
        .message()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    ArtefactError::Parse {
        file: file.to_owned(),
        line,
        message,
    }
}
