//! What `Status::Solved` promises about an answer of ADMM's own (one the exact finish did not
//! replace), checked from scratch in the problem's own units before it is given.
//!
//! ADMM's stopping test measures its residuals against `||C U||` and `||z||`, the rows of the
//! condensed QP, which on an open-loop unstable plant grow with the free response `A^k x0`:
//! there a state 17 degrees past its bound passed for small. So an answer whose residuals met
//! their tolerances is `Solved` only when, besides:
//!
//! - every bound of the published plan holds to within `eps_abs + eps_rel |b|` in that bound's
//!   own units, the plan's states, outputs and rates simulated from `x0` by the model (its
//!   inputs are within their bounds by construction; soft bounds may be exceeded by design);
//! - a duality-gap bound on its distance to the optimum,
//!   `||U - U*||_2 <= sqrt(2 G / mu) + ||U_pub - U||_2`, is at most
//!   `sqrt(eps_abs) (1 + max |u|)`: with `s = grad f(U) + C'y` the stationarity residual of
//!   the iterate `U` and its multipliers `y`, `G = s'(2H)^-1 s / 2` plus each row's gap
//!   `phi(c'U) + phi*(y) - y c'U` (for a hard row `y (b - c'U)`, `b` the bound `y` points at),
//!   and `mu` a lower bound on the strong convexity of the cost in the inputs. This bounds the
//!   distance of any plan that meets its bounds; the iterate does up to its primal residual.
//!
//! Otherwise ADMM goes on. The bound is evaluated in the inputs, whatever the decision
//! variable, so `y` and the rows mean what they mean in the QP in the inputs.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::plan::{Kkt, Plan};

/// `Solver::certified` and `Solver::gradient`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let affine = plan.add_affine(quote!(x));
    let checks = bound_checks(plan);
    let gradient = gradient(plan);
    let quadratic = quadratic(plan);
    let row_gaps = row_gaps(plan);
    let mu = plan.lits.real(plan.strong_convexity);
    let previous = plan
        .rate_rows
        .then(|| quote!(let mut before = self.u_prev;));
    // Without state, output or rate rows the inputs' bounds are all there is, and they hold.
    let bounds = (!checks.is_empty()).then(|| {
        quote! {
            let (eps_abs, eps_rel) = (self.settings.eps_abs, self.settings.eps_rel);
            // NaN fails; an infinite bound holds whatever its tolerance.
            let within = |v: Real, lo: Real, hi: Real| {
                v >= lo - (eps_abs + eps_rel * abs(lo)) && v <= hi + (eps_abs + eps_rel * abs(hi))
            };
            let mut x = *x0;
            #previous
            for k in 0..HORIZON {
                x = predict(&x, &out[k]);
                #affine
                #checks
            }
        }
    });
    quote! {
        /// A lower bound on the smallest eigenvalue of `2H` of the QP in the inputs: how
        /// fast the cost grows away from its minimiser, which turns a duality gap into a
        /// distance (see [`Solver::certified`]).
        const STRONG_CONVEXITY: Real = #mu;

        impl Solver {
            /// Whether ADMM's answer (its residuals within their tolerances) keeps what
            /// [`Status::Solved`] promises, checked from scratch in the problem's own units:
            /// every bound `b` of the published plan within `eps_abs + eps_rel |b|`, and its
            /// certified distance to the optimum within `sqrt(eps_abs) (1 + max |u|)` (the
            /// [`Solver`] docs give the bound).
            fn certified(&self, x0: &[Real; NX]) -> bool {
                let plan = self.planned_inputs(x0);
                let (out, finite) = self.published(plan);
                if !finite {
                    return false;
                }
                #bounds
                let (mut moved, mut largest) = (0.0, 0.0);
                for (p, o) in plan.as_flattened().iter().zip(out.as_flattened()) {
                    moved += (p - o) * (p - o);
                    largest = if abs(*o) > largest { abs(*o) } else { largest };
                }
                // Any multipliers give a bound; ADMM's own, with the rounding noise on rows
                // without the bound it points at taken out (there the conjugate is infinite).
                let mut y = self.y;
                for i in 0..NC {
                    if (y[i] > 0.0 && self.hi[i] == Real::INFINITY)
                        || (y[i] < 0.0 && self.lo[i] == Real::NEG_INFINITY)
                    {
                        y[i] = 0.0;
                    }
                }
                let mut s = self.gradient(x0, &plan);
                let mut forces = [[0.0; NU]; HORIZON];
                ct_mul(&y, &mut forces);
                for (g, f) in s.as_flattened_mut().iter_mut().zip(forces.as_flattened()) {
                    *g += *f;
                }
                let mut gap = #quadratic;
                for i in 0..NC {
                    #row_gaps
                }
                let distance = sqrt(2.0 * gap / STRONG_CONVEXITY) + sqrt(moved);
                distance <= sqrt(self.settings.eps_abs) * (1.0 + largest)
            }

            #gradient
        }
    }
}

/// The checks of one stage `k` of the published plan `out`, from its state `x`: the kept
/// states with hard bounds, the rates and the outputs (the inputs are within their bounds by
/// construction).
fn bound_checks(plan: &Plan) -> TokenStream {
    let soft = |s: usize| {
        plan.soft
            .as_ref()
            .is_some_and(|soft| soft.weights[s].is_some())
    };
    let mut states = TokenStream::new();
    for (s, &i) in plan.condensed.kept_states.iter().enumerate() {
        if soft(s) {
            continue;
        }
        let (lo, hi) = super::data::Access::state_bounds(plan, &Plan::int(s));
        let i = Plan::int(i);
        states.extend(quote! {
            if !within(x[#i], #lo, #hi) {
                return false;
            }
        });
    }
    let rates = plan.rate_rows.then(|| {
        quote! {
            for j in 0..NU {
                let row = RATE_BASE + k * NU + j;
                if !within(out[k][j] - before[j], LO_INIT[row], HI_INIT[row]) {
                    return false;
                }
            }
        }
    });
    let keep_previous = plan.rate_rows.then(|| quote!(before = out[k];));
    let soft_outputs = plan
        .soft
        .as_ref()
        .is_some_and(|s| s.outputs.iter().any(Option::is_some));
    let hard = soft_outputs.then(|| quote!(soft_weights(row).0 == Real::INFINITY &&));
    let outputs = plan.outputs.map(|_| {
        quote! {
            let e = e_mul(&x);
            for r in 0..NE {
                let row = OUTPUT_BASE + k * NE + r;
                if #hard !within(e[r], LO_INIT[row], HI_INIT[row]) {
                    return false;
                }
            }
        }
    });
    quote! {
        #states
        #rates
        #keep_previous
        #outputs
    }
}

/// `Solver::gradient`: the gradient of the MPC cost with respect to the inputs at the plan `u`
/// from `x0`, by simulation and one adjoint pass.
fn gradient(plan: &Plan) -> TokenStream {
    let super::data::Access { x_ref, r2u, .. } = super::data::Access::of(plan);
    let affine = plan.add_affine(quote!(x));
    let terminal = plan.terminal_weight_fn();
    let weight = if plan.terminal_is_stage {
        quote!(q2_mul(&d))
    } else {
        quote!(if k + 1 < HORIZON { q2_mul(&d) } else { #terminal(&d) })
    };
    let rates = plan.rate_cost.then(|| {
        quote! {
            let back = if k > 0 { u[k - 1] } else { self.u_prev };
            let mut rate = [0.0; NU];
            for j in 0..NU {
                rate[j] = u[k][j] - back[j];
            }
            let mine = rd2_mul(&rate);
            let next = if k + 1 < HORIZON {
                let mut rate = [0.0; NU];
                for j in 0..NU {
                    rate[j] = u[k + 1][j] - u[k][j];
                }
                rd2_mul(&rate)
            } else {
                [0.0; NU]
            };
            for j in 0..NU {
                out[k][j] += mine[j] - next[j];
            }
        }
    });
    quote! {
        /// The gradient with respect to the inputs of the MPC cost of the plan `u` from `x0`
        /// (the soft bounds' penalties apart): its states by simulation, then one adjoint pass.
        fn gradient(&self, x0: &[Real; NX], u: &[[Real; NU]; HORIZON]) -> [[Real; NU]; HORIZON] {
            let mut xs = [[0.0; NX]; HORIZON];
            let mut x = *x0;
            for k in 0..HORIZON {
                x = predict(&x, &u[k]);
                #affine
                xs[k] = x;
            }
            let mut out = [[0.0; NU]; HORIZON];
            let mut lam = [0.0; NX];
            for k in (0..HORIZON).rev() {
                lam = at_mul(&lam);
                let mut d = [0.0; NX];
                for i in 0..NX {
                    d[i] = xs[k][i] - #x_ref[i];
                }
                let w = #weight;
                for i in 0..NX {
                    lam[i] += w[i];
                }
                let g = bt_mul(&lam);
                let r = r2_mul(&u[k]);
                for j in 0..NU {
                    out[k][j] = g[j] + r[j] - #r2u[j];
                }
                #rates
            }
            out
        }
    }
}

/// `s'(2H)^-1 s / 2` of the stationarity residual `s` (in the inputs): through the exact
/// finish's factor of `2H` or the eigenbasis (`V V' = (2H)^-1`), in `v` where there is feedback
/// (`T's` there gives the same number); without either, `||s||^2 / (2 mu)`, which bounds it.
fn quadratic(plan: &Plan) -> TokenStream {
    let to_v = plan.gain.map(|_| quote!(tt_mul(&mut s);));
    let half = match (plan.kkt, plan.exact.as_ref().and_then(|e| e.factor)) {
        (Kkt::Eigen, _) => Some(quote!(to_basis(s.as_flattened_mut());)),
        (_, Some(_)) => Some(quote!(forward_sweep(&POLISH_FACTOR, s.as_flattened_mut());)),
        _ => None,
    };
    match half {
        Some(half) => quote! {{
            #to_v
            #half
            0.5 * dot(s.as_flattened(), s.as_flattened())
        }},
        None => quote! {{
            let mut squares = 0.0;
            for v in s.as_flattened() {
                squares += v * v;
            }
            0.5 * squares / STRONG_CONVEXITY
        }},
    }
}

/// Row `i`'s share of the duality gap at the iterate's rows `cu` (in the QP's own rows; only
/// differences with the bounds enter, which the free response does not change): for a hard
/// row `|y (b - c'U)|`, `b` the bound the sign of `y` points at; for a soft one
/// `phi(v) + phi*(y) - y v` of its penalty `phi(v) = w1 e + w2 e^2` of the violation `e`.
fn row_gaps(plan: &Plan) -> TokenStream {
    let hard = quote! {
        let y = y[i];
        let at = if y > 0.0 { self.hi[i] } else { self.lo[i] };
        if y != 0.0 {
            gap += abs(y * (at - self.cu[i]));
        }
    };
    if plan.soft.is_none() {
        return hard;
    }
    quote! {
        let (w1, w2x2) = soft_weights(i);
        if w1 < Real::INFINITY {
            let (y, v) = (y[i], self.cu[i]);
            let (lo, hi) = (self.lo[i], self.hi[i]);
            let e = if v > hi { v - hi } else if v < lo { lo - v } else { 0.0 };
            let at = if y > 0.0 { hi } else if y < 0.0 { lo } else { 0.0 };
            let over = abs(y) - w1;
            // With w2 = 0 the conjugate is finite only for |y| <= w1; ADMM's soft z step keeps
            // it there up to rounding.
            let conjugate = if !(over > 16.0 * Real::EPSILON * w1) {
                0.0
            } else if w2x2 > 0.0 {
                over * over / (2.0 * w2x2)
            } else {
                Real::INFINITY
            };
            gap += w1 * e + 0.5 * w2x2 * e * e + y * (at - v) + conjugate;
        } else {
            #hard
        }
    }
}
