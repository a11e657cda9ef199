//! What a solver costs: multiply-adds per iteration and bytes, counted from the same plan,
//! field table and tables the code is emitted from.

use super::plan::Plan;
use super::{api, iteration, kkt, polish, products, state, tables};

/// Counts the emitter reports in the generated docs (and `mpcgen check` prints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Costs {
    /// Multiply-adds of the two triangular sweeps.
    pub sweep_macs: usize,
    /// Multiply-adds of one product with `C` or `C'` of the QP in the inputs (structural
    /// nonzeros only).
    pub product_macs: usize,
    /// Multiply-adds of the feedback `-K x` along one closed-loop recursion (0 without gain).
    pub feedback_macs: usize,
    /// Products with `C`, `C'` (and `T'` with feedback) per iteration.
    pub products: usize,
    /// Multiply-adds of one whole iteration (sweeps, products, vector work).
    pub iteration_macs: usize,
    /// Bytes of all constant tables (the factors counted whether a table or inline code).
    pub table_bytes: usize,
    /// Bytes of the `Solver` struct, as `core::mem::size_of` reports it on a 64-bit target.
    pub solver_bytes: usize,
    /// What the exact finish costs, when the solver has it.
    pub polish: Option<PolishCosts>,
}

/// What the exact finish adds to a solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PolishCosts {
    /// Bytes of its factor of `2H` (counted in [`Costs::table_bytes`]).
    pub table_bytes: usize,
    /// Bytes of its workspace (counted in [`Costs::solver_bytes`]).
    pub workspace_bytes: usize,
    /// The most active rows it takes on.
    pub max_active: usize,
    /// Multiply-adds of one equality solve on an empty active set: the two sweeps and the
    /// product with `C` that checks the answer.
    pub base_macs: usize,
    /// Multiply-adds each active row adds: its column (a product with `C'` and a sweep) and its
    /// share of the small system, about.
    pub row_macs: usize,
}

impl Costs {
    /// Counts for `plan`.
    pub(super) fn of(plan: &Plan) -> Self {
        let real = plan.lits.bytes();
        let sweep_macs = kkt::macs(plan);
        let (product_macs, feedback_macs) = products::macs(plan);
        // C U, C'z and C'y; with feedback C V runs in closed loop and the right-hand side takes
        // one more closed-loop recursion, T'.
        let (products, feedbacks) = if plan.gain.is_some() { (4, 2) } else { (3, 0) };
        let numbers: usize = tables::tables(plan)
            .iter()
            .map(tables::Table::len)
            .sum::<usize>()
            + kkt::factor_numbers(plan)
            + polish::numbers(plan);
        Self {
            sweep_macs,
            product_macs,
            feedback_macs,
            products,
            iteration_macs: sweep_macs
                + products * product_macs
                + feedbacks * feedback_macs
                + iteration::vector_macs(plan),
            table_bytes: numbers * real,
            solver_bytes: state::bytes(
                plan,
                &state::fields(plan),
                real,
                api::settings_layout(plan),
            ),
            polish: plan.exact.as_ref().map(|e| {
                let (n, k) = (plan.condensed.n_vars, e.max_active);
                let closed_loop = if plan.gain.is_some() {
                    feedback_macs
                } else {
                    0
                };
                PolishCosts {
                    table_bytes: polish::numbers(plan) * real,
                    workspace_bytes: (k * n + k * k) * real,
                    max_active: k,
                    base_macs: sweep_macs + product_macs + closed_loop,
                    row_macs: product_macs + closed_loop + n * n / 2 + n * k / 2,
                }
            }),
        }
    }
}
