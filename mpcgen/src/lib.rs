//! # mpcgen
//!
//! Generates embedded Model Predictive Control solvers from a small TOML file. The pipeline
//! has one module per stage, and data only flows forward:
//!
//! | stage | module | produces |
//! |---|---|---|
//! | parse | [`spec`] | the file as written, with byte spans |
//! | check | [`validate`] | a [`Problem`] whose sizes and definiteness are guaranteed |
//! | condense | [`condense`] | the dense QP in the inputs ([`Condensed`]) |
//! | precompute | [`ladder`] | the rho ladder and one Cholesky factor per rung ([`Ladder`]) |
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
//! assert_eq!(prepared.condensed.n, 5);
//! assert_eq!(prepared.ladder.len(), 19);
//!
//! let err = mpcgen::prepare(&toml.replace("R = [0.1]", "R = [0.1, 0.2]"), "bad.toml").unwrap_err();
//! assert!(err.to_string().starts_with("bad.toml:8:5: cost.R is 2x2 but the model has 1 input"));
//! ```
//!
//! ## Feature flags
//!
//! - `cli` (default): the `mpcgen` command-line tool and its `clap` dependency. The proc-macro
//!   crate depends on this library with default features off.

#![deny(missing_docs)]

#[cfg(feature = "cli")]
pub mod cli;
pub mod condense;
pub mod error;
pub mod ladder;
mod riccati;
pub mod spec;
pub mod summary;
pub mod validate;

#[cfg(test)]
mod testing;

pub use condense::Condensed;
pub use error::{Diagnostic, Error, Location};
pub use ladder::Ladder;
pub use riccati::{riccati_residual, solve_dare};
pub use validate::Problem;

/// A problem carried through every offline stage: what the emitter consumes.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The validated problem.
    pub problem: Problem,
    /// Its condensed QP.
    pub condensed: Condensed,
    /// The rho ladder with its factors.
    pub ladder: Ladder,
}

/// Parses, validates, condenses and precomputes the ladder for the TOML text `source`;
/// `file` is the name errors are reported under.
pub fn prepare(source: &str, file: &str) -> Result<Prepared, Error> {
    let spec = spec::parse(source, file)?;
    let problem = validate::validate(&spec, source, file)?;
    let condensed = condense::condense(&problem)?;
    let ladder = ladder::build(&problem, &condensed)?;
    Ok(Prepared {
        problem,
        condensed,
        ladder,
    })
}
