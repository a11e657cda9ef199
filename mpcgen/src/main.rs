//! The `mpcgen` command: a thin shell over [`mpcgen::cli::run`].

use std::io::{ErrorKind, Write};
use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = mpcgen::cli::Args::parse();
    match mpcgen::cli::run(&args) {
        Ok(done) => {
            for w in &done.warnings {
                eprintln!("{w}");
            }
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(done.out.as_bytes())
                .and_then(|()| stdout.flush())
            {
                Ok(()) => ExitCode::SUCCESS,
                // The reader is gone (`mpcgen emit quad.toml | head`): stop quietly, as Unix
                // tools do.
                Err(e) if e.kind() == ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("mpcgen: cannot write to standard output: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
