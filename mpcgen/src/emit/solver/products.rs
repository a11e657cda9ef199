//! The products with `C` and `C'` through the dynamics recursion, with the model's zeros left
//! out: `N (nnz(A) + nnz(B))` multiply-adds each instead of a dense `m n`.
//!
//! With a prestabilising gain the product with `C` runs the closed loop `u_k = v_k - K x_k`,
//! `C'z` and `C'y` stay those of the QP in the inputs (so residuals and certificates measure the
//! same in both forms), and one closed-loop adjoint, `T'`, takes the right-hand side to `v`.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::literal;
use crate::emit::plan::Plan;

/// `c_mul`, `ct_mul`, with feedback `tt_mul`, and `Solver::planned_inputs`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let base = plan.kept.base();
    let c_rows = plan
        .kept
        .each(|row, state, _| quote!(out[#row] = x[#state];));
    let mut ct_rows = plan
        .kept
        .each(|row, state, _| quote!(lam[#state] += v[#row];));
    let mut c_outputs = TokenStream::new();
    if plan.outputs.is_some() {
        c_outputs = quote! {
            let e = e_mul(&x);
            for r in 0..NE {
                out[OUTPUT_BASE + k * NE + r] = e[r];
            }
        };
        ct_rows.extend(quote! {
            let mut w = [0.0; NE];
            for r in 0..NE {
                w[r] = v[OUTPUT_BASE + k * NE + r];
            }
            let back = et_mul(&w);
            for i in 0..NX {
                lam[i] += back[i];
            }
        });
    }
    // Rate row k adds to input k and takes from input k - 1.
    let per_input = if plan.rate_rows {
        quote! {
            let next = if k + 1 < HORIZON { v[RATE_BASE + (k + 1) * NU + j] } else { 0.0 };
            out[k][j] = g[j] + v[k * NU + j] + v[RATE_BASE + k * NU + j] - next;
        }
    } else {
        quote!(out[k][j] = g[j] + v[k * NU + j];)
    };
    let ct_pass = adjoint_pass(plan, &ct_rows, &per_input);
    let c_rates = plan.rate_rows.then(|| {
        quote! {
            for k in 0..HORIZON {
                for j in 0..NU {
                    let before = if k > 0 { out[(k - 1) * NU + j] } else { 0.0 };
                    out[RATE_BASE + k * NU + j] = out[k * NU + j] - before;
                }
            }
        }
    });
    // The open loop and the closed loop side by side: the input of stage k in `c_mul`, the
    // product's doc, `T'`, and the plan's inputs.
    let affine = plan.add_affine(quote!(x));
    let feedforward = super::data::Access::of(plan).feedforward;
    let stage_loop = if plan.problem.runtime.trajectories {
        quote!((k, stage) in plan.iter_mut().enumerate())
    } else {
        quote!(stage in plan.iter_mut())
    };
    let (input, c_doc, closed_loop, planned) = match plan.gain {
        None => (
            quote!(let uk = u[k];),
            "`C U`: the inputs, then the kept states of the simulated trajectory from x0 = 0.",
            quote!(),
            quote! {
                /// The input sequence of the current iterate: `U` itself.
                fn planned_inputs(&self, _x0: &[Real; NX]) -> [[Real; NU]; HORIZON] {
                    self.u
                }
            },
        ),
        Some(_) => (
            quote! {
                let fb = nk_mul(&x);
                let mut uk = u[k];
                for j in 0..NU {
                    uk[j] += fb[j];
                }
            },
            "`C V`: the inputs `u_k = v_k - K x_k`, then the kept states, of the closed-loop \
             trajectory from x0 = 0.",
            closed_loop(),
            quote! {
                /// The input sequence of the current iterate: `u_k = v_k - K x_k` plus the
                /// feedforward, along the closed-loop prediction from `x0`.
                fn planned_inputs(&self, x0: &[Real; NX]) -> [[Real; NU]; HORIZON] {
                    let mut plan = self.u;
                    let mut x = *x0;
                    for #stage_loop {
                        let fb = nk_mul(&x);
                        for j in 0..NU {
                            stage[j] += fb[j] + #feedforward[j];
                        }
                        x = predict(&x, stage);
                        #affine
                    }
                    plan
                }
            },
        ),
    };
    let polished = polished_inputs(plan);
    let c_doc = literal::attrs(c_doc);
    quote! {
        #c_doc
        fn c_mul(u: &[[Real; NU]; HORIZON], out: &mut [Real; NC]) {
            let mut x = [0.0; NX];
            for k in 0..HORIZON {
                #input
                x = predict(&x, &uk);
                for j in 0..NU {
                    out[k * NU + j] = uk[j];
                }
                #base
                #c_rows
                #c_outputs
            }
            #c_rates
        }

        /// `C' v` with `C = [I; Gamma_f]` of the QP in the inputs: the adjoint recursion over
        /// the state rows of `v`, its input rows added where the inputs enter. Whatever the
        /// decision variable, `C'z` and `C'y` are kept in these coordinates, so that the dual
        /// residual and the certificates measure the same as without feedback.
        fn ct_mul(v: &[Real; NC], out: &mut [[Real; NU]; HORIZON]) {
            let mut lam = [0.0; NX];
            #ct_pass
        }

        #closed_loop

        impl Solver {
            #planned
        }

        #polished
    }
}

/// The adjoint recursion over the stages, last first: `lam = A' lam` plus what `rows` adds
/// for the kept state rows of stage `k`, then `g = B' lam`, which `per_input` uses for each
/// input `j` of stage `k`.
pub(in crate::emit) fn adjoint_pass(
    plan: &Plan,
    rows: &TokenStream,
    per_input: &TokenStream,
) -> TokenStream {
    let base = plan.kept.base();
    quote! {
        for k in (0..HORIZON).rev() {
            lam = at_mul(&lam);
            #base
            #rows
            let g = bt_mul(&lam);
            for j in 0..NU {
                #per_input
            }
        }
    }
}

/// `tt_mul`, the closed-loop adjoint.
fn closed_loop() -> TokenStream {
    quote! {
        /// `T' w` in place: a gradient with respect to the inputs `U` turned into one with
        /// respect to `V`, by the adjoint of `u_k = v_k - K x_k` along the closed-loop
        /// prediction from x0 = 0.
        fn tt_mul(w: &mut [[Real; NU]; HORIZON]) {
            let mut lam = [0.0; NX];
            let mut g = [0.0; NU];
            for k in (0..HORIZON).rev() {
                lam = at_mul(&lam);
                let fb = nkt_mul(&g);
                for i in 0..NX {
                    lam[i] += fb[i];
                }
                g = bt_mul(&lam);
                for j in 0..NU {
                    g[j] += w[k][j];
                }
                w[k] = g;
            }
        }
    }
}

/// Multiply-adds of one product with `C` or `C'` of the QP in the inputs, and of the feedback
/// `-K x` along one closed-loop recursion.
pub(in crate::emit) fn macs(plan: &Plan) -> (usize, usize) {
    let nnz = |a: &nalgebra::DMatrix<f64>| a.iter().filter(|&&x| x != 0.0).count();
    let problem = plan.problem;
    (
        problem.horizon * (nnz(&problem.a) + nnz(&problem.b)),
        problem.horizon * plan.gain.map_or(0, nnz),
    )
}

/// With feedback and the exact finish, `Solver::polished_inputs`: a polished answer's plan
/// from its rows.
fn polished_inputs(plan: &Plan) -> Option<TokenStream> {
    plan.plan_from_rows().then(|| {
        quote! {
            impl Solver {
                /// The input sequence of a polished answer: its input rows `C V`, which the
                /// finish leaves in `cu`, plus their offsets, the free input. The same plan as
                /// [`Solver::planned_inputs`] to rounding, without the closed-loop pass, a chain
                /// of `HORIZON` dependent steps (on the AFTI-16 at N = 20 a median warm solve
                /// took 0.91-0.93 times as long without it).
                fn polished_inputs(&self) -> [[Real; NU]; HORIZON] {
                    let mut plan = [[0.0; NU]; HORIZON];
                    for k in 0..HORIZON {
                        for j in 0..NU {
                            plan[k][j] = self.cu[k * NU + j] + self.offset[k * NU + j];
                        }
                    }
                    plan
                }
            }
        }
    })
}
