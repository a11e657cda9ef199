//! The one function behind the three routes to a solver: `mpc_solver!`, `mpcgen emit` and
//! [`crate::Builder`] each call [`generate`] (or [`emit_source`], which also formats).

use crate::emit;
use crate::error::Error;
use crate::format::render;
use crate::prepare::prepare;

/// The solver items for one problem file, and what a user should know before trusting them.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The items, to be placed inside a module.
    pub items: proc_macro2::TokenStream,
    /// [`emit::warnings`]: `mpc_solver!` turns each into a compile-time warning, `mpcgen emit`
    /// prints them on standard error, [`Builder`](crate::Builder) hands them to cargo.
    pub warnings: Vec<String>,
}

/// The solver items for the TOML text `source` (to be placed inside a module): what
/// `mpc_solver!` expands to, and what `mpcgen emit` formats.
pub fn generate(source: &str, file: &str) -> Result<Generated, Error> {
    let prepared = prepare(source, file)?;
    Ok(Generated {
        items: emit::emit(&prepared)?,
        warnings: emit::warnings(&prepared),
    })
}

/// [`generate`] then [`render`](crate::render): the text `mpcgen emit` writes.
pub fn emit_source(source: &str, file: &str) -> Result<String, Error> {
    render(generate(source, file)?.items, file)
}
