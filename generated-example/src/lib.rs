//! The quadcopter of "Fast Model Predictive Control Based on Adaptive ADMM" as a user crate
//! of mpcgen: `quad.toml` in, a `no_std` solver out.
//!
//! ```
//! use generated_example::quad;
//!
//! let mut solver = quad::Solver::new();
//! let info = solver.solve(&[0.0; quad::NX]).unwrap();
//! assert_eq!(info.status, quad::Status::Solved);
//! let u = solver.first_input(); // thrust deviations from hover, within the bounds
//! assert!(u.iter().all(|&ui| (-0.9916 - 1e-3..=2.4084 + 1e-3).contains(&ui)));
//! ```
#![no_std]

/// The generated solver for `quad.toml` (horizon 10).
pub mod quad {
    mpcgen_macros::mpc_solver!("quad.toml");
}
