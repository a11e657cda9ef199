//! Primal infeasibility certificates, tried every few iterations on the dual step `dy` since
//! the previous check (which averages out the oscillation of single steps), and on the
//! direction in which the exact finish's multipliers grow without bound. By Farkas' lemma any
//! such `dy` proves infeasibility, however it was found.
//!
//! Two tests: Banjac et al.'s (the one OSQP uses), and, when every input is bounded, a sharper
//! one that asks nothing of `C'dy`: the state, output and rate rows of `dy` weigh their bounds,
//! in their own units, against the least the input box can do from x0.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::plan::Plan;

/// `INFEASIBILITY_CHECK_EVERY`, `Solver::primal_infeasible`, `Solver::certifies` and, for
/// bounded inputs, `Solver::infeasible_in_box`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    // A soft row can always be met (at a price), so it takes no part in a certificate: its
    // `dy` is projected to zero like that of a row with no bound.
    let soft = plan
        .soft
        .as_ref()
        .map(|_| quote!(|| soft_weights(i).0 < Real::INFINITY));
    let (x0, in_box, box_fn) = if plan.boxed {
        (
            quote!(x0),
            quote!(self.infeasible_in_box(x0, &dy, eps)),
            box_certificate(plan),
        )
    } else {
        (quote!(_x0), quote!(false), quote!())
    };
    quote! {
        /// Iterations between two checks of the infeasibility certificate.
        const INFEASIBILITY_CHECK_EVERY: u32 = 10;

        impl Solver {
            /// Whether the dual step `dy = y - y_old` proves the QP infeasible
            /// ([`Solver::certifies`]).
            fn primal_infeasible(&self, x0: &[Real; NX], y_old: &[Real; NC], cty_old: &[[Real; NU]; HORIZON]) -> bool {
                let mut dy = [0.0; NC];
                for i in 0..NC {
                    dy[i] = self.y[i] - y_old[i];
                }
                self.certifies(x0, dy, Some(cty_old))
            }

            /// Whether `dy` proves the QP infeasible. `dy` is first projected on the cone the
            /// bounds allow (no positive part where the upper bound is infinite, no negative
            /// part where the lower one is); then Banjac et al.'s test,
            /// `||C' dy|| <= eps ||dy||` and `hi' max(dy, 0) + lo' min(dy, 0) < -eps ||dy||`
            /// (infinity norms), and, when every input is bounded, the box test. `C' dy` is
            /// `C' y - cty_old` where `dy` is the step of ADMM's `y` from a point where `C' y`
            /// was `cty_old`, unless the projection changed it.
            fn certifies(&self, #x0: &[Real; NX], mut dy: [Real; NC], cty_old: Option<&[[Real; NU]; HORIZON]>) -> bool {
                let mut projected = false;
                let (mut dy_max, mut support) = (0.0, 0.0);
                for i in 0..NC {
                    let mut d = dy[i];
                    if (d > 0.0 && self.hi[i] == Real::INFINITY) || (d < 0.0 && self.lo[i] == Real::NEG_INFINITY) #soft {
                        d = 0.0;
                        projected = true;
                    }
                    dy[i] = d;
                    dy_max = if abs(d) > dy_max { abs(d) } else { dy_max };
                    support += support_of(d, self.lo[i], self.hi[i]);
                }
                if !(dy_max > 0.0) {
                    return false;
                }
                let eps = self.settings.eps_prim_inf * dy_max;
                if support < -eps {
                    // C' dy from the C'y already computed, unless the projection changed dy.
                    let mut ct_dy = [[0.0; NU]; HORIZON];
                    match cty_old {
                        Some(old) if !projected => {
                            for k in 0..HORIZON {
                                for j in 0..NU {
                                    ct_dy[k][j] = self.cty[k][j] - old[k][j];
                                }
                            }
                        }
                        _ => ct_mul(&dy, &mut ct_dy),
                    }
                    if ct_dy.as_flattened().iter().all(|v| abs(*v) <= eps) {
                        return true;
                    }
                }
                #in_box
            }

            #box_fn
        }
    }
}

/// The certificate for bounded inputs.
fn box_certificate(plan: &Plan) -> TokenStream {
    let mut rows = plan.kept.each(|row, state, s| {
        let (lo, hi) = super::data::Access::state_bounds(plan, s);
        quote! {
            let d = dy[#row];
            lam[#state] += d;
            support += support_of(d, #lo, #hi);
        }
    });
    // An output row weighs `E x_k` against its bounds; `E'` of its step joins the adjoint.
    if plan.outputs.is_some() {
        rows.extend(quote! {
            let mut w = [0.0; NE];
            for r in 0..NE {
                let row = OUTPUT_BASE + k * NE + r;
                w[r] = dy[row];
                support += support_of(w[r], LO_INIT[row], HI_INIT[row]);
            }
            let back = et_mul(&w);
            for i in 0..NX {
                lam[i] += back[i];
            }
        });
    }
    // The affine term's share of the free response: `lam` here is the adjoint state of the
    // stage, and the sum over the stages of `lam' c` is `(Psi' dy_x)' c`.
    if plan.affine {
        rows.extend(quote! {
            for i in 0..NX {
                least += lam[i] * self.c[i];
            }
        });
    }
    let super::data::Access {
        input_lo, input_hi, ..
    } = super::data::Access::of(plan);
    // A rate row weighs `u_k - u_(k-1)` against its bounds: its step adds to the weight of
    // input k and takes from that of input k - 1, and `u_(-1)` is a constant.
    let least = if plan.rate_rows {
        quote! {
            let row = RATE_BASE + k * NU + j;
            let d = dy[row];
            support += support_of(d, LO_INIT[row], HI_INIT[row]);
            let next = if k + 1 < HORIZON { dy[row + NU] } else { 0.0 };
            let weight = g[j] + d - next;
            if k == 0 {
                least -= d * self.u_prev[j];
            }
            least += if weight > 0.0 { weight * #input_lo } else { weight * #input_hi };
        }
    } else {
        quote! {
            least += if g[j] > 0.0 { g[j] * #input_lo } else { g[j] * #input_hi };
        }
    };
    let pass = super::products::adjoint_pass(plan, &rows, &least);
    quote! {
        /// The certificate for bounded inputs: a feasible plan keeps its states, outputs and
        /// rates within their bounds, so `dy_r' R <= r_max' max(dy_r, 0) + r_min' min(dy_r, 0)`
        /// for those rows `R` of the plan and their steps `dy_r`, bounds in their own units.
        /// With `X = Phi x0 + Gamma U` (open loop, the same states whatever the decision
        /// variable), the left side is at least its part from x0 (and `u_(-1)`) plus the
        /// least the input box can make of the rest, one adjoint pass; if even that exceeds
        /// the right side (by `eps`), no plan in the box is feasible. Unlike Banjac's test it
        /// asks nothing of `C' dy`, so it holds as soon as `dy` points at the bounds that
        /// conflict.
        fn infeasible_in_box(&self, x0: &[Real; NX], dy: &[Real; NC], eps: Real) -> bool {
            let mut lam = [0.0; NX];
            let (mut least, mut support) = (0.0, 0.0);
            #pass
            let free = at_mul(&lam);
            for i in 0..NX {
                least += free[i] * x0[i];
            }
            least > support + eps
        }
    }
}
