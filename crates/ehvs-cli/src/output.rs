//! Everything `ehvs` writes for its user: stdout through one sink
//! ([`Out`]), JSON through one path ([`Out::json`]), errors as one line on
//! stderr ([`finish`]; a command line clap cannot parse gets clap's whole
//! message, [`usage_error`]).
//!
//! # Stdout
//! One policy for every subcommand: when the reader has gone (`ehvs … |
//! head`) the rest of the output is dropped quietly and the command goes
//! on, so that what it does besides printing (writing a file, the safe
//! command of a real-time run) still happens and the exit status says how
//! it ended. Any other write error also silences the sink; it is reported
//! at the end, as one line with exit status 1, if the command itself
//! succeeded.
//!
//! # JSON
//! Every JSON document is a `Serialize` value (the library's result types,
//! or a view of them that adds the command's own fields). Object keys are
//! sorted, at every level, so the output does not depend on the order in
//! which fields are declared; [`Out::json_headed`] puts a chosen group of
//! fields first. Numbers that are not finite are `null`.

use std::fmt;
use std::io::Write as _;
use std::process::ExitCode;

use anyhow::Result;
use clap::error::{ContextKind, ContextValue, ErrorKind};
use serde::Serialize;

/// `writeln!` to an [`Out`].
macro_rules! outln {
    ($out:expr) => {
        $out.line(format_args!(""))
    };
    ($out:expr, $($arg:tt)*) => {
        $out.line(format_args!($($arg)*))
    };
}
pub(crate) use outln;

/// How a JSON document is laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// One line.
    Line,
    /// Indented, one field per line.
    Pretty,
}

/// The sink of everything written to stdout (see the [module docs](self)).
#[derive(Debug, Default)]
pub struct Out {
    /// The reader has gone.
    closed: bool,
    /// Another write error, kept for the end.
    failed: Option<std::io::Error>,
}

impl Out {
    /// A sink on the process's stdout.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes one line of text for a person, its numbers of hundreds of
    /// digits shortened ([`short_numbers`]).
    pub fn line(&mut self, args: fmt::Arguments<'_>) {
        let text = short_numbers(&args.to_string());
        self.write(|o| {
            o.write_all(text.as_bytes())
                .and_then(|()| o.write_all(b"\n"))
        });
    }

    /// Writes bytes as they are (a generated script or manual page).
    pub fn raw(&mut self, bytes: &[u8]) {
        self.write(|o| o.write_all(bytes));
    }

    /// Writes `value` as one JSON document and a newline.
    ///
    /// # Errors
    /// A value serde_json cannot represent (a map with non-string keys).
    pub fn json<T: Serialize + ?Sized>(&mut self, value: &T, layout: Layout) -> Result<()> {
        let value = serde_json::to_value(value)?;
        self.document(&value, layout)
    }

    /// Writes one JSON object: the fields of `head` first, in their order,
    /// then those of `rest`, sorted.
    ///
    /// # Errors
    /// As [`json`](Self::json); `head` and `rest` must be objects.
    pub fn json_headed<H: Serialize, R: Serialize>(
        &mut self,
        head: &H,
        rest: &R,
        layout: Layout,
    ) -> Result<()> {
        #[derive(Serialize)]
        struct Headed<'a, H> {
            #[serde(flatten)]
            head: &'a H,
            #[serde(flatten)]
            rest: serde_json::Value,
        }
        let doc = Headed {
            head,
            rest: serde_json::to_value(rest)?,
        };
        self.document(&doc, layout)
    }

    fn document<T: Serialize>(&mut self, doc: &T, layout: Layout) -> Result<()> {
        let text = match layout {
            Layout::Line => serde_json::to_string(doc)?,
            Layout::Pretty => serde_json::to_string_pretty(doc)?,
        };
        self.write(|o| {
            o.write_all(text.as_bytes())
                .and_then(|()| o.write_all(b"\n"))
        });
        Ok(())
    }

    /// Fails if anything written so far did not reach the reader (for
    /// output a caller depends on, such as the address line of
    /// `ehvs rig-server`).
    ///
    /// # Errors
    /// `writing to stdout: …`.
    pub fn check(&self) -> Result<()> {
        match (&self.failed, self.closed) {
            (Some(e), _) => anyhow::bail!("writing to stdout: {e}"),
            (None, true) => anyhow::bail!("writing to stdout: the reader has gone"),
            (None, false) => Ok(()),
        }
    }

    fn write(&mut self, f: impl FnOnce(&mut std::io::StdoutLock<'_>) -> std::io::Result<()>) {
        if self.closed || self.failed.is_some() {
            return;
        }
        let mut out = std::io::stdout().lock();
        match f(&mut out).and_then(|()| out.flush()) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => self.closed = true,
            Err(e) => self.failed = Some(e),
        }
    }
}

/// The exit of a subcommand: its error as one line on stderr and status 2
/// (a [`Status`]: its line and its own status), or a failed stdout as one line and status 1, or success.
pub fn finish(out: Out, result: Result<()>) -> ExitCode {
    match (result, out.failed) {
        (Err(e), _) if e.downcast_ref::<Status>().is_some() => {
            let status = e.downcast_ref::<Status>().map_or(2, |s| s.code);
            eprintln!("ehvs: {}", one_line(&e));
            ExitCode::from(status)
        }
        (Err(e), _) => {
            eprintln!("error: {}", one_line(&e));
            ExitCode::from(2)
        }
        (Ok(()), Some(e)) => {
            eprintln!("error: writing to stdout: {e}");
            ExitCode::from(1)
        }
        (Ok(()), None) => ExitCode::SUCCESS,
    }
}

/// A command that ended with an exit status of its own (a real-time run
/// stopped by a signal, or over its fault limit: `crate::realtime`), and
/// the line that says why, printed on stderr as `ehvs: …`.
#[derive(Debug)]
pub struct Status {
    /// The exit status.
    pub code: u8,
    /// Why, one line.
    pub message: String,
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Status {}

/// The error and its causes on one line, `outer: inner: …` (anyhow's
/// alternate form). Every library error either prints its cause or returns
/// it as `source()`, never both, so each cause appears once. Numbers that a
/// library printed with `{}` in hundreds of digits are shortened
/// ([`short_numbers`]).
fn one_line(e: &anyhow::Error) -> String {
    short_numbers(&format!("{e:#}"))
}

/// Every decimal number in `text` that only `{}` of a huge or tiny f64
/// prints (more than 17 digits with a decimal point: a shortest round-trip
/// form never needs more; or more than 20 digits, longer than any u64)
/// rewritten in its shortest round-trip form with an exponent (`1e300`,
/// `5e-301`); the value is unchanged, integers such as a u64 seed are kept.
pub fn short_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit() && (i == 0 || !is_word(b[i - 1]));
        if !starts {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
            continue;
        }
        let mut j = i;
        while j < b.len() && b[j].is_ascii_digit() {
            j += 1;
        }
        if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
            j += 1;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
        }
        let token = &text[i..j];
        let digits = token.bytes().filter(u8::is_ascii_digit).count();
        let plain = j == b.len() || !is_word(b[j]);
        match token.parse::<f64>() {
            Ok(x) if plain && (digits > 20 || (digits > 17 && token.contains('.'))) => {
                out.push_str(&crate::format::num(x));
            }
            _ => out.push_str(token),
        }
        i = j;
    }
    out
}

/// Part of a name or a number (so `x1000…` or `1.5e10…` are left alone).
fn is_word(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_' || c == b'.'
}

/// Help and version go to stdout as clap prints them. A flag value its
/// parser refused is one line naming the flag and the reason
/// (`error: --ts: 0: must be finite and > 0`); every other parse error is
/// clap's whole message (the missing arguments, the similar flag, the
/// possible values, the usage line), its last line pointing to the
/// subcommand's own `--help`. Status 2, like every other error of `ehvs`.
pub fn usage_error(e: &clap::Error, command: &str) -> ExitCode {
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit()
    }
    if e.kind() == ErrorKind::ValueValidation
        && let Some(line) = value_error(e)
    {
        eprintln!("error: {line}");
        return ExitCode::from(2);
    }
    eprint!("{}", full_usage_error(&e.render().to_string(), command));
    ExitCode::from(2)
}

/// clap's rendered error with its closing "try '--help'" line naming the
/// subcommand `command` (`try 'ehvs identify hysteresis --help'`).
fn full_usage_error(rendered: &str, command: &str) -> String {
    let mut text = String::new();
    let mut pointed = false;
    for line in rendered.lines() {
        if line.starts_with("For more information, try '--help'") {
            text.push_str(&format!("For more information, try '{command} --help'.\n"));
            pointed = true;
        } else {
            text.push_str(line);
            text.push('\n');
        }
    }
    if !pointed {
        text.push_str(&format!("For more information, try '{command} --help'.\n"));
    }
    text
}

/// The subcommand a command line names (`ehvs identify hysteresis`): the
/// longest chain of subcommand names among `args`, from the root `cmd`.
pub fn command_path(cmd: &clap::Command, args: &[String]) -> String {
    let mut path = vec![cmd.get_name().to_owned()];
    let mut at = cmd;
    for a in args {
        if let Some(sub) = at.find_subcommand(a) {
            path.push(sub.get_name().to_owned());
            at = sub;
        }
    }
    path.join(" ")
}

/// `--flag: reason` of a value a parser refused.
fn value_error(e: &clap::Error) -> Option<String> {
    let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg) else {
        return None;
    };
    let flag = arg.split_whitespace().next()?;
    let reason = std::error::Error::source(e)?;
    Some(format!("{flag}: {reason}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The long forms are what `{}` prints for 1e300, 5e-301 and 1e-300
    /// (Rust's Display of f64: every digit, no exponent).
    #[test]
    fn long_numbers_are_shortened_and_others_kept() {
        let big = format!("{}", 1e300);
        let tiny = format!("{}", 1e-300);
        assert!(big.len() > 300 && tiny.len() > 300);
        assert_eq!(
            short_numbers(&format!(
                "freq_hz = {big}: at or above 5 Hz of ts = {tiny} s"
            )),
            "freq_hz = 1e300: at or above 5 Hz of ts = 1e-300 s"
        );
        let kept = "x.csv:12: v = 30.000000000000004 V, 1e308, a_l[1], 123456789012345678, seed 18446744073709551615";
        assert_eq!(short_numbers(kept), kept);
        assert_eq!(short_numbers("−ü 5"), "−ü 5");
    }

    #[test]
    fn usage_errors_point_to_the_subcommand_help() {
        let rendered =
            "error: x\n\nUsage: ehvs signal sine\n\nFor more information, try '--help'.\n";
        assert_eq!(
            full_usage_error(rendered, "ehvs signal sine"),
            "error: x\n\nUsage: ehvs signal sine\n\nFor more information, try 'ehvs signal sine --help'.\n"
        );
    }
}
