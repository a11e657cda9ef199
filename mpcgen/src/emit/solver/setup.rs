//! Per-solve setup: the linear term `q` and the bounds shifted by the free response of `x0`.
//!
//! One forward pass of the free response and one adjoint pass give
//! `q = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref` in the inputs. With feedback the free
//! response is the closed loop's (`u_k = u_ref - K (x_k - x_ref)`), which also shifts the input
//! rows and enters `q` through `R`, and `T'` takes the gradient to `v`.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::literal;
use crate::emit::plan::Plan;

/// `fn setup` in its own `impl Solver`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let base = plan.kept.base();
    let terminal = plan.terminal_weight_fn();
    let stage_weight = if plan.terminal_is_stage {
        quote!(w[k] = q2_mul(&d);)
    } else {
        quote!(w[k] = if k + 1 < HORIZON { q2_mul(&d) } else { #terminal(&d) };)
    };
    // Open loop and feedback side by side: what starts the pass, what each stage adds, the
    // kept rows' offsets, and the last step to v.
    let (affine_f, affine_o) = (plan.add_affine(quote!(xf)), plan.add_affine(quote!(xo)));
    let super::data::Access {
        x_ref,
        r2u,
        feedforward,
        input_lo,
        input_hi,
        ..
    } = super::data::Access::of(plan);
    // Bounds set at run time: the open loop's input rows too are this solve's.
    let input_rows = plan.problem.runtime.bounds.then(|| {
        quote! {
            self.lo[k * NU + j] = #input_lo;
            self.hi[k * NU + j] = #input_hi;
        }
    });
    let (start, stage, offset, to_v) = match plan.gain {
        None => (
            quote!(),
            quote! {
                for j in 0..NU {
                    self.q[k][j] = -#r2u[j];
                    #input_rows
                }
                xf = a_mul(&xf);
                #affine_f
            },
            None,
            quote!(),
        ),
        Some(_) => (
            {
                let feedforward_pass = feedforward_pass(plan);
                quote! {
                    #feedforward_pass
                    let mut xo = *x0;
                }
            },
            quote! {
                let mut uf = nk_mul(&xf);
                for j in 0..NU {
                    uf[j] += #feedforward[j];
                }
                let r = r2_mul(&uf);
                for j in 0..NU {
                    self.lo[k * NU + j] = #input_lo - uf[j];
                    self.hi[k * NU + j] = #input_hi - uf[j];
                    self.q[k][j] = r[j] - #r2u[j];
                    self.offset[k * NU + j] = uf[j];
                }
                xf = predict(&xf, &uf);
                #affine_f
                xo = a_mul(&xo);
                #affine_o
            },
            Some(()),
            quote!(tt_mul(&mut self.q);),
        ),
    };
    let rows = plan.kept.each(|row, state, s| {
        let offset = offset.map(|()| quote!(self.offset[#row] = xf[#state] - xo[#state];));
        let (lo, hi) = super::data::Access::state_bounds(plan, s);
        quote! {
            self.lo[#row] = #lo - xf[#state];
            self.hi[#row] = #hi - xf[#state];
            #offset
        }
    });
    let rates = rates(plan);
    let outputs = outputs(plan, offset.is_some());
    let doc = match plan.gain {
        None => {
            "`q` and the bounds of this solve's QP, from one forward pass of the free response \
             of x0 and one adjoint pass: `q = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref`."
        }
        Some(_) => {
            "`q` and the bounds of this solve's QP in `v`: the free input \
             `u_ref - K (x_k - x_ref)` along the closed-loop free response of x0 shifts the \
             input rows and enters `q` through `R`; the gradient along that response, taken to \
             `v` by `T'`, is `q`. `offset` keeps the open-loop rows of the free input, by which \
             the rows in `v` differ from those in the inputs."
        }
    };
    let doc = literal::attrs(doc);
    quote! {
        impl Solver {
            #doc
            fn setup(&mut self, x0: &[Real; NX]) {
                let mut xf = *x0;
                #start
                let mut w = [[0.0; NX]; HORIZON];
                for k in 0..HORIZON {
                    #stage
                    let mut d = [0.0; NX];
                    for i in 0..NX {
                        d[i] = xf[i] - #x_ref[i];
                    }
                    #stage_weight
                    #base
                    #rows
                    #outputs
                }
                #rates
                let mut lam = [0.0; NX];
                for k in (0..HORIZON).rev() {
                    lam = at_mul(&lam);
                    for i in 0..NX {
                        lam[i] += w[k][i];
                    }
                    let g = bt_mul(&lam);
                    for j in 0..NU {
                        self.q[k][j] += g[j];
                    }
                }
                #to_v
            }
        }
    }
}

/// With feedback, the free input's feedforward `u_ref - K x_ref`: per stage with references
/// per stage, where `x_0`'s reference is `x_1`'s.
fn feedforward_pass(plan: &Plan) -> TokenStream {
    if plan.problem.runtime.trajectories {
        quote! {
            for k in 0..HORIZON {
                let kr = nk_mul(&self.x_ref[if k > 0 { k - 1 } else { 0 }]);
                for j in 0..NU {
                    self.feedforward[k][j] = self.u_ref[k][j] - kr[j];
                }
            }
        }
    } else {
        quote! {
            let kr = nk_mul(&self.x_ref);
            for j in 0..NU {
                self.feedforward[j] = self.u_ref[j] - kr[j];
            }
        }
    }
}

/// The output rows of stage k: `E x_k` of the free response shifts their bounds; with feedback
/// (`offset`) `E (xf - xo)` is their offset.
fn outputs(plan: &Plan, offset: bool) -> Option<TokenStream> {
    plan.outputs.map(|_| {
        let offset = offset.then(|| {
            quote! {
                let mut d = [0.0; NX];
                for i in 0..NX {
                    d[i] = xf[i] - xo[i];
                }
                let eo = e_mul(&d);
            }
        });
        let offset_row = offset.as_ref().map(|_| quote!(self.offset[row] = eo[r];));
        quote! {
            let e = e_mul(&xf);
            #offset
            for r in 0..NE {
                let row = OUTPUT_BASE + k * NE + r;
                self.lo[row] = LO_INIT[row] - e[r];
                self.hi[row] = HI_INIT[row] - e[r];
                #offset_row
            }
        }
    })
}

/// The input rates' share of the setup: the rate rows' bounds, shifted by the rates of the free
/// input (`u_(-1)` before the first stage), and `R_delta`'s gradient of those rates in `q`.
fn rates(plan: &Plan) -> TokenStream {
    if !plan.previous_input() {
        return quote!();
    }
    match plan.gain {
        // The free input is zero: only the first rate, `u_0 - u_(-1)`, moves.
        None => {
            let rows = plan.rate_rows.then(|| {
                quote! {
                    for j in 0..NU {
                        self.lo[RATE_BASE + j] = LO_INIT[RATE_BASE + j] + self.u_prev[j];
                        self.hi[RATE_BASE + j] = HI_INIT[RATE_BASE + j] + self.u_prev[j];
                    }
                }
            });
            let cost = plan.rate_cost.then(|| {
                quote! {
                    let g = rd2_mul(&self.u_prev);
                    for j in 0..NU {
                        self.q[0][j] -= g[j];
                    }
                }
            });
            quote!(#rows #cost)
        }
        // The free input of stage k is in `offset`; its rates shift the rows and enter q.
        Some(_) => {
            let rows = plan.rate_rows.then(|| {
                quote! {
                    for k in 0..HORIZON {
                        for j in 0..NU {
                            let row = RATE_BASE + k * NU + j;
                            self.lo[row] = LO_INIT[row] - rates[k][j];
                            self.hi[row] = HI_INIT[row] - rates[k][j];
                            self.offset[row] = rates[k][j] + if k == 0 { self.u_prev[j] } else { 0.0 };
                        }
                    }
                }
            });
            let cost = plan.rate_cost.then(|| {
                quote! {
                    for k in 0..HORIZON {
                        let mut d = rates[k];
                        if k + 1 < HORIZON {
                            for j in 0..NU {
                                d[j] -= rates[k + 1][j];
                            }
                        }
                        let g = rd2_mul(&d);
                        for j in 0..NU {
                            self.q[k][j] += g[j];
                        }
                    }
                }
            });
            quote! {
                let mut rates = [[0.0; NU]; HORIZON];
                let mut before = self.u_prev;
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let now = self.offset[k * NU + j];
                        rates[k][j] = now - before[j];
                        before[j] = now;
                    }
                }
                #rows
                #cost
            }
        }
    }
}
