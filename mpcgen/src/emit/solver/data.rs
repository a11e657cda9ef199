//! The run-time data a solver takes besides `x0`: the references, constant or per stage
//! (`[runtime] trajectories`), the bounds, fixed or settable (`[runtime] bounds`), and what it
//! hands back besides the inputs (`[runtime] predicted_states`). Each is opt-in, so a solver
//! pays in memory and code only for what its file asks for; without any the code is that of a
//! plain solver.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::part::{Field, Refusal, Ty};
use crate::emit::plan::Plan;

/// How the other sections read the references and the bounds, as expressions that may use the
/// stage `k` and the input `j` of the stage (the kept states' bounds: [`Access::state_bounds`]).
pub(in crate::emit) struct Access {
    /// The state reference of the stage's state, indexed by `[i]`.
    pub x_ref: TokenStream,
    /// The input reference of the stage, indexed by `[j]`.
    pub u_ref: TokenStream,
    /// `2 R u_ref` of the stage, indexed by `[j]`.
    pub r2u: TokenStream,
    /// The feedforward of the stage, indexed by `[j]`.
    pub feedforward: TokenStream,
    /// The lower bound of input `j` (at stage `k`).
    pub input_lo: TokenStream,
    /// The upper bound of input `j` (at stage `k`).
    pub input_hi: TokenStream,
}

impl Access {
    /// The expressions for `plan`.
    pub fn of(plan: &Plan) -> Self {
        let (x_ref, u_ref, r2u, feedforward) = if plan.problem.runtime.trajectories {
            (
                quote!(self.x_ref[k]),
                quote!(self.u_ref[k]),
                quote!(self.r2u[k]),
                quote!(self.feedforward[k]),
            )
        } else {
            (
                quote!(self.x_ref),
                quote!(self.u_ref),
                quote!(self.r2u),
                quote!(self.feedforward),
            )
        };
        let (input_lo, input_hi) = if plan.problem.runtime.bounds {
            (quote!(self.u_lo[j]), quote!(self.u_hi[j]))
        } else {
            (quote!(LO_INIT[k * NU + j]), quote!(HI_INIT[k * NU + j]))
        };
        Self {
            x_ref,
            u_ref,
            r2u,
            feedforward,
            input_lo,
            input_hi,
        }
    }

    /// `(lower, upper)` bound of the kept state `s` (a literal index).
    pub fn state_bounds(plan: &Plan, s: &proc_macro2::Literal) -> (TokenStream, TokenStream) {
        if plan.problem.runtime.bounds {
            (quote!(self.x_lo[#s]), quote!(self.x_hi[#s]))
        } else {
            (quote!(X_LO[#s]), quote!(X_HI[#s]))
        }
    }
}

/// The run-time data's fields: the references, the feedforward of `feedback = "lqr"`, and the
/// rest of `[runtime]`.
pub(in crate::emit) fn fields(plan: &Plan) -> Vec<Field> {
    let mut fields = reference_fields(plan);
    if plan.gain.is_some() {
        fields.push(feedforward_field(plan));
    }
    fields.extend(other_fields(plan));
    fields
}

/// The reference fields: one value, or one per stage.
fn reference_fields(plan: &Plan) -> Vec<Field> {
    let (problem, lits) = (plan.problem, &plan.lits);
    let x_ref = lits.list(problem.x_ref.iter().copied());
    let u_ref = lits.list(problem.u_ref.iter().copied());
    let r2u = lits.list((&problem.r * 2.0 * &problem.u_ref).iter().copied());
    let field = Field::new;
    if !problem.runtime.trajectories {
        return vec![
            field("x_ref", Ty::State, "The state reference.").init(quote!([#x_ref])),
            field("u_ref", Ty::Input, "The input reference.").init(quote!([#u_ref])),
            field(
                "r2u",
                Ty::Input,
                "`2 R u_ref`, kept up to date by `set_input_reference`.",
            )
            .init(quote!([#r2u])),
        ];
    }
    vec![
        field(
            "x_ref",
            Ty::StateStages,
            "The state reference of `x_1 .. x_N`.",
        )
        .init(quote!([[#x_ref]; HORIZON])),
        field(
            "u_ref",
            Ty::Stages,
            "The input reference of `u_0 .. u_(N-1)`.",
        )
        .init(quote!([[#u_ref]; HORIZON])),
        field(
            "r2u",
            Ty::Stages,
            "`2 R u_ref` of each stage, kept up to date by the setters.",
        )
        .init(quote!([[#r2u]; HORIZON])),
    ]
}

/// The feedforward field of `feedback = "lqr"`.
fn feedforward_field(plan: &Plan) -> Field {
    if plan.problem.runtime.trajectories {
        Field::new(
            "feedforward",
            Ty::Stages,
            "`u_ref_k + K x_ref_k` per stage (`x_ref_0` being that of `x_1`), the input the \
             feedback adds to `v_k - K x_k`.",
        )
    } else {
        Field::new(
            "feedforward",
            Ty::Input,
            "`u_ref + K x_ref`, the input the feedback adds to `v_k - K x_k`.",
        )
    }
}

/// The fields of settable bounds and of the predicted states.
fn other_fields(plan: &Plan) -> Vec<Field> {
    let (problem, lits) = (plan.problem, &plan.lits);
    let mut out = Vec::new();
    if problem.runtime.bounds {
        let u_lo = lits.bounds(problem.u_min.iter().copied());
        let u_hi = lits.bounds(problem.u_max.iter().copied());
        out.extend([
            Field::new(
                "u_lo",
                Ty::Input,
                "The input lower bounds, set by `set_input_bounds`.",
            )
            .init(quote!([#u_lo])),
            Field::new(
                "u_hi",
                Ty::Input,
                "The input upper bounds, set by `set_input_bounds`.",
            )
            .init(quote!([#u_hi])),
        ]);
        if !plan.condensed.kept_states.is_empty() {
            out.extend([
                Field::new(
                    "x_lo",
                    Ty::Kept,
                    "The kept states' lower bounds, set by `set_state_bounds`.",
                )
                .init(quote!(X_LO)),
                Field::new(
                    "x_hi",
                    Ty::Kept,
                    "The kept states' upper bounds, set by `set_state_bounds`.",
                )
                .init(quote!(X_HI)),
            ]);
        }
    }
    if problem.runtime.predicted_states {
        out.push(Field::new(
            "x0",
            Ty::State,
            "The state of the last solve, from which `predicted_states` runs the model.",
        ));
    }
    out
}

/// The `SolveError` variants of settable bounds.
pub(in crate::emit) fn refusals(plan: &Plan) -> Vec<Refusal> {
    if !plan.problem.runtime.bounds {
        return Vec::new();
    }
    vec![
        Refusal {
            name: "InvalidBounds",
            doc: &[
                " Bounds given at run time with a NaN, a lower bound above its upper bound, or a",
                " bound no value can meet (a lower one of `inf`, an upper one of `-inf`).",
            ],
            message: "a bound is NaN, above its upper bound, or unsatisfiable",
            code: -5,
        },
        Refusal {
            name: "NoStateRow",
            doc: &[
                " A finite bound given at run time for a state that has no row: its bounds were",
                " infinite on both sides in the problem file, so the QP was generated without it.",
            ],
            message: "this state has no row: its bounds in the problem file are infinite",
            code: -6,
        },
    ]
}

/// The finiteness test of the references in `solve`.
pub(in crate::emit) fn references_finite(plan: &Plan) -> TokenStream {
    if plan.problem.runtime.trajectories {
        quote!(
            self.x_ref
                .as_flattened()
                .iter()
                .chain(self.u_ref.as_flattened().iter())
                .all(|v| v.is_finite())
        )
    } else {
        quote!(
            self.x_ref
                .iter()
                .chain(self.u_ref.iter())
                .all(|v| v.is_finite())
        )
    }
}

/// The statement `solve` ends with to keep what `predicted_states` needs.
pub(in crate::emit) fn keep_state(plan: &Plan) -> TokenStream {
    if plan.problem.runtime.predicted_states {
        quote!(self.x0 = *x0;)
    } else {
        quote!()
    }
}

/// The setters of the references and bounds, and `predicted_states`.
pub(in crate::emit) fn methods(plan: &Plan) -> TokenStream {
    let runtime = plan.problem.runtime;
    let references = if runtime.trajectories {
        quote! {
            /// Changes the state reference for the following solves, the same at every stage.
            #[inline]
            pub fn set_state_reference(&mut self, x_ref: &[Real; NX]) {
                self.x_ref = [*x_ref; HORIZON];
            }

            /// Changes the input reference for the following solves, the same at every stage.
            #[inline]
            pub fn set_input_reference(&mut self, u_ref: &[Real; NU]) {
                self.u_ref = [*u_ref; HORIZON];
                self.r2u = [r2_mul(u_ref); HORIZON];
            }

            /// Changes the state reference of `x_1 .. x_N` for the following solves: entry `k`
            /// is that of `x_(k+1)`. A reference equal at every stage gives the same solves,
            /// to the bit, as [`Solver::set_state_reference`].
            #[inline]
            pub fn set_state_reference_trajectory(&mut self, x_ref: &[[Real; NX]; HORIZON]) {
                self.x_ref = *x_ref;
            }

            /// Changes the input reference of `u_0 .. u_(N-1)` for the following solves.
            #[inline]
            pub fn set_input_reference_trajectory(&mut self, u_ref: &[[Real; NU]; HORIZON]) {
                self.u_ref = *u_ref;
                for k in 0..HORIZON {
                    self.r2u[k] = r2_mul(&u_ref[k]);
                }
            }
        }
    } else {
        quote! {
            /// Changes the state reference for the following solves.
            #[inline]
            pub fn set_state_reference(&mut self, x_ref: &[Real; NX]) {
                self.x_ref = *x_ref;
            }

            /// Changes the input reference for the following solves.
            #[inline]
            pub fn set_input_reference(&mut self, u_ref: &[Real; NU]) {
                self.u_ref = *u_ref;
                self.r2u = r2_mul(u_ref);
            }
        }
    };
    let bounds = runtime.bounds.then(|| bound_setters(plan));
    let predicted = runtime.predicted_states.then(|| {
        let affine = plan.add_affine(quote!(x));
        quote! {
            /// The states `x_1 .. x_N` the last solution's inputs ([`Solver::inputs`]) lead to
            /// from the last solve's `x0`, by the model. Zero before the first solve.
            pub fn predicted_states(&self) -> [[Real; NX]; HORIZON] {
                let mut out = [[0.0; NX]; HORIZON];
                let mut x = self.x0;
                for (stage, u) in out.iter_mut().zip(&self.out) {
                    x = predict(&x, u);
                    #affine
                    *stage = x;
                }
                out
            }
        }
    });
    quote! {
        #references
        #bounds
        #predicted
    }
}

/// `set_input_bounds` and `set_state_bounds`.
fn bound_setters(plan: &Plan) -> TokenStream {
    let kept = &plan.condensed.kept_states;
    let copy = kept.iter().enumerate().map(|(s, &i)| {
        let (s, i) = (Plan::int(s), Plan::int(i));
        quote! {
            self.x_lo[#s] = lo[#i];
            self.x_hi[#s] = hi[#i];
        }
    });
    let dropped: Vec<_> = (0..plan.problem.nx())
        .filter(|i| !kept.contains(i))
        .map(Plan::int)
        .collect();
    let rowless = (!dropped.is_empty()).then(|| {
        quote! {
            for i in [#(#dropped),*] {
                if lo[i] > Real::NEG_INFINITY || hi[i] < Real::INFINITY {
                    return Err(SolveError::NoStateRow);
                }
            }
        }
    });
    quote! {
        /// Changes the input bounds for the following solves (infinite entries allowed).
        /// Refused, changing nothing, with [`SolveError::InvalidBounds`] for a NaN, `lo > hi`,
        /// a lower bound of `inf` or an upper one of `-inf`.
        pub fn set_input_bounds(&mut self, lo: &[Real; NU], hi: &[Real; NU]) -> Result<(), SolveError> {
            if !bounds_valid(lo, hi) {
                return Err(SolveError::InvalidBounds);
            }
            self.u_lo = *lo;
            self.u_hi = *hi;
            Ok(())
        }

        /// Changes the state bounds of `x_1 .. x_N` for the following solves (infinite entries
        /// allowed). Refused, changing nothing, with [`SolveError::InvalidBounds`] as
        /// [`Solver::set_input_bounds`], and with [`SolveError::NoStateRow`] for a finite bound
        /// on a state whose bounds were infinite on both sides in the problem file (it has no
        /// row in the QP; see `NS`).
        pub fn set_state_bounds(&mut self, lo: &[Real; NX], hi: &[Real; NX]) -> Result<(), SolveError> {
            if !bounds_valid(lo, hi) {
                return Err(SolveError::InvalidBounds);
            }
            #rowless
            #(#copy)*
            Ok(())
        }
    }
}

/// `bounds_valid`, the check of bounds given at run time.
pub(in crate::emit) fn helpers(plan: &Plan) -> TokenStream {
    if !plan.problem.runtime.bounds {
        return quote!();
    }
    quote! {
        /// Whether every `lo[i] <= hi[i]` (no NaN) with `lo[i] < inf` and `hi[i] > -inf`.
        fn bounds_valid<const D: usize>(lo: &[Real; D], hi: &[Real; D]) -> bool {
            lo.iter().zip(hi).all(|(&l, &h)| l <= h && l < Real::INFINITY && h > Real::NEG_INFINITY)
        }
    }
}
