//! The integration tests, one module per file, in one binary: each module's docs say what it
//! checks. `cargo test -p mpcgen-tests --test main MODULE::` runs one of them. The generated
//! solvers the tests drive are compiled apart, in `mpcgen-test-solvers` (`tests/solvers/`).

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
