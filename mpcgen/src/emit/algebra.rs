//! The algebra kernels the parts call: the KKT solve, the sparse products with the model's
//! matrices, and the fixed helpers kept as plain Rust files (`runtime/`).

pub(super) mod kkt;
pub(super) mod model;
pub(super) mod runtime;
