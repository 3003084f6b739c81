//! Everything `ehvs` writes for its user: stdout through one sink
//! ([`Out`]), JSON through one path ([`Out::json`]), errors as one line on
//! stderr ([`finish`], [`usage_error`]).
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

    /// Writes one line.
    pub fn line(&mut self, args: fmt::Arguments<'_>) {
        self.write(|o| o.write_fmt(args).and_then(|()| o.write_all(b"\n")));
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
        outln!(self, "{text}");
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
/// it as `source()`, never both, so each cause appears once.
fn one_line(e: &anyhow::Error) -> String {
    format!("{e:#}")
}

/// Help and version go to stdout as clap prints them. A flag value its
/// parser refused is one line naming the flag and the reason
/// (`error: --ts: 0: must be finite and > 0`); every other parse error
/// becomes its first line, without clap's tips and usage block. Status 2,
/// like every other error of `ehvs`.
pub fn usage_error(e: &clap::Error) -> ExitCode {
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
    let rendered = e.render().to_string();
    let first = rendered.lines().next().unwrap_or("invalid arguments");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    eprintln!("error: {first} (see `ehvs --help`)");
    ExitCode::from(2)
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
