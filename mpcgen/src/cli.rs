//! The `mpcgen` command line, kept apart from `main.rs` so it can be tested as a library.

use std::fmt::Write as _;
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
        /// Also write the C header of the solver's C interface to this file; with `--check`,
        /// check it instead. A problem file without `[c_api]` gets the interface as if it had
        /// one with the header's file name as the prefix (`quad.h`: `quad_solve`, ...), in the
        /// solver too.
        #[arg(long, value_name = "OUT.h")]
        c_header: Option<PathBuf>,
    },
}

/// What a command that succeeded prints.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Done {
    /// For standard output.
    pub out: String,
    /// For standard error: what a user should know before trusting the generated solver
    /// ([`crate::emit::warnings`]), each a line `warning: FILE: ...`. `check` prints them in
    /// its report instead.
    pub warnings: Vec<String>,
}

/// Runs a parsed command line: `Ok` is what to print, `Err` what to print on stderr before
/// exiting with status 1.
pub fn run(args: &Args) -> Result<Done, String> {
    match &args.command {
        Command::Check { file } => {
            let (source, name) = read(file)?;
            let prepared = crate::prepare::prepare(&source, &name).map_err(|e| e.to_string())?;
            Ok(Done {
                out: format!("{}\n", crate::summary::Summary::of(&prepared)),
                warnings: Vec::new(),
            })
        }
        Command::Emit {
            file,
            output,
            check,
            c_header,
        } => {
            let (source, name) = read(file)?;
            let mut prepared =
                crate::prepare::prepare(&source, &name).map_err(|e| e.to_string())?;
            if let Some(h) = c_header.as_deref()
                && prepared.problem.c_prefix.is_none()
            {
                prepared.problem.c_prefix = Some(prefix_of_header(h)?);
            }
            let header = c_header
                .as_deref()
                .map(|h| {
                    crate::generate::header_of(&prepared, &name, &header_name(file, Some(h)))
                        .map(|text| (h, text))
                        .map_err(|e| e.to_string())
                })
                .transpose()?;
            let written_to = check.as_deref().or(output.as_deref().filter(|o| *o != "-"));
            let generated =
                crate::generate::generate_prepared(&prepared).map_err(|e| e.to_string())?;
            let warnings = generated
                .warnings
                .iter()
                .map(|w| format!("warning: {name}: {w}"))
                .collect();
            let code = crate::format::render(generated.items, &header_name(file, written_to))
                .map_err(|e| e.to_string())?;
            if let Some(existing) = check {
                let mut out = String::new();
                let header = header.as_ref().map(|(h, text)| (*h, text.as_str()));
                for (path, text) in
                    std::iter::once((existing.as_path(), code.as_str())).chain(header)
                {
                    let shown = path.display();
                    let current = std::fs::read_to_string(path)
                        .map_err(|e| format!("{shown}: cannot read the file: {e}"))?;
                    if current != text {
                        return Err(format!(
                            "{shown} is out of date with {name}; regenerate it with `mpcgen emit {name} {}`",
                            match header {
                                Some((h, _)) =>
                                    format!("-o {} --c-header {}", existing.display(), h.display()),
                                None => format!("-o {shown}"),
                            }
                        ));
                    }
                    let _ = writeln!(out, "{shown} is up to date with {name}");
                }
                return Ok(Done { out, warnings });
            }
            if let Some((h, text)) = &header {
                write_replacing(file, h, text)?;
            }
            let out = match output {
                Some(out) if out.as_os_str() != "-" => {
                    write_replacing(file, out, &code)?;
                    String::new()
                }
                _ => code,
            };
            Ok(Done { out, warnings })
        }
    }
}

/// The prefix `--c-header` gives a problem file without `[c_api]`: the header's file stem.
fn prefix_of_header(header: &Path) -> Result<String, String> {
    let stem = header
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    match crate::validate::c_prefix_problem(&stem) {
        None => Ok(stem),
        Some(problem) => Err(format!(
            "{}: the file name cannot be the C prefix ({problem}); name the header otherwise, \
             or give the prefix in the problem file: `[c_api]` with `prefix = \"...\"`",
            header.display()
        )),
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

/// Writes `code` to `out`. A regular file (or a new one) is replaced through a temporary file
/// beside it, renamed into place, so that a failed write (a full disk) leaves the previous file
/// whole. A symbolic link is followed, and its target replaced so: the link stays. A character
/// device or a FIFO (`/dev/null`, `/dev/stdout`, a pipe) is written through, as a shell's `>`
/// would; a rename would have replaced it with a regular file. Anything else (a directory, a
/// block device, a socket, a dangling link) is refused, and so is the problem file itself.
fn write_replacing(input: &Path, out: &Path, code: &str) -> Result<(), String> {
    let shown = out.display();
    let target = match std::fs::symlink_metadata(out) {
        Ok(meta) if meta.file_type().is_symlink() => std::fs::canonicalize(out).map_err(|e| {
            format!("{shown}: a symbolic link to nothing that can be written ({e})")
        })?,
        _ => out.to_path_buf(),
    };
    if std::fs::canonicalize(input).ok() == std::fs::canonicalize(&target).ok() && target.exists() {
        return Err(format!(
            "{shown}: the output is the problem file itself; write the solver to another file"
        ));
    }
    match std::fs::metadata(&target) {
        Ok(meta) if meta.is_file() => {}
        Ok(meta) if streams(&meta.file_type()) => {
            return std::fs::write(&target, code)
                .map_err(|e| format!("{shown}: cannot write the file: {e}"));
        }
        Ok(_) => {
            return Err(format!(
                "{shown}: not a regular file, a character device or a FIFO; write the solver to \
                 a file"
            ));
        }
        // Nothing there yet: it is created below.
        Err(_) => {}
    }
    let name = target
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let temporary = target.with_file_name(format!(".{name}.mpcgen-tmp"));
    let written =
        std::fs::write(&temporary, code).and_then(|()| std::fs::rename(&temporary, &target));
    written.map_err(|e| {
        // Nothing useful is left in the temporary file; the old output is untouched.
        let _ = std::fs::remove_file(&temporary);
        format!("{shown}: cannot write the file: {e}")
    })
}

/// Whether a file of this type takes a stream of bytes written through it rather than a
/// replacement: a character device or a FIFO.
#[cfg(unix)]
fn streams(file_type: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    file_type.is_char_device() || file_type.is_fifo()
}

/// Whether a file of this type takes a stream of bytes written through it rather than a
/// replacement: none are known off Unix.
#[cfg(not(unix))]
fn streams(_: &std::fs::FileType) -> bool {
    false
}
