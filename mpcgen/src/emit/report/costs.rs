//! What a solver costs: multiply-adds per iteration and bytes, counted from the same plan,
//! field table and tables the code is emitted from.

use crate::emit::algebra::kkt;
use crate::emit::part::{Field, Table};
use crate::emit::plan::{Kkt, Plan, ladder_setup, workspace_bytes};
use crate::emit::solver::{api, iteration, penalty, polish, products, state};
use crate::ladder::Ladder;

/// Counts the emitter reports in the generated docs (and `mpcgen check` prints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Costs {
    /// Multiply-adds of the KKT solve: the two triangular sweeps, or the two products with the
    /// eigenbasis.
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
    /// The same solver with either KKT back end, so that a user can choose: `[ladder, eigen]`.
    pub backends: [Backend; 2],
}

/// What one KKT back end makes of the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Backend {
    /// `"ladder"` or `"eigen"`, as `solver.kkt` spells it.
    pub name: &'static str,
    /// Whether the solver was generated with it.
    pub chosen: bool,
    /// Bytes of all constant tables.
    pub table_bytes: usize,
    /// Bytes of the `Solver` struct.
    pub solver_bytes: usize,
    /// Multiply-adds of one iteration.
    pub iteration_macs: usize,
}

/// What the exact finish adds to a solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PolishCosts {
    /// Bytes of its factor of `2H`, and of the inverse where kept (counted in
    /// [`Costs::table_bytes`]).
    pub table_bytes: usize,
    /// Whether it keeps `(2H)^-1` for the answer without active rows.
    pub inverse: bool,
    /// Whether it forms that answer from a table over the solve's data (`POLISH_FREE`).
    pub free: bool,
    /// Bytes of its workspace (counted in [`Costs::solver_bytes`]).
    pub workspace_bytes: usize,
    /// The most active rows it takes on.
    pub max_active: usize,
    /// Repairs of a guess that fails before it gives up.
    pub repairs: usize,
    /// Multiply-adds of one equality solve on an empty active set: two sweeps (or the product
    /// with `(2H)^-1` where kept, two with the basis) and the product with `C` that checks
    /// the answer.
    pub base_macs: usize,
    /// Multiply-adds each active row adds: its column (a product with `C'` and a sweep) and its
    /// share of the small system, about.
    pub row_macs: usize,
}

impl PolishCosts {
    /// What its tables are, for `check` and the generated docs.
    pub fn tables(&self) -> &'static str {
        if self.free {
            "the rows' scales, columns and directions, the factor and inverse of 2H and the free \
             answer's map"
        } else if self.inverse {
            "the rows' scales, columns and directions and the factor and inverse of 2H"
        } else {
            "the rows' scales and columns and the factor of 2H"
        }
    }
}

impl Costs {
    /// Counts for `plan`.
    pub(in crate::emit) fn of(plan: &Plan, fields: &[Field], tables: &[Table]) -> Self {
        let real = plan.lits.bytes();
        let sweep_macs = kkt::macs(plan);
        let (product_macs, feedback_macs) = products::macs(plan);
        // C U, C'z and C'y; with feedback C V runs in closed loop and the right-hand side takes
        // one more closed-loop recursion, T'.
        let (products, feedbacks) = if plan.gain.is_some() { (4, 2) } else { (3, 0) };
        let numbers = tables.iter().map(Table::len).sum::<usize>() + kkt::inline_numbers(plan);
        let iteration_macs = sweep_macs
            + products * product_macs
            + feedbacks * feedback_macs
            + iteration::vector_macs(plan);
        let solver_bytes = state::bytes(plan, fields, real, api::settings_layout(plan));
        Self {
            sweep_macs,
            product_macs,
            feedback_macs,
            products,
            iteration_macs,
            table_bytes: numbers * real,
            solver_bytes,
            backends: backends(plan, fields, numbers * real, solver_bytes, iteration_macs),
            polish: plan.exact.as_ref().map(|e| {
                let (n, k) = (plan.condensed.n_vars, e.max_active);
                let closed_loop = if plan.gain.is_some() {
                    feedback_macs
                } else {
                    0
                };
                // Through the factor a column is read from a table, but an input row's without
                // feedback where its table is not kept, a sweep from its unit vector, the dearer
                // one; through the basis, a product with `C'` and with the basis (an input row's
                // is read off it).
                let column = match (e.factor, plan.gain) {
                    (Some(_), Some(_)) => n,
                    (Some(_), None) if polish::keeps_unit_columns(plan) => n,
                    (Some(_), None) => n * n / 2,
                    (None, _) => product_macs + closed_loop + n * n,
                };
                PolishCosts {
                    table_bytes: polish::numbers(plan) * real,
                    inverse: e.factor.is_some_and(|(_, inverse)| inverse.is_some()),
                    free: plan.free_answer().is_some(),
                    workspace_bytes: workspace_bytes(n, k, real),
                    max_active: k,
                    repairs: e.repairs,
                    base_macs: sweep_macs + product_macs + closed_loop,
                    row_macs: column + n * k / 2,
                }
            }),
        }
    }
}

/// Both back ends, from the chosen one's counts: they differ only in the KKT tables (with the
/// rungs' `RHO_LADDER`, `INV_RHO`, and the exact finish's factor of `2H`, its columns and
/// where kept its inverse and the rows' directions, which the eigenbasis replaces), the
/// setup's tables where the ladder keeps them ([`Plan::setup`]), the `Solver`'s rho (a rung, or rho and
/// `NV` shrink factors) and the solve's multiply-adds (`n^2` for two sweeps, `2 n^2 + n`
/// through the basis).
fn backends(
    plan: &Plan,
    fields: &[Field],
    table_bytes: usize,
    solver_bytes: usize,
    macs: usize,
) -> [Backend; 2] {
    let (n, real) = (plan.condensed.n_vars, plan.lits.bytes());
    let packed = Ladder::packed_len(n);
    let finish = usize::from(plan.exact.is_some());
    // The ladder the same file would get with the default [solver.ladder].
    let rungs = if plan.kkt == Kkt::Eigen {
        let d = crate::validate::Settings::default();
        let s = &plan.problem.settings;
        let count = crate::validate::rungs(d.steps_per_decade, s.rho, d.rho_min, d.rho_max);
        if s.method == crate::validate::Method::Fixed {
            1
        } else {
            count.map_or(1, |(_, c)| c)
        }
    } else {
        plan.ladder.len()
    };
    let inverse = if crate::ladder::dense_inverse(plan.condensed) {
        n * n
    } else {
        0
    };
    let columns = polish::table_rows(plan).len() * n;
    // The same rows' directions are kept beside the inverse.
    let directions = if inverse > 0 { columns } else { 0 };
    let units = if polish::keeps_unit_columns(plan) {
        packed
    } else {
        0
    };
    // The setup's tables, which only the ladder keeps (with its rungs).
    let setup = match &plan.setup {
        Some(tables) => tables.numbers(),
        // With the inverse the ladder's finish would also tabulate its free answer.
        None if plan.kkt == Kkt::Eigen => ladder_setup(plan.problem, plan.condensed, rungs, None)
            .map_or(0, |t| {
                let (nx, nu) = (plan.problem.nx(), plan.problem.nu());
                t.numbers() + finish * usize::from(inverse > 0) * n * t.answer_columns(nx, nu)
            }),
        None => 0,
    };
    let ladder_numbers =
        rungs * (packed + 2) + finish * (packed + inverse + columns + directions + units) + setup;
    let eigen_numbers = n * n + n;
    let (shared_tables, ladder_macs, eigen_macs) = (
        table_bytes
            - real
                * if plan.kkt == Kkt::Eigen {
                    eigen_numbers
                } else {
                    ladder_numbers
                },
        macs - kkt::macs(plan) + n * n,
        macs - kkt::macs(plan) + 2 * n * n + n,
    );
    // The same fields with the other form of rho.
    let (own, others) = (
        penalty::fields(plan),
        penalty::rho_fields(plan.kkt != Kkt::Eigen),
    );
    let kept = fields
        .iter()
        .filter(|f| own.iter().all(|o| o.name != f.name));
    let other = state::bytes(plan, kept.chain(&others), real, api::settings_layout(plan));
    let (ladder_solver, eigen_solver) = if plan.kkt == Kkt::Eigen {
        (other, solver_bytes)
    } else {
        (solver_bytes, other)
    };
    [
        Backend {
            name: "ladder",
            chosen: plan.kkt != Kkt::Eigen,
            table_bytes: shared_tables + ladder_numbers * real,
            solver_bytes: ladder_solver,
            iteration_macs: ladder_macs,
        },
        Backend {
            name: "eigen",
            chosen: plan.kkt == Kkt::Eigen,
            table_bytes: shared_tables + eigen_numbers * real,
            solver_bytes: eigen_solver,
            iteration_macs: eigen_macs,
        },
    ]
}
