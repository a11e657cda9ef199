//! The tables of numbers, which the emitter puts last in the module so that the code reads
//! first, and which the byte count adds up.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::part::Table;
use crate::emit::plan::Plan;

/// The bounds' tables.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    let (problem, qp) = (plan.problem, plan.condensed);
    let kept = |b: &nalgebra::DVector<f64>| qp.kept_states.iter().map(|&i| b[i]).collect();
    let mut tables = vec![
        Table::bounds(
            "LO_INIT",
            "Lower bounds of the rows for x0 = 0: the input rows are final, the state rows are \
         shifted by the free response in `setup`.",
            quote!([Real; NC]),
            qp.lower.iter().copied().collect(),
        ),
        Table::bounds(
            "HI_INIT",
            "Upper bounds of the rows for x0 = 0 (see [`LO_INIT`]).",
            quote!([Real; NC]),
            qp.upper.iter().copied().collect(),
        ),
    ];
    // Only the kept state rows read the per-state bounds.
    if !qp.kept_states.is_empty() {
        tables.extend([
            Table::bounds(
                "X_LO",
                "Lower bounds of the kept states, one per state row of a stage.",
                quote!([Real; NS]),
                kept(&problem.x_min),
            ),
            Table::bounds(
                "X_HI",
                "Upper bounds of the kept states, one per state row of a stage.",
                quote!([Real; NS]),
                kept(&problem.x_max),
            ),
        ]);
    }
    if let Some(soft) = &plan.soft {
        let (l1, l2) = soft.tables();
        tables.extend([
            Table::bounds(
                "SOFT_L1",
                "Exact penalty weight `w1` on a violation of each kept state's bounds, then of \
                 each output row's; infinite where they are hard.",
                quote!([Real; NS + SOFT_NE]),
                l1,
            ),
            Table::vector(
                "SOFT_L2",
                "Twice the quadratic penalty weight `w2` on a violation of each kept state's \
                 bounds, then of each output row's; 0 where they are hard.",
                quote!([Real; NS + SOFT_NE]),
                l2,
            ),
        ]);
    }
    tables
}

/// The tables as items, in order.
pub(in crate::emit) fn items(plan: &Plan, tables: &[Table]) -> TokenStream {
    tables.iter().map(|t| t.item(plan)).collect()
}
