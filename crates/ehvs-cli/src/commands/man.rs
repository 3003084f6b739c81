//! `ehvs man [--dir DIR]`: the manual page (clap_mangen), on stdout as
//! `ehvs.1`, or one page per command and subcommand (`ehvs.1`,
//! `ehvs-signal.1`, `ehvs-signal-triangle.1`, …) written into DIR.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use clap_mangen::Man;
use ehvs::data::atomic::write_atomic;

use crate::output::{Out, outln};

/// Arguments of `ehvs man`.
#[derive(Debug, Args)]
pub struct ManArgs {
    /// Write one page per command and subcommand into this folder (created
    /// if absent) instead of the top page to stdout.
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
}

/// Renders the pages of `cmd` (the whole `ehvs` command).
///
/// # Errors
/// A page that cannot be rendered or written, naming `--dir` and the file.
pub fn run(args: &ManArgs, cmd: clap::Command, out: &mut Out) -> Result<()> {
    let mut cmd = cmd.disable_help_subcommand(true);
    cmd.build();
    let Some(dir) = &args.dir else {
        let mut page = Vec::new();
        Man::new(cmd).render(&mut page)?;
        out.raw(&page);
        return Ok(());
    };
    std::fs::create_dir_all(dir).with_context(|| format!("--dir {}", dir.display()))?;
    let mut pages = Vec::new();
    collect(cmd, &mut pages);
    for (name, page) in &pages {
        let path = dir.join(name);
        write_atomic(&path, page).with_context(|| format!("--dir: writing {}", path.display()))?;
    }
    outln!(
        out,
        "wrote {} manual pages into {}",
        pages.len(),
        dir.display()
    );
    Ok(())
}

/// Every page of `cmd` and its visible subcommands, with its file name.
fn collect(cmd: clap::Command, pages: &mut Vec<(String, Vec<u8>)>) {
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()).cloned() {
        collect(sub, pages);
    }
    let man = Man::new(cmd);
    let mut page = Vec::new();
    if man.render(&mut page).is_ok() {
        pages.push((man.get_filename(), page));
    }
}
