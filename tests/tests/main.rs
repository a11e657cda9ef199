//! The integration tests, one module per file, in one binary: each module's docs say what it
//! checks. `cargo test -p mpcgen-tests --test main MODULE::` runs one of them. The solvers that
//! several modules drive are expanded once, in `solvers`.

// The binary holds 127 generated solvers, mostly float tables, and these two lints look at every
// float literal: on the property tests' modules alone they were 9 s of clippy's 50. They can
// only be allowed for the whole crate to save that time; the generated code is held to every
// default lint where it is emitted (`mpcgen/tests/cli.rs`).
#![allow(
    clippy::approx_constant,
    clippy::excessive_precision,
    reason = "cost, not findings: see above"
)]

mod accuracy;
mod backends;
mod compile;
mod contract;
mod diagnostics;
mod docs;
mod emit;
mod extensions;
mod feedback;
mod fuzz;
mod infeasible;
mod layers;
mod plants;
mod properties;
mod rebuild;
mod reference;
mod runtime;
mod snapshots;
mod solvers;
mod trace;
mod trust;
