//! When to stop, and how rho moves.
//!
//! The stopping test is Boyd et al.'s: `||r|| <= sqrt(NC) eps_abs + eps_rel max(||C U||, ||z||)`
//! and `||s|| <= sqrt(NV) eps_abs + eps_rel ||C'y||`, on squared norms throughout with one square
//! root per threshold. Residual balancing (adaptive rho) moves along the ladder: up when the
//! primal residual exceeds `mu` times the dual one, down in the opposite case. Because the dual
//! `y` is unscaled, nothing else changes with the rung.

use proc_macro2::TokenStream;
use quote::quote;

use super::plan::Plan;

/// `Solver::converged`, and with adaptive rho `Solver::adapt` and its constants.
pub(super) fn items(plan: &Plan) -> TokenStream {
    let adapt = plan.adaptive.then(|| {
        let (ladder, s) = (plan.ladder, &plan.problem.settings);
        let steps_up = Plan::int(ladder.steps_up);
        let steps_down = Plan::int(ladder.steps_down);
        let mu2 = plan.lits.real(s.mu * s.mu);
        let (up_doc, down_doc) = (
            super::literal::attrs(&format!(
                "Rungs one raise moves up: rho times {:.4} (asked: tau_incr = {}).",
                ladder.effective_tau_incr(),
                s.tau_incr
            )),
            super::literal::attrs(&format!(
                "Rungs one lowering moves down: rho divided by {:.4} (asked: tau_decr = {}).",
                ladder.effective_tau_decr(),
                s.tau_decr
            )),
        );
        quote! {
            #up_doc
            const STEPS_UP: usize = #steps_up;
            #down_doc
            const STEPS_DOWN: usize = #steps_down;
            /// `mu^2`: residual balancing compares squared norms.
            const MU2: Real = #mu2;

            impl Solver {
                /// Residual balancing: a primal residual more than `mu` times the dual one
                /// raises rho, the opposite lowers it; the ends of the ladder clamp.
                fn adapt(&mut self, last: &Residuals) {
                    if last.primal > MU2 * last.dual {
                        self.rung = if self.rung + STEPS_UP < RUNGS { self.rung + STEPS_UP } else { RUNGS - 1 };
                    } else if last.dual > MU2 * last.primal {
                        self.rung = self.rung.saturating_sub(STEPS_DOWN);
                    }
                }
            }
        }
    });
    quote! {
        impl Solver {
            /// Whether both residuals of `last` meet their tolerances.
            fn converged(&self, last: &Residuals) -> bool {
                let (eps_abs, eps_rel) = (self.settings.eps_abs, self.settings.eps_rel);
                let tp = SQRT_NC * eps_abs + eps_rel * sqrt(last.rows);
                let td = SQRT_NV * eps_abs + eps_rel * sqrt(last.duals);
                last.primal <= tp * tp && last.dual <= td * td
            }
        }

        #adapt
    }
}

/// The statement that adapts rho after an iteration (none with fixed rho).
pub(super) fn adapt_call(plan: &Plan) -> TokenStream {
    if plan.adaptive {
        quote!(self.adapt(&last);)
    } else {
        quote!()
    }
}
