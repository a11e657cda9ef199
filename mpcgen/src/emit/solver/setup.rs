//! Per-solve setup: the linear term `q` and the bounds shifted by the free response of `x0`.
//!
//! One forward pass of the free response and one adjoint pass give
//! `q = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref` in the inputs. With feedback the free
//! response is the closed loop's (`u_k = u_ref - K (x_k - x_ref)`), which also shifts the input
//! rows and enters `q` through `R`, and `T'` takes the gradient to `v`. Where the plan has the
//! maps written out ([`crate::condense::SetupMaps`]), each number of `q` and each shift is one
//! product of a table row with `x0` (and `x_ref`) instead: the passes are chains of `N`
//! dependent steps, which on the AFTI-16 at N = 10 were a tenth of a warm solve's time.

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::literal;
use crate::emit::part::{Table, Values};
use crate::emit::plan::Plan;

/// `fn setup` in its own `impl Solver`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    if plan.setup.is_some() {
        return tabulated(plan);
    }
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

/// `fn setup` from the tables [`tables`] lists: open loop, no affine term, one reference.
fn tabulated(plan: &Plan) -> TokenStream {
    let super::data::Access {
        x_ref,
        r2u,
        input_lo,
        input_hi,
        ..
    } = super::data::Access::of(plan);
    let input_rows = plan.problem.runtime.bounds.then(|| {
        quote! {
            self.lo[k * NU + j] = #input_lo;
            self.hi[k * NU + j] = #input_hi;
        }
    });
    let base = plan.kept.base();
    let rows = plan.kept.each(|row, _, s| {
        let (lo, hi) = super::data::Access::state_bounds(plan, s);
        quote! {
            let shift = free_dot(&SETUP_STATES[#row - NV], x0);
            self.lo[#row] = #lo - shift;
            self.hi[#row] = #hi - shift;
        }
    });
    let outputs = plan.outputs.map(|_| {
        quote! {
            for r in 0..NE {
                let row = OUTPUT_BASE + k * NE + r;
                let shift = free_dot(&SETUP_OUTPUTS[k * NE + r], x0);
                self.lo[row] = LO_INIT[row] - shift;
                self.hi[row] = HI_INIT[row] - shift;
            }
        }
    });
    let rates = rates(plan);
    quote! {
        impl Solver {
            /// `q` and the bounds of this solve's QP, each number one product with a table
            /// row: `q = F x0 + G_x x_ref - 2 Rbar U_ref` (`SETUP_Q_X0`, `SETUP_Q_X_REF`), and
            /// the free response `Phi x0` that shifts the state and output rows. The tables
            /// replace a forward pass of the free response and an adjoint pass, chains of
            /// `HORIZON` dependent steps, by independent products.
            fn setup(&mut self, x0: &[Real; NX]) {
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let r = k * NU + j;
                        self.q[k][j] = free_dot(&SETUP_Q_X0[r], x0)
                            + free_dot(&SETUP_Q_X_REF[r], &#x_ref)
                            - #r2u[j];
                        #input_rows
                    }
                    #base
                    #rows
                    #outputs
                }
                #rates
            }
        }

        /// `row' x`, summed in order.
        #[inline(always)]
        fn free_dot(row: &[Real; NX], x: &[Real; NX]) -> Real {
            let mut v = 0.0;
            for i in 0..NX {
                v += row[i] * x[i];
            }
            v
        }
    }
}

/// The tables of a tabulated setup ([`Plan::setup`]): none where the setup runs its passes.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    let Some(maps) = &plan.setup else {
        return Vec::new();
    };
    let rows = |m: &DMatrix<f64>| {
        Values::Rows(m.row_iter().map(|r| r.iter().copied().collect()).collect())
    };
    let table = |name, doc, ty, m| Table {
        name,
        doc,
        public: false,
        ty,
        values: rows(m),
        bounds: false,
    };
    let mut tables = vec![
        table(
            "SETUP_Q_X0",
            "`F` of `q = F x0 + G_x x_ref - 2 Rbar U_ref`, a row per decision variable: \
             `2 Gamma' Qbar Phi`.",
            quote!([[Real; NX]; NV]),
            &maps.q_from_x0,
        ),
        table(
            "SETUP_Q_X_REF",
            "`G_x` of `q = F x0 + G_x x_ref - 2 Rbar U_ref`: `-2 Gamma' Qbar` summed over the \
             stages' copies of `x_ref`.",
            quote!([[Real; NX]; NV]),
            &maps.q_from_x_ref,
        ),
    ];
    if !plan.condensed.kept_states.is_empty() {
        tables.push(table(
            "SETUP_STATES",
            "The free response of the kept states, row `k NS + s` for kept state `s` of \
             `x_(k+1)`: the shift of that state row's bounds is the row times `x0`.",
            quote!([[Real; NX]; HORIZON * NS]),
            &maps.state_shift,
        ));
    }
    if plan.outputs.is_some() {
        tables.push(table(
            "SETUP_OUTPUTS",
            "`E A^(k+1)`, row `k NE + r`: the shift of output row `r` of stage `k` is the row \
             times `x0`.",
            quote!([[Real; NX]; HORIZON * NE]),
            &maps.output_shift,
        ));
    }
    tables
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

#[cfg(test)]
mod tests {
    /// A plant of three states with `model`'s `A` (and `c`), its states and inputs bounded, and
    /// `tail` (a `[solver]` or `[runtime]` section) at the end.
    fn file(model: &str, tail: &str) -> String {
        format!(
            "horizon = 8\n[model]\n{model}\nB = [[0.1, 0.0], [0.0, 0.2], [0.05, 0.1]]\n\
             [cost]\nQ = [1.0, 2.0, 1.0]\nR = [0.1, 0.1]\n[constraints]\nu_min = [-1.0, -1.0]\n\
             u_max = [1.0, 1.0]\nx_min = [-2.0, -2.0, -2.0]\nx_max = [2.0, 2.0, 2.0]\n{tail}"
        )
    }

    /// A dense `A`, whose passes take more multiply-adds than the tables.
    const DENSE: &str = "A = [[0.9, 0.2, 0.1], [-0.1, 0.8, 0.3], [0.2, -0.2, 0.7]]";

    fn tabulated(toml: &str) -> bool {
        crate::emit_source(toml, "t.toml")
            .unwrap()
            .contains("static SETUP_Q_X0")
    }

    /// The setup is a table product only open loop, without an affine term or references per
    /// stage, through the ladder, and where the tables take fewer multiply-adds than the passes.
    #[test]
    fn the_setup_is_tabulated_only_where_it_is_cheaper() {
        assert!(tabulated(&file(DENSE, "")));
        let sparse = "A = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]";
        assert!(!tabulated(&file(sparse, "")));
        assert!(!tabulated(&file(DENSE, "[solver]\nfeedback = \"lqr\"\n")));
        assert!(!tabulated(&file(DENSE, "[solver]\nkkt = \"eigen\"\n")));
        assert!(!tabulated(&file(
            &format!("{DENSE}\nc = [0.0, 0.1, 0.0]"),
            ""
        )));
        assert!(!tabulated(&file(DENSE, "[runtime]\ntrajectories = true\n")));
    }

    /// What `check` says of the other back end is what that back end generates, now that only
    /// the ladder keeps the setup's tables.
    #[test]
    fn the_other_back_end_is_counted_with_its_own_setup() {
        let costs = |toml: &str| {
            let p = crate::prepare(toml, "t.toml").unwrap();
            crate::emit::costs(&p)
        };
        let (ladder, eigen) = (
            costs(&file(DENSE, "")),
            costs(&file(DENSE, "[solver]\nkkt = \"eigen\"\n")),
        );
        assert!(tabulated(&file(DENSE, "")));
        assert_eq!(ladder.backends[1].table_bytes, eigen.table_bytes);
        assert_eq!(eigen.backends[0].table_bytes, ladder.table_bytes);
    }
}
