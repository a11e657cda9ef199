//! The tables of numbers, which the emitter puts last in the module so that the code reads
//! first, and which the byte count adds up.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::plan::Plan;

/// A constant table of the generated module.
pub(super) struct Table {
    pub name: &'static str,
    pub doc: &'static str,
    /// Part of the public API.
    pub public: bool,
    /// Its Rust type.
    pub ty: TokenStream,
    /// Its numbers.
    pub values: Values,
    /// Whether they are bounds, which may be infinite.
    pub bounds: bool,
}

/// The numbers of a table.
pub(super) enum Values {
    /// A vector.
    Vector(Vec<f64>),
    /// An array of arrays, emitted as a `static` (large: one copy, not one per use).
    Rows(Vec<Vec<f64>>),
    /// A long vector, emitted as a `static` for the same reason.
    Long(Vec<f64>),
}

impl Table {
    pub(super) fn vector(
        name: &'static str,
        doc: &'static str,
        ty: TokenStream,
        v: Vec<f64>,
    ) -> Self {
        Self {
            name,
            doc,
            public: false,
            ty,
            values: Values::Vector(v),
            bounds: false,
        }
    }

    fn bounds(name: &'static str, doc: &'static str, ty: TokenStream, v: Vec<f64>) -> Self {
        Self {
            bounds: true,
            ..Self::vector(name, doc, ty, v)
        }
    }

    /// How many numbers it holds.
    pub fn len(&self) -> usize {
        match &self.values {
            Values::Vector(v) | Values::Long(v) => v.len(),
            Values::Rows(rows) => rows.iter().map(Vec::len).sum(),
        }
    }

    /// `const NAME: TY = [...];`, or `static` for an array of arrays.
    fn item(&self, plan: &Plan) -> TokenStream {
        let (name, doc) = (
            format_ident!("{}", self.name),
            super::literal::attrs(self.doc),
        );
        let ty = &self.ty;
        let vis = if self.public { quote!(pub) } else { quote!() };
        match &self.values {
            Values::Vector(v) if self.bounds => {
                let values = plan.lits.bounds(v.iter().copied());
                quote!(#doc #vis const #name: #ty = [#values];)
            }
            Values::Vector(v) => {
                let values = plan.lits.list(v.iter().copied());
                quote!(#doc #vis const #name: #ty = [#values];)
            }
            Values::Long(v) => {
                let values = plan.lits.list(v.iter().copied());
                quote!(#doc #vis static #name: #ty = [#values];)
            }
            Values::Rows(rows) => {
                let rows = rows.iter().map(|r| {
                    let values = plan.lits.list(r.iter().copied());
                    quote!([#values])
                });
                quote!(#doc #vis static #name: #ty = [#(#rows),*];)
            }
        }
    }
}

/// The penalties' and the bounds' tables.
pub(super) fn tables(plan: &Plan) -> Vec<Table> {
    let (problem, qp) = (plan.problem, plan.condensed);
    let kept = |b: &nalgebra::DVector<f64>| qp.kept_states.iter().map(|&i| b[i]).collect();
    let mut tables = super::penalty::tables(plan);
    tables.extend([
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
    ]);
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
pub(super) fn items(plan: &Plan, tables: &[Table]) -> TokenStream {
    tables.iter().map(|t| t.item(plan)).collect()
}
