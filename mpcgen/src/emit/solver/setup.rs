//! Per-solve setup: the linear term `q` and the bounds shifted by the free response of `x0`.
//!
//! One forward pass of the free response and one adjoint pass give
//! `q = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref` in the inputs. With feedback the free
//! response is the closed loop's (`u_k = u_ref - K (x_k - x_ref)`), which also shifts the input
//! rows and enters `q` through `R`, and `T'` takes the gradient to `v`. Where the plan keeps
//! the maps as tables ([`Plan::setup`]), each number of `q`, each shift and each offset is one
//! product of a table row with the solve's data instead: the passes are chains of `N`
//! dependent steps, which on the AFTI-16 at N = 10 were a tenth of a warm solve's time.

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

use crate::condense::Datum;
use crate::emit::literal;
use crate::emit::part::{Table, Values};
use crate::emit::plan::{Plan, SetupTables};

/// `fn setup` in its own `impl Solver`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    if let Some(tables) = &plan.setup {
        return tabulated(plan, tables);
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

/// `fn setup` from the tables [`tables`] lists ([`Plan::setup`]): each number of `q` one
/// product of a table row with the solve's data, each row's shift (and with feedback its
/// offset) one with `x0` and the feedforward.
fn tabulated(plan: &Plan, tables: &SetupTables) -> TokenStream {
    let access = super::data::Access::of(plan);
    let super::data::Access {
        r2u,
        input_lo,
        input_hi,
        ..
    } = &access;
    let data = gather(plan, &access, quote!(data), &tables.data);
    let free =
        (tables.shift.nrows() > 0).then(|| gather(plan, &access, quote!(free), &tables.free));
    let base = plan.kept.base();
    let feedback = tables.offset.is_some();
    let (q, input_rows, start) = if feedback {
        (
            quote!(table_dot(&SETUP_Q[r], &data)),
            Some(quote! {
                let shift = table_dot(&SETUP_SHIFT[r], &free);
                self.lo[r] = #input_lo - shift;
                self.hi[r] = #input_hi - shift;
                self.offset[r] = table_dot(&SETUP_OFFSET[r], &free);
            }),
            feedforward_pass(plan),
        )
    } else {
        (
            quote!(table_dot(&SETUP_Q[r], &data) - #r2u[j]),
            plan.problem.runtime.bounds.then(|| {
                quote! {
                    self.lo[r] = #input_lo;
                    self.hi[r] = #input_hi;
                }
            }),
            quote!(),
        )
    };
    // Open loop the shifts of the state rows come first in their table, then the output
    // rows'; with feedback the tables have every row.
    let (state_at, output_at) = if feedback {
        (quote!(row), quote!(row))
    } else {
        (quote!(row - NV), quote!(HORIZON * NS + k * NE + r))
    };
    let offset = |at: &TokenStream| {
        feedback.then(|| quote!(self.offset[row] = table_dot(&SETUP_OFFSET[#at], &free);))
    };
    let state_offset = offset(&state_at);
    let rows = plan.kept.each(|row, _, s| {
        let (lo, hi) = super::data::Access::state_bounds(plan, s);
        quote! {
            let row = #row;
            let shift = table_dot(&SETUP_SHIFT[#state_at], &free);
            self.lo[row] = #lo - shift;
            self.hi[row] = #hi - shift;
            #state_offset
        }
    });
    let output_offset = offset(&output_at);
    let outputs = plan.outputs.map(|_| {
        quote! {
            for r in 0..NE {
                let row = OUTPUT_BASE + k * NE + r;
                let shift = table_dot(&SETUP_SHIFT[#output_at], &free);
                self.lo[row] = LO_INIT[row] - shift;
                self.hi[row] = HI_INIT[row] - shift;
                #output_offset
            }
        }
    });
    let rates = if feedback {
        plan.rate_rows.then(|| {
            quote! {
                for row in RATE_BASE..RATE_BASE + NV {
                    let shift = table_dot(&SETUP_SHIFT[row], &free);
                    self.lo[row] = LO_INIT[row] - shift;
                    self.hi[row] = HI_INIT[row] - shift;
                    self.offset[row] = table_dot(&SETUP_OFFSET[row], &free);
                }
            }
        })
    } else {
        Some(rates(plan))
    };
    let doc = literal::attrs(
        "`q` and the bounds of this solve's QP, each number one product of a table row with \
         this solve's data: `SETUP_Q` for `q`, `SETUP_SHIFT` for the rows' shifts by the free \
         response (and `SETUP_OFFSET` for their offsets). The tables replace a forward pass of \
         the free response and an adjoint pass, chains of `HORIZON` dependent steps, by \
         independent products.",
    );
    quote! {
        impl Solver {
            #doc
            fn setup(&mut self, x0: &[Real; NX]) {
                #start
                #data
                #free
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let r = k * NU + j;
                        self.q[k][j] = #q;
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
        fn table_dot<const L: usize>(row: &[Real; L], x: &[Real; L]) -> Real {
            let mut v = 0.0;
            for i in 0..L {
                v += row[i] * x[i];
            }
            v
        }
    }
}

/// `let name = [...]` with the vectors of `data` one after another, entry by entry (`x0`
/// itself where it is the only one).
pub(in crate::emit) fn gather(
    plan: &Plan,
    access: &super::data::Access,
    name: TokenStream,
    data: &[Datum],
) -> TokenStream {
    if data == [Datum::State] {
        return quote!(let #name = *x0;);
    }
    let (nx, nu) = (plan.problem.nx(), plan.problem.nu());
    let entries = data.iter().flat_map(|d| {
        let (source, len) = match d {
            Datum::State => (quote!(x0), nx),
            Datum::Feedforward => (access.feedforward.clone(), nu),
            Datum::StateReference => (access.x_ref.clone(), nx),
            Datum::InputReference => (access.r2u.clone(), nu),
            Datum::PreviousInput => (quote!(self.u_prev), nu),
        };
        (0..len).map(move |i| {
            let i = crate::emit::plan::Plan::int(i);
            quote!(#source[#i])
        })
    });
    quote!(let #name = [#(#entries),*];)
}

/// The tables of a tabulated setup ([`Plan::setup`]): none where the setup runs its passes.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    let Some(t) = &plan.setup else {
        return Vec::new();
    };
    let width = |m: &DMatrix<f64>| crate::emit::plan::Plan::int(m.ncols());
    let table = |name, doc, rows: TokenStream, m: &DMatrix<f64>| {
        let w = width(m);
        Table {
            name,
            doc,
            public: false,
            ty: quote!([[Real; #w]; #rows]),
            values: Values::Rows(m.row_iter().map(|r| r.iter().copied().collect()).collect()),
            bounds: false,
        }
    };
    let mut tables = vec![table(
        "SETUP_Q",
        "`q`'s rows, one per decision variable, over this solve's data (`setup` gathers them): \
         `2 Gamma' Qbar Phi` on `x0`, `-2 Gamma' Qbar` summed over the stages on `x_ref`, and with \
         feedback the feedforward's and `2 R u_ref`'s (through `T'`).",
        quote!(NV),
        &t.q,
    )];
    match &t.offset {
        None if t.shift.nrows() == 0 => {}
        None => tables.push(table(
            "SETUP_SHIFT",
            "The free response of the kept states (row `k NS + s` for kept state `s` of \
             `x_(k+1)`), then of the output rows (row `HORIZON NS + k NE + r`): a row's bounds \
             shift by its table row times `x0`.",
            {
                let rows = crate::emit::plan::Plan::int(t.shift.nrows());
                quote!(#rows)
            },
            &t.shift,
        )),
        Some(offset) => tables.extend([
            table(
                "SETUP_SHIFT",
                "Every row's shift by the closed-loop free response, over `x0` and the \
                 feedforward (and `u_(-1)` with rate rows).",
                quote!(NC),
                &t.shift,
            ),
            table(
                "SETUP_OFFSET",
                "Every row's offset, the free input's share of it (the open-loop rows differ \
                 from the rows in `v` by it), over the same data as `SETUP_SHIFT`.",
                quote!(NC),
                offset,
            ),
        ]),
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
    /// A plant of three states with `model`'s `A` (and `c`), its inputs bounded and its states
    /// too where `states`, and `tail` (a `[solver]` or `[runtime]` section) at the end.
    fn file(model: &str, states: bool, tail: &str) -> String {
        let states = if states {
            "x_min = [-2.0, -2.0, -2.0]\nx_max = [2.0, 2.0, 2.0]\n"
        } else {
            ""
        };
        format!(
            "horizon = 8\n[model]\n{model}\nB = [[0.1, 0.0], [0.0, 0.2], [0.05, 0.1]]\n\
             [cost]\nQ = [1.0, 2.0, 1.0]\nR = [0.1, 0.1]\n[constraints]\nu_min = [-1.0, -1.0]\n\
             u_max = [1.0, 1.0]\n{states}{tail}"
        )
    }

    /// A dense `A`, whose passes take more multiply-adds than the tables.
    const DENSE: &str = "A = [[0.9, 0.2, 0.1], [-0.1, 0.8, 0.3], [0.2, -0.2, 0.7]]";

    const LQR: &str = "[solver]\nfeedback = \"lqr\"\n";

    fn tabulated(toml: &str) -> bool {
        crate::emit_source(toml, "t.toml")
            .unwrap()
            .contains("static SETUP_Q:")
    }

    /// The setup is a table product only without an affine term or references per stage,
    /// through the ladder, and where the tables take fewer multiply-adds than the passes: with
    /// feedback every row has a shift and an offset, so three state rows a stage cost more than
    /// the closed-loop passes.
    #[test]
    fn the_setup_is_tabulated_only_where_it_is_cheaper() {
        assert!(tabulated(&file(DENSE, true, "")));
        assert!(tabulated(&file(DENSE, false, LQR)));
        assert!(!tabulated(&file(DENSE, true, LQR)));
        let sparse = "A = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]";
        assert!(!tabulated(&file(sparse, true, "")));
        assert!(!tabulated(&file(
            DENSE,
            true,
            "[solver]\nkkt = \"eigen\"\n"
        )));
        let affine = format!("{DENSE}\nc = [0.0, 0.1, 0.0]");
        assert!(!tabulated(&file(&affine, true, "")));
        assert!(!tabulated(&file(
            DENSE,
            true,
            "[runtime]\ntrajectories = true\n"
        )));
    }

    /// What `check` says of the other back end is what that back end generates, now that only
    /// the ladder keeps the setup's tables.
    #[test]
    fn the_other_back_end_is_counted_with_its_own_setup() {
        let costs = |toml: &str| {
            let p = crate::prepare(toml, "t.toml").unwrap();
            crate::emit::costs(&p)
        };
        for (states, solver) in [(true, "[solver]\n"), (false, LQR)] {
            let ladder = file(DENSE, states, solver);
            let eigen = file(DENSE, states, &format!("{solver}kkt = \"eigen\"\n"));
            assert!(tabulated(&ladder), "{ladder}");
            let (ladder, eigen) = (costs(&ladder), costs(&eigen));
            assert_eq!(ladder.backends[1].table_bytes, eigen.table_bytes);
            assert_eq!(eigen.backends[0].table_bytes, ladder.table_bytes);
        }
    }
}
