//! The build-script route, beside the macro and the CLI (as `prost-build` and typify's
//! builder offer): generate the solver into `OUT_DIR` from `build.rs`.
//!
//! ```no_run
//! // build.rs, with `mpcgen = { ..., default-features = false }` under [build-dependencies]
//! fn main() -> Result<(), mpcgen::builder::BuildError> {
//!     mpcgen::Builder::new("quad.toml").generate()?;
//!     Ok(())
//! }
//! ```
//!
//! ```ignore
//! // src/lib.rs or src/main.rs
//! mod quad {
//!     include!(concat!(env!("OUT_DIR"), "/quad.rs"));
//! }
//! ```
//!
//! The written file is what `mpcgen emit` writes; cargo reruns the build script when the
//! problem file changes.

use std::fmt;
use std::path::{Path, PathBuf};

/// Generates one problem file's solver from a build script.
#[derive(Debug, Clone)]
pub struct Builder {
    problem: PathBuf,
    out_dir: Option<PathBuf>,
    file_name: Option<String>,
    c_header: Option<String>,
}

/// Why [`Builder::generate`] failed. `Debug` prints the same report as `Display`, so that a
/// build script returning `Result<(), BuildError>` (or calling `unwrap`) shows the located
/// diagnostics as `mpcgen check` would.
pub struct BuildError(String);

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl fmt::Debug for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BuildError {}

impl Builder {
    /// A builder for the problem file at `problem` (relative to the package root, where cargo
    /// runs build scripts).
    pub fn new(problem: impl Into<PathBuf>) -> Self {
        Self {
            problem: problem.into(),
            out_dir: None,
            file_name: None,
            c_header: None,
        }
    }

    /// Writes into `dir` instead of `$OUT_DIR`.
    pub fn out_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.out_dir = Some(dir.into());
        self
    }

    /// Names the written file `name` instead of the problem file's stem with `.rs`.
    pub fn file_name(mut self, name: impl Into<String>) -> Self {
        self.file_name = Some(name.into());
        self
    }

    /// Also writes the C header of the solver's C interface (the problem file needs a
    /// `[c_api]` table) as `name` beside the solver: what `mpcgen emit --c-header` writes.
    pub fn c_header(mut self, name: impl Into<String>) -> Self {
        self.c_header = Some(name.into());
        self
    }

    /// Generates the solver, writes it (only if it changed, so nothing downstream rebuilds
    /// for nothing), tells cargo to rerun when the problem file changes and passes it
    /// [`crate::emit::warnings`] as `cargo:warning` lines, and returns the written file's
    /// path.
    pub fn generate(&self) -> Result<PathBuf, BuildError> {
        let shown = self.problem.display().to_string();
        // Cargo reads its instructions a line at a time: the rest of such a path would be
        // taken as an instruction of its own.
        if shown.contains(['\n', '\r']) {
            return Err(BuildError(format!(
                "{shown:?}: a problem file path with a line break cannot be given to cargo \
                 (cargo:rerun-if-changed); rename the file"
            )));
        }
        let source = std::fs::read_to_string(&self.problem)
            .map_err(|e| BuildError(format!("{shown}: cannot read the file: {e}")))?;
        println!("cargo:rerun-if-changed={shown}");
        // Prepared once for the solver and the header: condensing and the factors are the work.
        let prepared =
            crate::prepare::prepare(&source, &shown).map_err(|e| BuildError(e.to_string()))?;
        let generated =
            crate::generate::generate_prepared(&prepared).map_err(|e| BuildError(e.to_string()))?;
        for w in &generated.warnings {
            println!("cargo:warning={shown}: {w}");
        }
        let code = crate::format::render(generated.items, &shown)
            .map_err(|e| BuildError(e.to_string()))?;
        let dir = match &self.out_dir {
            Some(dir) => dir.clone(),
            None => std::env::var_os("OUT_DIR").map(PathBuf::from).ok_or_else(|| {
                BuildError("OUT_DIR is not set: call Builder::generate from a build script, or set Builder::out_dir".into())
            })?,
        };
        let name = match &self.file_name {
            Some(name) => name.clone(),
            None => stem(&self.problem)? + ".rs",
        };
        let path = dir.join(name);
        write_if_changed(&path, &code)?;
        if let Some(header) = &self.c_header {
            let text = crate::generate::header_of(&prepared, &shown, &shown)
                .map_err(|e| BuildError(e.to_string()))?;
            write_if_changed(&dir.join(header), &text)?;
        }
        Ok(path)
    }
}

/// Writes `text` to `path` unless it holds that already, so that nothing downstream rebuilds
/// for nothing.
fn write_if_changed(path: &Path, text: &str) -> Result<(), BuildError> {
    if std::fs::read_to_string(path).ok().as_deref() != Some(text) {
        std::fs::write(path, text)
            .map_err(|e| BuildError(format!("{}: cannot write the file: {e}", path.display())))?;
    }
    Ok(())
}

/// The problem file's name without its extension.
fn stem(problem: &Path) -> Result<String, BuildError> {
    problem
        .file_stem()
        .and_then(|s| s.to_str())
        .map(str::to_owned)
        .ok_or_else(|| {
            BuildError(format!(
                "{}: no file name to name the output after; set Builder::file_name",
                problem.display()
            ))
        })
}
