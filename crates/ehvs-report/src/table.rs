//! Report tables: header, rows of cells, number formatting chosen by the
//! caller per cell.

use super::axis::superscript;

/// Whether a number of the paper reproduces in this run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// ✓ reproduces.
    Reproduces,
    /// ✗ this run differs (a real deviation of this run from the paper).
    Differs,
    /// ⚠ paper misprint: the paper's printed value contradicts its own
    /// equations, which this run follows.
    PaperMisprint,
    /// – not comparable (the paper prints no such number, or it depends on
    /// the rig).
    NotComparable,
}

impl Status {
    /// The text shown in the cell.
    pub fn label(self) -> &'static str {
        match self {
            Self::Reproduces => "✓ reproduces",
            Self::Differs => "✗ this run differs",
            Self::PaperMisprint => "⚠ paper misprint",
            Self::NotComparable => "– not comparable",
        }
    }

    pub(crate) fn css_class(self) -> &'static str {
        match self {
            Self::Reproduces => "ok",
            Self::Differs => "bad",
            Self::PaperMisprint => "misprint",
            Self::NotComparable => "na",
        }
    }
}

/// One table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Plain text (escaped when rendered).
    Text(String),
    /// A number shown with `sig` significant digits (see [`format_sig`]),
    /// right-aligned.
    Num {
        /// The number shown.
        value: f64,
        /// Significant digits, 1–17.
        sig: u8,
    },
    /// A reproduction verdict with an optional short note.
    Status {
        /// The verdict.
        status: Status,
        /// Shown after the verdict; may be empty.
        note: String,
    },
    /// An empty cell.
    Empty,
}

impl Cell {
    /// A text cell.
    pub fn text(text: impl Into<String>) -> Self {
        Self::Text(text.into())
    }

    /// A number with `sig` significant digits.
    pub fn num(value: f64, sig: u8) -> Self {
        Self::Num { value, sig }
    }

    /// A verdict without a note.
    pub fn status(status: Status) -> Self {
        Self::Status {
            status,
            note: String::new(),
        }
    }

    /// A verdict with a note, e.g. "atanh domain left at 47 % of the range".
    pub fn status_note(status: Status, note: impl Into<String>) -> Self {
        Self::Status {
            status,
            note: note.into(),
        }
    }

    /// The text shown, before HTML escaping.
    pub fn display(&self) -> String {
        match self {
            Self::Text(t) => t.clone(),
            Self::Num { value, sig } => format_sig(*value, *sig),
            Self::Status { status, note } if note.is_empty() => status.label().to_owned(),
            Self::Status { status, note } => format!("{}: {note}", status.label()),
            Self::Empty => String::new(),
        }
    }
}

/// A table: optional caption, header row, body rows.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Caption shown above the table; empty for none.
    pub caption: String,
    /// Column headings, with units, e.g. "k_p (V·min/L)".
    pub header: Vec<String>,
    /// Rows; a row shorter than the header is padded with empty cells.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table with the given header.
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Self {
            caption: String::new(),
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Sets the caption.
    pub fn caption(mut self, caption: impl Into<String>) -> Self {
        self.caption = caption.into();
        self
    }

    /// Appends a row.
    pub fn row(mut self, cells: Vec<Cell>) -> Self {
        self.rows.push(cells);
        self
    }
}

/// `value` with `sig` significant digits (clamped to 1–17), trailing zeros
/// kept because they are significant: `format_sig(0.99999999, 8)` is
/// `"0.99999999"`, `format_sig(1.5, 3)` is `"1.50"`. Magnitudes from 10⁻⁴
/// up to below 10⁶ are written plainly, others as `9.18×10⁻⁶`. Zero is
/// `"0"`; NaN is `"—"` and infinities `"∞"`/`"-∞"`, so no report ever shows
/// `NaN` or `inf`.
pub fn format_sig(value: f64, sig: u8) -> String {
    if value.is_nan() {
        return "—".to_owned();
    }
    if value.is_infinite() {
        return if value > 0.0 { "∞" } else { "-∞" }.to_owned();
    }
    if value == 0.0 {
        return "0".to_owned();
    }
    let sig = usize::from(sig.clamp(1, 17));
    let s = format!("{:.*e}", sig - 1, value.abs());
    let (mantissa, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let sign = if value < 0.0 { "-" } else { "" };
    if (-4..6).contains(&exp) {
        let body = if exp >= 0 {
            let int_len = exp as usize + 1;
            if digits.len() <= int_len {
                format!("{digits}{}", "0".repeat(int_len - digits.len()))
            } else {
                format!("{}.{}", &digits[..int_len], &digits[int_len..])
            }
        } else {
            format!("0.{}{digits}", "0".repeat((-exp - 1) as usize))
        };
        format!("{sign}{body}")
    } else {
        format!("{sign}{mantissa}×10{}", superscript(exp))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits() {
        assert_eq!(format_sig(0.99999999, 8), "0.99999999");
        assert_eq!(format_sig(0.999_831_93, 8), "0.99983193");
        assert_eq!(format_sig(13.738445, 8), "13.738445");
        assert_eq!(format_sig(3.677_038_57, 9), "3.67703857");
        assert_eq!(format_sig(0.011537, 6), "0.0115370");
        assert_eq!(format_sig(1.5, 3), "1.50");
        assert_eq!(format_sig(197_400.0, 4), "197400");
        assert_eq!(format_sig(-22.163734, 4), "-22.16");
        assert_eq!(format_sig(9.18e-6, 3), "9.18×10⁻⁶");
        assert_eq!(format_sig(3.948e5, 4), "394800");
        assert_eq!(format_sig(6.285e6, 4), "6.285×10⁶");
        assert_eq!(format_sig(0.000_403, 3), "0.000403");
        assert_eq!(format_sig(999_999.7, 3), "1.00×10⁶");
        assert_eq!(format_sig(0.0, 5), "0");
        assert_eq!(format_sig(f64::NAN, 5), "—");
        assert_eq!(format_sig(f64::NEG_INFINITY, 5), "-∞");
    }
}
