//! The exact finish (polish): on ADMM's guess of the active rows, one equality-constrained
//! solve gives the QP's exact solution, kept only when it passes the KKT check.
//!
//! With `L L' = 2H` precomputed and `M_A = L^-1 C_A'` built online one active row at a time
//! (a product with `C'` and a forward sweep), the multipliers solve the small system
//! `(M_A' M_A) lambda = -b_A - M_A' L^-1 q` and the answer is `U = -L^-T (L^-1 q + M_A lambda)`,
//! which meets stationarity `2H U + q + C_A' lambda = 0` by construction. With no active row
//! that is `U = -(2H)^-1 q`, which most warm solves end with: where it pays, a precomputed
//! `(2H)^-1` gives it in one dense product, which vectorises, instead of two dependent sweeps.
//! The check recomputes `C U` against every bound and looks at the multipliers' signs, so a
//! wrong guess or a lost digit is refused, never returned. A guess that fails is repaired one
//! row at a time (the steps of a dual active-set method), which is what cuts the cold starts'
//! tail.

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

use super::plan::{Kkt, Plan};
use super::runtime;
use super::state::{Field, Ty};
use super::tables::{Table, Values};
use crate::ladder::Finish;
use crate::validate::{DEFAULT_MAX_ACTIVE, Scalar};

/// Iterations the guess must stay the same before it is tried ahead of convergence.
const STABLE_ITERATIONS: u32 = 3;

/// Repairs of one guess per row the active set can hold. On the cart-pendulum (21 rows;
/// BENCHMARKS.md, "The exact finish") the longest walk from ADMM's guess took 82 repairs, and
/// 32, 48 and 64 repairs reached 23, 30 and 34 of its 37 answers, 84 all of them.
const REPAIRS_PER_ROW: usize = 4;

/// What the plan knows about the finish.
pub(super) struct Exact<'a> {
    /// `L` with `L L' = 2H` and, where the ladder stage kept it, the inverse `(2H)^-1`; `None`
    /// when the finish solves through the eigenbasis.
    pub factor: Option<(&'a DMatrix<f64>, Option<&'a DMatrix<f64>>)>,
    /// The bound on the active set, at most `NV` plus the soft rows, plus one: more equality
    /// rows than variables are dependent (a soft row beyond its bound is no equality row), and
    /// the one more is room for a row to join a full set and, found dependent, make room.
    pub max_active: usize,
    /// Repairs of one guess.
    pub repairs: usize,
    /// The rows the default room holds for this problem, `min(DEFAULT_MAX_ACTIVE, n + soft +
    /// 1)`: one attempt may spend what a walk in that room can, however much room it has.
    pub sized: usize,
}

impl<'a> Exact<'a> {
    /// The finish the ladder stage prepared, for `n` variables, `soft` soft rows and at most
    /// `max_active` rows (`solver.max_active`).
    pub fn new(finish: &'a Finish, n: usize, soft: usize, max_active: usize) -> Self {
        let factor = match finish {
            Finish::Factor { l, inverse, .. } => Some((l, inverse.as_ref())),
            Finish::Basis => None,
        };
        let max_active = max_active.min(n + soft + 1);
        Self {
            factor,
            max_active,
            repairs: REPAIRS_PER_ROW * max_active,
            sized: (DEFAULT_MAX_ACTIVE as usize).min(n + soft + 1),
        }
    }
}

/// The relative tolerance of the KKT check in the solver's scalar type.
pub(super) fn tolerance(scalar: Scalar) -> f64 {
    match scalar {
        Scalar::F64 => 1e-9,
        Scalar::F32 => 1e-4,
    }
}

/// The solver's workspace for the finish.
#[rustfmt::skip]
pub(super) fn fields(plan: &Plan) -> Vec<Field> {
    if plan.exact.is_none() {
        return Vec::new();
    }
    vec![
        Field::new("columns", Ty::Columns, "The exact finish's columns `L^-1 c_i` of the active rows."),
        Field::new("gram", Ty::Gram, "The exact finish's `M_A' M_A`, factorised in place."),
        Field::new("column_rows", Ty::ColumnRows, "The row of each of `columns` (`NC` for none): a column depends on its row alone, so it is kept from one repair, and one solve, to the next."),
    ]
}

/// `POLISH_FACTOR`, the packed `L` of `2H`, and where kept, `POLISH_INVERSE`, `(2H)^-1` (none
/// through the eigenbasis).
pub(super) fn tables(plan: &Plan) -> Vec<Table> {
    let Some((l, inverse)) = plan.exact.as_ref().and_then(|e| e.factor) else {
        return Vec::new();
    };
    let mut tables = vec![Table {
        name: "POLISH_FACTOR",
        doc: "The Cholesky factor `L` of `2H` for the exact finish's columns, packed as \
              `FACTORS` are: the lower triangle by columns, each column starting with the \
              reciprocal of its diagonal entry.",
        public: false,
        ty: quote!([Real; PACKED]),
        values: Values::Long(super::kkt::packed_factor(l)),
        bounds: false,
    }];
    if let Some(inverse) = inverse {
        let rows = (0..inverse.nrows())
            .map(|i| inverse.row(i).iter().copied().collect())
            .collect();
        tables.push(Table {
            name: "POLISH_INVERSE",
            doc: "`(2H)^-1`, symmetric, for the exact finish's answer without active rows: \
                  one dense product, which vectorises, where `L` takes two dependent sweeps.",
            public: false,
            ty: quote!([[Real; NV]; NV]),
            values: Values::Rows(rows),
            bounds: false,
        });
    }
    tables
}

/// Numbers of [`tables`].
pub(super) fn numbers(plan: &Plan) -> usize {
    tables(plan).iter().map(Table::len).sum()
}

/// The statements `solve` runs once the iterate is set up, and in its loop after each finite
/// iteration. Every solve is tried at once on the shifted guess: after a warm start it is
/// usually the new active set in a closed loop; after a cold one every multiplier is zero, so
/// it is the empty set, whose answer is the unconstrained minimum, where a dual active-set
/// method starts and the repairs walk on from. Either way, when that passes, no ADMM iteration
/// runs (on the quadcopter the cold medians fell from 2.5-31 µs to those of warm solves).
pub(super) fn calls(plan: &Plan) -> (TokenStream, TokenStream) {
    if plan.exact.is_none() {
        return (
            quote! {
                let polished = false;
                let finish = Finish::LeftOut;
                let finish_work = 0;
            },
            quote!(),
        );
    }
    // Not a let chain: the generated code must build in crates of any edition.
    let attempt = |guess: TokenStream, now: TokenStream, then: TokenStream| {
        quote! {
            let (print, set) = self.#guess();
            if polishing.due(print, #now) {
                let mut left = FINISH_WORK_LIMIT;
                let answer = set.ok_or(Finish::NoRoom).and_then(|s| self.polish(s, &mut left));
                finish_work += FINISH_WORK_LIMIT - left;
                match answer {
                    Ok(primal) => {
                        last.primal = primal;
                        last.dual = 0.0;
                        polished = true;
                        finish = Finish::Polished;
                        status = Status::Solved;
                        #then
                    }
                    Err(why) => finish = why,
                }
            }
        }
    };
    let (first, later) = (
        attempt(quote!(shifted_guess), quote!(true), quote!()),
        attempt(
            quote!(guess),
            quote!(converged || iterations == self.settings.max_iter),
            quote!(break;),
        ),
    );
    (
        quote! {
            let mut polished = false;
            let mut finish = if self.settings.polish { Finish::NotTried } else { Finish::Off };
            let mut finish_work = 0;
            let mut polishing = Polishing::START;
            if self.settings.polish {
                #first
            }
        },
        quote! {
            if self.settings.polish {
                #later
            }
        },
    )
}

/// What the finish does differently where some bounds are soft, as code spliced into
/// `polish`, `make_room` and `solve_on` (nothing without soft bounds).
///
/// A soft row of the guess is either at its bound, an equality row whose multiplier must stay
/// within `w1` (the slope of the penalty there), or beyond it (`beyond`), where its multiplier
/// is the penalty's slope `+-(w1 + 2 w2 e)` at the violation `e`: the `w1` part is a known force
/// `+-w1 c_i`, folded into `q`, and the rest `mu = +-2 w2 e` solves the row
/// `c_i'U = b_i + mu / (2 w2)`, which adds `1 / (2 w2)` to its diagonal of the small system
/// (with `w2 = 0`, `mu = 0` and the row drops out). With the violation as a slack `s >= 0`,
/// these are the states of an active set over `(U, s)`: a row at its bound whose multiplier
/// exceeds `w1` is the slack's bound with a multiplier of the wrong sign, and goes beyond; a
/// row beyond whose violation turns negative is the slack's bound violated, and comes back.
/// So each competes with the other repairs on the same measure, one change per repair.
#[derive(Default)]
struct SoftFinish {
    beyond_init: TokenStream,
    beyond_param: TokenStream,
    beyond_arg: TokenStream,
    beyond_mut_param: TokenStream,
    beyond_mut_arg: TokenStream,
    /// `let mut switch = false;`: whether the chosen repair is a soft row's change of state.
    switch_init: TokenStream,
    /// A plain repair chosen after a switch undoes the flag.
    unswitch: TokenStream,
    /// In the sign loop: a soft row at its bound whose multiplier exceeds `w1`.
    over: TokenStream,
    /// After the primal loop: a soft row beyond its bound that is within it.
    come_back: TokenStream,
    /// The switches that replace the plain leave, join and room (see [`or_switch`]).
    leave_switch: TokenStream,
    join_switch: TokenStream,
    room_switch: TokenStream,
    /// In `make_room`'s ratio test: a soft row's multiplier reaching `w1` also blocks.
    block: TokenStream,
    /// The same in `partial_step`'s.
    over_path: TokenStream,
    stop_switch: TokenStream,
    z_row: TokenStream,
    fold: TokenStream,
    compliance: TokenStream,
    total: TokenStream,
}

fn soft_finish(plan: &Plan) -> SoftFinish {
    if plan.soft.is_none() {
        return SoftFinish {
            z_row: quote!(clamp(cu[i], self.lo[i], self.hi[i])),
            ..SoftFinish::default()
        };
    }
    let beyond_of = quote!(beyond.get(row).copied().unwrap_or(false));
    SoftFinish {
        // A violated soft row's multiplier is above w1 (the z step makes it so), a hard row's
        // w1 is infinite.
        beyond_init: quote! {
            let mut beyond = [false; NC];
            for (i, b) in beyond.iter_mut().enumerate() {
                *b = abs(self.y[i]) > soft_weights(i).0;
            }
        },
        beyond_param: quote!(, beyond: &[bool; NC]),
        beyond_arg: quote!(, &beyond),
        beyond_mut_param: quote!(, beyond: &mut [bool; NC]),
        beyond_mut_arg: quote!(, &mut beyond),
        switch_init: quote!(let mut switch = false;),
        unswitch: quote!(switch = false;),
        over: quote! {
            let over = -wrong - soft_weights(set.rows[a]).0;
            if over > floor[a] && over > worst_sign {
                (worst_sign, leaving, switch) = (over, a, true);
            }
        },
        come_back: quote! {
            for a in 0..k {
                let row = set.rows[a];
                if #beyond_of {
                    let (Some(&c), Some(&lo), Some(&hi)) =
                        (cu.get(row), self.lo.get(row), self.hi.get(row))
                    else {
                        return Err(Finish::Refused);
                    };
                    let within = (if set.upper[a] { hi - c } else { c - lo }) - POLISH_TOL * (1.0 + abs(c));
                    if within > worst_row {
                        (worst_row, joining, switch) = (within, row, true);
                    }
                }
            }
        },
        leave_switch: quote! {
            if let Some(b) = set.rows.get(leaving).and_then(|&row| beyond.get_mut(row)) {
                *b = true;
            }
        },
        join_switch: quote! {
            if let Some(b) = beyond.get_mut(joining) {
                *b = false;
            }
        },
        room_switch: quote! {
            if let Some(b) = set.rows.get(blocking).and_then(|&row| beyond.get_mut(row)) {
                *b = true;
            }
            Some((set, Some(mu)))
        },
        over_path: quote! {
            let w1 = soft_weights(set.rows[a]).0;
            if to > w1 + floor[a] {
                let t = if from < w1 { (w1 - from) / (to - from) } else { 0.0 };
                if t < step {
                    (step, blocking, switch) = (t, a, true);
                }
            }
        },
        stop_switch: quote! {
            if let Some(b) = set.rows.get(blocking).and_then(|&row| beyond.get_mut(row)) {
                *b = true;
            }
            Some(at)
        },
        block: quote! {
            let w1 = soft_weights(set.rows[p]).0;
            if -r > POLISH_TOL * big && (w1 - m) / -r < step {
                (step, blocking, switch) = ((w1 - m) / -r, p, true);
            }
        },
        z_row: quote! {
            if beyond[i] && set.contains(i) {
                cu[i]
            } else {
                clamp(cu[i], self.lo[i], self.hi[i])
            }
        },
        fold: quote! {
            for a in 0..k {
                let row = set.rows[a];
                if #beyond_of {
                    let w1 = soft_weights(row).0;
                    let force = if set.upper[a] { w1 } else { -w1 };
                    for (t, m) in w.as_flattened_mut().iter_mut().zip(self.columns[a].as_flattened()) {
                        *t += force * *m;
                    }
                }
            }
        },
        compliance: quote! {
            for a in 0..k {
                let row = set.rows[a];
                if #beyond_of {
                    let w2x2 = soft_weights(row).1;
                    if w2x2 > 0.0 {
                        self.gram[a][a] += 1.0 / w2x2;
                    } else {
                        for c in 0..a {
                            self.gram[a][c] = 0.0;
                        }
                        for b in a + 1..k {
                            self.gram[b][a] = 0.0;
                        }
                        self.gram[a][a] = 1.0;
                        lambda[a] = 0.0;
                    }
                }
            }
        },
        total: quote! {
            for a in 0..k {
                let row = set.rows[a];
                if #beyond_of {
                    let w1 = soft_weights(row).0;
                    lambda[a] += if set.upper[a] { w1 } else { -w1 };
                }
            }
        },
    }
}

/// `plain`, or where some bounds are soft, `switch` when the chosen repair is a soft row's
/// change of state.
fn or_switch(switch: &TokenStream, plain: TokenStream) -> TokenStream {
    if switch.is_empty() {
        plain
    } else {
        quote!(if switch { #switch } else { #plain })
    }
}

/// The constants, the schedule and `Solver::polish`.
pub(super) fn items(plan: &Plan) -> Result<TokenStream, crate::Error> {
    let Some(exact) = &plan.exact else {
        return Ok(quote!());
    };
    let max_active = Plan::int(exact.max_active);
    let tol = plan.lits.real(tolerance(plan.problem.settings.scalar));
    let repairs = Plan::int(exact.repairs);
    let sized = Plan::int(exact.sized);
    let per_row = Plan::int(REPAIRS_PER_ROW);
    let stable = proc_macro2::Literal::u32_unsuffixed(STABLE_ITERATIONS);
    // The row's `c_i = C' e_i` in the decision variable: an input row is a unit vector, unless
    // the feedback mixes the stages.
    let unit = quote! {
        let mut e = [0.0; NC];
        if let Some(v) = e.get_mut(row) {
            *v = 1.0;
        }
    };
    let half = |x: TokenStream| match exact.factor {
        Some(_) => quote!(forward_sweep(&POLISH_FACTOR, #x.as_flattened_mut());),
        None => quote!(to_basis(#x.as_flattened_mut());),
    };
    let half_column = half(quote!(column));
    // M_A's column `L^-1 c_i` (or `V'c_i`); for an input row `V'e_i` is row i of V, read off
    // the basis without a product.
    let column = match (plan.gain.is_some(), exact.factor.is_some()) {
        (true, _) => quote! {
            #unit
            ct_mul(&e, column);
            tt_mul(column);
            #half_column
        },
        (false, true) => quote! {
            if row < NV {
                *column = [[0.0; NU]; HORIZON];
                if let Some(v) = column.as_flattened_mut().get_mut(row) {
                    *v = 1.0;
                }
            } else {
                #unit
                ct_mul(&e, column);
            }
            #half_column
        },
        (false, false) => quote! {
            if row < NV {
                for (c, v) in column.as_flattened_mut().iter_mut().zip(BASIS.iter()) {
                    *c = v.get(row).copied().unwrap_or(0.0);
                }
            } else {
                #unit
                ct_mul(&e, column);
                #half_column
            }
        },
    };
    let SoftFinish {
        beyond_init,
        beyond_param,
        beyond_arg,
        beyond_mut_param,
        beyond_mut_arg,
        switch_init,
        unswitch,
        over,
        come_back,
        leave_switch,
        join_switch,
        room_switch,
        block,
        over_path,
        stop_switch,
        z_row,
        fold,
        compliance,
        total,
    } = soft_finish(plan);
    // A loop over the set skips the `index`-th row when it is beyond its bound.
    let skip = |index: TokenStream| match plan.soft {
        Some(_) => quote! {
            if beyond.get(set.rows[#index]).copied().unwrap_or(false) {
                continue;
            }
        },
        None => quote!(),
    };
    let (skip_a, skip_p) = (skip(quote!(a)), skip(quote!(p)));
    let leave = or_switch(&leave_switch, quote!(set = set.without(leaving);));
    let join = or_switch(
        &join_switch,
        quote! {
            let upper = cu.get(joining).zip(self.hi.get(joining)).is_some_and(|(c, h)| c > h);
            if set.contains(joining) {
                return Err(Finish::Refused);
            }
            if !set.push(joining, upper) {
                return Err(Finish::NoRoom);
            }
            path = Some(lambda);
        },
    );
    let room = or_switch(
        &room_switch,
        quote!(Some((
            set.without(blocking),
            Some(without_entry(&mu, blocking))
        ))),
    );
    let stop = or_switch(
        &stop_switch,
        quote! {
            *set = set.without(blocking);
            Some(without_entry(&at, blocking))
        },
    );
    let inv_rho = super::penalty::inv_rho(plan);
    let algebra = runtime::exact(&plan.problem.locations.r.file)?;
    let half = half(quote!(w));
    let back = match exact.factor {
        Some(_) => quote!(backward_sweep(&POLISH_FACTOR, w.as_flattened_mut());),
        None => quote!(from_basis(w.as_flattened_mut());),
    };
    let (m_a, w_is, back_is) = match exact.factor {
        Some(_) => ("L^-1 C_A'", "L^-1 q", "-L^-T"),
        None => ("V'C_A'", "V'q", "-V"),
    };
    let solve_doc = super::literal::attrs(&format!(
        "The equality-constrained QP on the rows of `set`: `(U, lambda)` and each \
         multiplier's sign floor ([`sign_floors`]), or `Err(a)` when its row `a` depends on the \
         rows before it. With `M_A = {m_a}` and `w = {w_is}`, the multipliers solve \
         `(M_A' M_A) lambda = -b_A - M_A' w` and `U = {back_is} (w + M_A lambda)`."
    ));
    // The answer without active rows from the dense inverse, where the ladder stage kept it.
    let no_rows = match exact.factor {
        Some((_, Some(_))) => quote! {
            if k == 0 {
                let mut u = [[0.0; NU]; HORIZON];
                rows_dot(&POLISH_INVERSE, self.q.as_flattened(), u.as_flattened_mut());
                for v in u.as_flattened_mut() {
                    *v = -*v;
                }
                return Ok((u, [0.0; MAX_ACTIVE], [0.0; MAX_ACTIVE]));
            }
        },
        _ => quote!(),
    };
    // Unrolled KKT solves leave the packed sweeps to the finish.
    let sweeps = match plan.kkt {
        Kkt::Unrolled => super::kkt::packed_sweeps(plan)?,
        Kkt::Packed | Kkt::Eigen => quote!(),
    };
    Ok(quote! {
        /// Most rows the exact finish takes as active; a guess with more is not tried.
        const MAX_ACTIVE: usize = #max_active;

        /// Relative tolerance of the exact finish's KKT check.
        const POLISH_TOL: Real = #tol;

        /// Iterations the active-set guess must stay the same before the finish tries it
        /// ahead of ADMM's own convergence.
        const POLISH_STABLE: u32 = #stable;

        /// Repairs of a guess the finish tries before it gives up (see [`Solver::polish`]).
        const POLISH_REPAIRS: usize = #repairs;

        /// The rows the default room of `solver.max_active` holds for this problem.
        const POLISH_SIZED: usize = #sized;

        /// The most multiply-adds one attempt of the exact finish spends, by the cost model
        /// of `repair_work`: what a walk of `4 POLISH_SIZED + 1` repairs in the default room
        /// can, so that more room (`solver.max_active`) never makes an attempt that fails
        /// slower than that. An attempt that would exceed it ends [`Finish::Budget`]; with at
        /// most the default room the repairs run out first. A solve makes at most one attempt
        /// before its first iteration and one per iteration; [`Info::finish_work`] says what
        /// they spent.
        pub const FINISH_WORK_LIMIT: u64 = (#per_row * POLISH_SIZED as u64 + 1) * repair_work(POLISH_SIZED);

        /// The multiply-adds of one repair on `k` rows, by the finish's cost model: two sweeps
        /// with the factor (or the basis) and one new column, `3 NV^2 / 2`; forming the small
        /// system, `NV k^2 / 2`, and applying its answer, `NV k`; factoring it, `k^3 / 6`.
        const fn repair_work(k: usize) -> u64 {
            let (n, k) = (NV as u64, k as u64);
            3 * n * n / 2 + n * k * (k + 2) / 2 + k * k * k / 6
        }

        /// The answer of the equality-constrained QP on a set of rows: the inputs `U`, the
        /// multipliers and their sign floors (see [`Solver::solve_on`]).
        type Answer = ([[Real; NU]; HORIZON], [Real; MAX_ACTIVE], [Real; MAX_ACTIVE]);

        /// What the exact finish remembers within one solve.
        #[derive(Clone, Copy, Debug)]
        struct Polishing {
            /// The fingerprint of the last iteration's guess.
            seen: u64,
            /// Iterations it has stayed the same.
            stable: u32,
            /// The last guess tried, if any: the same guess gives the same answer.
            tried: Option<u64>,
        }

        impl Polishing {
            /// At the start of a solve.
            const START: Polishing = Polishing {
                seen: 0,
                stable: 0,
                tried: None,
            };

            /// Records this iteration's guess; whether to try it: when `now` (ADMM met its
            /// tolerance or the budget is spent) or once it has held for [`POLISH_STABLE`]
            /// iterations, and never twice.
            fn due(&mut self, guess: u64, now: bool) -> bool {
                self.stable = if guess == self.seen { self.stable + 1 } else { 1 };
                self.seen = guess;
                let due = (now || self.stable >= POLISH_STABLE) && self.tried != Some(guess);
                if due {
                    self.tried = Some(guess);
                }
                due
            }
        }

        impl Solver {
            /// The active-set guess of the iterate (see [`side_of`]).
            fn guess(&self) -> (u64, Option<Active>) {
                let inv_rho = #inv_rho;
                guess_by(|i| side_of(self.z[i], self.y[i] * inv_rho, self.lo[i], self.hi[i]))
            }

            /// The guess of a solve before its rows are computed: the rows whose shifted
            /// multiplier is not zero, at the (finite) bound of its sign. After a polished
            /// solve that is the previous active set, one stage on; after a cold start, no row.
            fn shifted_guess(&self) -> (u64, Option<Active>) {
                guess_by(|i| {
                    let y = self.y[i];
                    if y > 0.0 && self.hi[i] < Real::INFINITY {
                        1
                    } else if y < 0.0 && self.lo[i] > Real::NEG_INFINITY {
                        -1
                    } else {
                        0
                    }
                })
            }

            /// The exact finish on the guess `set`: `||C U - z||^2` of the polished answer,
            /// which then replaces `U`, `z` and `y` (`C'z` and `C'y` are left to the next
            /// solve's start, which sets them anyway). A guess whose answer misses a bound by
            /// more than `POLISH_TOL` relative, or has a multiplier of the wrong sign, is
            /// repaired up to [`POLISH_REPAIRS`] times, one row at a time: while a multiplier
            /// has the wrong sign, the row most so leaves the set; then, as in a dual active-set
            /// method (Goldfarb and Idnani's), the row furthest outside its bounds joins, and
            /// on the way to its bound the first multiplier to reach its limit stops the step
            /// and its row leaves ([`partial_step`], [`Solver::make_room`]), so the multipliers
            /// keep their signs and the set does not cycle. Changing nothing, why not when no
            /// set passes ([`Finish::Refused`]), one would have more than [`MAX_ACTIVE`] rows
            /// ([`Finish::NoRoom`]) or the repairs or the work `left` run out
            /// ([`Finish::Budget`]). Stationarity `2H U + q + C'y = 0` holds by construction.
            fn polish(&mut self, mut set: Active, left: &mut u64) -> Result<Real, Finish> {
                #beyond_init
                // While a row joins: the multipliers at the point reached on the way from the
                // answer without it (all of the right sign) to the answer with it.
                let mut path: Option<[Real; MAX_ACTIVE]> = None;
                for _ in 0..=POLISH_REPAIRS {
                    // Charged before it runs, so no attempt spends more than it was given.
                    let cost = repair_work(set.len());
                    if cost > *left {
                        return Err(Finish::Budget);
                    }
                    *left -= cost;
                    let (u, lambda, floor) = match self.solve_on(&set #beyond_arg) {
                        Ok(answer) => answer,
                        Err(dependent) => {
                            (set, path) = self
                                .make_room(set, dependent, path.take() #beyond_mut_arg)
                                .ok_or(Finish::Refused)?;
                            continue;
                        }
                    };
                    let k = set.len();
                    if let Some(mu) = path.take() {
                        path = partial_step(&mut set, &mu, &lambda, &floor #beyond_mut_arg);
                        if path.is_some() {
                            continue;
                        }
                    }
                    let mut cu = [0.0; NC];
                    c_mul(&u, &mut cu);
                    // One change per repair: the multiplier most of the wrong sign leaves, else
                    // the row most outside its bounds joins.
                    let (mut worst_sign, mut leaving) = (0.0, k);
                    #switch_init
                    for a in 0..k {
                        #skip_a
                        let wrong = if set.upper[a] { -lambda[a] } else { lambda[a] };
                        if wrong > floor[a] && wrong > worst_sign {
                            (worst_sign, leaving) = (wrong, a);
                            #unswitch
                        }
                        #over
                    }
                    // Active rows at their bounds (else the multipliers are not the answer's).
                    for a in 0..k {
                        #skip_a
                        let row = set.rows[a];
                        let (Some(&c), Some(&lo), Some(&hi)) =
                            (cu.get(row), self.lo.get(row), self.hi.get(row))
                        else {
                            return Err(Finish::Refused);
                        };
                        let at = if set.upper[a] { hi } else { lo };
                        if !(abs(c - at) <= POLISH_TOL * (1.0 + abs(c))) {
                            return Err(Finish::Refused);
                        }
                    }
                    let (mut primal, mut worst_row, mut joining) = (0.0, 0.0, NC);
                    let mut z = [0.0; NC];
                    for i in 0..NC {
                        z[i] = #z_row;
                        let r = cu[i] - z[i];
                        if r.is_nan() {
                            return Err(Finish::Refused);
                        }
                        primal += r * r;
                        let excess = abs(r) - POLISH_TOL * (1.0 + abs(cu[i]));
                        if excess > worst_row {
                            (worst_row, joining) = (excess, i);
                        }
                    }
                    #come_back
                    if leaving < k {
                        #leave
                    } else if joining < NC {
                        #join
                    } else {
                        let mut y = [0.0; NC];
                        for (&row, &l) in set.rows.iter().zip(&lambda).take(k) {
                            if let Some(v) = y.get_mut(row) {
                                *v = l;
                            }
                        }
                        self.z = z;
                        self.u = u;
                        self.cu = cu;
                        self.y = y;
                        return Ok(primal);
                    }
                }
                Err(Finish::Budget)
            }

            /// Room for row `j` of `set`, which depends on the rows before it (so the small
            /// system is singular), and the multipliers on the way. When `j` is joining, at
            /// the multipliers `path`, the step of a dual active-set method without a primal
            /// part: its multiplier grows, the others move along the dependence
            /// `c_j = sum_p alpha_p c_p` so that stationarity still holds, and the first to
            /// reach its bound's limit (zero, or a soft row's `w1`) gives way. With no such
            /// row the rows cannot all hold, and the finish gives up (`None`). Otherwise row
            /// `j` adds nothing the others do not say, and leaves.
            fn make_room(&self, set: Active, j: usize, path: Option<[Real; MAX_ACTIVE]> #beyond_mut_param) -> Option<(Active, Option<[Real; MAX_ACTIVE]>)> {
                let Some(mut mu) = path.filter(|_| j + 1 == set.len()) else {
                    return Some((set.without(j), None));
                };
                let j = if j < MAX_ACTIVE { j } else { MAX_ACTIVE };
                let alpha = dependence(&self.gram, j);
                let big = max_abs(alpha.iter().take(j));
                // Multipliers and rows signed so that each bound is `n_p'U <= b_p`, `mu_p >= 0`.
                let side = |upper: bool| if upper { 1.0 } else { -1.0 };
                let joined = side(set.upper.get(j).copied().unwrap_or(false));
                let (mut step, mut blocking) = (Real::INFINITY, j);
                #switch_init
                for p in 0..j {
                    #skip_p
                    let (r, m) = (joined * side(set.upper[p]) * alpha[p], side(set.upper[p]) * mu[p]);
                    if r > POLISH_TOL * big && m / r < step {
                        (step, blocking) = (m / r, p);
                        #unswitch
                    }
                    #block
                }
                if blocking == j {
                    return None;
                }
                for p in 0..j {
                    #skip_p
                    mu[p] -= step * joined * alpha[p];
                }
                if let Some(m) = mu.get_mut(j) {
                    *m += joined * step;
                }
                #room
            }

            #solve_doc
            fn solve_on(&mut self, set: &Active #beyond_param) -> Result<Answer, usize> {
                let k = set.len();
                for a in 0..k {
                    let row = set.rows[a];
                    if self.column_rows[a] == row {
                        continue;
                    }
                    // The rows before `a` have their columns in place, so a kept one is later.
                    if let Some(b) = (a + 1..MAX_ACTIVE).find(|&b| self.column_rows[b] == row) {
                        self.columns.swap(a, b);
                        self.column_rows.swap(a, b);
                        continue;
                    }
                    let column = &mut self.columns[a];
                    #column
                    self.column_rows[a] = row;
                }
                #no_rows
                // w = L^-1 q (or V'q), then the multipliers, then U = -L^-T (w + M_A lambda).
                let mut w = self.q;
                #half
                #fold
                let mut lambda = [0.0; MAX_ACTIVE];
                // Row a of the small system in its own scale: the size of its right-hand side's
                // terms, and its diagonal. The upper triangle keeps `M_A' M_A`, which the
                // in-place factor does not touch.
                let (mut size, mut diagonal) = ([0.0; MAX_ACTIVE], [0.0; MAX_ACTIVE]);
                for a in 0..k {
                    let ma = self.columns[a].as_flattened();
                    for c in 0..=a {
                        let s = dot(ma, self.columns[c].as_flattened());
                        self.gram[a][c] = s;
                        self.gram[c][a] = s;
                    }
                    let row = set.rows[a];
                    let at = if set.upper[a] { self.hi.get(row) } else { self.lo.get(row) };
                    let b = at.copied().unwrap_or(0.0);
                    lambda[a] = -b - dot(ma, w.as_flattened());
                    size[a] = abs(b) + abs_dot(ma, w.as_flattened());
                    diagonal[a] = self.gram[a][a];
                }
                #compliance
                solve_gram(&mut self.gram, &mut lambda, k)?;
                let floor = sign_floors(&self.gram, &lambda, &size, &diagonal, k);
                for a in 0..k {
                    let ma = self.columns[a].as_flattened();
                    for (t, m) in w.as_flattened_mut().iter_mut().zip(ma) {
                        *t += *m * lambda[a];
                    }
                }
                #back
                let mut u = [[0.0; NU]; HORIZON];
                for (v, t) in u.as_flattened_mut().iter_mut().zip(w.as_flattened()) {
                    *v = -*t;
                }
                #total
                Ok((u, lambda, floor))
            }
        }

        /// How far each multiplier of the small system's answer may be of the wrong sign and
        /// still count as zero: [`POLISH_TOL`] times the size of the terms of its own row (its
        /// right-hand side's, `size`, and its products `S_ac lambda_c`, from the copy of `S` in
        /// the upper triangle of `gram`), over its diagonal. Per row, because a floor scaled by
        /// the largest multiplier let a wrong-signed one pass on a row that hardly couples to it
        /// (a weight of 1e4 on one state hid a multiplier of 1.3e-5 of the wrong sign on an
        /// input of another, whose answer was then 2.5e-6 off).
        fn sign_floors(gram: &[[Real; MAX_ACTIVE]; MAX_ACTIVE], lambda: &[Real; MAX_ACTIVE], size: &[Real; MAX_ACTIVE], diagonal: &[Real; MAX_ACTIVE], k: usize) -> [Real; MAX_ACTIVE] {
            let mut floor = [0.0; MAX_ACTIVE];
            let k = if k < MAX_ACTIVE { k } else { MAX_ACTIVE };
            for a in 0..k {
                let mut terms = size[a] + abs(diagonal[a] * lambda[a]);
                for c in 0..k {
                    if c != a {
                        let s = if c > a { gram[a][c] } else { gram[c][a] };
                        terms += abs(s * lambda[c]);
                    }
                }
                floor[a] = POLISH_TOL * terms / diagonal[a];
            }
            floor
        }

        /// The step of a joining row (the last of `set`) from the multipliers `mu`, all of
        /// the right sign, toward `lambda`, the answer with the row at its bound: the first
        /// multiplier to reach its limit on the way (zero, or a soft row's `w1`) stops it
        /// there, its row leaves the set (or goes beyond its bound), and the multipliers at
        /// that point are returned to go on from. `None` when nothing stops it: `lambda`
        /// holds. A multiplier of the wrong sign by less than its `floor` counts as zero.
        fn partial_step(set: &mut Active, mu: &[Real; MAX_ACTIVE], lambda: &[Real; MAX_ACTIVE], floor: &[Real; MAX_ACTIVE] #beyond_mut_param) -> Option<[Real; MAX_ACTIVE]> {
            let k = set.len();
            let (mut step, mut blocking): (Real, usize) = (1.0, k);
            #switch_init
            for a in 0..k.saturating_sub(1) {
                #skip_a
                let side = if set.upper[a] { 1.0 } else { -1.0 };
                let (from, to) = (side * mu[a], side * lambda[a]);
                if to < -floor[a] {
                    let t = if from > 0.0 { from / (from - to) } else { 0.0 };
                    if t < step {
                        (step, blocking) = (t, a);
                        #unswitch
                    }
                }
                #over_path
            }
            if blocking >= k {
                return None;
            }
            let mut at = [0.0; MAX_ACTIVE];
            for a in 0..k {
                at[a] = mu[a] + step * (lambda[a] - mu[a]);
            }
            #stop
        }

        /// `x` without its entry `a`, the later ones moved up: the rows of an [`Active`] set
        /// and the multipliers that go with them.
        fn without_entry<T: Copy + Default>(x: &[T; MAX_ACTIVE], a: usize) -> [T; MAX_ACTIVE] {
            let mut rest = [T::default(); MAX_ACTIVE];
            for (r, (_, &v)) in rest.iter_mut().zip(x.iter().enumerate().filter(|&(b, _)| b != a)) {
                *r = v;
            }
            rest
        }

        /// The rows `side` puts at a bound (`1` upper, `-1` lower), `None` when they are more
        /// than [`MAX_ACTIVE`], and their fingerprint: equal guesses give equal fingerprints,
        /// and a rare collision of two different ones only skips one attempt.
        fn guess_by(side: impl Fn(usize) -> i8) -> (u64, Option<Active>) {
            let mut h: u64 = 0xcbf2_9ce4_8422_2325;
            let (mut set, mut fits) = (Active::EMPTY, true);
            for i in 0..NC {
                let side = side(i);
                if side != 0 {
                    h = (h ^ (2 * i as u64 + u64::from(side > 0))).wrapping_mul(0x0100_0000_01b3);
                    fits &= set.push(i, side > 0);
                }
            }
            (h, fits.then_some(set))
        }

        /// A set of rows taken as active, each at its upper or lower bound.
        #[derive(Clone, Copy, Debug)]
        struct Active {
            /// The rows, the first `k` in use.
            rows: [usize; MAX_ACTIVE],
            /// Whether each is at its upper bound.
            upper: [bool; MAX_ACTIVE],
            /// Rows in use.
            k: usize,
        }

        impl Active {
            /// No row.
            const EMPTY: Active = Active {
                rows: [0; MAX_ACTIVE],
                upper: [false; MAX_ACTIVE],
                k: 0,
            };

            /// Rows in use, provably at most `MAX_ACTIVE`.
            fn len(&self) -> usize {
                if self.k < MAX_ACTIVE { self.k } else { MAX_ACTIVE }
            }

            /// Adds `row`; false when the set is full.
            fn push(&mut self, row: usize, upper: bool) -> bool {
                // `get_mut`, not indexing: the optimiser then proves this panic-free.
                match (self.rows.get_mut(self.k), self.upper.get_mut(self.k)) {
                    (Some(r), Some(u)) => {
                        *r = row;
                        *u = upper;
                        self.k += 1;
                        true
                    }
                    _ => false,
                }
            }

            /// The set without its `a`-th row.
            fn without(&self, a: usize) -> Active {
                let k = self.len();
                Active {
                    rows: without_entry(&self.rows, a),
                    upper: without_entry(&self.upper, a),
                    k: if a < k { k - 1 } else { k },
                }
            }

            /// Whether `row` is in the set.
            fn contains(&self, row: usize) -> bool {
                self.rows.iter().take(self.len()).any(|&r| r == row)
            }
        }

        #algebra
        #sweeps
    })
}

#[cfg(test)]
mod tests {
    //! The finish's guess and small solve, compiled as ordinary code against nalgebra.

    use nalgebra::{DMatrix, DVector};

    mod algebra {
        #![allow(dead_code, reason = "only the algebra is exercised")]
        pub type Real = f64;
        pub const MAX_ACTIVE: usize = 4;
        include!("runtime/scalar.rs");
        include!("runtime/exact.rs");
        pub fn side(z: Real, w: Real, lo: Real, hi: Real) -> i8 {
            side_of(z, w, lo, hi)
        }
        pub fn gram(
            s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE],
            b: &mut [Real; MAX_ACTIVE],
            k: usize,
        ) -> Result<(), usize> {
            solve_gram(s, b, k)
        }
        pub fn dependence_of(s: &[[Real; MAX_ACTIVE]; MAX_ACTIVE], j: usize) -> [Real; MAX_ACTIVE] {
            dependence(s, j)
        }
    }

    #[test]
    fn the_guess_reads_the_clamp_of_the_z_step() {
        // z = clamp(C U + y_old / rho) and y = rho (C U + y_old / rho - z): a row clamped at a
        // bound has y of the bound's sign, an unclamped one y = 0.
        assert_eq!(algebra::side(-1.0, -0.5, -1.0, 1.0), -1);
        assert_eq!(algebra::side(1.0, 0.5, -1.0, 1.0), 1);
        assert_eq!(algebra::side(0.3, 0.0, -1.0, 1.0), 0);
        assert_eq!(
            algebra::side(-1.0, 0.0, -1.0, 1.0),
            0,
            "at the bound, no pull"
        );
        assert_eq!(algebra::side(2.0, 0.5, -1.0, 2.0), 1, "an equality row");
        assert_eq!(algebra::side(2.0, -0.5, 2.0, 2.0), -1);
        assert_eq!(
            algebra::side(5.0, 1e300, f64::NEG_INFINITY, f64::INFINITY),
            0
        );
        assert_eq!(
            algebra::side(5.0, -1e300, f64::NEG_INFINITY, f64::INFINITY),
            0
        );
    }

    #[test]
    fn the_small_system_is_solved_and_a_dependent_row_is_named_with_its_dependence() {
        let mut rng = crate::testing::Lcg(7);
        let m = DMatrix::from_fn(3, 3, |_, _| rng.uniform(-1.0, 1.0));
        let s = &m * m.transpose() + DMatrix::identity(3, 3);
        let mut gram = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                gram[i][j] = s[(i, j)];
            }
        }
        let mut b = [1.0, -2.0, 0.5, 99.0];
        assert_eq!(algebra::gram(&mut gram, &mut b, 3), Ok(()));
        let want = s
            .cholesky()
            .unwrap()
            .solve(&DVector::from_vec(vec![1.0, -2.0, 0.5]));
        for i in 0..3 {
            assert!((b[i] - want[i]).abs() < 1e-12);
        }
        assert_eq!(b[3], 99.0, "rows past k untouched");
        // Columns e1, e2, e1 + e2: M_A' M_A is singular, and the third row is the one that
        // depends on those before it.
        let mut gram = [
            [1.0, 0.0, 1.0, 0.0],
            [0.0, 1.0, 1.0, 0.0],
            [1.0, 1.0, 2.0, 0.0],
            [0.0; 4],
        ];
        assert_eq!(algebra::gram(&mut gram, &mut [1.0; 4], 3), Err(2));
        assert_eq!(algebra::dependence_of(&gram, 2), [1.0, 1.0, 0.0, 0.0]);
        // A dependence on a scaled, non-orthogonal pair: m = (1, 0), (1, 2), 3 (1, 0) - (1, 2).
        let cols = [[1.0, 0.0], [1.0, 2.0], [2.0, -2.0]];
        let mut gram = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                gram[i][j] = cols[i][0] * cols[j][0] + cols[i][1] * cols[j][1];
            }
        }
        assert_eq!(algebra::gram(&mut gram, &mut [1.0; 4], 3), Err(2));
        let alpha = algebra::dependence_of(&gram, 2);
        assert!(
            (alpha[0] - 3.0).abs() < 1e-12 && (alpha[1] + 1.0).abs() < 1e-12,
            "{alpha:?}"
        );
    }

    #[test]
    fn polish_false_leaves_the_finish_out() {
        let toml = "horizon = 5\n[model]\nA = [[1.0, 0.1], [0.0, 1.0]]\nB = [[0.0], [0.1]]\n\
                    [cost]\nQ = [1.0, 1.0]\nR = [0.1]\n[constraints]\nu_min = [-1.0]\n\
                    u_max = [1.0]\n";
        let off = format!("{toml}[solver]\npolish = false\n");
        let (with, without) = (
            crate::emit_source(toml, "t.toml").unwrap(),
            crate::emit_source(&off, "t.toml").unwrap(),
        );
        for item in [
            "static POLISH_FACTOR",
            "static POLISH_INVERSE",
            "fn polish(",
            "pub polish: bool",
            "MAX_ACTIVE",
        ] {
            assert!(with.contains(item), "{item}");
            assert!(!without.contains(item), "{item}");
        }
        assert!(
            without.contains("pub polished: bool"),
            "the Info field stays"
        );
        let (p_on, p_off) = (
            crate::prepare(toml, "t.toml").unwrap(),
            crate::prepare(&off, "t.toml").unwrap(),
        );
        let (c_on, c_off) = (crate::emit::costs(&p_on), crate::emit::costs(&p_off));
        let finish = c_on.polish.unwrap();
        assert!(c_off.polish.is_none());
        // 5 variables: a factor of 15 numbers and an inverse of 25; room for 6 rows (a full set
        // and one that joins it): 6 columns of 5, a 6 x 6 system and the 6 columns' rows; 4
        // repairs per row.
        assert_eq!(
            (
                finish.table_bytes,
                finish.workspace_bytes,
                finish.max_active,
                finish.repairs
            ),
            (320, 576, 6, 24)
        );
        assert_eq!(c_on.table_bytes - c_off.table_bytes, finish.table_bytes);
        assert!(c_on.solver_bytes >= c_off.solver_bytes + finish.workspace_bytes);
        let summary = crate::summary::Summary::of(&p_off).to_string();
        assert!(summary.contains("exact finish      off"), "{summary}");
    }
}
