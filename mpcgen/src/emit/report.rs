//! What a solver costs and says about itself, from the parts' collected fields and tables: the
//! multiply-add and byte counts, the size constants, the `Solver` docs.

pub(super) mod consts;
pub(super) mod costs;
pub(super) mod docs;
pub(super) mod header;
