//! The `mpcgen` command line, kept apart from `main.rs` so it can be tested as a library.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Generates embedded MPC solvers (adaptive ADMM, no_std) from a TOML problem file.
#[derive(Debug, Parser)]
#[command(name = "mpcgen", version, about)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Validate a problem file and print its sizes, ladder and memory needs.
    Check {
        /// The problem file (TOML).
        file: PathBuf,
    },
}

/// Runs a parsed command line: `Ok` is what to print on stdout, `Err` what to print on stderr
/// before exiting with status 1.
pub fn run(args: &Args) -> Result<String, String> {
    match &args.command {
        Command::Check { file } => {
            let (source, name) = read(file)?;
            let prepared = crate::prepare(&source, &name).map_err(|e| e.to_string())?;
            Ok(format!("{}\n", crate::summary::Summary::of(&prepared)))
        }
    }
}

fn read(file: &PathBuf) -> Result<(String, String), String> {
    let name = file.display().to_string();
    let source =
        std::fs::read_to_string(file).map_err(|e| format!("{name}: cannot read the file: {e}"))?;
    Ok((source, name))
}
