//! The solver's parts: each emits its share of the generated module and hands `emit.rs` the
//! `Solver` fields and the tables it needs.

pub(super) mod api;
pub(super) mod c_api;
pub(super) mod certificate;
pub(super) mod data;
pub(super) mod iteration;
pub(super) mod penalty;
pub(super) mod polish;
pub(super) mod products;
pub(super) mod setup;
pub(super) mod state;
pub(super) mod stopping;
pub(super) mod tables;
pub(super) mod verdict;
pub(super) mod warm_start;
