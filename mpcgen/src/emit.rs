//! Stage 5: the solver module, as tokens.
//!
//! The emitted code is the iteration of the [`crate::algorithm`] notes for one problem and
//! nothing else: sizes are constants, the ladder's factors are tables, and the products with
//! `C` and `C'` run through the dynamics recursion. It uses `core` only and never allocates.
//!
//! `emit/plan.rs` makes every choice once; each other file emits one part of the solver, with
//! its variants side by side, and hands over the `Solver` fields and the tables it needs
//! (`emit/part.rs`). Only this file lists the parts: it collects their fields and tables and
//! calls their items in the order they appear in the output (the crate docs list them). Tables
//! go last, so that a generated file reads code first.

mod algebra;
mod literal;
mod part;
mod plan;
mod report;
mod solver;

use proc_macro2::TokenStream;
use quote::quote;

use crate::error::Error;
use crate::prepare::Prepared;
use algebra::{kkt, model, runtime};
pub use literal::Literals;
use part::{Field, Table};
use plan::Plan;
pub use plan::UNROLL_MAX_VARIABLES;
pub use report::costs::{Costs, PolishCosts};
pub use report::docs::warnings;
use report::{consts, docs};
use solver::{
    api, c_api, certificate, data, iteration, penalty, polish, products, setup, state, stopping,
    tables, verdict, warm_start,
};

/// The sizes and costs of what [`emit`] produces for `p`.
pub fn costs(p: &Prepared) -> Costs {
    let plan = Plan::new(p);
    let (fields, tables) = parts(&plan);
    Costs::of(&plan, &fields, &tables)
}

/// The C header of `p`'s solver (`[c_api]`), naming `file` as its problem file; `None` where
/// the file has no `[c_api]`.
pub fn c_header(p: &Prepared, file: &str) -> Option<String> {
    let plan = Plan::new(p);
    let (fields, tables) = parts(&plan);
    report::header::header(&plan, &fields, &Costs::of(&plan, &fields, &tables), file)
}

/// The `Solver` fields and the tables of every part, in the order they are declared.
fn parts(plan: &Plan) -> (Vec<Field>, Vec<Table>) {
    let mut fields = state::fields(plan);
    fields.extend(data::fields(plan));
    fields.extend(polish::fields(plan));
    fields.extend(penalty::fields(plan));
    let mut tables = penalty::tables(plan);
    tables.extend(tables::tables(plan));
    tables.extend(setup::tables(plan));
    tables.extend(kkt::tables(plan));
    tables.extend(polish::tables(plan));
    (fields, tables)
}

/// Emits the solver items (to be placed inside a module) for a prepared problem. Fails only
/// for a solver whose computed constants (factors, scaled weights) are not finite in its scalar
/// type.
pub fn emit(p: &Prepared) -> Result<TokenStream, Error> {
    let plan = Plan::new(p);
    let (fields, tables) = parts(&plan);
    let costs = Costs::of(&plan, &fields, &tables);
    let sections = [
        consts::sizes(&plan, &costs),
        api::types(&plan),
        api::solver(&plan, &fields, &docs::solver_doc(&plan, p, &costs)),
        api::accessors(&plan),
        c_api::items(&plan, &fields),
        setup::items(&plan),
        iteration::items(&plan),
        stopping::items(&plan),
        verdict::items(&plan),
        certificate::items(&plan),
        polish::items(&plan),
        warm_start::items(&plan, &fields),
        products::items(&plan),
        kkt::items(&plan),
        runtime::scalar(),
        data::helpers(&plan),
        match plan.soft {
            Some(_) => runtime::soft(),
            None => TokenStream::new(),
        },
        model::items(&plan),
        tables::items(&plan, &tables),
    ];
    if let Some(x) = plan.lits.overflow() {
        return Err(p
            .problem
            .locations
            .r
            .error(format!(
                "a constant the {} solver computes with ({x:e}) is not finite in {0}; rescale \
                 the problem{}",
                plan.real,
                if plan.lits.bytes() == 4 {
                    " or use scalar = \"f64\""
                } else {
                    ""
                }
            ))
            .into());
    }
    // The items live in a private module whose attribute can silence, for the whole generated
    // code, lints that are noise there (unused helpers when a user calls only part of the
    // API; clippy reading a computed constant such as pi/6 or sqrt(2) as a hand-typed
    // approximation; index loops that mirror the formulas; `!(x > 0.0)`, which is how a test
    // is made to fail on NaN); an `include!`d file could not carry an inner `#![allow]`.
    Ok(quote! {
        #[allow(
            dead_code,
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_lines,
            clippy::needless_range_loop,
            clippy::neg_cmp_op_on_partial_ord
        )]
        mod solver {
            #(#sections)*
        }
        pub use self::solver::*;
    })
}
