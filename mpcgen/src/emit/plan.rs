//! Every choice the emitter makes about a problem, made once.
//!
//! The sections read the variant they need from here and keep the code of each variant next
//! to the other, so no section matches on the settings itself.

use nalgebra::{DMatrix, DVector};
use proc_macro2::{Literal, TokenStream};
use quote::quote;

use super::literal::Literals;
use crate::condense::{self, Condensed, Datum, SetupMaps};
use crate::ladder::{Finish, Ladder};
use crate::prepare::Prepared;
use crate::validate::{MAX_ROOM, Method, Problem, Scalar};

/// Largest number of decision variables for which the triangular solves are emitted as
/// straight-line code with the factors inline (one block per rung); above it they are loops
/// over packed tables (measured: see BENCHMARKS.md, "Unrolled or packed").
pub const UNROLL_MAX_VARIABLES: usize = 24;

/// How the KKT system is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kkt {
    /// Straight-line code per rung, the factors as literals.
    Unrolled,
    /// Loops over one packed factor table per rung.
    Packed,
    /// Two products with the eigenbasis, one table for every rho (`kkt = "eigen"`).
    Eigen,
}

/// The problem being emitted and the decisions taken about it.
pub(super) struct Plan<'a> {
    pub problem: &'a Problem,
    pub condensed: &'a Condensed,
    pub ladder: &'a Ladder,
    /// Literals in the solver's scalar type.
    pub lits: Literals,
    /// `f64` or `f32`.
    pub real: TokenStream,
    pub kkt: Kkt,
    /// The prestabilising gain `K` of `feedback = "lqr"`.
    pub gain: Option<&'a DMatrix<f64>>,
    /// The relaxation `alpha`, when it is not 1.
    pub relaxation: Option<f64>,
    /// Whether rho adapts (moves along the ladder, or continuously).
    pub adaptive: bool,
    /// Whether every input is bounded and some row is not an input's (a state, output or rate
    /// row): then the box certificate applies.
    pub boxed: bool,
    /// Whether the terminal weight is the stage weight, so one product serves both.
    pub terminal_is_stage: bool,
    /// The kept state rows of one stage.
    pub kept: Kept,
    /// The exact finish, with `polish` on.
    pub exact: Option<Exact<'a>>,
    /// The soft state bounds, when some state has one.
    pub soft: Option<Soft>,
    /// Whether the input rates have rows (`du_min`, `du_max`), after the state rows.
    pub rate_rows: bool,
    /// Whether the cost weighs the input rates (`R_delta`).
    pub rate_cost: bool,
    /// The output matrix `E` of the output rows, after the rate rows.
    pub outputs: Option<&'a DMatrix<f64>>,
    /// Whether the dynamics have an affine term `c` (the file's `model.c`): the solver keeps
    /// one, which `set_affine_term` changes.
    pub affine: bool,
    /// A lower bound on the smallest eigenvalue of `2H` of the QP in the inputs
    /// ([`crate::Conditioning::strong_convexity`]).
    pub strong_convexity: f64,
    /// The setup as products with tables ([`SetupTables`]), where the back end is the ladder,
    /// they hold no more numbers than its factors and they take no more multiply-adds than the
    /// passes; otherwise the setup's forward and adjoint passes. The eigenbasis is chosen for
    /// memory, and the tables grow with the state rows where the factors grow with the inputs;
    /// the passes skip the zeros of `A`, `B`, `K`, `Q` and `E`, which the dense tables cannot (the
    /// quadcopter's sparse model took 1.12-1.17 times as long per median QP with tables).
    pub setup: Option<SetupTables>,
}

impl<'a> Plan<'a> {
    /// Decides everything for `p`.
    pub fn new(p: &'a Prepared) -> Self {
        let (problem, condensed) = (&p.problem, &p.condensed);
        let ne = problem.outputs.as_ref().map_or(0, |(e, _, _)| e.nrows());
        let soft = (!problem.soft.is_empty() || !problem.output_soft.is_empty()).then(|| Soft {
            weights: condensed
                .kept_states
                .iter()
                .map(|&i| problem.soft.get(i).copied().flatten())
                .collect(),
            outputs: (0..ne)
                .map(|r| problem.output_soft.get(r).copied().flatten())
                .collect(),
        });
        let s = &problem.settings;
        let inputs_bounded = problem
            .u_min
            .iter()
            .chain(problem.u_max.iter())
            .all(|b| b.is_finite());
        Self {
            problem,
            condensed,
            ladder: &p.ladder,
            lits: Literals::new(s.scalar),
            real: match s.scalar {
                Scalar::F64 => quote!(f64),
                Scalar::F32 => quote!(f32),
            },
            kkt: if p.ladder.basis.is_some() {
                Kkt::Eigen
            } else if condensed.n_vars <= UNROLL_MAX_VARIABLES {
                Kkt::Unrolled
            } else {
                Kkt::Packed
            },
            gain: problem.gain.as_ref(),
            relaxation: (s.alpha != 1.0).then_some(s.alpha),
            adaptive: s.method == Method::Adaptive,
            boxed: condensed.n_rows() > condensed.n_vars && inputs_bounded,
            terminal_is_stage: problem.p == problem.q,
            kept: Kept {
                states: condensed.kept_states.clone(),
            },
            exact: Exact::new(
                &p.ladder,
                condensed.n_vars,
                soft.as_ref().map_or(0, |s| s.rows(problem.horizon)),
                s.max_active.map(|k| k as usize),
            ),
            affine: problem.c.is_some(),
            strong_convexity: p.conditioning.strong_convexity,
            rate_rows: condensed.rate_rows > 0,
            rate_cost: problem.r_delta.is_some(),
            outputs: problem.outputs.as_ref().map(|(e, _, _)| e),
            soft,
            setup: tabulated_setup(p),
        }
    }

    /// An unsuffixed integer literal.
    pub fn int(n: usize) -> Literal {
        Literal::usize_unsuffixed(n)
    }

    /// Whether the solver keeps the previous input `u_(-1)`: for rate rows or a rate cost.
    pub fn previous_input(&self) -> bool {
        self.problem.previous_input()
    }

    /// The exact finish's free answer, where the solver tabulates it: its table
    /// ([`SetupTables::answer`]) and the data that table multiplies.
    pub fn free_answer(&self) -> Option<(&DMatrix<f64>, &[Datum])> {
        let tables = self.setup.as_ref()?;
        Some((tables.answer.as_ref()?, &tables.answer_data))
    }

    /// Whether a polished answer's plan is built from its input rows (`Solver::polished_inputs`):
    /// with feedback and the exact finish, where the rows in `v` and their offsets give it
    /// without a closed-loop pass.
    pub fn plan_from_rows(&self) -> bool {
        self.gain.is_some() && self.exact.is_some()
    }

    /// `x += c` after a step of the model, where the dynamics have an affine term.
    pub fn add_affine(&self, x: TokenStream) -> TokenStream {
        if self.affine {
            quote! {
                for i in 0..NX {
                    #x[i] += self.c[i];
                }
            }
        } else {
            quote!()
        }
    }

    /// The name of the product with `2 P`: that of `2 Q` when `P = Q`.
    pub fn terminal_weight_fn(&self) -> TokenStream {
        if self.terminal_is_stage {
            quote!(q2_mul)
        } else {
            quote!(p2_mul)
        }
    }
}

/// [`Plan::setup`]'s choice, with the finish's free answer where the finish keeps `(2H)^-1`
/// and the rows' directions.
fn tabulated_setup(p: &Prepared) -> Option<SetupTables> {
    if p.ladder.basis.is_some() {
        return None;
    }
    let inverse = match &p.ladder.exact {
        Some(Finish::Factor {
            inverse: Some(inverse),
            ..
        }) if !p.ladder.directions.is_empty() => Some(inverse),
        _ => None,
    };
    ladder_setup(&p.problem, &p.condensed, p.ladder.factors.len(), inverse)
}

/// The setup's tables with the ladder of `rungs` factors, where they hold no more numbers than
/// the factors and take no more multiply-adds than the passes over the horizon; never with
/// references per stage, whose `x_ref` would take a column per stage. With `inverse`, the
/// finish's `(2H)^-1`, also the free answer's table ([`SetupTables::answer`]).
pub(super) fn ladder_setup(
    problem: &Problem,
    condensed: &Condensed,
    rungs: usize,
    inverse: Option<&DMatrix<f64>>,
) -> Option<SetupTables> {
    if problem.runtime.trajectories {
        return None;
    }
    let n = condensed.n_vars;
    let nonzeros = |m: &DMatrix<f64>| m.iter().filter(|&&v| v != 0.0).count();
    let (a, b, q) = (
        nonzeros(&problem.a),
        nonzeros(&problem.b),
        nonzeros(&problem.q),
    );
    let e = problem.outputs.as_ref().map_or(0, |(e, _, _)| nonzeros(e));
    // Per stage, open loop: `A` forward and back, `2 Q`, `B'` and `E`. With feedback also `-K`
    // and `2 R` on the free input, `B` in the step, `A` on the open-loop response, `E` on the
    // offset, and `T'` (`A'`, `-K'`, `B'`).
    let passes = match &problem.gain {
        None => 2 * a + q + b + e,
        Some(k) => {
            let k = nonzeros(k);
            k + nonzeros(&problem.r) + 2 * b + 2 * a + q + 2 * e + a + b + (a + k + b)
        }
    };
    let maps = condense::setup_maps(problem, condensed)?;
    let tables = SetupTables::select(problem, condensed, &maps, inverse);
    // The free answer replaces the finish's sweeps, not the passes, and is smaller than the
    // inverse it comes from.
    let numbers = tables.numbers() - tables.answer.as_ref().map_or(0, DMatrix::len);
    (numbers <= rungs * n * (n + 1) / 2 && numbers <= passes * problem.horizon).then_some(tables)
}

/// The numbers of [`SetupMaps`] a solver keeps, as its tables: open loop `q`'s rows over
/// `[x0; x_ref]` (its `-2 R u_ref` and the first rate's `u_(-1)` are one term each) and the
/// kept state rows' and output rows' shifts by `x0`; with feedback, `q`'s rows over
/// `[x0; ff; x_ref; 2 R u_ref]` (and `u_(-1)` with the rates), and every row's shift and offset
/// over `[x0; ff]` (and `u_(-1)` with rate rows).
#[derive(Debug, Clone)]
pub(super) struct SetupTables {
    /// `q`'s rows.
    pub q: DMatrix<f64>,
    /// Open loop, the kept state rows' shifts then the output rows'; with feedback every row's.
    pub shift: DMatrix<f64>,
    /// With feedback, every row's offset.
    pub offset: Option<DMatrix<f64>>,
    /// The data `q` multiplies, in order.
    pub data: Vec<Datum>,
    /// The data the shifts and offsets multiply, in order.
    pub free: Vec<Datum>,
    /// Where the finish keeps `(2H)^-1` and the rows' directions, its answer without active
    /// rows, `-(2H)^-1 q`, as rows over [`SetupTables::answer_data`]: a product of `NV D`
    /// independent multiply-adds, where `L^-1 q`, the products of the rows' columns with it and
    /// the sweep back are chains (see `Finisher::free` in the runtime).
    pub answer: Option<DMatrix<f64>>,
    /// The data the free answer multiplies: `q`'s, and open loop also `2 R u_ref` and, with a
    /// rate cost or rows, `u_(-1)`, which `q` takes as terms of their own.
    pub answer_data: Vec<Datum>,
}

impl SetupTables {
    fn select(
        problem: &Problem,
        condensed: &Condensed,
        maps: &SetupMaps,
        inverse: Option<&DMatrix<f64>>,
    ) -> Self {
        let span = |d: Datum| d.columns(problem.nx(), problem.nu());
        let gather = |m: &DMatrix<f64>, data: &[Datum]| {
            let columns: Vec<usize> = data
                .iter()
                .flat_map(|&d| {
                    let (start, len) = span(d);
                    start..start + len
                })
                .collect();
            m.select_columns(&columns)
        };
        let answer = |data: &[Datum]| inverse.map(|inverse| -(inverse * gather(&maps.q, data)));
        if problem.gain.is_none() {
            let data = vec![Datum::State, Datum::StateReference];
            let free = vec![Datum::State];
            let (n, states) = (condensed.n_vars, condensed.state_rows());
            let outputs = condensed.n_rows() - condensed.output_rows..condensed.n_rows();
            let rows: Vec<usize> = (n..n + states).chain(outputs).collect();
            let shift = gather(&maps.shift, &free).select_rows(&rows);
            let mut answer_data = vec![Datum::State, Datum::StateReference, Datum::InputReference];
            if problem.previous_input() {
                answer_data.push(Datum::PreviousInput);
            }
            return Self {
                q: gather(&maps.q, &data),
                shift,
                offset: None,
                data,
                free,
                answer: answer(&answer_data),
                answer_data,
            };
        }
        let mut data = vec![
            Datum::State,
            Datum::Feedforward,
            Datum::StateReference,
            Datum::InputReference,
        ];
        if problem.previous_input() {
            data.push(Datum::PreviousInput);
        }
        let mut free = vec![Datum::State, Datum::Feedforward];
        if problem.rate_rows() {
            free.push(Datum::PreviousInput);
        }
        Self {
            q: gather(&maps.q, &data),
            shift: gather(&maps.shift, &free),
            offset: Some(gather(&maps.offset, &free)),
            answer: answer(&data),
            answer_data: data.clone(),
            data,
            free,
        }
    }

    /// How many numbers the tables hold.
    pub fn numbers(&self) -> usize {
        self.q.len()
            + self.shift.len()
            + self.offset.as_ref().map_or(0, DMatrix::len)
            + self.answer.as_ref().map_or(0, DMatrix::len)
    }

    /// The columns of the free answer's table: the numbers of [`SetupTables::answer_data`].
    pub fn answer_columns(&self, nx: usize, nu: usize) -> usize {
        self.answer_data.iter().map(|d| d.columns(nx, nu).1).sum()
    }
}

/// The states with a finite bound, whose rows stage `k` keeps at `NV + k * NS + s`.
pub(super) struct Kept {
    states: Vec<usize>,
}

impl Kept {
    /// `let base = NV + k * NS;` where there are kept rows (nothing otherwise, so that no
    /// unused variable is emitted).
    pub fn base(&self) -> TokenStream {
        if self.states.is_empty() {
            quote!()
        } else {
            quote!(let base = NV + k * NS;)
        }
    }

    /// One statement per kept state of stage `k`, from `(row, state, s)`: the row index in the
    /// constraint vectors (`base`, `base + 1`, ...), the index into `x`, and the index into the
    /// per-stage tables `X_LO`, `X_HI`.
    pub fn each(&self, f: impl Fn(&TokenStream, &Literal, &Literal) -> TokenStream) -> TokenStream {
        self.states
            .iter()
            .enumerate()
            .map(|(s, &i)| {
                // No `base + 0`, which clippy flags in the code users include.
                let row = if s == 0 {
                    quote!(base)
                } else {
                    let s = Plan::int(s);
                    quote!(base + #s)
                };
                f(&row, &Plan::int(i), &Plan::int(s))
            })
            .collect()
    }
}

/// The penalty weights of the kept states' rows, in the order of [`Kept`], and of the output
/// rows.
pub(super) struct Soft {
    /// Per kept state `(w1, w2)` if its bounds are soft, `None` if hard.
    pub weights: Vec<Option<(f64, f64)>>,
    /// Per row of `E`, the same (empty without output rows).
    pub outputs: Vec<Option<(f64, f64)>>,
}

impl Soft {
    /// `SOFT_L1` and `SOFT_L2` per kept state, then per output row: `w1` (infinite for a hard
    /// bound) and `2 w2`.
    pub fn tables(&self) -> (Vec<f64>, Vec<f64>) {
        self.weights
            .iter()
            .chain(&self.outputs)
            .map(|w| w.map_or((f64::INFINITY, 0.0), |(w1, w2)| (w1, 2.0 * w2)))
            .unzip()
    }

    /// Soft rows over the horizon.
    pub fn rows(&self, horizon: usize) -> usize {
        horizon * self.weights.iter().chain(&self.outputs).flatten().count()
    }
}

/// Repairs of one guess per row the active set can hold. On the cart-pendulum (21 rows;
/// BENCHMARKS.md, "The exact finish") the longest walk from ADMM's guess took 82 repairs, and
/// 32, 48 and 64 repairs reached 23, 30 and 34 of its 37 answers, 84 all of them.
pub(super) const REPAIRS_PER_ROW: usize = 4;

/// The rows one attempt's work is sized for (`POLISH_SIZED`, fewer where the QP cannot hold
/// as many): the walk of [`REPAIRS_PER_ROW`] repairs per row on a set of 24. 12, 24, 40 and
/// 160 rows gave the same iterations on the quadcopter's closed loops (BENCHMARKS.md), which
/// keep at most 12 active; the chains of masses, which keep up to 48, are polished within it.
const WORK_ROWS: usize = 24;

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
    /// The rows the work of one attempt is sized for, `min(WORK_ROWS, n + soft + 1)`: one
    /// attempt may spend what a walk on that many rows can, however much room it has.
    pub sized: usize,
    /// Per row, the scale the walk measures its violation in ([`crate::ladder::row_scales`]).
    pub row_scales: &'a [f64],
    /// Per row, its column of the small system ([`crate::ladder::finish_columns`]).
    pub columns: &'a [DVector<f64>],
    /// Per row, its direction `(2H)^-1 c_i`, where the ladder stage kept the inverse; empty
    /// otherwise ([`crate::ladder::Ladder::directions`]).
    pub directions: &'a [DVector<f64>],
}

impl<'a> Exact<'a> {
    /// The finish the ladder stage prepared, if any, for `n` variables, `soft` soft rows and at
    /// most `max_active` rows (`solver.max_active`; by default every row the QP can hold, up to
    /// [`MAX_ROOM`]).
    pub fn new(
        ladder: &'a Ladder,
        n: usize,
        soft: usize,
        max_active: Option<usize>,
    ) -> Option<Self> {
        let factor = match ladder.exact.as_ref()? {
            Finish::Factor { l, inverse, .. } => Some((l, inverse.as_ref())),
            Finish::Basis => None,
        };
        let max_active = max_active.unwrap_or(MAX_ROOM as usize).min(n + soft + 1);
        Some(Self {
            factor,
            max_active,
            repairs: REPAIRS_PER_ROW * max_active,
            sized: WORK_ROWS.min(n + soft + 1),
            row_scales: &ladder.row_scales,
            columns: &ladder.columns,
            directions: &ladder.directions,
        })
    }
}

/// The bytes of the finish's `Workspace` on a 64-bit target, for `n` variables, room for `k`
/// rows and `real` bytes per scalar: `k` columns of `n`, the `k x k` system, `k` squares and
/// `k` products with the right-hand side, `2 k + 4` indices (each column's row and
/// first entry that may be nonzero, four counts) and `k` flags, in a struct aligned to the
/// larger of a scalar and an index.
pub(super) fn workspace_bytes(n: usize, k: usize, real: usize) -> usize {
    ((k * n + k * k + 2 * k) * real + (2 * k + 4) * 8 + k).next_multiple_of(real.max(8))
}
