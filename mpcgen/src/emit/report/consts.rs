//! Documented constants: the sizes first, then the scalar settings the iteration reads.

use proc_macro2::TokenStream;
use quote::quote;

use super::costs::Costs;
use crate::emit::plan::Plan;
use crate::emit::solver::penalty;

/// The public sizes and the private scalars of the iteration.
pub(in crate::emit) fn sizes(plan: &Plan, costs: &Costs) -> TokenStream {
    let (problem, qp, lits) = (plan.problem, plan.condensed, &plan.lits);
    let int = Plan::int;
    let (nx, nu, horizon) = (int(problem.nx()), int(problem.nu()), int(problem.horizon));
    let (nv, nc, ns) = (int(qp.n_vars), int(qp.n_rows()), int(qp.kept_states.len()));
    let rungs = penalty::rungs_const(plan);
    let (table_bytes, solver_bytes) = (int(costs.table_bytes), int(costs.solver_bytes));
    let macs = int(costs.iteration_macs);
    let initial = penalty::initial_const(plan);
    let sigma = (problem.settings.sigma > 0.0).then(|| {
        let sigma = lits.real(problem.settings.sigma);
        quote! {
            /// The proximal weight `sigma` of the KKT matrix `2H + sigma I + rho C'C`.
            const SIGMA: Real = #sigma;
        }
    });
    let rate_base = plan.rate_rows.then(|| {
        quote! {
            /// The first rate row: the rows of `u_k - u_(k-1)` follow the state rows, `NU` per
            /// stage (`u_(-1)` being the previous input, which shifts the first stage's bounds).
            const RATE_BASE: usize = NV + HORIZON * NS;
        }
    });
    let outputs = plan.outputs.map(|e| {
        let ne = int(e.nrows());
        let base = int(qp.n_rows() - qp.output_rows);
        quote! {
            /// Output rows per stage: the rows of `E` in `e_min <= E x_k <= e_max`.
            pub const NE: usize = #ne;
            /// The first output row: the rows of `E x_k` come last, `NE` per stage.
            const OUTPUT_BASE: usize = #base;
        }
    });
    // The soft weights' tables name the output rows whether or not there are any.
    let soft_outputs = plan.soft.as_ref().map(|s| {
        let ne = int(s.outputs.len());
        let base = match plan.outputs {
            Some(_) => quote!(OUTPUT_BASE),
            None => quote!(NC),
        };
        quote! {
            /// Output rows per stage in the soft weights' tables, after the kept states'.
            const SOFT_NE: usize = #ne;
            /// The first row the soft weights' output entries belong to.
            const SOFT_OUTPUT_BASE: usize = #base;
        }
    });
    let sqrt_nc = lits.real((qp.n_rows() as f64).sqrt());
    let sqrt_nv = lits.real((qp.n_vars as f64).sqrt());
    let real_doc = format!(" The scalar type of this solver ({}).", plan.real);
    let real = &plan.real;
    quote! {
        #[doc = #real_doc]
        pub type Real = #real;
        /// Number of states.
        pub const NX: usize = #nx;
        /// Number of inputs.
        pub const NU: usize = #nu;
        /// Prediction horizon.
        pub const HORIZON: usize = #horizon;
        /// Decision variables of the condensed QP, `NU * HORIZON`.
        pub const NV: usize = #nv;
        /// Constraint rows of the condensed QP: `NV` input rows, then the kept state rows.
        pub const NC: usize = #nc;
        /// State rows kept per stage (states with a finite bound).
        pub const NS: usize = #ns;
        #rungs
        /// Bytes of this module's constant tables (the factors counted whether they are a
        /// table or inline in the code).
        pub const TABLE_BYTES: usize = #table_bytes;
        /// Bytes of a [`Solver`] on a 64-bit target (checked against `core::mem::size_of` by
        /// mpcgen's tests).
        pub const SOLVER_BYTES: usize = #solver_bytes;
        /// Multiply-adds per ADMM iteration (approximate for the vector work).
        pub const MACS_PER_ITERATION: usize = #macs;
        #initial
        #sigma
        #rate_base
        #outputs
        #soft_outputs
        /// `sqrt(NC)`: the absolute part of the primal tolerance scales with it.
        const SQRT_NC: Real = #sqrt_nc;
        /// `sqrt(NV)`: the absolute part of the dual tolerance scales with it.
        const SQRT_NV: Real = #sqrt_nv;
    }
}
