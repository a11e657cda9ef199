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
//! | (all four) | `prepare.rs` ([`prepare`]) | the problem carried through the stages above ([`Prepared`]) |
//! | emit | `emit.rs`, `emit/` ([`emit`]) | the solver module as tokens, one file per part of the solver |
//! | format | `format.rs` | the emitted file laid out for people ([`render`]) |
//! | generate | `generate.rs` | [`generate`] and [`emit_source`], behind the macro, the CLI and [`Builder`] |
//!
//! Each stage imports only the ones before it. The emitter is layered the same way: the plan and
//! the field and table types (`emit/plan.rs`, `emit/part.rs`) at the bottom, the algebra
//! kernels (`emit/algebra/`), the solver's parts (`emit/solver/`), and the counts, sizes and
//! docs over them (`emit/report/`); only `emit.rs` lists the parts. The test suite's `layers`
//! module checks both.
//!
//! The emitter's files, in the order their parts appear in a generated module:
//!
//! | file | emits |
//! |---|---|
//! | `emit/plan.rs` | nothing: every choice about the problem, made once |
//! | `emit/part.rs` | nothing: a `Solver` field and a table, as every part hands them over |
//! | `emit/report/consts.rs` | `Real`, the sizes, the scalar constants; the tables, last |
//! | `emit/solver/api.rs` | `Settings`, `Status`, `Info`, `SolveError`, `Solver` and its public methods |
//! | `emit/solver/state.rs` | the iterate's fields; from every part's, the struct, `new()`, cold start, bytes |
//! | `emit/solver/setup.rs` | `q` and the shifted bounds from x0 |
//! | `emit/solver/iteration.rs` | one ADMM iteration and its residuals |
//! | `emit/solver/stopping.rs` | the stopping test and rho adaptation |
//! | `emit/solver/penalty.rs` | rho as a rung of the ladder, or continuous with the eigenbasis |
//! | `emit/solver/certificate.rs` | the primal infeasibility certificates |
//! | `emit/solver/polish.rs` | the exact finish: the active-set guess, its equality solve, check and repair |
//! | `emit/solver/warm_start.rs` | the cold start and the warm start's shift |
//! | `emit/solver/products.rs` | `C` and `C'` through the dynamics recursion |
//! | `emit/algebra/kkt.rs` | the KKT solve, unrolled, over packed factors, or through the eigenbasis |
//! | `emit/algebra/runtime/*.rs` | the fixed helpers (sweeps, the basis products, dot products, `sqrt`, `clamp`, the finish's small solve) as plain Rust files |
//! | `emit/algebra/model.rs` | `predict` and the sparse products with the model's matrices |
//! | `emit/report/costs.rs`, `emit/report/docs.rs` | the multiply-add and byte counts; the `Solver` docs |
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
/// The user's reference, also in the repository's `docs/` folder.
pub mod guide {
    pub mod problem_file {
        #![doc = include_str!("../../docs/problem-file.md")]
    }
    pub mod checking {
        #![doc = include_str!("../../docs/checking.md")]
    }
    pub mod generated_solver {
        #![doc = include_str!("../../docs/generated-solver.md")]
    }
}
pub mod builder;
#[cfg(feature = "cli")]
pub mod cli;
pub mod condense;
pub mod conditioning;
pub mod emit;
pub mod error;
mod format;
mod generate;
pub mod ladder;
mod prepare;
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
pub use format::render;
pub use generate::{Generated, c_header, emit_source, generate};
pub use ladder::Ladder;
pub use prepare::{Prepared, prepare};
pub use riccati::{riccati_residual, solve_dare};
pub use validate::Problem;
