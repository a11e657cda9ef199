//! The one function behind the three routes to a solver: `mpc_solver!`, `mpcgen emit` and
//! [`crate::Builder`] each call [`generate`] (or [`emit_source`], which also formats).

use crate::emit;
use crate::error::{Error, Location};
use crate::format::render;
use crate::prepare::{Prepared, prepare};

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
    generate_prepared(&prepare(source, file)?)
}

/// [`generate`] for a problem already prepared.
pub(crate) fn generate_prepared(prepared: &Prepared) -> Result<Generated, Error> {
    Ok(Generated {
        items: emit::emit(prepared)?,
        warnings: emit::warnings(prepared),
    })
}

/// [`generate`] then [`render`](crate::render): the text `mpcgen emit` writes.
pub fn emit_source(source: &str, file: &str) -> Result<String, Error> {
    render(generate(source, file)?.items, file)
}

/// The C header of the solver for the TOML text `source`, which must have a `[c_api]` table:
/// what `mpcgen emit --c-header` writes. `file` names the problem file in the header's first
/// line.
pub fn c_header(source: &str, file: &str) -> Result<String, Error> {
    header_of(&prepare(source, file)?, file, file)
}

/// The C header of a prepared problem: `file` names the problem file in the error, `shown` in
/// the header's first line (`mpcgen emit` gives it relative to the header).
pub(crate) fn header_of(prepared: &Prepared, file: &str, shown: &str) -> Result<String, Error> {
    emit::c_header(prepared, shown).ok_or_else(|| {
        Location::whole_file(file)
            .error(
                "the file has no [c_api] table, so its solver has no C interface to declare; \
                 add one, e.g. `[c_api]` with `prefix = \"quad\"`",
            )
            .into()
    })
}
