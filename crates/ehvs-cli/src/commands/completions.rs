//! `ehvs completions <shell>`: the shell completion script (clap_complete)
//! on stdout, e.g. `ehvs completions bash > ~/.local/share/bash-completion/completions/ehvs`.

use anyhow::Result;
use clap::Args;
use clap_complete::aot::{Shell, generate};

use crate::output::Out;

/// Arguments of `ehvs completions`.
#[derive(Debug, Args)]
pub struct CompletionsArgs {
    /// The shell: bash, elvish, fish, powershell or zsh.
    #[arg(value_enum)]
    shell: Shell,
}

/// Writes the completion script of `cmd` (the whole `ehvs` command) for
/// the chosen shell.
///
/// # Errors
/// None of its own; stdout errors are reported by [`Out`] at the end.
pub fn run(args: &CompletionsArgs, cmd: &mut clap::Command, out: &mut Out) -> Result<()> {
    let mut script = Vec::new();
    generate(args.shell, cmd, "ehvs", &mut script);
    out.raw(&script);
    Ok(())
}
