//! Measurement and run files: CSV with a header row, a uniformly sampled
//! time column `t` in seconds and named signal columns.
//!
//! Reading is strict so that a bad file fails loudly instead of giving a
//! wrong fit: every problem is a [`DataError`] whose one-line `Display`
//! names the file, the line, the column and what is wrong, e.g.
//!
//! ```text
//! tri.csv:17: column 'y': "abc" is not a number
//! ```
//!
//! Rules for [`read_measurement`] (and [`parse_measurement`] on bytes):
//! - the first record is the header; names are trimmed; a leading UTF-8 byte
//!   order mark is ignored; empty lines are skipped;
//! - every row has as many fields as the header (no ragged rows, so a file
//!   cut off in the middle of a row is an error, not a shorter measurement);
//! - every required column is present exactly once, and every value in it is
//!   a finite number (`NaN`, `inf` and overflowing literals like `1e999` are
//!   rejected); columns the [`ColumnSpec`] does not ask for are ignored
//!   unless [`ColumnSpec::keep_all_columns`] is set;
//! - time strictly increases and every sampling interval lies within
//!   [`SAMPLING_TOLERANCE`] (1 %) of the median interval;
//! - there are at least [`ColumnSpec::min_samples`] rows (and never fewer
//!   than 2, the least that defines a sampling interval).
//!
//! Writing ([`write_csv`], [`encode_csv`]) uses the shortest decimal text that
//! reads back to the same `f64` bit for bit, rejects non-finite values and
//! goes through [`write_atomic`], so a failed
//! write never leaves a truncated file.

use std::fmt;
use std::path::Path;

use thiserror::Error;

use super::atomic::write_atomic;

/// Largest relative deviation of any sampling interval from the median
/// interval that still counts as uniform sampling (1 %, issue 5).
pub const SAMPLING_TOLERANCE: f64 = 0.01;

/// Label used in errors of [`encode_csv`], which has no file name.
const IN_MEMORY: &str = "<csv>";

/// Longest cell text quoted in an error message; longer text is cut with `…`.
const MAX_QUOTED_CHARS: usize = 40;

/// Everything that can be wrong with reading or writing a CSV file.
///
/// `file` is the path as the caller gave it (or the source label of
/// [`parse_measurement`]); `line` is 1-based, the header being line 1.
#[derive(Debug, Error)]
pub enum DataError {
    /// The file could not be read or written.
    #[error("{file}: {error}")]
    Io {
        /// File name.
        file: String,
        /// The underlying I/O error (printed in the message, so not a
        /// `source()`).
        error: std::io::Error,
    },
    /// The file has no header row (it is empty or only blank lines).
    #[error("{file}: empty file (expected a header row such as `t,v,y`)")]
    Empty {
        /// File name.
        file: String,
    },
    /// The file is not valid CSV text (for example invalid UTF-8).
    #[error("{file}:{line}: not valid CSV: {message}")]
    Malformed {
        /// File name.
        file: String,
        /// Line of the bad record (0 when unknown).
        line: u64,
        /// What the CSV parser reported.
        message: String,
    },
    /// Required columns are absent from the header.
    #[error("{file}:1: missing column{} {}; columns found: {}", plural(missing.len()), quoted_list(missing), quoted_list(found))]
    MissingColumns {
        /// File name.
        file: String,
        /// The required names (as they should appear in the file) not found.
        missing: Vec<String>,
        /// Every column name in the header.
        found: Vec<String>,
    },
    /// A column name appears more than once in the header.
    #[error("{file}:1: column '{column}' appears more than once in the header")]
    DuplicateColumn {
        /// File name.
        file: String,
        /// The repeated name.
        column: String,
    },
    /// A row has a different number of fields from the header.
    #[error("{file}:{line}: row has {found} field{} but the header has {expected}", plural(*found))]
    RaggedRow {
        /// File name.
        file: String,
        /// Line of the row.
        line: u64,
        /// Number of header fields.
        expected: usize,
        /// Number of fields in this row.
        found: usize,
    },
    /// A cell of a required column is empty.
    #[error("{file}:{line}: column '{column}': empty value")]
    EmptyValue {
        /// File name.
        file: String,
        /// Line of the row.
        line: u64,
        /// Column name in the file.
        column: String,
    },
    /// A cell of a required column does not parse as a number.
    #[error("{file}:{line}: column '{column}': \"{text}\" is not a number")]
    NotANumber {
        /// File name.
        file: String,
        /// Line of the row.
        line: u64,
        /// Column name in the file.
        column: String,
        /// The cell text (shortened when long).
        text: String,
    },
    /// A cell parses as a number that is not finite (NaN, ±infinity, or a
    /// literal too large for `f64`).
    #[error("{file}:{line}: column '{column}': \"{text}\" is not a finite number")]
    NotFinite {
        /// File name.
        file: String,
        /// Line of the row.
        line: u64,
        /// Column name in the file.
        column: String,
        /// The cell text (shortened when long).
        text: String,
    },
    /// Time does not strictly increase.
    #[error(
        "{file}:{line}: column '{column}': time {time_s} s does not come after the previous {previous_s} s (time must strictly increase)"
    )]
    TimeNotIncreasing {
        /// File name.
        file: String,
        /// Line of the offending sample.
        line: u64,
        /// Time column name in the file.
        column: String,
        /// Time of the previous sample, s.
        previous_s: f64,
        /// Time of this sample, s.
        time_s: f64,
    },
    /// The sampling interval is not uniform within [`SAMPLING_TOLERANCE`].
    #[error(
        "{file}:{line}: column '{column}': sampling is not uniform: interval {interval_s} s here, median {median_s} s ({deviation_pct:.1} % off, limit 1 %); intervals range from {min_s} s (line {min_line}) to {max_s} s (line {max_line})"
    )]
    NonUniformSampling {
        /// File name.
        file: String,
        /// Line of the sample ending the worst interval.
        line: u64,
        /// Time column name in the file.
        column: String,
        /// The worst interval, s.
        interval_s: f64,
        /// The median interval, s.
        median_s: f64,
        /// Relative deviation of the worst interval from the median, %.
        deviation_pct: f64,
        /// Shortest interval, s.
        min_s: f64,
        /// Line of the sample ending the shortest interval.
        min_line: u64,
        /// Longest interval, s.
        max_s: f64,
        /// Line of the sample ending the longest interval.
        max_line: u64,
    },
    /// Fewer data rows than needed.
    #[error("{file}: {found} sample{} but at least {needed} needed", plural(*found))]
    TooFewSamples {
        /// File name.
        file: String,
        /// Data rows found.
        found: usize,
        /// Data rows needed.
        needed: usize,
    },
    /// A column given to the writer is unusable (empty or repeated name, or
    /// a name with a line break).
    #[error("{file}: cannot write column '{column}': {reason}")]
    BadColumnName {
        /// File name.
        file: String,
        /// The column name.
        column: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Columns given to the writer have different lengths.
    #[error("{file}: column '{column}' has {len} values but column '{first}' has {expected}")]
    LengthMismatch {
        /// File name.
        file: String,
        /// The first column, whose length is the reference.
        first: String,
        /// Its length.
        expected: usize,
        /// The column of a different length.
        column: String,
        /// Its length.
        len: usize,
    },
    /// A value given to the writer is not finite.
    #[error(
        "{file}: column '{column}', sample {index}: value is not finite ({value}); refusing to write it"
    )]
    NonFiniteValue {
        /// File name.
        file: String,
        /// Column name.
        column: String,
        /// 0-based sample index.
        index: usize,
        /// The value (NaN or ±inf).
        value: f64,
    },
    /// The writer was given no column at all.
    #[error("{file}: no columns to write")]
    NoColumns {
        /// File name.
        file: String,
    },
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn quoted_list(names: &[String]) -> String {
    if names.is_empty() {
        return "(none)".to_owned();
    }
    names
        .iter()
        .map(|n| format!("'{n}'"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Cell text for an error message: at most [`MAX_QUOTED_CHARS`] characters,
/// with `"` and control characters shown escaped so the message stays one
/// line.
fn shorten(text: &str) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == MAX_QUOTED_CHARS {
            out.push('…');
            break;
        }
        match c {
            '"' => out.push_str("\\\""),
            c if c.is_control() => out.extend(c.escape_default()),
            c => out.push(c),
        }
    }
    out
}

/// Which columns a measurement file must have, under which names, and how
/// many samples it needs.
///
/// Columns are asked for by their *canonical* name (`t`, `v`, `y`, `r`, …),
/// which is how the [`Measurement`] exposes them; [`remap`](Self::remap)
/// says under which name the file holds one (the CLI's `--time-col`,
/// `--input-col`, `--output-col`).
///
/// ```
/// use ehvs::data::csv::ColumnSpec;
/// let spec = ColumnSpec::new()
///     .require("v")
///     .require("y")
///     .remap("y", "flow_lpm")
///     .min_samples(100);
/// assert_eq!(spec.file_name_of("y"), Some("flow_lpm"));
/// assert_eq!(spec.file_name_of("t"), Some("t"));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ColumnSpec {
    /// `(canonical, name in the file)`; the time column `t` is first.
    columns: Vec<(String, String)>,
    min_samples: usize,
    keep_all: bool,
}

impl Default for ColumnSpec {
    fn default() -> Self {
        Self::new()
    }
}

impl ColumnSpec {
    /// Canonical name of the time column.
    pub const TIME: &'static str = "t";

    /// A spec that requires only the time column `t` and 2 samples.
    pub fn new() -> Self {
        Self {
            columns: vec![(Self::TIME.to_owned(), Self::TIME.to_owned())],
            min_samples: 2,
            keep_all: false,
        }
    }

    /// Requires the column `name` (found in the file under the same name
    /// unless [`remap`](Self::remap)ped). Requiring a name twice is a no-op.
    pub fn require(mut self, name: &str) -> Self {
        if !self.columns.iter().any(|(c, _)| c == name) {
            self.columns.push((name.to_owned(), name.to_owned()));
        }
        self
    }

    /// Reads the canonical column `canonical` from the file column
    /// `file_name`; requires `canonical` if it was not yet.
    pub fn remap(mut self, canonical: &str, file_name: &str) -> Self {
        match self.columns.iter_mut().find(|(c, _)| c == canonical) {
            Some(entry) => entry.1 = file_name.to_owned(),
            None => self
                .columns
                .push((canonical.to_owned(), file_name.to_owned())),
        }
        self
    }

    /// The least number of data rows accepted (never below 2).
    pub fn min_samples(mut self, n: usize) -> Self {
        self.min_samples = n.max(2);
        self
    }

    /// Also reads every other column of the file, under its own name, with
    /// the same strictness (every value a finite number).
    pub fn keep_all_columns(mut self) -> Self {
        self.keep_all = true;
        self
    }

    /// Name in the file of the canonical column `canonical`, if required.
    pub fn file_name_of(&self, canonical: &str) -> Option<&str> {
        self.columns
            .iter()
            .find(|(c, _)| c == canonical)
            .map(|(_, f)| f.as_str())
    }

    /// The required minimum number of samples.
    pub fn needed_samples(&self) -> usize {
        self.min_samples
    }
}

/// A rectangular table of named `f64` columns, all of one length.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl Table {
    /// Builds a table; `None` if the columns differ in length or the
    /// numbers of names and columns differ.
    pub fn new(names: Vec<String>, columns: Vec<Vec<f64>>) -> Option<Self> {
        let n = columns.first().map_or(0, Vec::len);
        (names.len() == columns.len() && columns.iter().all(|c| c.len() == n))
            .then_some(Self { names, columns })
    }

    /// Column names in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The column called `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.columns[i].as_slice())
    }

    /// All columns in order.
    pub fn columns(&self) -> &[Vec<f64>] {
        &self.columns
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// `true` when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `(name, values)` pairs, the form [`write_csv`] takes.
    pub fn as_pairs(&self) -> Vec<(&str, &[f64])> {
        self.names
            .iter()
            .zip(&self.columns)
            .map(|(n, c)| (n.as_str(), c.as_slice()))
            .collect()
    }
}

/// A validated measurement: uniformly sampled time `t` (s) plus signal
/// columns, all under their canonical names.
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    source: String,
    table: Table,
    ts_s: f64,
}

impl Measurement {
    /// The file (or source label) it was read from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Sampling interval, s: `(t_last − t_first) / (n − 1)`.
    pub fn ts_s(&self) -> f64 {
        self.ts_s
    }

    /// Time stamps, s.
    pub fn t_s(&self) -> &[f64] {
        &self.table.columns[0]
    }

    /// The column with canonical name `name` (`"t"` is the time).
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.table.column(name)
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.table.len()
    }

    /// Always `false`: a measurement has at least 2 samples.
    pub fn is_empty(&self) -> bool {
        self.table.is_empty()
    }

    /// The columns, time first, under canonical names.
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// Consumes the measurement, returning its table.
    pub fn into_table(self) -> Table {
        self.table
    }
}

/// Reads and validates a measurement file; see the [module docs](self) for
/// the rules.
///
/// # Errors
/// A [`DataError`] naming the file, line, column and problem.
pub fn read_measurement(path: &Path, spec: &ColumnSpec) -> Result<Measurement, DataError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| DataError::Io {
        file: file.clone(),
        error,
    })?;
    parse_measurement(&file, &bytes, spec)
}

/// [`read_measurement`] on bytes already in memory; `source` names them in
/// errors.
///
/// # Errors
/// As [`read_measurement`], less I/O.
pub fn parse_measurement(
    source: &str,
    bytes: &[u8],
    spec: &ColumnSpec,
) -> Result<Measurement, DataError> {
    let raw = parse_raw(source, bytes, Some(spec))?;
    if raw.table.len() < spec.min_samples {
        return Err(DataError::TooFewSamples {
            file: source.to_owned(),
            found: raw.table.len(),
            needed: spec.min_samples,
        });
    }
    let time_name = spec.columns[0].1.as_str();
    let ts_s = check_time(source, time_name, &raw.table.columns[0], &raw.lines)?;
    Ok(Measurement {
        source: source.to_owned(),
        table: raw.table,
        ts_s,
    })
}

/// Reads a CSV file of numbers without any time-column rules: every column
/// must hold finite numbers and every row have the header's width.
///
/// # Errors
/// A [`DataError`] naming the file, line, column and problem.
pub fn read_table(path: &Path) -> Result<Table, DataError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|error| DataError::Io {
        file: file.clone(),
        error,
    })?;
    parse_table(&file, &bytes)
}

/// [`read_table`] on bytes already in memory.
///
/// # Errors
/// As [`read_table`], less I/O.
pub fn parse_table(source: &str, bytes: &[u8]) -> Result<Table, DataError> {
    parse_raw(source, bytes, None).map(|r| r.table)
}

struct Raw {
    table: Table,
    /// Line of each data row.
    lines: Vec<u64>,
}

fn malformed(file: &str, e: &csv::Error) -> DataError {
    DataError::Malformed {
        file: file.to_owned(),
        line: e.position().map_or(0, csv::Position::line),
        message: match e.kind() {
            csv::ErrorKind::Utf8 { err, .. } => {
                format!("invalid UTF-8 in field {}", err.field() + 1)
            }
            _ => e.to_string(),
        },
    }
}

/// Parses the header and the wanted columns. `spec = None` reads every
/// column under its own name.
fn parse_raw(file: &str, bytes: &[u8], spec: Option<&ColumnSpec>) -> Result<Raw, DataError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let mut header = csv::StringRecord::new();
    if !reader
        .read_record(&mut header)
        .map_err(|e| malformed(file, &e))?
    {
        return Err(DataError::Empty {
            file: file.to_owned(),
        });
    }
    let found: Vec<String> = header.iter().map(str::to_owned).collect();
    // Any repeated name, wanted or not: which one is meant is unknowable.
    if let Some(i) = (1..found.len()).find(|&i| found[..i].contains(&found[i])) {
        return Err(DataError::DuplicateColumn {
            file: file.to_owned(),
            column: found[i].clone(),
        });
    }

    // (index in the row, name in the file, name in the table)
    let mut wanted: Vec<(usize, String, String)> = Vec::new();
    match spec {
        Some(spec) => {
            let mut missing = Vec::new();
            for (canonical, in_file) in &spec.columns {
                let hits: Vec<usize> = found
                    .iter()
                    .enumerate()
                    .filter(|(_, n)| *n == in_file)
                    .map(|(i, _)| i)
                    .collect();
                match hits.as_slice() {
                    [] => missing.push(in_file.clone()),
                    [i] => wanted.push((*i, in_file.clone(), canonical.clone())),
                    _ => {
                        return Err(DataError::DuplicateColumn {
                            file: file.to_owned(),
                            column: in_file.clone(),
                        });
                    }
                }
            }
            if !missing.is_empty() {
                return Err(DataError::MissingColumns {
                    file: file.to_owned(),
                    missing,
                    found,
                });
            }
            if spec.keep_all {
                for (i, name) in found.iter().enumerate() {
                    if wanted.iter().any(|(j, _, _)| *j == i) {
                        continue;
                    }
                    if wanted.iter().any(|(_, _, c)| c == name) {
                        // An unused column shadowed by a canonical name.
                        continue;
                    }
                    wanted.push((i, name.clone(), name.clone()));
                }
            }
        }
        None => {
            for (i, name) in found.iter().enumerate() {
                if found[..i].contains(name) {
                    return Err(DataError::DuplicateColumn {
                        file: file.to_owned(),
                        column: name.clone(),
                    });
                }
                wanted.push((i, name.clone(), name.clone()));
            }
        }
    }

    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    let mut lines = Vec::new();
    // One record reused for every row (no allocation per row).
    let mut record = csv::StringRecord::new();
    while reader
        .read_record(&mut record)
        .map_err(|e| malformed(file, &e))?
    {
        let line = record.position().map_or(0, csv::Position::line);
        if record.len() != found.len() {
            return Err(DataError::RaggedRow {
                file: file.to_owned(),
                line,
                expected: found.len(),
                found: record.len(),
            });
        }
        for ((idx, in_file, _), column) in wanted.iter().zip(columns.iter_mut()) {
            let text = &record[*idx];
            column.push(parse_cell(file, line, in_file, text)?);
        }
        lines.push(line);
    }
    let names = wanted.into_iter().map(|(_, _, c)| c).collect();
    Ok(Raw {
        table: Table { names, columns },
        lines,
    })
}

fn parse_cell(file: &str, line: u64, column: &str, text: &str) -> Result<f64, DataError> {
    if text.is_empty() {
        return Err(DataError::EmptyValue {
            file: file.to_owned(),
            line,
            column: column.to_owned(),
        });
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(DataError::NotFinite {
            file: file.to_owned(),
            line,
            column: column.to_owned(),
            text: shorten(text),
        }),
        Err(_) => Err(DataError::NotANumber {
            file: file.to_owned(),
            line,
            column: column.to_owned(),
            text: shorten(text),
        }),
    }
}

/// Checks strictly increasing, uniformly sampled time; returns the mean
/// interval.
fn check_time(file: &str, column: &str, t: &[f64], lines: &[u64]) -> Result<f64, DataError> {
    let mut intervals = Vec::with_capacity(t.len().saturating_sub(1));
    for k in 1..t.len() {
        let dt = t[k] - t[k - 1];
        if dt.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(DataError::TimeNotIncreasing {
                file: file.to_owned(),
                line: lines[k],
                column: column.to_owned(),
                previous_s: t[k - 1],
                time_s: t[k],
            });
        }
        intervals.push(dt);
    }
    let mut sorted = intervals.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let (mut worst, mut worst_dev) = (0, 0.0_f64);
    let (mut min_k, mut max_k) = (0, 0);
    for (k, &dt) in intervals.iter().enumerate() {
        let dev = (dt - median).abs() / median;
        if dev > worst_dev {
            (worst, worst_dev) = (k, dev);
        }
        if dt < intervals[min_k] {
            min_k = k;
        }
        if dt > intervals[max_k] {
            max_k = k;
        }
    }
    if worst_dev > SAMPLING_TOLERANCE {
        return Err(DataError::NonUniformSampling {
            file: file.to_owned(),
            line: lines[worst + 1],
            column: column.to_owned(),
            interval_s: round_sig(intervals[worst], 6),
            median_s: round_sig(median, 6),
            deviation_pct: 100.0 * worst_dev,
            min_s: round_sig(intervals[min_k], 6),
            min_line: lines[min_k + 1],
            max_s: round_sig(intervals[max_k], 6),
            max_line: lines[max_k + 1],
        });
    }
    let n = t.len();
    Ok((t[n - 1] - t[0]) / (n - 1) as f64)
}

/// `x` rounded to `sig` significant digits (for readable messages: a
/// difference of decimal times like 0.30000000000000004 − 0.2 shows as 0.1).
fn round_sig(x: f64, sig: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let p = sig - 1 - x.abs().log10().floor() as i32;
    if !(-300..=300).contains(&p) {
        return x;
    }
    let scale = 10f64.powi(p);
    let r = (x * scale).round() / scale;
    if r.is_finite() { r } else { x }
}

/// Shortest text that reads back to exactly `v` (finite): plain decimal for
/// magnitudes in [1e-5, 1e16), exponent form otherwise (so `1e-300` is not
/// written with 300 zeros).
fn format_float(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A CSV document of the given columns, as [`write_csv`] writes it.
///
/// # Errors
/// [`DataError::NoColumns`], [`DataError::BadColumnName`],
/// [`DataError::LengthMismatch`] or [`DataError::NonFiniteValue`], with
/// `file` set to `"<csv>"`.
pub fn encode_csv(columns: &[(&str, &[f64])]) -> Result<Vec<u8>, DataError> {
    encode(IN_MEMORY, columns)
}

/// Writes columns as a CSV file with a header row, atomically (temporary
/// file, then rename). Values use the shortest round-trip representation.
///
/// # Errors
/// As [`encode_csv`] (naming `path`), or [`DataError::Io`]; `path` is left
/// untouched on error.
pub fn write_csv(path: &Path, columns: &[(&str, &[f64])]) -> Result<(), DataError> {
    let file = path.display().to_string();
    let bytes = encode(&file, columns)?;
    write_atomic(path, &bytes).map_err(|error| DataError::Io { file, error })
}

fn encode(file: &str, columns: &[(&str, &[f64])]) -> Result<Vec<u8>, DataError> {
    let Some(&(first, first_values)) = columns.first() else {
        return Err(DataError::NoColumns {
            file: file.to_owned(),
        });
    };
    for (i, &(name, values)) in columns.iter().enumerate() {
        let bad = |reason| DataError::BadColumnName {
            file: file.to_owned(),
            column: name.to_owned(),
            reason,
        };
        if name.trim().is_empty() {
            return Err(bad("empty name"));
        }
        if name.trim() != name {
            return Err(bad("leading or trailing white space (readers trim it)"));
        }
        if name.contains(['\n', '\r']) {
            return Err(bad("line break in the name"));
        }
        if columns[..i].iter().any(|&(n, _)| n == name) {
            return Err(bad("name used twice"));
        }
        if values.len() != first_values.len() {
            return Err(DataError::LengthMismatch {
                file: file.to_owned(),
                first: first.to_owned(),
                expected: first_values.len(),
                column: name.to_owned(),
                len: values.len(),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(DataError::NonFiniteValue {
                file: file.to_owned(),
                column: name.to_owned(),
                index,
                value: values[index],
            });
        }
    }
    let mut writer = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let io_err = |e: csv::Error| DataError::Io {
        file: file.to_owned(),
        error: std::io::Error::other(e.to_string()),
    };
    writer
        .write_record(columns.iter().map(|(n, _)| *n))
        .map_err(io_err)?;
    let mut row: Vec<String> = Vec::with_capacity(columns.len());
    for k in 0..first_values.len() {
        row.clear();
        row.extend(columns.iter().map(|(_, v)| format_float(v[k])));
        writer.write_record(&row).map_err(io_err)?;
    }
    writer.into_inner().map_err(|e| DataError::Io {
        file: file.to_owned(),
        error: std::io::Error::other(e.to_string()),
    })
}

impl fmt::Display for Table {
    /// A one-line summary: the column names and the row count.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} rows × [{}]", self.len(), self.names.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_text_round_trips_and_stays_short() {
        for v in [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            -2.5e-6,
            123456.789,
        ] {
            let s = format_float(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
            assert!(s.len() <= 24, "{s}");
        }
        assert_eq!(format_float(0.1), "0.1");
        assert_eq!(format_float(1e-300), "1e-300");
    }

    #[test]
    fn round_sig_cleans_decimal_noise() {
        assert_eq!(
            round_sig(0.30000000000000004 - 0.2, 6).to_bits(),
            0.1_f64.to_bits()
        );
    }

    #[test]
    fn a_repeated_column_is_refused_even_when_unused() {
        let spec = ColumnSpec::new().require("v");
        for text in [
            "t,v,y,y\n0,1,2,3\n0.1,1,2,3\n",
            "t,v,v\n0,1,2\n0.1,1,2\n",
            "t,y,y,v\n0,1,2,3\n0.1,1,2,3\n",
        ] {
            for spec in [spec.clone(), spec.clone().keep_all_columns()] {
                let e = parse_measurement("run.csv", text.as_bytes(), &spec)
                    .unwrap_err()
                    .to_string();
                assert!(
                    e.starts_with("run.csv:1: column '")
                        && e.ends_with("' appears more than once in the header"),
                    "{text:?}: {e}"
                );
            }
        }
    }

    #[test]
    fn shorten_keeps_messages_on_one_line() {
        assert_eq!(shorten("a\"b\nc"), "a\\\"b\\nc");
        assert_eq!(
            shorten(&"x".repeat(50)).chars().count(),
            MAX_QUOTED_CHARS + 1
        );
    }
}
