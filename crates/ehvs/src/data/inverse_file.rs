//! `inverse.toml`: the parameters of the inverse generalized
//! Prandtl–Ishlinskii model, eqs. (1)–(5) with the scalings c_v, c_y of
//! Section 2.2. The identification step writes it; the controller reads it.
//!
//! ```toml
//! [inverse]
//! n = 10                                        # play operators j = 1..n
//! c_v = 10.0                                    # v = c_v·u (V)
//! c_y = 10.0                                    # r = y/c_y (y in L/min)
//! a_l = [0.461584, 0.860918, 0.888605, -0.714533]  # γ_l⁻¹, eq. (3)
//! a_r = [0.376703, 1.079503, 0.863578, -0.554349]  # γ_r⁻¹, eq. (3)
//! b_q = 0.000403                                # q_j = b_q·j, eq. (4)
//! c_g = [13.204966, -0.866600, -0.000001]       # g_j, eq. (5)
//! ```
//!
//! Rules: exactly the table `[inverse]` with these seven keys (unknown keys
//! are rejected, all are required), every number finite, `n` an integer
//! with 0 ≤ n ≤ [`MAX_PLAYS`], `c_v > 0`, `c_y > 0`, `b_q ≥ 0`,
//! `a_l[1] ≠ 0`, `a_r[1] ≠ 0`, and the derived thresholds and weights
//! finite ([`InversePiParams::validate`]). Every problem is one
//! [`ArtefactError`] line naming the file, the line and the field:
//!
//! ```text
//! inverse.toml:4: inverse.c_y: -1 must be > 0
//! inverse.toml:5: inverse.a_l[1]: a2 must be nonzero
//! inverse.toml:9: unknown field `c_x`, expected one of `n`, `c_v`, …
//! ```
//!
//! Reading and writing go through [`Artefact`] (`InversePiParams::read`,
//! `params.write(path, comment)`, …). Floats are written in shortest
//! round-trip form, so reading a written file gives the same bits.
//!
//! ```
//! use ehvs::core::inverse::InversePiParams;
//! use ehvs::data::toml::Artefact;
//! let text = "[inverse]\nn = 2\nc_v = 10\nc_y = 10.0\na_l = [0.5, 0.25, 0, 0]\n\
//!             a_r = [0.4, 0.5, 0.2, -0.1]\nb_q = 0.1\nc_g = [1.0, 0.5, 0.0]\n";
//! let p = InversePiParams::parse("inverse.toml", text)?;
//! assert_eq!(p.n, 2);
//! let bad = text.replace("c_y = 10.0", "c_y = -1");
//! let e = InversePiParams::parse("inverse.toml", &bad).unwrap_err();
//! assert_eq!(e.to_string(), "inverse.toml:4: inverse.c_y: -1 must be > 0");
//! # Ok::<(), ehvs::data::toml::ArtefactError>(())
//! ```

use ehvs_core::inverse::{InverseError, InversePiParams, MAX_PLAYS, ParamField};
use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::toml::{Artefact, ArtefactError, parse_error};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    inverse: RawInverse,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInverse {
    n: Spanned<i64>,
    c_v: Spanned<f64>,
    c_y: Spanned<f64>,
    // Lists of any length, checked by `fixed` (a fixed-size array would
    // silently drop extra values).
    a_l: Spanned<Vec<f64>>,
    a_r: Spanned<Vec<f64>>,
    b_q: Spanned<f64>,
    c_g: Spanned<Vec<f64>>,
}

/// The array `key` with exactly `N` values, or an error naming the file,
/// line, key and both lengths.
fn fixed<const N: usize>(
    file: &str,
    text: &str,
    key: &str,
    v: &Spanned<Vec<f64>>,
) -> Result<[f64; N], ArtefactError> {
    <[f64; N]>::try_from(v.get_ref().as_slice()).map_err(|_| {
        ArtefactError::invalid(
            file,
            text,
            Some(v.span().start),
            format!("inverse.{key}"),
            format!("{} values, expected {N}", v.get_ref().len()),
        )
    })
}

impl RawInverse {
    /// Byte offset of a field's value, for the error line.
    fn span_of(&self, field: ParamField) -> usize {
        match field {
            ParamField::N => self.n.span().start,
            ParamField::CV => self.c_v.span().start,
            ParamField::CY => self.c_y.span().start,
            ParamField::AL(_) => self.a_l.span().start,
            ParamField::AR(_) => self.a_r.span().start,
            ParamField::BQ => self.b_q.span().start,
            ParamField::CG(_) => self.c_g.span().start,
        }
    }
}

#[derive(Serialize)]
struct OutFile<'a> {
    inverse: &'a InversePiParams,
}

/// `inverse.toml`; see the [module docs](self).
impl Artefact for InversePiParams {
    const TABLE: &'static str = "inverse";

    fn parse(file: &str, text: &str) -> Result<Self, ArtefactError> {
        let raw: RawFile =
            toml::from_str(text).map_err(|e| parse_error_with_key(file, text, &e))?;
        let r = raw.inverse;
        let n = *r.n.get_ref();
        let n = usize::try_from(n)
            .ok()
            .filter(|&n| n <= MAX_PLAYS)
            .ok_or_else(|| {
                ArtefactError::invalid(
                    file,
                    text,
                    Some(r.n.span().start),
                    "inverse.n",
                    format!("{n} must be an integer between 0 and {MAX_PLAYS}"),
                )
            })?;
        let params = InversePiParams {
            n,
            c_v: *r.c_v.get_ref(),
            c_y: *r.c_y.get_ref(),
            a_l: fixed(file, text, "a_l", &r.a_l)?,
            a_r: fixed(file, text, "a_r", &r.a_r)?,
            b_q: *r.b_q.get_ref(),
            c_g: fixed(file, text, "c_g", &r.c_g)?,
        };
        params.validate().map_err(|e| {
            let at = e.field().map(|f| r.span_of(f));
            ArtefactError::invalid(file, text, at, field_of(&e), message(&e))
        })?;
        Ok(params)
    }

    fn check_writable(&self, file: &str) -> Result<(), ArtefactError> {
        self.validate()
            .map_err(|e| ArtefactError::unwritable(file, field_of(&e), message(&e)))
    }

    fn document(&self) -> impl Serialize {
        OutFile { inverse: self }
    }
}

/// The dotted key of a validation error (`inverse.c_y`, `inverse.a_l[1]`).
fn field_of(e: &InverseError) -> String {
    e.field()
        .map_or_else(|| "inverse".to_owned(), |f| format!("inverse.{f}"))
}

/// One-line message for a validation error, without the field name (the
/// [`ArtefactError`] carries it).
fn message(e: &InverseError) -> String {
    match e {
        InverseError::NotFinite { value, .. } => format!("{value} is not a finite number"),
        InverseError::NotPositive { value, .. } => format!("{value} must be > 0"),
        InverseError::Negative { value, .. } => format!("{value} must be >= 0"),
        InverseError::ZeroSlope { .. } => "a2 must be nonzero".to_owned(),
        InverseError::TooManyPlays { n, max } => format!("{n} exceeds the maximum {max}"),
        InverseError::DerivedOverflow { j, .. } => {
            format!("too large: the threshold or weight of play j = {j} overflows")
        }
        other => other.to_string(),
    }
}

/// [`parse_error`], with `inverse.<key>: ` in front of the message when the
/// error points at a `key = value` line (wrong type, wrong array length).
fn parse_error_with_key(file: &str, text: &str, e: &toml::de::Error) -> ArtefactError {
    let err = parse_error(file, text, e);
    let key = e.span().and_then(|s| {
        let start = text[..s.start.min(text.len())]
            .rfind('\n')
            .map_or(0, |i| i + 1);
        let line = text[start..].lines().next()?;
        let (key, _) = line.split_once('=')?;
        let key = key.trim();
        let plain = !key.is_empty() && key.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_');
        plain.then(|| key.to_owned())
    });
    match (err, key) {
        (
            ArtefactError::Parse {
                file,
                line,
                message,
            },
            Some(key),
        ) if !message.contains(&format!("`{key}`")) => ArtefactError::Parse {
            file,
            line,
            message: format!("inverse.{key}: {message}"),
        },
        (err, _) => err,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PAPER: &str = "[inverse]
n = 10
c_v = 10.0
c_y = 10.0
a_l = [0.461584, 0.860918, 0.888605, -0.714533]
a_r = [0.376703, 1.079503, 0.863578, -0.554349]
b_q = 0.000403
c_g = [13.204966, -0.866600, -0.000001]
";

    #[test]
    fn reads_the_issue_example() {
        let p = InversePiParams::parse("inverse.toml", PAPER).unwrap();
        assert_eq!(p, InversePiParams::paper());
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let mut p = InversePiParams::paper();
        p.a_l[0] = 0.1 + 0.2; // 0.30000000000000004
        p.c_g[2] = -1.234_567_890_123_456_7e-300;
        let text = p
            .encode(&["identified by CNT-PSO, seed 42".to_owned()])
            .unwrap();
        assert!(
            text.starts_with("# identified by CNT-PSO, seed 42\n[inverse]\n"),
            "{text}"
        );
        let q = InversePiParams::parse("x.toml", &text).unwrap();
        assert_eq!(q.a_l[0].to_bits(), p.a_l[0].to_bits());
        assert_eq!(q.c_g[2].to_bits(), p.c_g[2].to_bits());
        assert_eq!(q, p);
    }

    fn err(text: &str) -> String {
        InversePiParams::parse("inverse.toml", text)
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let cases = [
            (
                "c_y = 10.0",
                "c_y = -1",
                "inverse.toml:4: inverse.c_y: -1 must be > 0",
            ),
            (
                "c_v = 10.0",
                "c_v = 0",
                "inverse.toml:3: inverse.c_v: 0 must be > 0",
            ),
            (
                "n = 10",
                "n = -1",
                "inverse.toml:2: inverse.n: -1 must be an integer between 0 and 32",
            ),
            (
                "n = 10",
                "n = 33",
                "inverse.toml:2: inverse.n: 33 must be an integer between 0 and 32",
            ),
            (
                "b_q = 0.000403",
                "b_q = -0.1",
                "inverse.toml:7: inverse.b_q: -0.1 must be >= 0",
            ),
            (
                "b_q = 0.000403",
                "b_q = nan",
                "inverse.toml:7: inverse.b_q: NaN is not a finite number",
            ),
            (
                "a_l = [0.461584, 0.860918,",
                "a_l = [0.461584, 0.0,",
                "inverse.toml:5: inverse.a_l[1]: a2 must be nonzero",
            ),
            (
                "a_r = [0.376703, 1.079503, 0.863578,",
                "a_r = [0.376703, 1.079503, inf,",
                "inverse.toml:6: inverse.a_r[2]: inf is not a finite number",
            ),
            (
                "c_g = [13.204966, -0.866600, -0.000001]",
                "c_g = [13.204966, -0.866600, 1e308]",
                "inverse.toml:8: inverse.c_g[2]: too large: the threshold or weight of play j = 1 overflows",
            ),
        ];
        for (from, to, want) in cases {
            let text = PAPER.replace(from, to);
            assert_ne!(text, PAPER, "{from}");
            assert_eq!(err(&text), want);
        }
    }

    #[test]
    fn structural_errors_are_one_line_with_the_key() {
        let unknown = err(&format!("{PAPER}c_x = 1.0\n"));
        assert!(
            unknown.starts_with("inverse.toml:9: ") && unknown.contains("unknown field `c_x`"),
            "{unknown}"
        );
        let missing = err(&PAPER.replace("b_q = 0.000403\n", ""));
        assert!(missing.contains("missing field `b_q`"), "{missing}");
        let short = err(&PAPER.replace("0.888605, -0.714533]", "0.888605]"));
        assert!(
            short.starts_with("inverse.toml:5: inverse.a_l: "),
            "{short}"
        );
        assert_eq!(short, "inverse.toml:5: inverse.a_l: 3 values, expected 4");
        // One value too many is refused too (it used to be dropped).
        let c_g = PAPER.lines().find(|l| l.starts_with("c_g")).unwrap();
        let long = err(&PAPER.replace(c_g, &c_g.replace('[', "[0.5, ")));
        assert!(
            long.ends_with("inverse.c_g: 4 values, expected 3")
                && long.starts_with("inverse.toml:"),
            "{long}"
        );
        let long_ar = err(&PAPER.replace("a_r = [", "a_r = [1.0, 2.0, "));
        assert!(
            long_ar.ends_with("inverse.a_r: 6 values, expected 4"),
            "{long_ar}"
        );
        let typed = err(&PAPER.replace("c_v = 10.0", "c_v = \"ten\""));
        assert!(
            typed.starts_with("inverse.toml:3: inverse.c_v: "),
            "{typed}"
        );
        let float_n = err(&PAPER.replace("n = 10", "n = 10.5"));
        assert!(
            float_n.starts_with("inverse.toml:2: inverse.n: "),
            "{float_n}"
        );
        let other_table = err(&format!("{PAPER}[extra]\nx = 1\n"));
        assert!(
            other_table.contains("unknown field `extra`"),
            "{other_table}"
        );
        for e in [unknown, missing, short, typed, float_n, other_table] {
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn refuses_to_write_invalid_parameters() {
        let p = InversePiParams {
            c_v: -1.0,
            ..InversePiParams::paper()
        };
        let e = p.encode(&[]).unwrap_err().to_string();
        assert_eq!(e, "<toml>: cannot write inverse.c_v: -1 must be > 0");
    }

    #[test]
    fn writes_atomically_and_reads_back() {
        let dir = std::env::temp_dir().join(format!("ehvs-inverse-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("inverse.toml");
        InversePiParams::paper().write(&path, &[]).unwrap();
        assert_eq!(
            InversePiParams::read(&path).unwrap(),
            InversePiParams::paper()
        );
        let e = InversePiParams::read(&dir.join("missing.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing.toml"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
