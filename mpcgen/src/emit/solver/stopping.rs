//! When to stop, and how rho moves.
//!
//! The stopping test is Boyd et al.'s: `||r|| <= sqrt(NC) eps_abs + eps_rel max(||C U||, ||z||)`
//! and `||s|| <= sqrt(NV) eps_abs + eps_rel ||C'y||`, on squared norms throughout with one square
//! root per threshold. Residual balancing (adaptive rho) moves rho along the ladder, or by the
//! exact factors with the eigenbasis ([`super::penalty`]): up when the primal residual exceeds
//! `mu` times the dual one, down in the opposite case, and damped in a solve that runs long, so
//! that it cannot cycle. Because the dual `y` is unscaled, nothing else changes with rho.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::plan::{Kkt, Plan};

/// Iterations of a solve under the paper's residual balancing, before it is damped (measured:
/// BENCHMARKS.md, "Rho cycles").
const FREE_ITERATIONS: u32 = 50;

/// `Solver::converged`, and with adaptive rho `Solver::adapt` and its constants.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let adapt = plan.adaptive.then(|| {
        let s = &plan.problem.settings;
        let mu2 = plan.lits.real(s.mu * s.mu);
        let free_iterations = proc_macro2::Literal::u32_unsuffixed(FREE_ITERATIONS);
        let (consts, bind, raise, lower) = super::penalty::moves(plan);
        let doc = if plan.kkt == Kkt::Eigen {
            quote! {
                /// Residual balancing: a primal residual more than `mu` times the dual one
                /// multiplies rho by `tau_incr`, the opposite divides it by `tau_decr`, within
                /// `[RHO_MIN, RHO_MAX]`. Left alone it can alternate forever; so after
                /// [`FREE_ITERATIONS`] rho moves by [`DAMPED_TAU`] either way, and the `k`-th
                /// reversal from then on holds it for `2^k` iterations: a persistent imbalance
                /// still moves it, a cycle turns into ever longer runs of fixed-rho ADMM, which
                /// converges.
            }
        } else {
            quote! {
                /// Residual balancing: a primal residual more than `mu` times the dual one
                /// raises rho, the opposite lowers it; the ends of the ladder clamp. Left alone
                /// it can alternate between rungs forever; so after [`FREE_ITERATIONS`] rho moves
                /// one rung at a time, and the `k`-th reversal from then on holds it for `2^k`
                /// iterations: a persistent imbalance still moves it, a cycle turns into ever
                /// longer runs of fixed-rho ADMM, which converges.
            }
        };
        quote! {
            #consts
            /// `mu^2`: residual balancing compares squared norms.
            const MU2: Real = #mu2;

            /// Iterations of a solve under the paper's residual balancing; a solve still running
            /// then is damped (see [`Solver::adapt`]).
            const FREE_ITERATIONS: u32 = #free_iterations;

            /// What residual balancing remembers within one solve.
            #[derive(Clone, Copy, Debug)]
            struct Balancing {
                /// The last move: 1 up, -1 down, 0 none yet.
                last: i8,
                /// Moves opposite to the one before.
                reversals: u32,
                /// No move before this iteration.
                hold_until: u32,
            }

            impl Balancing {
                /// At the start of a solve.
                const START: Balancing = Balancing { last: 0, reversals: 0, hold_until: 0 };
            }

            impl Solver {
                #doc
                fn adapt(&mut self, last: &Residuals, balancing: &mut Balancing, iteration: u32) {
                    if iteration < balancing.hold_until {
                        return;
                    }
                    let damped = iteration >= FREE_ITERATIONS;
                    #bind
                    let step = if last.primal > MU2 * last.dual {
                        #raise
                        1
                    } else if last.dual > MU2 * last.primal {
                        #lower
                        -1
                    } else {
                        0
                    };
                    if step != 0 {
                        if damped && step == -balancing.last {
                            balancing.reversals += 1;
                            let k = if balancing.reversals < 20 { balancing.reversals } else { 20 };
                            balancing.hold_until = iteration.saturating_add(1 << k);
                        }
                        balancing.last = step;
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

/// The statements that start residual balancing before the first iteration, and that adapt
/// rho after each (none with fixed rho).
pub(in crate::emit) fn adapt_calls(plan: &Plan) -> (TokenStream, TokenStream) {
    if plan.adaptive {
        (
            quote!(let mut balancing = Balancing::START;),
            quote!(self.adapt(&last, &mut balancing, iterations);),
        )
    } else {
        (quote!(), quote!())
    }
}
