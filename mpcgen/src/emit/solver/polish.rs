//! The exact finish (polish): on ADMM's guess of the active rows, one equality-constrained
//! solve gives the QP's exact solution, kept only when it passes the KKT check; a guess that
//! fails is repaired one row at a time by the steps of a dual active-set method.
//!
//! The algorithm is plain Rust in `algebra/runtime/finish.rs`, the same in every solver and
//! tested as ordinary code (`walk`); this file emits what differs by problem: the constants, the
//! kernels the walk calls (a row's column `L^-1 c_i`, the sweeps or the eigenbasis products,
//! the unconstrained answer from a dense `(2H)^-1` where it pays, and with it the rows'
//! directions `(2H)^-1 c_i`), the tables, the workspace fields and the calls from `solve`.

use proc_macro2::TokenStream;
use quote::quote;

use crate::emit::algebra::kkt;
use crate::emit::algebra::runtime;
use crate::emit::literal;
use crate::emit::part::{Field, Table, Ty, Values};
use crate::emit::plan::{Exact, Kkt, Plan, REPAIRS_PER_ROW};
use crate::validate::Scalar;

/// Iterations the guess must stay the same before it is tried ahead of convergence.
const STABLE_ITERATIONS: u32 = 3;

/// The relative tolerance of the KKT check in the solver's scalar type.
pub(in crate::emit) fn tolerance(scalar: Scalar) -> f64 {
    match scalar {
        Scalar::F64 => 1e-9,
        Scalar::F32 => 1e-4,
    }
}

/// The solver's workspace for the finish.
#[rustfmt::skip]
pub(in crate::emit) fn fields(plan: &Plan) -> Vec<Field> {
    if plan.exact.is_none() {
        return Vec::new();
    }
    vec![Field::new("workspace", Ty::Workspace, "What the exact finish keeps from one repair, and one solve, to the next.")]
}

/// The rows whose columns the factor's finish tabulates ([`tables`]; the eigenbasis's forms
/// them all): every row where the feedback mixes the stages, else every row but the inputs'
/// (the first `NV`), whose columns come from a unit vector.
pub(in crate::emit) fn table_rows(plan: &Plan) -> std::ops::Range<usize> {
    let rows = plan.condensed.n_rows();
    match plan.gain {
        Some(_) => 0..rows,
        None => plan.condensed.n_vars.min(rows)..rows,
    }
}

/// Most variables for which the factor's finish tabulates the input rows' columns `L^-1 e_i`
/// (`POLISH_UNIT_COLUMNS`, `n (n + 1) / 2` numbers: 25.9 kB at 80 variables, 37.2 kB at 96).
/// Formed by a sweep from entry `i`, a column costs `(n - i)^2 / 2` multiply-adds, read from
/// the table `n - i` copies: on the quadcopter's cold walks at N = 20 (80 variables), whose
/// rows joining are inputs, the sweeps were a fifth of the walk's instructions.
pub(in crate::emit) const MAX_UNIT_COLUMN_VARIABLES: usize = 96;

/// Whether a factor's finish for `plan` tabulates the input rows' columns: where they are unit
/// vectors (no feedback), the table is at most [`MAX_UNIT_COLUMN_VARIABLES`] wide, and the
/// scalar is `f64`, in which the table holds the bits the sweep forms (an `f32` literal read
/// from the `f64` one could round twice).
pub(in crate::emit) fn keeps_unit_columns(plan: &Plan) -> bool {
    plan.gain.is_none()
        && plan.condensed.n_vars <= MAX_UNIT_COLUMN_VARIABLES
        && plan.problem.settings.scalar == Scalar::F64
}

/// `POLISH_ROW_SCALE`, the rows' scales, then (none through the eigenbasis) `POLISH_COLUMNS`,
/// the rows' columns, `POLISH_FACTOR`, the packed `L` of `2H`, and where kept,
/// `POLISH_UNIT_COLUMNS`, the input rows' columns, `POLISH_DIRECTIONS`, the tabulated rows'
/// directions, and `POLISH_INVERSE`, `(2H)^-1`.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    let Some(exact) = &plan.exact else {
        return Vec::new();
    };
    let mut tables = vec![Table {
        name: "POLISH_ROW_SCALE",
        doc: "Per row `i` of `C`, `1 / sqrt(c_i'(2H)^-1 c_i)`: the walk measures how far a row \
              is outside its bounds in these units, so that the row to join is the one whose \
              dual step gains most, whatever the units of its bound.",
        public: false,
        ty: quote!([Real; NC]),
        values: Values::Long(exact.row_scales.to_vec()),
        bounds: false,
    }];
    let Some((l, inverse)) = exact.factor else {
        return tables;
    };
    let rows = table_rows(plan);
    let table_of = |vectors: &[nalgebra::DVector<f64>]| {
        let count = proc_macro2::Literal::usize_unsuffixed(rows.len());
        let values = vectors[rows.clone()]
            .iter()
            .map(|v| v.iter().copied().collect())
            .collect();
        (quote!([[Real; NV]; #count]), Values::Rows(values))
    };
    let (ty, values) = table_of(exact.columns);
    tables.push(Table {
        name: "POLISH_COLUMNS",
        doc: "The exact finish's column `L^-1 c_i` of each tabulated row `i` of `C`, computed \
              offline in f64: every row where feedback mixes the stages, else the rows from `NV` \
              on (an input row's `c_i` is a unit vector, whose column is `POLISH_UNIT_COLUMNS`'s \
              or a sweep of its own).",
        public: false,
        ty,
        values,
        bounds: false,
    });
    if keeps_directions(exact) {
        let (ty, values) = table_of(exact.directions);
        tables.push(Table {
            name: "POLISH_DIRECTIONS",
            doc: "The direction `(2H)^-1 c_i = L^-T m_i` of each row of `POLISH_COLUMNS`, computed \
                  offline in f64 (an input row's, without feedback, is its row of \
                  `POLISH_INVERSE`): a repair's answer is then the free answer minus the active \
                  rows' directions times their multipliers, with no sweep back.",
            public: false,
            ty,
            values,
            bounds: false,
        });
    }
    let packed = kkt::packed_factor(l);
    tables.push(Table {
        name: "POLISH_FACTOR",
        doc: "The Cholesky factor `L` of `2H` for the exact finish's columns, packed as \
              `FACTORS` are: the lower triangle by columns, each column starting with the \
              reciprocal of its diagonal entry.",
        public: false,
        ty: quote!([Real; PACKED]),
        values: Values::Long(packed.clone()),
        bounds: false,
    });
    if keeps_unit_columns(plan) {
        let n = plan.condensed.n_vars;
        tables.push(Table {
            name: "POLISH_UNIT_COLUMNS",
            doc: "The column `L^-1 e_i` of each input row `i`, packed as `POLISH_FACTOR` is: its \
                  entries from `i` on (those above are zero), computed offline by the operations \
                  of `forward_sweep_from`, so that a column read here is the one the sweep would \
                  form, to the bit.",
            public: false,
            ty: quote!([Real; PACKED]),
            values: Values::Long(kkt::unit_columns(&packed, n)),
            bounds: false,
        });
    }
    if let Some((answer, _)) = plan.free_answer() {
        tables.push(Table {
            name: "POLISH_FREE",
            doc: "The answer without active rows, `-(2H)^-1 q`, one row per decision variable over \
                  the data `free_answer` gathers: `q`'s map through the inverse, computed offline \
                  in f64. With it a set the rows' directions answer takes no sweep.",
            public: false,
            ty: {
                let width = Plan::int(answer.ncols());
                quote!([[Real; #width]; NV])
            },
            values: Values::Rows(
                answer
                    .row_iter()
                    .map(|r| r.iter().copied().collect())
                    .collect(),
            ),
            bounds: false,
        });
    }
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

/// The free answer `-(2H)^-1 q` from `POLISH_FREE` and this solve's data, an expression over
/// `x0` and the solver's fields; `None` where the setup keeps no such table.
fn free_answer(plan: &Plan) -> Option<TokenStream> {
    let (_, answer_data) = plan.free_answer()?;
    let access = super::data::Access::of(plan);
    let data = super::setup::gather(plan, &access, quote!(data), answer_data);
    Some(quote! {{
        #data
        let mut free = [[0.0; NU]; HORIZON];
        for k in 0..HORIZON {
            for j in 0..NU {
                free[k][j] = table_dot(&POLISH_FREE[k * NU + j], &data);
            }
        }
        free
    }})
}

/// Numbers of [`tables`].
pub(in crate::emit) fn numbers(plan: &Plan) -> usize {
    tables(plan).iter().map(Table::len).sum()
}

/// The statements `solve` runs once the iterate is set up, and in its loop after each finite
/// iteration. Every solve is tried at once on the shifted guess: after a warm start it is
/// usually the new active set in a closed loop; after a cold one every multiplier is zero, so
/// it is the empty set, whose answer is the unconstrained minimum, where a dual active-set
/// method starts and the repairs walk on from. Either way, when that passes, no ADMM iteration
/// runs (on the quadcopter the cold medians fell from 2.5-31 µs to those of warm solves).
pub(in crate::emit) fn calls(plan: &Plan) -> (TokenStream, TokenStream) {
    if plan.exact.is_none() {
        return (
            quote! {
                let polished = false;
                let finish = Finish::LeftOut;
                let finish_work = 0;
                let repairs = 0;
            },
            quote!(),
        );
    }
    let inv_rho = super::penalty::inv_rho(plan);
    // Not a let chain: the generated code must build in crates of any edition.
    let attempt = |guess: TokenStream, now: TokenStream, then: TokenStream| {
        quote! {
            let (print, set) = #guess;
            if polishing.due(print, #now) {
                let mut left = FINISH_WORK_LIMIT;
                let answer = set.ok_or(Finish::NoRoom).and_then(|s| self.polish(x0, s, &mut left, &mut repairs));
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
                    Err(Finish::Infeasible) => {
                        finish = Finish::Infeasible;
                        status = Status::PrimalInfeasible;
                        #then
                    }
                    Err(why) => finish = why,
                }
            }
        }
    };
    let (first, later) = (
        attempt(
            quote!(shifted_guess(&self.y, &self.lo, &self.hi)),
            quote!(true),
            quote!(),
        ),
        attempt(
            quote!(iterate_guess(&self.z, &self.y, #inv_rho, &self.lo, &self.hi)),
            quote!(converged || iterations == self.settings.max_iter),
            quote!(break;),
        ),
    );
    (
        quote! {
            let mut polished = false;
            let mut finish = if self.settings.polish { Finish::NotTried } else { Finish::Off };
            let mut finish_work = 0;
            let mut repairs = 0;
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

/// The constants, the problem's kernels and `Solver::polish`, over the walk of
/// `algebra/runtime/finish.rs`.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let Some(exact) = &plan.exact else {
        return quote!();
    };
    let max_active = Plan::int(exact.max_active);
    let tol = plan.lits.real(tolerance(plan.problem.settings.scalar));
    let repairs = Plan::int(exact.repairs);
    let sized = Plan::int(exact.sized);
    let per_row = Plan::int(REPAIRS_PER_ROW);
    let stable = proc_macro2::Literal::u32_unsuffixed(STABLE_ITERATIONS);
    let soft = plan.soft.is_some();
    let direct = keeps_directions(exact);
    // The rows before the tabulated ones are the input rows, unit vectors (no feedback).
    let inverse_rows = Plan::int(if direct { table_rows(plan).start } else { 0 });
    let mut walk = runtime::exact();
    walk.extend(runtime::finish());
    // Unrolled KKT solves leave the packed sweeps to the finish.
    let sweeps = match plan.kkt {
        Kkt::Unrolled => kkt::packed_sweeps(),
        Kkt::Packed | Kkt::Eigen => quote!(),
    };
    let kernels = kernels(plan, exact);
    let (free_answer, free) = match free_answer(plan) {
        Some(answer) => (quote!(let free = #answer;), quote!(Some(&free))),
        None => (quote!(), quote!(None)),
    };
    quote! {
        /// Most rows the exact finish takes as active; a guess with more is not tried.
        const MAX_ACTIVE: usize = #max_active;

        /// Relative tolerance of the exact finish's KKT check.
        const POLISH_TOL: Real = #tol;

        /// Iterations the active-set guess must stay the same before the finish tries it
        /// ahead of ADMM's own convergence.
        const POLISH_STABLE: u32 = #stable;

        /// Repairs of a guess the finish tries before it gives up (see [`Finisher::polish`]).
        const POLISH_REPAIRS: usize = #repairs;

        /// The rows the work of one attempt is sized for: 24, or every row the QP can hold
        /// where that is fewer.
        const POLISH_SIZED: usize = #sized;

        /// Whether some rows are soft, so that the finish tracks which are beyond their
        /// bounds.
        const SOFT_FINISH: bool = #soft;

        /// Whether every row's direction `(2H)^-1 c_i` is kept (see `polish_direction`), so
        /// that a repair's answer needs no sweep back.
        const POLISH_DIRECT: bool = #direct;

        /// The rows whose directions are rows of the dense inverse: `0..INVERSE_ROWS`.
        const INVERSE_ROWS: usize = #inverse_rows;

        /// The most multiply-adds one attempt of the exact finish spends, by the cost model
        /// of `repair_work`: what a walk of `4 POLISH_SIZED + 1` repairs on `POLISH_SIZED` rows
        /// that keep nothing can, so that more room (`solver.max_active`) never makes an
        /// attempt that fails slower than that. Each repair is charged the work it did, and
        /// one that what is left would not cover if it kept nothing ends the attempt
        /// [`Finish::Budget`]; with room for at most `POLISH_SIZED` rows the repairs run out
        /// first. A solve makes at most one
        /// attempt before its first iteration and one per iteration; [`Info::finish_work`] says
        /// what they spent.
        pub const FINISH_WORK_LIMIT: u64 = (#per_row * POLISH_SIZED as u64 + 1) * repair_work(POLISH_SIZED);

        impl Solver {
            /// The exact finish on the guess `set` from `x0` (see [`Finisher::polish`]):
            /// `||C U - z||^2` of the polished answer, which then replaces the iterate. Where the
            /// walk finds the QP infeasible, its proof is held to the test ADMM's must pass: if
            /// it passes, the walk's plan replaces `U` and the answer is [`Finish::Infeasible`],
            /// else [`Finish::Refused`].
            fn polish(&mut self, x0: &[Real; NX], set: Active, left: &mut u64, repairs: &mut u32) -> Result<Real, Finish> {
                let mut conflict = None;
                #free_answer
                let answer = Finisher {
                    work: &mut self.workspace,
                    q: &self.q,
                    free: #free,
                    lo: &self.lo,
                    hi: &self.hi,
                    u: &mut self.u,
                    z: &mut self.z,
                    cu: &mut self.cu,
                    y: &mut self.y,
                    conflict: &mut conflict,
                }
                .polish(set, left, repairs);
                match (answer, conflict) {
                    (Err(Finish::Infeasible), Some(found)) if self.certifies(x0, found.ray, None) => {
                        self.u = found.plan;
                        Err(Finish::Infeasible)
                    }
                    (Err(Finish::Infeasible), _) => Err(Finish::Refused),
                    (answer, _) => answer,
                }
            }
        }

        #kernels
        #walk
        #sweeps
    }
}

/// Whether the finish keeps every row's direction `(2H)^-1 c_i`: where the ladder stage kept
/// the dense inverse (few variables, so the tables stay small). On the quadcopter's cold
/// walks the sweep back that they save was a quarter of each repair.
fn keeps_directions(exact: &Exact) -> bool {
    !exact.directions.is_empty()
}

/// The problem's side of the finish, behind the signatures `algebra/runtime/finish.rs` calls.
fn kernels(plan: &Plan, exact: &Exact) -> TokenStream {
    let (half, back, m_a, back_is) = match exact.factor {
        Some(_) => (
            quote!(forward_sweep(&POLISH_FACTOR, w.as_flattened_mut());),
            quote!(backward_sweep(&POLISH_FACTOR, w.as_flattened_mut());),
            "L^-1",
            "L^-T",
        ),
        None => (
            quote!(to_basis(w.as_flattened_mut());),
            quote!(from_basis(w.as_flattened_mut());),
            "V'",
            "V",
        ),
    };
    let column = column_kernel(plan, exact);
    // The answer without active rows from the dense inverse, where the ladder stage kept it.
    let (q, unconstrained) = match exact.factor {
        Some((_, Some(_))) => (
            quote!(q),
            quote! {
                let mut u = [[0.0; NU]; HORIZON];
                rows_dot(&POLISH_INVERSE, q.as_flattened(), u.as_flattened_mut());
                for v in u.as_flattened_mut() {
                    *v = -*v;
                }
                Some(u)
            },
        ),
        _ => (quote!(_), quote!(None)),
    };
    let direction = direction_kernel(plan, exact);
    let all_hard = match plan.soft {
        Some(_) => quote!(),
        None => quote! {
            /// `(w1, 2 w2)` of row `i`: every row is hard (`w1` infinite).
            #[inline(always)]
            fn soft_weights(_: usize) -> (Real, Real) {
                (Real::INFINITY, 0.0)
            }
        },
    };
    let docs = [
        format!("`w <- {m_a} c_i`: the exact finish's column of constraint row `row`."),
        format!("`w <- {m_a} w`."),
        format!("`w <- {back_is} w`."),
    ]
    .map(|d| literal::attrs(&d));
    let [column_doc, half_doc, back_doc] = docs;
    quote! {
        #column_doc
        #[inline(always)]
        fn polish_column(row: usize, w: &mut [[Real; NU]; HORIZON]) {
            #column
        }

        #half_doc
        #[inline(always)]
        fn polish_half(w: &mut [[Real; NU]; HORIZON]) {
            #half
        }

        #back_doc
        #[inline(always)]
        fn polish_back(w: &mut [[Real; NU]; HORIZON]) {
            #back
        }

        /// `-(2H)^-1 q` in one dense product, where the exact finish keeps the inverse.
        #[inline(always)]
        fn polish_unconstrained(#q: &[[Real; NU]; HORIZON]) -> Option<[[Real; NU]; HORIZON]> {
            #unconstrained
        }

        /// The scale of row `i`'s violation, from [`POLISH_ROW_SCALE`].
        #[inline(always)]
        fn row_scale(i: usize) -> Real {
            POLISH_ROW_SCALE.get(i).copied().unwrap_or(1.0)
        }

        #direction

        #all_hard
    }
}

/// The body of `polish_column`: `M_A`'s column `L^-1 c_i` (`V'c_i` through the eigenbasis) of
/// row `row`.
fn column_kernel(plan: &Plan, exact: &Exact) -> TokenStream {
    // The row's `c_i = C' e_i` in the decision variable: an input row is a unit vector, unless
    // the feedback mixes the stages.
    let unit = quote! {
        let mut e = [0.0; NC];
        if let Some(v) = e.get_mut(row) {
            *v = 1.0;
        }
    };
    // A tabulated column ([`tables`]): the row's `c_i`, from the prediction's adjoint, and a
    // sweep were most of a repair on the state and output rows.
    let slot = match table_rows(plan).start {
        0 => quote!(row),
        _ => quote!(row - NV),
    };
    let tabulated = quote! {
        if let Some(m) = POLISH_COLUMNS.get(#slot) {
            w.as_flattened_mut().copy_from_slice(m);
        }
    };
    // An input row without feedback is a unit vector `e_i`: its `L^-1 e_i` is read from
    // `POLISH_UNIT_COLUMNS` where kept, else a sweep from entry `i` on; its `V'e_i` is row `i` of
    // `V`. Through the eigenbasis every other column is formed here, as a table of them would
    // outweigh the basis.
    match (plan.gain.is_some(), exact.factor.is_some()) {
        (true, true) => tabulated,
        (false, true) if keeps_unit_columns(plan) => quote! {
            if row < NV {
                *w = [[0.0; NU]; HORIZON];
                let start = packed_start(row);
                let column = POLISH_UNIT_COLUMNS.get(start..start + (NV - row));
                if let (Some(m), Some(t)) = (column, w.as_flattened_mut().get_mut(row..)) {
                    t.copy_from_slice(m);
                }
            } else {
                #tabulated
            }
        },
        (false, true) => quote! {
            if row < NV {
                *w = [[0.0; NU]; HORIZON];
                if let Some(v) = w.as_flattened_mut().get_mut(row) {
                    *v = 1.0;
                }
                forward_sweep_from(&POLISH_FACTOR, w.as_flattened_mut(), row);
            } else {
                #tabulated
            }
        },
        (true, false) => quote! {
            #unit
            ct_mul(&e, w);
            tt_mul(w);
            polish_half(w);
        },
        (false, false) => quote! {
            if row < NV {
                for (c, v) in w.as_flattened_mut().iter_mut().zip(BASIS.iter()) {
                    *c = v.get(row).copied().unwrap_or(0.0);
                }
            } else {
                #unit
                ct_mul(&e, w);
                polish_half(w);
            }
        },
    }
}

/// `polish_direction`: where kept, a row's direction `(2H)^-1 c_i` (see [`keeps_directions`]).
fn direction_kernel(plan: &Plan, exact: &Exact) -> TokenStream {
    match (keeps_directions(exact), table_rows(plan).start) {
        (false, _) => quote! {
            /// No row's direction is kept: every answer goes back through the sweep.
            #[inline(always)]
            fn polish_direction(_: usize) -> Option<&'static [Real; NV]> {
                None
            }
        },
        (true, 0) => quote! {
            /// Row `row`'s direction `(2H)^-1 c_i`, tabulated.
            #[inline(always)]
            fn polish_direction(row: usize) -> Option<&'static [Real; NV]> {
                POLISH_DIRECTIONS.get(row)
            }
        },
        (true, _) => quote! {
            /// Row `row`'s direction `(2H)^-1 c_i`: an input row's `c_i` is a unit vector, so
            /// its direction is its row of the dense inverse; the others' are tabulated.
            #[inline(always)]
            fn polish_direction(row: usize) -> Option<&'static [Real; NV]> {
                match row.checked_sub(NV) {
                    None => POLISH_INVERSE.get(row),
                    Some(slot) => POLISH_DIRECTIONS.get(slot),
                }
            }
        },
    }
}

#[cfg(test)]
mod walk;

#[cfg(test)]
mod tests {
    //! The finish's guess and small solve, compiled as ordinary code against nalgebra.

    use nalgebra::{DMatrix, DVector};

    /// The small system's kernels in a module `$name` with room for `$room` rows.
    macro_rules! small_system {
        ($name:ident, $room:literal) => {
            mod $name {
                #![allow(dead_code, reason = "only the algebra is exercised")]
                pub type Real = f64;
                pub const MAX_ACTIVE: usize = $room;
                pub const NV: usize = $room;
                include!("../algebra/runtime/scalar.rs");
                include!("../algebra/runtime/dot.rs");
                include!("../algebra/runtime/exact.rs");
                pub fn size(a: &[Real], b: &[Real]) -> Real {
                    abs_dot(a, b)
                }
                pub fn side(z: Real, w: Real, lo: Real, hi: Real) -> i8 {
                    side_of(z, w, lo, hi)
                }
                pub fn gram(
                    s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE],
                    b: &mut [Real; MAX_ACTIVE],
                    k: usize,
                ) -> Result<(), usize> {
                    factor_rows(s, 0, k)?;
                    substitute(s, b, k);
                    Ok(())
                }
                pub fn factor_from(
                    s: &mut [[Real; MAX_ACTIVE]; MAX_ACTIVE],
                    from: usize,
                    k: usize,
                ) -> Result<(), usize> {
                    factor_rows(s, from, k)
                }
                pub fn dependence_of(
                    s: &[[Real; MAX_ACTIVE]; MAX_ACTIVE],
                    j: usize,
                ) -> [Real; MAX_ACTIVE] {
                    dependence(s, j)
                }
                pub fn sum_of(t: &mut [Real], terms: &[(Vec<Real>, Real)]) {
                    add_terms(t, terms.iter().map(|(x, s)| (x.as_slice(), *s)));
                }
            }
        };
    }

    small_system!(algebra, 4);
    // Room for passes of four entries, then two, then one.
    small_system!(wide, 11);

    /// The size of a product's terms is `sum |a_i| |b_i|` at every length about the chunks of
    /// four.
    #[test]
    fn the_size_of_a_product_is_the_sum_of_its_terms_magnitudes() {
        let mut rng = crate::testing::Lcg(17);
        for n in 0..=13 {
            let a: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let b: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let size = algebra::size(&a, &b);
            let exact: f64 = a.iter().zip(&b).map(|(x, y)| (x * y).abs()).sum();
            assert!((size - exact).abs() <= 1e-14 * exact.max(1.0), "n = {n}");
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

    /// Two entries taken out per pass give the answer of one per pass to the bit, for every
    /// size, odd and even, and leave the entries past `k` alone.
    #[test]
    fn four_terms_per_pass_are_one_pass_per_term_to_the_bit() {
        let mut rng = crate::testing::Lcg(29);
        for trial in 0..20 {
            for count in 0..=9 {
                let t0: Vec<f64> = (0..7).map(|_| rng.uniform(-5.0, 5.0)).collect();
                let terms: Vec<(Vec<f64>, f64)> = (0..count)
                    .map(|_| {
                        let x = (0..7).map(|_| rng.uniform(-1.0, 1.0)).collect();
                        (x, rng.uniform(-1e3, 1e3))
                    })
                    .collect();
                let mut want = t0.clone();
                for (x, s) in &terms {
                    for (v, a) in want.iter_mut().zip(x) {
                        *v += a * s;
                    }
                }
                let mut got = t0;
                algebra::sum_of(&mut got, &terms);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "trial {trial}, {count} terms");
            }
        }
    }

    #[test]
    fn the_substitution_by_several_entries_is_the_one_entry_per_pass_answer_to_the_bit() {
        const W: usize = wide::MAX_ACTIVE;
        let mut rng = crate::testing::Lcg(23);
        for trial in 0..50 {
            let m = DMatrix::from_fn(W, W + 3, |_, _| rng.uniform(-1.0, 1.0));
            let s = &m * m.transpose() + DMatrix::identity(W, W) * 1e-3;
            let b0: [f64; W] = std::array::from_fn(|_| rng.uniform(-5.0, 5.0));
            for k in 0..=W {
                let mut whole = [[0.0; W]; W];
                for i in 0..W {
                    for j in 0..W {
                        whole[i][j] = s[(i, j)];
                    }
                }
                // The reference runs on the factor that `gram` forms before it substitutes.
                let mut f = whole;
                assert_eq!(wide::factor_from(&mut f, 0, k), Ok(()));
                let mut want = b0;
                for j in 0..k {
                    for i in j + 1..k {
                        want[i] -= f[i][j] * want[j];
                    }
                }
                for j in 0..k {
                    want[j] /= f[j][j];
                }
                for j in (0..k).rev() {
                    for t in 0..j {
                        want[t] -= f[j][t] * want[j];
                    }
                }
                let mut got = b0;
                assert_eq!(wide::gram(&mut whole, &mut got, k), Ok(()));
                assert_eq!(
                    got.map(f64::to_bits),
                    want.map(f64::to_bits),
                    "trial {trial}, k = {k}"
                );
            }
        }
    }

    #[test]
    fn a_factor_extended_row_by_row_is_the_factor_computed_anew() {
        let mut rng = crate::testing::Lcg(11);
        let m = DMatrix::from_fn(4, 6, |_, _| rng.uniform(-1.0, 1.0));
        let s = &m * m.transpose();
        let mut whole = [[0.0; 4]; 4];
        for i in 0..4 {
            for j in 0..4 {
                whole[i][j] = s[(i, j)];
            }
        }
        let mut grown = whole;
        assert_eq!(algebra::factor_from(&mut whole, 0, 4), Ok(()));
        for k in 1..=4 {
            assert_eq!(algebra::factor_from(&mut grown, k - 1, k), Ok(()));
        }
        assert_eq!(whole, grown);
    }

    /// The input rows' columns are a table in f64 without feedback up to
    /// [`super::MAX_UNIT_COLUMN_VARIABLES`] variables, and a sweep of their own everywhere else.
    #[test]
    fn the_input_rows_columns_are_a_table_only_where_kept() {
        let file = |horizon: usize, solver: &str| {
            format!(
                "horizon = {horizon}\n[model]\nA = [[0.5, 0.1], [0.0, 0.5]]\nB = [[0.0], [0.1]]\n\
                 [cost]\nQ = [1.0, 1.0]\nR = [0.1]\n[constraints]\nu_min = [-1.0]\n\
                 u_max = [1.0]\n[solver]\n{solver}"
            )
        };
        let kept = |toml: String| {
            let code = crate::emit_source(&toml, "t.toml").unwrap();
            code.contains("static POLISH_UNIT_COLUMNS")
        };
        let widest = super::MAX_UNIT_COLUMN_VARIABLES;
        assert!(kept(file(5, "")));
        assert!(kept(file(widest, "")));
        assert!(!kept(file(widest + 1, "")));
        assert!(!kept(file(5, "scalar = \"f32\"\nkkt = \"ladder\"\n")));
        assert!(!kept(file(5, "feedback = \"lqr\"\n")));
        assert!(!kept(file(5, "kkt = \"eigen\"\n")));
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
            "static POLISH_ROW_SCALE",
            "static POLISH_COLUMNS",
            "static POLISH_FACTOR",
            "static POLISH_INVERSE",
            "static POLISH_FREE",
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
        // 5 variables: 5 rows' scales (and no tabulated row: the 5 rows are the input's),
        // a factor of 15 numbers, the input rows' columns (15, packed as the factor), an
        // inverse of 25 and the free answer over x0, x_ref and 2 R u_ref (25); room for 6 rows (a full set and one
        // that joins it): 6 columns of 5, a 6 x 6 system, 6 squares, 6 right-hand-side
        // products (78 numbers), the 6 columns' rows and first entries and 4 counts (128
        // bytes), 6 flags, to 760 bytes; 4 repairs per row.
        assert_eq!(
            (
                finish.table_bytes,
                finish.workspace_bytes,
                finish.max_active,
                finish.repairs
            ),
            (680, 760, 6, 24)
        );
        assert_eq!(c_on.table_bytes - c_off.table_bytes, finish.table_bytes);
        assert!(c_on.solver_bytes >= c_off.solver_bytes + finish.workspace_bytes);
        let summary = crate::summary::Summary::of(&p_off).to_string();
        assert!(summary.contains("exact finish      off"), "{summary}");
    }
}
