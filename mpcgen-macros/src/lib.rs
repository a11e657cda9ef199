//! The `mpc_solver!` proc macro (arrives with the emitter).
