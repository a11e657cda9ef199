//! The penalty rho as the solver holds it, in its two forms side by side: an index on the
//! ladder (`kkt = "ladder"`), or a number with the factors `1 / (1 + rho d_i)` of the
//! eigenbasis (`kkt = "eigen"`), which residual balancing multiplies by exactly `tau_incr` and
//! divides by exactly `tau_decr`.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::literal;
use crate::emit::part::{Field, Table, Ty};
use crate::emit::plan::{Kkt, Plan};

/// Whether rho is a number rather than a rung.
fn continuous(plan: &Plan) -> bool {
    plan.kkt == Kkt::Eigen
}

/// The fields that hold rho for this plan.
pub(in crate::emit) fn fields(plan: &Plan) -> Vec<Field> {
    rho_fields(continuous(plan))
}

/// The fields that hold rho, as a number (`continuous`) or a rung.
#[rustfmt::skip]
pub(in crate::emit) fn rho_fields(continuous: bool) -> Vec<Field> {
    if continuous {
        vec![
            Field::new("rho", Ty::Real, "The current penalty rho.").init(quote!(RHO_INIT)).cold(),
            Field::new("shrink", Ty::Variables, "`1 / (1 + rho d_i)` for the current rho, the middle of `K_rho^-1 = V (I + rho D)^-1 V'`.")
                .init(quote!(shrink_for(RHO_INIT)))
                .cold(),
        ]
    } else {
        vec![Field::new("rung", Ty::Index, "The current rung of the rho ladder.").init(quote!(INITIAL_RUNG)).cold()]
    }
}

/// The public count of rungs (after `NS`), none for a continuous rho.
pub(in crate::emit) fn rungs_const(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        return quote!();
    }
    let rungs = Plan::int(plan.ladder.len());
    quote! {
        /// Rungs on the rho ladder.
        pub const RUNGS: usize = #rungs;
    }
}

/// Where a cold start begins: the rung nearest the problem file's rho, or rho itself.
pub(in crate::emit) fn initial_const(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        let rho = plan.lits.real(plan.problem.settings.rho);
        let s = &plan.problem.settings;
        let (lo, hi) = (plan.lits.real(s.rho_min), plan.lits.real(s.rho_max));
        quote! {
            /// The least rho (`kkt = "eigen"`: rho is continuous, with no ladder).
            pub const RHO_MIN: Real = #lo;
            /// The largest rho.
            pub const RHO_MAX: Real = #hi;
            /// The penalty a cold start uses: the problem file's rho.
            const RHO_INIT: Real = #rho;
        }
    } else {
        let initial = Plan::int(plan.ladder.initial);
        quote! {
            /// The rung a cold start uses: the one nearest the problem file's rho.
            const INITIAL_RUNG: usize = #initial;
        }
    }
}

/// `RHO_LADDER` and `INV_RHO`, for the ladder.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    if continuous(plan) {
        return Vec::new();
    }
    let rhos = &plan.ladder.rhos;
    vec![
        Table {
            public: true,
            ..Table::vector(
                "RHO_LADDER",
                "The penalties the solver can use, increasing.",
                quote!([Real; RUNGS]),
                rhos.clone(),
            )
        },
        Table::vector(
            "INV_RHO",
            "`1 / RHO_LADDER[i]`, so the iteration multiplies instead of dividing.",
            quote!([Real; RUNGS]),
            rhos.iter().map(|r| 1.0 / r).collect(),
        ),
    ]
}

/// The statements at the start of an iteration that bind `rho` and `inv_rho` (and `rung`).
pub(in crate::emit) fn current(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        quote! {
            let rho = self.rho;
            let inv_rho = 1.0 / rho;
        }
    } else {
        quote! {
            let rung = self.rung();
            let rho = RHO_LADDER[rung];
            let inv_rho = INV_RHO[rung];
        }
    }
}

/// `1 / rho`, as an expression on `self`.
pub(in crate::emit) fn inv_rho(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        quote!(1.0 / self.rho)
    } else {
        quote!(INV_RHO[self.rung()])
    }
}

/// rho, as an expression on `self`.
pub(in crate::emit) fn value(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        quote!(self.rho)
    } else {
        quote!(RHO_LADDER[self.rung()])
    }
}

/// `Solver::rung`, or `Solver::set_rho`, for the body of an `impl Solver`.
pub(in crate::emit) fn methods(plan: &Plan) -> TokenStream {
    if continuous(plan) {
        quote! {
            /// Moves to `rho` (the shrink factors only when it changes).
            fn set_rho(&mut self, rho: Real) {
                if rho != self.rho {
                    self.rho = rho;
                    self.shrink = shrink_for(rho);
                }
            }
        }
    } else {
        quote! {
            /// The current rung, provably on the ladder (so indexing with it cannot fail).
            fn rung(&self) -> usize {
                if self.rung < RUNGS { self.rung } else { RUNGS - 1 }
            }
        }
    }
}

/// Residual balancing's moves: the constants, then the statements that bind `(up, down)`
/// from `damped`, raise rho and lower it (see `Solver::adapt`).
pub(in crate::emit) fn moves(plan: &Plan) -> (TokenStream, TokenStream, TokenStream, TokenStream) {
    let (ladder, s) = (plan.ladder, &plan.problem.settings);
    if continuous(plan) {
        let (incr, decr) = (plan.lits.real(s.tau_incr), plan.lits.real(s.tau_decr));
        let damped = plan.lits.real(s.tau_incr.min(s.tau_decr));
        (
            quote! {
                /// The factor one raise multiplies rho by (`tau_incr`).
                const TAU_INCR: Real = #incr;
                /// The factor one lowering divides rho by (`tau_decr`).
                const TAU_DECR: Real = #decr;
                /// The factor of a damped move, either way: the smaller of the two.
                const DAMPED_TAU: Real = #damped;
            },
            quote!(let (up, down) = if damped { (DAMPED_TAU, DAMPED_TAU) } else { (TAU_INCR, TAU_DECR) };),
            quote! {
                let rho = self.rho * up;
                self.set_rho(if rho < RHO_MAX { rho } else { RHO_MAX });
            },
            quote! {
                let rho = self.rho / down;
                self.set_rho(if rho > RHO_MIN { rho } else { RHO_MIN });
            },
        )
    } else {
        let steps_up = Plan::int(ladder.steps_up);
        let steps_down = Plan::int(ladder.steps_down);
        let (up_doc, down_doc) = (
            literal::attrs(&format!(
                "Rungs one raise moves up: rho times {:.4} (asked: tau_incr = {}).",
                ladder.effective_tau_incr(),
                s.tau_incr
            )),
            literal::attrs(&format!(
                "Rungs one lowering moves down: rho divided by {:.4} (asked: tau_decr = {}).",
                ladder.effective_tau_decr(),
                s.tau_decr
            )),
        );
        (
            quote! {
                #up_doc
                const STEPS_UP: usize = #steps_up;
                #down_doc
                const STEPS_DOWN: usize = #steps_down;
            },
            quote!(let (up, down) = if damped { (1, 1) } else { (STEPS_UP, STEPS_DOWN) };),
            quote! {
                self.rung = if self.rung + up < RUNGS { self.rung + up } else { RUNGS - 1 };
            },
            quote! {
                self.rung = self.rung.saturating_sub(down);
            },
        )
    }
}
