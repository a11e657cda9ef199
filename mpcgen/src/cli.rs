//! The `mpcgen` command line, kept apart from `main.rs` so it can be tested as a library.

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

/// Generates embedded MPC solvers (adaptive ADMM, no_std) from a TOML problem file.
#[derive(Debug, Parser)]
// Help is printed as written, never wrapped to the terminal: the same text everywhere, whether
// or not another crate in the build turns on clap's `wrap_help` (divan, in this workspace).
#[command(name = "mpcgen", version, about, term_width = 0)]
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
    /// Generate the solver: the same items `mpc_solver!` expands to, formatted.
    ///
    /// Use the output as `mod quad { include!("quad.rs"); }`.
    Emit {
        /// The problem file (TOML).
        file: PathBuf,
        /// Write to this file instead of standard output (`-` is standard output).
        #[arg(short, long, value_name = "OUT.rs")]
        output: Option<PathBuf>,
        /// Do not write anything; exit with status 1 if OUT.rs differs from what would be
        /// generated (for CI of projects that keep the generated file).
        #[arg(long, value_name = "OUT.rs", conflicts_with = "output")]
        check: Option<PathBuf>,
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
        Command::Emit {
            file,
            output,
            check,
        } => {
            let (source, name) = read(file)?;
            let written_to = check.as_deref().or(output.as_deref().filter(|o| *o != "-"));
            let code = crate::generate(&source, &name)
                .and_then(|items| crate::render(items, &header_name(file, written_to)))
                .map_err(|e| e.to_string())?;
            if let Some(existing) = check {
                let shown = existing.display();
                let current = std::fs::read_to_string(existing)
                    .map_err(|e| format!("{shown}: cannot read the file: {e}"))?;
                return if current == code {
                    Ok(format!("{shown} is up to date with {name}\n"))
                } else {
                    Err(format!(
                        "{shown} is out of date with {name}; regenerate it with `mpcgen emit {name} -o {shown}`"
                    ))
                };
            }
            match output {
                Some(out) if out.as_os_str() != "-" => {
                    write_replacing(file, out, &code)?;
                    Ok(String::new())
                }
                _ => Ok(code),
            }
        }
    }
}

fn read(file: &PathBuf) -> Result<(String, String), String> {
    let name = file.display().to_string();
    let source =
        std::fs::read_to_string(file).map_err(|e| format!("{name}: cannot read the file: {e}"))?;
    Ok((source, name))
}

/// How the header of a generated file names its problem file: relative to the output's
/// directory (the file is meant to be committed, so neither an absolute path nor the
/// directory `mpcgen` ran in belongs in it), with `/` on every platform. On standard output, or
/// where no relative path exists, a relative input path as typed, else the file name.
fn header_name(input: &Path, output: Option<&Path>) -> String {
    let relative = output.and_then(|out| {
        let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
        let dir = std::fs::canonicalize(dir.unwrap_or(Path::new("."))).ok()?;
        relative_path(&dir, &std::fs::canonicalize(input).ok()?)
    });
    let path = match relative {
        Some(path) => path,
        None if input.is_relative() => input.to_path_buf(),
        None => input.file_name().map_or_else(PathBuf::new, PathBuf::from),
    };
    let parts: Vec<String> = path
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    parts.join("/")
}

/// The path from the directory `from` to `to`, both canonical; `None` if they share no root.
fn relative_path(from: &Path, to: &Path) -> Option<PathBuf> {
    let (from, to): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return None;
    }
    let up = std::iter::repeat_n(std::path::Component::ParentDir, from.len() - common);
    Some(up.chain(to[common..].iter().copied()).collect())
}

/// Writes `code` to `out` through a temporary file beside it, renamed into place, so that a
/// failed write (a full disk) leaves the previous file whole; refuses an `out` that is the
/// problem file itself.
fn write_replacing(input: &Path, out: &Path, code: &str) -> Result<(), String> {
    let shown = out.display();
    let same = match (std::fs::canonicalize(input), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(format!(
            "{shown}: the output is the problem file itself; write the solver to another file"
        ));
    }
    let name = out
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let temporary = out.with_file_name(format!(".{name}.mpcgen-tmp"));
    let written = std::fs::write(&temporary, code).and_then(|()| std::fs::rename(&temporary, out));
    written.map_err(|e| {
        // Nothing useful is left in the temporary file; the old output is untouched.
        let _ = std::fs::remove_file(&temporary);
        format!("{shown}: cannot write the file: {e}")
    })
}
