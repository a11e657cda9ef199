//! The public items: `Settings`, `Status`, `Info`, `SolveError`, `Solver` with `new`, `solve`
//! and the getters and setters. `solve` is the table of contents of one solve; the steps it
//! calls are the other sections.

use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::state;
use crate::emit::literal;
use crate::emit::part::{Field, Refusal};
use crate::emit::plan::Plan;

/// The type of a run-time setting.
#[derive(Clone, Copy)]
pub(in crate::emit) enum SettingTy {
    Real,
    Count,
    Flag,
}

impl SettingTy {
    pub(in crate::emit) fn tokens(self) -> TokenStream {
        match self {
            SettingTy::Real => quote!(Real),
            SettingTy::Count => quote!(u32),
            SettingTy::Flag => quote!(bool),
        }
    }

    /// `(size, alignment)` with `real` bytes per scalar.
    fn layout(self, real: usize) -> (usize, usize) {
        match self {
            SettingTy::Real => (real, real),
            SettingTy::Count => (4, 4),
            SettingTy::Flag => (1, 1),
        }
    }
}

/// `(name, type, doc, value in the problem file)` of each run-time setting.
pub(in crate::emit) fn settings_table(
    plan: &Plan,
) -> Vec<(&'static str, SettingTy, &'static str, TokenStream)> {
    let (s, lits) = (&plan.problem.settings, &plan.lits);
    let max_iter = proc_macro2::Literal::u32_unsuffixed(s.max_iter);
    let warm_start = s.warm_start;
    let mut table = vec![
        (
            "eps_abs",
            SettingTy::Real,
            "Absolute tolerance on the primal and dual residuals.",
            lits.real(s.eps_abs),
        ),
        (
            "eps_rel",
            SettingTy::Real,
            "Relative tolerance on the primal and dual residuals.",
            lits.real(s.eps_rel),
        ),
        (
            "eps_prim_inf",
            SettingTy::Real,
            "Tolerance of the primal infeasibility certificate (see [`Status::PrimalInfeasible`]).",
            lits.real(s.eps_prim_inf),
        ),
        (
            "max_iter",
            SettingTy::Count,
            "Iteration limit per solve.",
            quote!(#max_iter),
        ),
        (
            "warm_start",
            SettingTy::Flag,
            "Start each solve from the previous solution shifted by one stage.",
            quote!(#warm_start),
        ),
    ];
    if plan.exact.is_some() {
        table.push((
            "polish",
            SettingTy::Flag,
            "Try the exact finish on ADMM's active-set guess (see [`Info::polished`]).",
            quote!(true),
        ));
    }
    table
}

/// `(size, alignment)` of `Settings`, from the same table the struct is emitted from.
pub(in crate::emit) fn settings_layout(plan: &Plan) -> (usize, usize) {
    let real = plan.lits.bytes();
    state::struct_layout(settings_table(plan).iter().map(|t| t.1.layout(real)))
}

/// `Settings`, `Status`, `Info`, `Finish` and `SolveError`.
pub(in crate::emit) fn types(plan: &Plan) -> TokenStream {
    let mut t = settings_type(plan);
    t.extend(outcome_types(plan));
    t.extend(error_type(plan));
    t
}

/// `Settings`, from the settings table.
fn settings_type(plan: &Plan) -> TokenStream {
    let table = settings_table(plan);
    let fields = table.iter().map(|(name, ty, doc, _)| {
        let (name, ty, doc) = (format_ident!("{name}"), ty.tokens(), literal::attrs(doc));
        quote!(#doc pub #name: #ty,)
    });
    let defaults = table.iter().map(|(name, _, _, value)| {
        let name = format_ident!("{name}");
        quote!(#name: #value,)
    });
    quote! {
        /// Run-time settings; [`Settings::DEFAULT`] holds the values from the problem file.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Settings {
            #(#fields)*
        }

        impl Settings {
            /// The settings written in the problem file.
            pub const DEFAULT: Settings = Settings { #(#defaults)* };

            /// Whether [`Solver::solve`] accepts these settings: the three tolerances positive
            /// and finite, `max_iter` at least 1 (the rules of the problem file).
            pub fn is_valid(&self) -> bool {
                let positive = |x: Real| x > 0.0 && x.is_finite();
                positive(self.eps_abs)
                    && positive(self.eps_rel)
                    && positive(self.eps_prim_inf)
                    && self.max_iter >= 1
            }
        }

        impl Default for Settings {
            fn default() -> Self {
                Self::DEFAULT
            }
        }
    }
}

/// `Status`, `Info` and `Finish`: what a solve did.
fn outcome_types(plan: &Plan) -> TokenStream {
    let polished_doc = literal::attrs(&format!(
        "Whether the answer is the exact finish's: the QP solved on ADMM's guess of the active \
         rows, kept because it met every bound to a relative {:e} with multipliers of the right \
         signs; then `primal_residual` is its distance to the bounds. Always false for a solver \
         generated without the finish (`polish = false`, or cond(H) beyond the scalar type: see \
         the [`Solver`] docs).",
        super::polish::tolerance(plan.problem.settings.scalar)
    ));
    quote! {
        /// How a solve ended.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum Status {
            /// The exact finish's answer passed its check ([`Info::polished`]), or ADMM's
            /// residuals met their tolerances and its plan, checked from scratch in the
            /// problem's own units, meets every bound `b` to `eps_abs + eps_rel |b|` and is
            /// certified within `sqrt(eps_abs) (1 + max |u|)` of the optimum (the [`Solver`]
            /// docs); the inputs are finite and within their bounds.
            Solved,
            /// `max_iter` iterations ran first; the last iterate is still available.
            MaxIterations,
            /// No input sequence meets the bounds from this state: a direction `dy` of the
            /// multipliers is a certificate by Banjac et al.'s test (Banjac, Goulart, Stellato
            /// and Boyd, "Infeasibility detection in the alternating direction method of
            /// multipliers for convex optimization", 2019), `||C' dy|| <= eps ||dy||` and
            /// `u' max(dy, 0) + l' min(dy, 0) < -eps ||dy||` (infinity norms), or, when every
            /// input is bounded, the state rows of `dy` alone conflict with the input box.
            /// `dy` is the change of ADMM's dual iterate over the last few iterations, checked
            /// every few iterations, or the direction along which the exact finish's
            /// multipliers grow without bound ([`Finish::Infeasible`]). The inputs are then
            /// ADMM's last iterate, or the finish's last plan on its way (the QP's minimiser
            /// with only the rows it had taken in, which it meets); the next solve starts cold.
            PrimalInfeasible,
            /// A NaN or an infinity appeared in the iteration: the state, a reference or a
            /// weight is too large for this scalar type. The inputs are `u_ref` within the
            /// input bounds, and the next solve starts cold.
            NonFinite,
        }

        /// What a solve did.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Info {
            /// How it ended.
            pub status: Status,
            /// Iterations run.
            pub iterations: u32,
            /// The penalty in use at the end.
            pub rho: Real,
            /// Final `||C U - z||`: the polished answer's where polished, 0 where the exact finish
            /// proved the QP infeasible before the first iteration.
            pub primal_residual: Real,
            /// Final `||rho C'(z - z_prev)||`; 0 when polished, as the polished answer solves
            /// the optimality conditions of its active rows exactly (up to rounding).
            pub dual_residual: Real,
            #polished_doc
            pub polished: bool,
            /// Whether the exact finish answered, and where it did not, why.
            pub finish: Finish,
            /// The multiply-adds the exact finish spent in this solve, by its cost model (0
            /// without it); each attempt spends at most `FINISH_WORK_LIMIT`.
            pub finish_work: u64,
            /// The repairs the exact finish made to its guesses in this solve, over all its
            /// attempts (see [`Finish`]): 0 when it answered on its first guess, or did not run.
            pub repairs: u32,
        }

        /// What became of the exact finish in a solve: whether it answered, and where it did
        /// not, why the answer is ADMM's (or there is none).
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum Finish {
            /// It answered: the QP's exact solution, up to rounding ([`Info::polished`]).
            Polished,
            /// It was not generated: `polish = false` in the problem file, or cond(H) beyond
            /// what it can be exact to in this scalar type (the [`Solver`] docs say which).
            LeftOut,
            /// [`Settings::polish`] is off.
            Off,
            /// No attempt was due: the solve ended first (infeasible, or not finite).
            NotTried,
            /// The active set it was given, or reached, has more rows than it has room for
            /// (`solver.max_active`; by default every row the QP can hold).
            NoRoom,
            /// Its repairs, or the work one attempt may spend (`FINISH_WORK_LIMIT`), ran out
            /// before a set passed.
            Budget,
            /// No set passed its check: an active row off its bound, a number that is not
            /// finite, or rows that cannot all hold whose proof did not pass the certificate
            /// test of [`Status::PrimalInfeasible`].
            Refused,
            /// It proved the QP infeasible ([`Status::PrimalInfeasible`]): the rows it was
            /// walking toward cannot all hold, and the direction of their multipliers passed
            /// the same certificate test as ADMM's.
            Infeasible,
        }
    }
}

/// Every `SolveError` variant of this problem, the ones only some problems have last.
pub(in crate::emit) fn refusals(plan: &Plan) -> Vec<Refusal> {
    let mut all = vec![
        Refusal {
            name: "NonFiniteState",
            doc: &[" The initial state has a NaN or infinite entry."],
            message: "the initial state is not finite",
            code: -2,
        },
        Refusal {
            name: "NonFiniteReference",
            doc: &[" A reference set at run time has a NaN or infinite entry."],
            message: "a reference is not finite",
            code: -3,
        },
        Refusal {
            name: "InvalidSettings",
            doc: &[" The run-time settings are out of range (see [`Settings::is_valid`])."],
            message: "the solver settings are out of range",
            code: -4,
        },
    ];
    all.extend(super::data::refusals(plan));
    if plan.previous_input() {
        all.push(Refusal {
            name: "NonFinitePreviousInput",
            doc: &[" The previous input set at run time has a NaN or infinite entry."],
            message: "the previous input is not finite",
            code: -7,
        });
    }
    if plan.affine {
        all.push(Refusal {
            name: "NonFiniteAffineTerm",
            doc: &[" The affine term set at run time has a NaN or infinite entry."],
            message: "the affine term is not finite",
            code: -8,
        });
    }
    all
}

/// `SolveError`, from [`refusals`].
fn error_type(plan: &Plan) -> TokenStream {
    let refusals = refusals(plan);
    let variants = refusals.iter().map(|r| {
        let (name, doc) = (format_ident!("{}", r.name), r.doc);
        quote!(#(#[doc = #doc])* #name,)
    });
    let messages = refusals.iter().map(|r| {
        let (name, message) = (format_ident!("{}", r.name), r.message);
        quote!(SolveError::#name => #message,)
    });
    quote! {
        /// Why a solve was refused. The solver's state is left as it was.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum SolveError {
            #(#variants)*
        }

        impl ::core::fmt::Display for SolveError {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(match self {
                    #(#messages)*
                })
            }
        }

        /// So that `?` carries a refused solve into `Box<dyn Error>` and other error types.
        impl ::core::error::Error for SolveError {}
    }
}

/// `Solver`: its documentation, fields, `new` and the public methods.
pub(in crate::emit) fn solver(plan: &Plan, fields: &[Field], doc: &TokenStream) -> TokenStream {
    let declarations = state::declarations(fields);
    let initial = state::initial_values(fields);
    let (balancing, adapt) = super::stopping::adapt_calls(plan);
    let rho = super::penalty::value(plan);
    let (polishing, polish) = super::polish::calls(plan);
    let references_finite = super::data::references_finite(plan);
    let keep_state = super::data::keep_state(plan);
    let previous_check = plan.previous_input().then(|| {
        quote! {
            if !self.u_prev.iter().all(|v| v.is_finite()) {
                return Err(SolveError::NonFinitePreviousInput);
            }
        }
    });
    let keep_previous = plan
        .previous_input()
        .then(|| quote!(self.u_prev = self.out[0];));
    let affine_check = plan.affine.then(|| {
        quote! {
            if !self.c.iter().all(|v| v.is_finite()) {
                return Err(SolveError::NonFiniteAffineTerm);
            }
        }
    });
    // With feedback a polished answer's inputs are its input rows plus their offsets, which
    // the finish leaves in place: no closed-loop pass.
    let answer_plan = if plan.plan_from_rows() {
        quote! {
            if polished {
                self.polished_inputs()
            } else {
                self.planned_inputs(x0)
            }
        }
    } else {
        quote!(self.planned_inputs(x0))
    };
    quote! {
        #doc
        #[derive(Clone, Debug)]
        pub struct Solver {
            #declarations
        }

        impl Default for Solver {
            fn default() -> Self {
                Self::new()
            }
        }

        impl Solver {
            /// A solver with the problem file's settings and references and a cold start.
            #[inline]
            pub const fn new() -> Self {
                #initial
            }

            /// Solves the MPC problem for the current state `x0`.
            ///
            /// A non-finite `x0` or reference, or settings out of range, are refused and leave
            /// the solver untouched, warm-start state included. `Ok` does not mean converged: check
            /// [`Info::status`]. The input sequence is then in [`Solver::inputs`]. After
            /// anything but [`Status::Solved`] the next solve starts cold: the iterates of an
            /// unfinished solve may be far off (or, when infeasible, growing).
            #[inline]
            pub fn solve(&mut self, x0: &[Real; NX]) -> Result<Info, SolveError> {
                if !x0.iter().all(|v| v.is_finite()) {
                    return Err(SolveError::NonFiniteState);
                }
                if !#references_finite {
                    return Err(SolveError::NonFiniteReference);
                }
                if !self.settings.is_valid() {
                    return Err(SolveError::InvalidSettings);
                }
                #affine_check
                #previous_check
                self.setup(x0);
                let warm = self.settings.warm_start && self.warm;
                if warm {
                    self.shift();
                } else {
                    self.cold_start();
                }
                let mut status = Status::MaxIterations;
                let mut iterations = 0;
                let mut last = Residuals::NONE;
                #polishing
                if warm && !polished {
                    self.shifted_rows();
                }
                // The finish's first attempt may have ended the solve, polished or infeasible:
                // then there is nothing to keep for ADMM's infeasibility test.
                let mut checkpoint = if status == Status::MaxIterations {
                    (self.y, self.cty)
                } else {
                    ([0.0; NC], [[0.0; NU]; HORIZON])
                };
                #balancing
                while status == Status::MaxIterations && iterations < self.settings.max_iter {
                    iterations += 1;
                    last = self.iterate();
                    if !last.finite() {
                        status = Status::NonFinite;
                        break;
                    }
                    let converged = self.converged(&last);
                    #polish
                    if converged && self.certified(x0) {
                        status = Status::Solved;
                        break;
                    }
                    if iterations % INFEASIBILITY_CHECK_EVERY == 0 {
                        if self.primal_infeasible(x0, &checkpoint.0, &checkpoint.1) {
                            status = Status::PrimalInfeasible;
                            break;
                        }
                        checkpoint = (self.y, self.cty);
                    }
                    #adapt
                }
                let plan = #answer_plan;
                if !self.publish(plan) {
                    status = Status::NonFinite;
                }
                #keep_state
                #keep_previous
                self.warm = status == Status::Solved;
                Ok(Info {
                    status,
                    iterations,
                    rho: #rho,
                    primal_residual: sqrt(last.primal),
                    dual_residual: sqrt(last.dual),
                    polished: polished && status == Status::Solved,
                    finish,
                    finish_work,
                    repairs,
                })
            }
        }
    }
}

/// The getters and setters, and the bookkeeping `solve` calls at its ends.
pub(in crate::emit) fn accessors(plan: &Plan) -> TokenStream {
    let penalty = super::penalty::methods(plan);
    let data = super::data::methods(plan);
    let super::data::Access {
        u_ref,
        input_lo,
        input_hi,
        ..
    } = super::data::Access::of(plan);
    let publish_loop = if plan.rate_rows {
        // Stage by stage, within the input bounds and the rate bounds from the input just
        // published (u_(-1) first); where the two do not meet (a u_(-1) far outside the input
        // bounds), the input bounds win.
        quote! {
            let mut before = self.u_prev;
            for k in 0..HORIZON {
                for j in 0..NU {
                    let v = if finite { plan[k][j] } else { #u_ref[j] };
                    let (mut lo, mut hi) = (#input_lo, #input_hi);
                    let (from, to) = (before[j] + LO_INIT[RATE_BASE + j], before[j] + HI_INIT[RATE_BASE + j]);
                    if from <= hi && to >= lo {
                        lo = if from > lo { from } else { lo };
                        hi = if to < hi { to } else { hi };
                    }
                    out[k][j] = clamp(v, lo, hi);
                }
                before = out[k];
            }
        }
    } else {
        quote! {
            for k in 0..HORIZON {
                for j in 0..NU {
                    let v = if finite { plan[k][j] } else { #u_ref[j] };
                    out[k][j] = clamp(v, #input_lo, #input_hi);
                }
            }
        }
    };
    let previous = plan.previous_input().then(|| {
        quote! {
            /// Sets the previous input `u_(-1)`, from which the next solve measures the first
            /// rate `u_0 - u_(-1)`: the input the actuator really holds. Without a call it is
            /// the last solve's first input (0 before the first solve). A NaN or an infinity
            /// here makes the next solve return [`SolveError::NonFinitePreviousInput`].
            #[inline]
            pub fn set_previous_input(&mut self, u: &[Real; NU]) {
                self.u_prev = *u;
            }
        }
    });
    let affine = plan.affine.then(|| {
        quote! {
            /// Changes the affine term `c` of the dynamics `x+ = A x + B u + c` for the
            /// following solves: the offset of a model linearised away from an equilibrium, or
            /// a disturbance known in advance. A NaN or an infinity here makes the next solve
            /// return [`SolveError::NonFiniteAffineTerm`].
            #[inline]
            pub fn set_affine_term(&mut self, c: &[Real; NX]) {
                self.c = *c;
            }
        }
    });
    quote! {
        impl Solver {
            /// The first input of the last solution: the one to apply now. Like
            /// [`Solver::inputs`], it lies within the input bounds.
            #[inline]
            pub fn first_input(&self) -> [Real; NU] {
                self.out[0]
            }

            /// The whole input sequence of the last solution, projected on the input bounds
            /// (the ADMM iterate meets them up to the primal residual; the projection moves
            /// it by no more than that).
            #[inline]
            pub fn inputs(&self) -> &[[Real; NU]; HORIZON] {
                &self.out
            }

            /// The multipliers `y` of the last solution, one per constraint row: the `NV` input
            /// rows (stage by stage), then the kept state rows (`NS` per stage). Positive at an
            /// upper bound, negative at a lower one, zero in between; together with the
            /// inputs they satisfy `2 H U + q + C' y = 0` of the QP in the inputs (see the
            /// [`Solver`] docs) up to the dual residual, whatever the decision variable.
            #[inline]
            pub fn constraint_duals(&self) -> &[Real; NC] {
                &self.y
            }

            #data

            #affine
            #previous

            /// The run-time settings.
            #[inline]
            pub fn settings_mut(&mut self) -> &mut Settings {
                &mut self.settings
            }

            #penalty

            /// Stores the inputs of the solution's `plan`, [`Solver::published`]; false when
            /// the plan had a NaN or an infinity.
            fn publish(&mut self, plan: [[Real; NU]; HORIZON]) -> bool {
                let (out, finite) = self.published(plan);
                self.out = out;
                finite
            }

            /// The inputs of the current iterate's plan as the actuator gets them: projected on
            /// the input bounds, as the iterate meets them only up to the primal residual and
            /// an actuator command should never exceed its limit (the projection moves it by
            /// no more than that residual). A plan with a NaN or an infinity is replaced by
            /// `u_ref`, so that no actuator is ever handed one, and `false` says so.
            fn published(&self, plan: [[Real; NU]; HORIZON]) -> ([[Real; NU]; HORIZON], bool) {
                let finite = plan.as_flattened().iter().all(|v| v.is_finite());
                let mut out = [[0.0; NU]; HORIZON];
                #publish_loop
                (out, finite)
            }
        }
    }
}
