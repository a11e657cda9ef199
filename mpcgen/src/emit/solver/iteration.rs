//! One ADMM iteration: right-hand side, KKT solve, relaxation, projection on the box, dual
//! update and the residuals' squared norms.
//!
//! ```text
//! U~ = K_rho^-1 (sigma U - q + C'(rho z - y))      K_rho = 2H + sigma I + rho C'C
//! z~ = C U~
//! U  = alpha U~ + (1 - alpha) U,   zr = alpha z~ + (1 - alpha) z
//! z+ = clamp(zr + y / rho, lo, hi),   y += rho (zr - z+)
//! ```

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::algebra::kkt;
use crate::emit::plan::Plan;

/// `Residuals` and `Solver::iterate`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let rhs = right_hand_side(plan);
    let kkt = kkt::call(plan);
    let current = super::penalty::current(plan);
    let (relax_u, relax_row) = relaxation(plan);
    let project = match plan.soft {
        None => quote!(let znew = clamp(v, self.lo[i], self.hi[i]);),
        Some(_) => quote! {
            let (w1, w2x2) = soft_weights(i);
            let znew = soft_clamp(v, self.lo[i], self.hi[i], w1, w2x2, rho);
        },
    };
    // The tolerances scale with ||C U|| and ||z|| of the QP in the inputs; in v the rows are
    // shifted by the open-loop rows of the free input, kept per solve in `offset`.
    let row_sizes = match plan.gain {
        None => quote!(let (cv, zv) = (self.cu[i], znew);),
        Some(_) => quote!(let (cv, zv) = (self.cu[i] + self.offset[i], znew + self.offset[i]);),
    };
    quote! {
        /// Squared norms of one iteration, for the stopping test.
        #[derive(Clone, Copy, Debug)]
        struct Residuals {
            /// `||r||^2 = ||C U - z+||^2`.
            primal: Real,
            /// `||s||^2 = ||rho C'(z+ - z)||^2`.
            dual: Real,
            /// `max(||C U||^2, ||z+||^2)`, the scale of the primal tolerance.
            rows: Real,
            /// `||C' y||^2`, the scale of the dual tolerance.
            duals: Real,
        }

        impl Residuals {
            /// Before the first iteration.
            const NONE: Residuals = Residuals { primal: 0.0, dual: 0.0, rows: 0.0, duals: 0.0 };

            /// Whether all four are finite: a NaN or an infinity in any iterate reaches one of
            /// them, and a comparison with one proves nothing.
            fn finite(&self) -> bool {
                self.primal.is_finite()
                    && self.dual.is_finite()
                    && self.rows.is_finite()
                    && self.duals.is_finite()
            }
        }

        impl Solver {
            /// One ADMM iteration at the current rho (the module docs of [`Solver`] give the
            /// formulas). `C'z+` is needed for the next right-hand side anyway, so the dual
            /// residual `rho C'(z+ - z)` costs one subtraction per variable.
            fn iterate(&mut self) -> Residuals {
                #current
                #rhs
                #kkt
                c_mul(&self.ut, &mut self.zt);
                #relax_u
                let (mut rr, mut cc, mut zz) = (0.0, 0.0, 0.0);
                for i in 0..NC {
                    #relax_row
                    let v = zr + inv_rho * self.y[i];
                    #project
                    self.y[i] += rho * (zr - znew);
                    self.z[i] = znew;
                    let r = self.cu[i] - znew;
                    rr += r * r;
                    #row_sizes
                    cc += cv * cv;
                    zz += zv * zv;
                }
                let old = self.ctz;
                ct_mul(&self.z, &mut self.ctz);
                ct_mul(&self.y, &mut self.cty);
                let (mut ss, mut yy) = (0.0, 0.0);
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let d = self.ctz[k][j] - old[k][j];
                        ss += d * d;
                        yy += self.cty[k][j] * self.cty[k][j];
                    }
                }
                Residuals {
                    primal: rr,
                    dual: rho * rho * ss,
                    rows: if cc > zz { cc } else { zz },
                    duals: yy,
                }
            }
        }
    }
}

/// `U~ <- sigma U - q + C'(rho z - y)`, in `v` through `T'` (the `C'` products being those of
/// the QP in the inputs).
fn right_hand_side(plan: &Plan) -> TokenStream {
    // `kkt = "eigen"` has sigma = 0, and no proximal term.
    let prox = (plan.problem.settings.sigma > 0.0).then(|| quote!(SIGMA * self.u[k][j]));
    let start = prox.map_or_else(|| quote!(-self.q[k][j]), |p| quote!(#p - self.q[k][j]));
    match plan.gain {
        None => quote! {
            for k in 0..HORIZON {
                for j in 0..NU {
                    self.ut[k][j] = #start + rho * self.ctz[k][j] - self.cty[k][j];
                }
            }
        },
        Some(_) => quote! {
            let mut w = [[0.0; NU]; HORIZON];
            for k in 0..HORIZON {
                for j in 0..NU {
                    w[k][j] = rho * self.ctz[k][j] - self.cty[k][j];
                }
            }
            tt_mul(&mut w);
            for k in 0..HORIZON {
                for j in 0..NU {
                    self.ut[k][j] = #start + w[k][j];
                }
            }
        },
    }
}

/// The relaxation of `U` and of one row. With alpha = 1 the relaxed point is the new point
/// itself and `C U` is the product just computed, so nothing extra is touched.
fn relaxation(plan: &Plan) -> (TokenStream, TokenStream) {
    match plan.relaxation {
        None => (
            quote! { self.u = self.ut; },
            quote! {
                let zr = self.zt[i];
                self.cu[i] = zr;
            },
        ),
        Some(alpha) => {
            let (a, b) = (plan.lits.real(alpha), plan.lits.real(1.0 - alpha));
            (
                quote! {
                    for k in 0..HORIZON {
                        for j in 0..NU {
                            self.u[k][j] = #a * self.ut[k][j] + #b * self.u[k][j];
                        }
                    }
                },
                quote! {
                    let zr = #a * self.zt[i] + #b * self.z[i];
                    self.cu[i] = #a * self.zt[i] + #b * self.cu[i];
                },
            )
        }
    }
}

/// Multiply-adds of the vector work: right-hand side (3 per variable), projection, dual update
/// and norms (about 6 per row), dual-residual norms (2 per variable), and with relaxation 2 per
/// variable and 4 per row.
pub(in crate::emit) fn vector_macs(plan: &Plan) -> usize {
    let (n, m) = (plan.condensed.n_vars, plan.condensed.n_rows());
    5 * n + 6 * m + plan.relaxation.map_or(0, |_| 2 * n + 4 * m)
}
