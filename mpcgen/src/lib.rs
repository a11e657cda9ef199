//! # mpcgen
//!
//! Generates embedded Model Predictive Control solvers from a small TOML file. The pipeline
//! has one module per stage, and data only flows forward; the mathematics of what the
//! generated solver computes is in [`algorithm`].
//!
//! | stage | file | produces |
//! |---|---|---|
//! | parse | `spec.rs` ([`spec`]) | the file as written, with byte spans |
//! | check | `validate.rs`, `validate/*.rs` ([`validate`]) | a [`Problem`] whose sizes and definiteness are guaranteed |
//! | condense | `condense.rs` ([`condense`]) | `H`, `C'C` and the bounds of the QP in the inputs, or in `v` of `u = -Kx + v` ([`Condensed`]) |
//! | precompute | `ladder.rs` ([`ladder`]) | the rho ladder, one Cholesky factor per rung and the exact finish's factor of `2H`, or the eigenbasis of `kkt = "eigen"` ([`Ladder`]) |
//! | emit | `emit.rs`, `emit/*.rs` ([`emit`]) | the solver module as tokens, one file per part of the solver |
//! | format | `format.rs` | the emitted file laid out for people ([`render`]) |
//!
//! The emitter's files, in the order their parts appear in a generated module:
//!
//! | file | emits |
//! |---|---|
//! | `emit/plan.rs` | nothing: every choice about the problem, made once |
//! | `emit/consts.rs` | `Real`, the sizes, the scalar constants; the tables, last |
//! | `emit/api.rs` | `Settings`, `Status`, `Info`, `SolveError`, `Solver` and its public methods |
//! | `emit/state.rs` | the `Solver` fields as one table (struct, `new()`, cold start, bytes) |
//! | `emit/setup.rs` | `q` and the shifted bounds from x0 |
//! | `emit/iteration.rs` | one ADMM iteration and its residuals |
//! | `emit/stopping.rs` | the stopping test and rho adaptation |
//! | `emit/penalty.rs` | rho as a rung of the ladder, or continuous with the eigenbasis |
//! | `emit/certificate.rs` | the primal infeasibility certificates |
//! | `emit/polish.rs` | the exact finish: the active-set guess, its equality solve, check and repair |
//! | `emit/warm_start.rs` | the cold start and the warm start's shift |
//! | `emit/products.rs` | `C` and `C'` through the dynamics recursion |
//! | `emit/kkt.rs` | the KKT solve, unrolled, over packed factors, or through the eigenbasis |
//! | `emit/runtime/*.rs` | the fixed helpers (sweeps, the basis products, dot products, `sqrt`, `clamp`, the finish's small solve) as plain Rust files |
//! | `emit/model.rs` | `predict` and the sparse products with the model's matrices |
//! | `emit/costs.rs`, `emit/docs.rs` | the multiply-add and byte counts; the `Solver` docs |
//!
//! [`prepare`] runs them all; every error points into the TOML file:
//!
//! ```
//! let toml = r#"
//! horizon = 5
//! [model]
//! A = [[1.0, 0.1], [0.0, 1.0]]
//! B = [[0.0], [0.1]]
//! [cost]
//! Q = [1.0, 1.0]
//! R = [0.1]
//! [constraints]
//! u_min = [-1.0]
//! u_max = [1.0]
//! "#;
//! let prepared = mpcgen::prepare(toml, "double_integrator.toml").unwrap();
//! assert_eq!(prepared.condensed.n_vars, 5);
//! assert_eq!(prepared.ladder.len(), 18);
//! assert_eq!(prepared.ladder.rhos[prepared.ladder.initial], 0.7);
//!
//! let err = mpcgen::prepare(&toml.replace("R = [0.1]", "R = [0.1, 0.2]"), "bad.toml").unwrap_err();
//! assert!(err.to_string().starts_with("bad.toml:8:5: cost.R is 2x2 but the model has 1 input"));
//! ```
//!
//! Three routes lead to the same generated items: the proc macro `mpc_solver!` (crate
//! `mpcgen-macros`, over [`generate`]), the `mpcgen emit` command (over [`emit_source`]), and
//! [`Builder`] in a build script, which writes the file into `OUT_DIR`.
//!
//! ## Feature flags
//!
//! - `cli` (default): the `mpcgen` command-line tool and its `clap` dependency. The proc-macro
//!   crate depends on this library with default features off.

#![deny(missing_docs)]

pub mod algorithm {
    #![doc = include_str!("../ALGORITHM.md")]
}
pub mod builder;
#[cfg(feature = "cli")]
pub mod cli;
pub mod condense;
pub mod conditioning;
pub mod emit;
pub mod error;
mod format;
pub mod ladder;
mod riccati;
pub mod spec;
pub mod summary;
pub mod validate;

#[cfg(test)]
mod testing;

pub use builder::Builder;
pub use condense::Condensed;
pub use conditioning::Conditioning;
pub use error::{Diagnostic, Error, Location};
pub use ladder::Ladder;
pub use riccati::{riccati_residual, solve_dare};
pub use validate::Problem;

/// The solver items for one problem file, and what a user should know before trusting them.
#[derive(Debug, Clone)]
pub struct Generated {
    /// The items, to be placed inside a module.
    pub items: proc_macro2::TokenStream,
    /// [`emit::warnings`]: `mpc_solver!` turns each into a compile-time warning, `mpcgen emit`
    /// prints them on standard error, [`Builder`] hands them to cargo.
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

/// Formats generated items as a Rust source file with a short `@generated` header naming
/// `file` (its control characters escaped, so that a newline in a path cannot end the comment
/// and put the rest of the name into the code). The output depends only on the tokens and the
/// name, byte for byte.
pub fn render(tokens: proc_macro2::TokenStream, file: &str) -> Result<String, Error> {
    let parsed: syn::File = syn::parse2(tokens).map_err(|e| {
        Location::whole_file(file).error(format!(
            "internal error: generated code does not parse ({e}); please report"
        ))
    })?;
    let mut shown = String::new();
    for c in file.chars() {
        if c.is_control() {
            shown.extend(c.escape_default());
        } else {
            shown.push(c);
        }
    }
    Ok(format!(
        "// @generated by mpcgen from {shown}. Do not edit: regenerate with `mpcgen emit`.\n\n{}",
        format::layout(&prettyplease::unparse(&parsed))
    ))
}

/// [`generate`] then [`render`]: the text `mpcgen emit` writes.
pub fn emit_source(source: &str, file: &str) -> Result<String, Error> {
    render(generate(source, file)?.items, file)
}

/// A problem carried through every offline stage: what the emitter consumes.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The validated problem.
    pub problem: Problem,
    /// Its condensed QP.
    pub condensed: Condensed,
    /// What the scalar type resolves of that QP.
    pub conditioning: Conditioning,
    /// The rho ladder with its factors.
    pub ladder: Ladder,
}

/// Parses, validates, condenses and precomputes the ladder for the TOML text `source`;
/// `file` is the name errors are reported under.
pub fn prepare(source: &str, file: &str) -> Result<Prepared, Error> {
    let spec = spec::parse(source, file)?;
    let problem = validate::validate(&spec, source, file)?;
    let (problem, condensed, conditioning) = conditioning::condition(problem)?;
    let ladder = ladder::build(&problem, &condensed, &conditioning)?;
    Ok(Prepared {
        problem,
        condensed,
        conditioning,
        ladder,
    })
}
