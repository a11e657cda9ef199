//! The finish's walk (`algebra/runtime/finish.rs`) compiled as ordinary code over dense kernels,
//! and checked on random small QPs with every degenerate kind a solver meets: rows duplicated (an
//! output row that repeats an input's bound), rows that depend on others, equal bounds, bounds
//! through the unconstrained optimum (zero multipliers), soft rows, and QPs with no solution.
//!
//! The reference is the QP's optimality conditions, evaluated densely from `H`, `q`, `C` and
//! the bounds: stationarity, feasibility and the sign of every multiplier. A strictly convex
//! QP has one point that meets them, so an answer that does is the optimum. Where the walk
//! gives up, every active set of independent rows is enumerated to show that none meets them
//! either: the QP has no solution.

use std::cell::RefCell;

use nalgebra::{DMatrix, DVector};

use crate::testing::Lcg;

/// Variables.
const N: usize = 4;
/// Rows: `N` input rows (the identity), then general ones.
const M: usize = 10;

/// One small QP: `min 1/2 U'(2H)U + q'U` over `lo <= C U <= hi`, soft rows penalised by
/// `w1 |e| + w2 e^2` on their violation `e`.
#[derive(Clone, Debug)]
struct Qp {
    h2: DMatrix<f64>,
    q: DVector<f64>,
    c: DMatrix<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// `w1` per row, infinite for a hard one.
    w1: Vec<f64>,
    /// `2 w2` per row.
    w2x2: Vec<f64>,
}

/// What the kernels read: the QP and `L` with `L L' = 2H`.
struct Kernels {
    qp: Qp,
    l: DMatrix<f64>,
    inverse: Option<DMatrix<f64>>,
    /// Where there is an inverse, every row's direction `(2H)^-1 c_i` from it, as the
    /// generator tabulates them: the kernel hands out a table that lives as long as the
    /// generated one, so each QP's is leaked (a few hundred bytes).
    directions: Option<&'static [[f64; N]; M]>,
    /// Where the problem forms its free answer `-(2H)^-1 q` (from a table, in a solver), that
    /// answer, for the walk's [`Finisher::free`].
    free: Option<Vec<f64>>,
}

/// What the kernels keep beside `L`, as a solver's tables can.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kept {
    /// `L` only.
    Factor,
    /// `(2H)^-1` too, and every row's direction.
    Inverse,
    /// Those, and the free answer.
    Free,
}

impl Kept {
    /// Each in turn, a whole round of [`KINDS`] at a time, so that every kind meets each.
    fn of_trial(trial: usize) -> Kept {
        [Kept::Factor, Kept::Inverse, Kept::Free][(trial / KINDS.len()) % 3]
    }
}

thread_local! {
    static KERNELS: RefCell<Option<Kernels>> = const { RefCell::new(None) };
}

fn with<T>(f: impl FnOnce(&Kernels) -> T) -> T {
    KERNELS.with(|k| f(k.borrow().as_ref().expect("a QP is set")))
}

/// The walk in a module of its own per value of `SOFT_FINISH`, as the generator emits it.
macro_rules! walk {
    ($name:ident, $soft:expr) => {
        mod $name {
            #![allow(dead_code, reason = "only the walk is exercised")]
            #![allow(clippy::needless_range_loop, reason = "as in the generated code")]
            #![allow(clippy::neg_cmp_op_on_partial_ord, reason = "as in the generated code")]
            use super::{M, N, with};
            pub type Real = f64;
            pub const NU: usize = 1;
            pub const HORIZON: usize = N;
            pub const NV: usize = N;
            pub const NC: usize = M;
            pub const MAX_ACTIVE: usize = M + 1;
            pub const POLISH_TOL: Real = 1e-9;
            pub const POLISH_STABLE: u32 = 3;
            pub const POLISH_REPAIRS: usize = 4 * MAX_ACTIVE;
            pub const SOFT_FINISH: bool = $soft;
            pub const POLISH_DIRECT: bool = true;
            pub const INVERSE_ROWS: usize = N;

            #[derive(Clone, Copy, Debug, PartialEq, Eq)]
            pub enum Finish {
                NoRoom,
                Budget,
                Refused,
                Infeasible,
            }

            /// Why a walk gave no answer, and where it ended [`Finish::Infeasible`], the
            /// direction it found.
            pub type Failed = (Finish, Option<Vec<f64>>);

            include!("../../algebra/runtime/scalar.rs");
            include!("../../algebra/runtime/dot.rs");
            include!("../../algebra/runtime/exact.rs");
            include!("../../algebra/runtime/finish.rs");

            fn polish_column(row: usize, w: &mut [[Real; NU]; HORIZON]) {
                with(|k| {
                    let c = k.qp.c.row(row).transpose();
                    let m = k.l.solve_lower_triangular(&c).expect("L is regular");
                    for (t, v) in w.as_flattened_mut().iter_mut().zip(m.iter()) {
                        *t = *v;
                    }
                });
            }

            fn polish_half(w: &mut [[Real; NU]; HORIZON]) {
                with(|k| {
                    let v = nalgebra::DVector::from_column_slice(w.as_flattened());
                    let m = k.l.solve_lower_triangular(&v).expect("L is regular");
                    w.as_flattened_mut().copy_from_slice(m.as_slice());
                });
            }

            fn polish_back(w: &mut [[Real; NU]; HORIZON]) {
                with(|k| {
                    let v = nalgebra::DVector::from_column_slice(w.as_flattened());
                    let m =
                        k.l.transpose()
                            .solve_upper_triangular(&v)
                            .expect("L is regular");
                    w.as_flattened_mut().copy_from_slice(m.as_slice());
                });
            }

            fn polish_unconstrained(q: &[[Real; NU]; HORIZON]) -> Option<[[Real; NU]; HORIZON]> {
                with(|k| {
                    k.inverse.as_ref().map(|inv| {
                        let u = -(inv * nalgebra::DVector::from_column_slice(q.as_flattened()));
                        let mut out = [[0.0; NU]; HORIZON];
                        out.as_flattened_mut().copy_from_slice(u.as_slice());
                        out
                    })
                })
            }

            /// Every row's direction is kept where the QP has an inverse, as the generator
            /// keeps them.
            fn polish_direction(row: usize) -> Option<&'static [Real; NV]> {
                with(|k| k.directions.and_then(|d| d.get(row)))
            }

            fn c_mul(u: &[[Real; NU]; HORIZON], out: &mut [Real; NC]) {
                with(|k| {
                    let cu = &k.qp.c * nalgebra::DVector::from_column_slice(u.as_flattened());
                    out.copy_from_slice(cu.as_slice());
                });
            }

            fn soft_weights(i: usize) -> (Real, Real) {
                with(|k| (k.qp.w1[i], k.qp.w2x2[i]))
            }

            fn row_scale(i: usize) -> Real {
                with(|k| {
                    let c = k.qp.c.row(i).transpose();
                    let m = k.l.solve_lower_triangular(&c).expect("L is regular");
                    1.0 / m.norm().max(1e-300)
                })
            }

            /// The walk from `guess` (per row: `1` upper, `-1` lower, `0` not active), with
            /// the iterate's multipliers `y` (which say which soft rows start beyond their
            /// bounds): the answer `(U, y)`, or why not.
            pub fn run(guess: &[i8], y: &[f64]) -> Result<(Vec<f64>, Vec<f64>), Failed> {
                let mut work = Workspace::EMPTY;
                walk_on(&mut work, set_of(guess), y)
            }

            /// [`run`] from the rows `order` (each with whether it is at its upper bound), in
            /// that order.
            pub fn run_in_order(
                order: &[(usize, bool)],
                y: &[f64],
            ) -> Result<(Vec<f64>, Vec<f64>), Failed> {
                let mut set = Active::EMPTY;
                for &(row, upper) in order {
                    assert!(set.push(row, upper));
                }
                let mut work = Workspace::EMPTY;
                walk_on(&mut work, set, y)
            }

            /// [`run`] with the workspace a walk from `first` (its guess and multipliers)
            /// left behind, and `between` run after that walk, as a solver keeps it from one
            /// solve to the next; with the order the walk took the guess's rows in (the
            /// workspace's, [`Active::in_order_of`]).
            pub fn run_after(
                first: (&[i8], &[f64]),
                between: impl FnOnce(),
                guess: &[i8],
                y: &[f64],
            ) -> (Result<(Vec<f64>, Vec<f64>), Failed>, Vec<(usize, bool)>) {
                let mut work = Workspace::EMPTY;
                let _ = walk_on(&mut work, set_of(first.0), first.1);
                between();
                let set = set_of(guess).in_order_of(&work);
                let order = (0..set.len())
                    .map(|a| (set.rows[a], set.upper[a]))
                    .collect();
                (walk_on(&mut work, set, y), order)
            }

            /// The set of `guess`, by row index.
            fn set_of(guess: &[i8]) -> Active {
                let mut set = Active::EMPTY;
                for (i, &s) in guess.iter().enumerate() {
                    if s != 0 {
                        assert!(set.push(i, s > 0));
                    }
                }
                set
            }

            fn walk_on(
                work: &mut Workspace,
                set: Active,
                y: &[f64],
            ) -> Result<(Vec<f64>, Vec<f64>), Failed> {
                let (mut u, mut z, mut cu) = ([[0.0; NU]; HORIZON], [0.0; NC], [0.0; NC]);
                let mut y_out = [0.0; NC];
                y_out.copy_from_slice(y);
                let (q, lo, hi) = with(|k| {
                    let mut q = [[0.0; NU]; HORIZON];
                    q.as_flattened_mut().copy_from_slice(k.qp.q.as_slice());
                    let (mut lo, mut hi) = ([0.0; NC], [0.0; NC]);
                    lo.copy_from_slice(&k.qp.lo);
                    hi.copy_from_slice(&k.qp.hi);
                    (q, lo, hi)
                });
                let (mut left, mut repairs) = (u64::MAX, 0);
                let mut conflict = None;
                let free = with(|k| {
                    k.free.as_ref().map(|f| {
                        let mut free = [[0.0; NU]; HORIZON];
                        free.as_flattened_mut().copy_from_slice(f);
                        free
                    })
                });
                Finisher {
                    work,
                    q: &q,
                    free: free.as_ref(),
                    lo: &lo,
                    hi: &hi,
                    u: &mut u,
                    z: &mut z,
                    cu: &mut cu,
                    y: &mut y_out,
                    conflict: &mut conflict,
                }
                .polish(set, &mut left, &mut repairs)
                .map_err(|why| (why, conflict.map(|found| found.ray.to_vec())))?;
                Ok((u.as_flattened().to_vec(), y_out.to_vec()))
            }

            /// A workspace holding `columns` (of `N` entries each, slot `s` for row `s`) with
            /// their products and factor, and then, with `leaving`, the same after that slot is
            /// rotated out ([`Workspace::rotate_out`]): its rows, its `gram` (products above
            /// the diagonal, factor on and below it), and its `known` and `factored` counts.
            pub fn kept(
                columns: &[Vec<f64>],
                leaving: Option<usize>,
            ) -> (Vec<usize>, Vec<Vec<f64>>, usize, usize) {
                let k = columns.len();
                let mut work = Workspace::EMPTY;
                for (s, c) in columns.iter().enumerate() {
                    work.columns[s].as_flattened_mut().copy_from_slice(c);
                    work.rows[s] = s;
                }
                for i in 0..k {
                    for c in 0..i {
                        work.gram[c][i] = dot(columns[i].as_slice(), columns[c].as_slice());
                        work.gram[i][c] = work.gram[c][i];
                    }
                    work.squares[i] = dot(columns[i].as_slice(), columns[i].as_slice());
                    work.gram[i][i] = work.squares[i];
                }
                factor_rows(&mut work.gram, 0, k).expect("independent columns");
                (work.held, work.known, work.factored) = (k, k, k);
                if let Some(a) = leaving {
                    work.rotate_out(a, k);
                }
                let gram = work.gram[..k].iter().map(|row| row[..k].to_vec()).collect();
                (work.rows[..k].to_vec(), gram, work.known, work.factored)
            }
        }
    };
}

walk!(soft_walk, true);
walk!(hard_walk, false);

/// The degenerate kinds a random QP is drawn with.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// General rows only.
    Plain,
    /// Row `N` repeats input row 0 (as an output row `E = [1 0 ...]` on `u_0` would), with a
    /// bound of its own or the same.
    Duplicated,
    /// Row `N` is the sum of rows `N + 1` and `N + 2`.
    Dependent,
    /// Some rows with `lo = hi`.
    Equal,
    /// Up to three rows with a bound through the optimum, where they are not active.
    ZeroMultiplier,
    /// The general rows soft, some exact (`w1`), some quadratic, some both.
    Soft,
}

const KINDS: [Kind; 6] = [
    Kind::Plain,
    Kind::Duplicated,
    Kind::Dependent,
    Kind::Equal,
    Kind::ZeroMultiplier,
    Kind::Soft,
];

fn random_qp(rng: &mut Lcg, kind: Kind) -> Qp {
    let f = DMatrix::from_fn(N, N, |_, _| rng.uniform(-1.0, 1.0));
    let h2 = &f * f.transpose() + DMatrix::identity(N, N) * rng.uniform(0.05, 1.0);
    // A large linear term pushes the optimum into the bounds, so that several rows are active.
    let q = DVector::from_fn(N, |_, _| rng.uniform(-4.0, 4.0));
    let mut c = DMatrix::zeros(M, N);
    let (mut lo, mut hi) = (vec![0.0; M], vec![0.0; M]);
    for i in 0..N {
        c[(i, i)] = 1.0;
        let b = rng.uniform(0.2, 1.5);
        (lo[i], hi[i]) = (-b, b);
    }
    for i in N..M {
        for j in 0..N {
            c[(i, j)] = rng.uniform(-1.0, 1.0);
        }
        let (a, b) = (rng.uniform(-2.0, 0.5), rng.uniform(-0.5, 2.0));
        (lo[i], hi[i]) = (a.min(b), a.max(b));
        if rng.next_f64() < 0.2 {
            lo[i] = f64::NEG_INFINITY;
        }
    }
    let (mut w1, mut w2x2) = (vec![f64::INFINITY; M], vec![0.0; M]);
    match kind {
        Kind::Plain => {}
        Kind::Duplicated => {
            c.set_row(N, &c.row(0).clone_owned());
            if rng.next_f64() < 0.5 {
                (lo[N], hi[N]) = (lo[0], hi[0]);
            } else {
                (lo[N], hi[N]) = (lo[0], 0.5 * hi[0]);
            }
        }
        Kind::Dependent => {
            let sum = c.row(N + 1) + c.row(N + 2);
            c.set_row(N, &sum);
        }
        Kind::Equal => {
            for i in [N, N + 3] {
                let v = rng.uniform(-0.5, 0.5);
                (lo[i], hi[i]) = (v, v);
            }
        }
        Kind::ZeroMultiplier => {
            // Bounds through the optimum of the plain QP on rows it leaves inactive: the
            // optimum stays, and those rows are at a bound with a zero multiplier.
            let plain = Qp {
                h2: h2.clone(),
                q: q.clone(),
                c: c.clone(),
                lo: lo.clone(),
                hi: hi.clone(),
                w1: w1.clone(),
                w2x2: w2x2.clone(),
            };
            set(&plain, Kept::Factor);
            if let Ok((u, y)) = soft_walk::run(&[0; M], &[0.0; M]) {
                let cu = &c * DVector::from_column_slice(&u);
                for i in (0..M).filter(|&i| y[i] == 0.0).take(3) {
                    if rng.next_f64() < 0.5 {
                        hi[i] = cu[i];
                    } else {
                        lo[i] = cu[i];
                    }
                }
            }
        }
        Kind::Soft => {
            for i in N..M {
                match rng.int(0, 3) {
                    0 => {}
                    1 => w1[i] = rng.uniform(0.1, 2.0),
                    2 => (w1[i], w2x2[i]) = (0.0, rng.uniform(0.5, 4.0)),
                    _ => (w1[i], w2x2[i]) = (rng.uniform(0.1, 2.0), rng.uniform(0.5, 4.0)),
                }
            }
        }
    }
    Qp {
        h2,
        q,
        c,
        lo,
        hi,
        w1,
        w2x2,
    }
}

fn set(qp: &Qp, kept: Kept) {
    set_off(qp, kept, 0.0);
}

/// [`set`], with the directions off by `error` relative.
fn set_off(qp: &Qp, kept: Kept, error: f64) {
    let l = qp
        .h2
        .clone()
        .cholesky()
        .expect("2H is positive definite")
        .l();
    let inverse =
        (kept != Kept::Factor).then(|| qp.h2.clone().try_inverse().expect("2H is regular"));
    let free = inverse
        .as_ref()
        .filter(|_| kept == Kept::Free)
        .map(|inv| (-(inv * &qp.q)).as_slice().to_vec());
    let directions = inverse.as_ref().map(|inv| {
        let table: &'static mut [[f64; N]; M] = Box::leak(Box::new([[0.0; N]; M]));
        for (i, d) in table.iter_mut().enumerate() {
            let di = inv * qp.c.row(i).transpose() * (1.0 + error);
            d.copy_from_slice(di.as_slice());
        }
        &*table
    });
    KERNELS.with(|k| {
        *k.borrow_mut() = Some(Kernels {
            qp: qp.clone(),
            l,
            inverse,
            directions,
            free,
        });
    });
}

/// How far `(u, y)` is from the optimality conditions, relative to the problem's scale:
/// stationarity `2H U + q + C'y = 0`, every hard row within its bounds, every multiplier of
/// the sign of its bound (zero inside), a soft row's the penalty's slope.
fn kkt_error(qp: &Qp, u: &[f64], y: &[f64]) -> f64 {
    let (u, y) = (DVector::from_column_slice(u), DVector::from_column_slice(y));
    let scale = 1.0 + qp.q.amax() + (&qp.h2 * &u).amax();
    let mut worst = (&qp.h2 * &u + &qp.q + qp.c.transpose() * &y).amax() / scale;
    let cu = &qp.c * &u;
    let mut note = |e: f64| worst = worst.max(e);
    for i in 0..M {
        let (v, lo, hi, yi) = (cu[i], qp.lo[i], qp.hi[i], y[i]);
        let room = 1e-9 * (1.0 + v.abs());
        let (above, below) = (v - hi, lo - v);
        if qp.w1[i].is_infinite() {
            note(above.max(below).max(0.0));
            // A positive multiplier pushes on the upper bound, a negative one on the lower; on
            // an infinite bound, not at all.
            let (gap, bound) = if yi > 0.0 { (hi - v, hi) } else { (v - lo, lo) };
            if yi != 0.0 {
                note(yi.abs() * if bound.is_finite() { gap.abs() } else { 1.0 } / scale);
            }
        } else if above > room {
            note((yi - qp.w1[i] - qp.w2x2[i] * above).abs() / scale);
        } else if below > room {
            note((yi + qp.w1[i] + qp.w2x2[i] * below).abs() / scale);
        } else {
            // Within the bounds: pulled at most by `w1`, and only at a bound.
            note((yi.abs() - qp.w1[i]).max(0.0) / scale);
            if yi != 0.0 {
                let gap = if yi > 0.0 { hi - v } else { v - lo };
                note(yi.abs() * gap.abs() / scale);
            }
        }
    }
    worst
}

/// The QP without its soft rows (their bounds infinite): it has a solution exactly when the
/// QP has, as a soft row can always be violated, at a cost.
fn hard_part(qp: &Qp) -> Qp {
    let mut hard = qp.clone();
    for i in 0..M {
        if qp.w1[i].is_finite() {
            (hard.lo[i], hard.hi[i], hard.w1[i]) =
                (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY);
        }
    }
    hard
}

/// Whether any active set of independent hard rows meets the optimality conditions: the QP
/// has a solution. Enumerated, so only for hard QPs.
fn has_solution(qp: &Qp) -> bool {
    let mut sides = [0i8; M];
    let total = 3usize.pow(M as u32);
    (0..total).any(|mut code| {
        for s in sides.iter_mut() {
            *s = (code % 3) as i8 - 1;
            code /= 3;
        }
        let rows: Vec<usize> = (0..M).filter(|&i| sides[i] != 0).collect();
        if rows.len() > N {
            return false;
        }
        let k = rows.len();
        let mut kkt = DMatrix::zeros(N + k, N + k);
        let mut rhs = DVector::zeros(N + k);
        kkt.view_mut((0, 0), (N, N)).copy_from(&qp.h2);
        for (a, &i) in rows.iter().enumerate() {
            let b = if sides[i] > 0 { qp.hi[i] } else { qp.lo[i] };
            if !b.is_finite() {
                return false;
            }
            for j in 0..N {
                kkt[(N + a, j)] = qp.c[(i, j)];
                kkt[(j, N + a)] = qp.c[(i, j)];
            }
            rhs[N + a] = b;
        }
        rhs.rows_mut(0, N).copy_from(&(-&qp.q));
        let svd = kkt.clone().svd(false, false);
        if svd.singular_values.min() < 1e-10 * svd.singular_values.max() {
            return false;
        }
        let Some(x) = kkt.lu().solve(&rhs) else {
            return false;
        };
        let mut y = vec![0.0; M];
        for (a, &i) in rows.iter().enumerate() {
            y[i] = x[N + a];
        }
        kkt_error(qp, x.rows(0, N).as_slice(), &y) < 1e-7
    })
}

/// How far `dy` is from proving the hard rows of `qp` inconsistent (Farkas): negative when
/// `C' dy = 0` (to rounding, relative to `||dy||` and `C`), `dy` is positive only at finite
/// upper bounds and negative only at finite lower ones of hard rows, and the bounds' support
/// `hi' max(dy, 0) + lo' min(dy, 0)` is negative: the support, relative to `||dy||`, or
/// infinity where `dy` is not such a direction.
fn farkas_shortfall(qp: &Qp, dy: &[f64]) -> f64 {
    let size = dy.iter().fold(0.0f64, |a, d| a.max(d.abs()));
    let mut support = 0.0;
    for (i, &d) in dy.iter().enumerate() {
        let bound = if d > 0.0 { qp.hi[i] } else { qp.lo[i] };
        if d != 0.0 {
            if !bound.is_finite() || qp.w1[i].is_finite() {
                return f64::INFINITY;
            }
            support += d * bound;
        }
    }
    let ct_dy = qp.c.transpose() * DVector::from_column_slice(dy);
    if !(size > 0.0) || ct_dy.amax() > 1e-9 * size * qp.c.amax() {
        return f64::INFINITY;
    }
    support / size
}

#[test]
fn from_no_row_the_walk_solves_every_qp_that_has_a_solution_and_refuses_the_others() {
    cold_walks(2026, 600);
}

#[test]
fn from_any_guess_the_walk_answers_only_with_the_optimum() {
    guessed_walks(7, 600);
}

/// The two tests above on 50 times as many QPs (about a minute).
#[test]
#[ignore = "a soak: cargo test -p mpcgen --lib -- --ignored walk"]
fn soak_of_walks() {
    cold_walks(11, 30_000);
    guessed_walks(12, 30_000);
}

/// `trials` QPs from seed `seed`, each walked from no row: every one with a solution solved,
/// the others refused.
fn cold_walks(seed: u64, trials: usize) {
    let mut rng = Lcg(seed);
    let (mut solved, mut refused, mut proved) = ([0usize; 6], [0usize; 6], [0usize; 6]);
    for trial in 0..trials {
        let kind = KINDS[trial % KINDS.len()];
        let qp = random_qp(&mut rng, kind);
        set(&qp, Kept::of_trial(trial));
        let none = [0i8; M];
        let answer = soft_walk::run(&none, &[0.0; M]);
        match &answer {
            Ok((u, y)) => {
                let e = kkt_error(&qp, u, y);
                assert!(
                    e < 1e-8,
                    "trial {trial} ({kind:?}): optimality off by {e:e}\n{qp:?}"
                );
                solved[trial % KINDS.len()] += 1;
            }
            Err((why, ray)) => {
                assert!(
                    !has_solution(&hard_part(&qp)),
                    "trial {trial} ({kind:?}): {why:?} on a QP with a solution\n{qp:?}"
                );
                refused[trial % KINDS.len()] += 1;
                // A direction the walk hands out is Farkas' certificate for the hard rows.
                if let Some(ray) = ray {
                    let shortfall = farkas_shortfall(&qp, ray);
                    assert!(
                        shortfall < 0.0 || matches!(kind, Kind::Soft),
                        "trial {trial} ({kind:?}): {ray:?} proves nothing ({shortfall:e})\n{qp:?}"
                    );
                    proved[trial % KINDS.len()] += usize::from(shortfall < 0.0);
                }
            }
        }
        if !matches!(kind, Kind::Soft) {
            // Without soft rows the walk is the same with the soft states compiled out.
            let hard = hard_walk::run(&none, &[0.0; M]);
            assert_eq!(
                answer.map_err(|e| format!("{e:?}")),
                hard.map_err(|e| format!("{e:?}")),
                "trial {trial}"
            );
        }
    }
    println!(
        "from no row, per kind {KINDS:?}: solved {solved:?}, refused {refused:?}, of which \
         proved infeasible {proved:?}"
    );
    // Enough of each kind solved, and some refused, for the test to mean something.
    for (k, kind) in KINDS.iter().enumerate() {
        let (s, r) = (solved[k], refused[k]);
        assert!(15 * s >= trials, "{kind:?}: {s} solved, {r} refused");
    }
    assert!(60 * refused.iter().sum::<usize>() >= trials, "{refused:?}");
}

/// `trials` QPs from seed `seed`, each walked from a random guess: every answer the optimum.
fn guessed_walks(seed: u64, trials: usize) {
    let mut rng = Lcg(seed);
    let mut solved = 0;
    for trial in 0..trials {
        let kind = KINDS[trial % KINDS.len()];
        let qp = random_qp(&mut rng, kind);
        set(&qp, Kept::of_trial(trial + KINDS.len()));
        let (guess, multipliers) = random_guess(&mut rng);
        if let Ok((u, y)) = soft_walk::run(&guess, &multipliers) {
            let e = kkt_error(&qp, &u, &y);
            assert!(
                e < 1e-8,
                "trial {trial} ({kind:?}): optimality off by {e:e} from {guess:?}\n{qp:?}"
            );
            solved += 1;
        }
    }
    println!("from a random guess: {solved} of {trials} answered");
    assert!(2 * solved >= trials, "only {solved} of {trials} answered");
}

/// An answer formed from rows' directions that are off (kept ones are, by about cond(H)
/// machine epsilons; here by 1e-6) misses its set's bounds, and the sweeps form it
/// again: every QP with a solution is still solved to the optimum.
#[test]
fn directions_that_are_off_cost_no_answer() {
    let mut rng = Lcg(31);
    let mut solved = 0;
    for trial in 0..300 {
        let qp = random_qp(&mut rng, Kind::Plain);
        set_off(&qp, [Kept::Inverse, Kept::Free][trial % 2], 1e-6);
        match hard_walk::run(&[0; M], &[0.0; M]) {
            Ok((u, y)) => {
                let e = kkt_error(&qp, &u, &y);
                assert!(e < 1e-8, "trial {trial}: optimality off by {e:e}\n{qp:?}");
                solved += 1;
            }
            Err(why) => assert!(
                !has_solution(&qp),
                "trial {trial}: {why:?} on a QP with a solution\n{qp:?}"
            ),
        }
    }
    assert!(solved >= 100, "only {solved} of 300 solved");
}

/// A guess as ADMM's can be wrong: random rows at random bounds, some infinite, some
/// dependent; the iterate's multipliers put random soft rows beyond their bounds.
fn random_guess(rng: &mut Lcg) -> (Vec<i8>, Vec<f64>) {
    let guess = (0..M)
        .map(|_| match rng.int(0, 5) {
            0 => 1,
            1 => -1,
            _ => 0,
        })
        .collect();
    (guess, (0..M).map(|_| rng.uniform(-3.0, 3.0)).collect())
}

/// A walk's outcome: the answer `(U, y)`, or why not.
type Walk = Result<(Vec<f64>, Vec<f64>), soft_walk::Failed>;

/// Whether two walks' outcomes agree to rounding: the same verdict, and answers (or rays) that
/// differ by at most `1e-10` relative to their size.
fn same_to_rounding(a: &Walk, b: &Walk) -> bool {
    let close = |x: &[f64], y: &[f64]| {
        let size = x.iter().chain(y).fold(1.0_f64, |m, v| m.max(v.abs()));
        x.len() == y.len() && x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-10 * size)
    };
    match (a, b) {
        (Ok((u, y)), Ok((v, z))) => close(u, v) && close(y, z),
        (Err((f, r)), Err((g, s))) => {
            f == g
                && match (r, s) {
                    (Some(r), Some(s)) => close(r, s),
                    (r, s) => r.is_none() && s.is_none(),
                }
        }
        _ => false,
    }
}

/// The free answer a solver forms from its table (`Finisher::free`) changes no answer: from the
/// same guess, each walk gives, to rounding, what it gives with the inverse alone (which forms
/// its products with `w = L^-1 q` and its first answers by the sweeps), and where a verdict on
/// the edge of a tolerance goes the other way (at most 1 in 50), any answer given is the QP's.
#[test]
fn the_free_answer_changes_no_answer() {
    let mut rng = Lcg(43);
    let (mut answered, mut differed) = (0, 0);
    for trial in 0..600 {
        let kind = KINDS[trial % KINDS.len()];
        let qp = random_qp(&mut rng, kind);
        let (guess, multipliers) = random_guess(&mut rng);
        let [with, without] = [Kept::Free, Kept::Inverse].map(|kept| {
            set(&qp, kept);
            soft_walk::run(&guess, &multipliers)
        });
        differed += usize::from(differ_at_an_edge(&qp, [&with, &without], trial, kind));
        answered += usize::from(with.is_ok());
    }
    assert!(2 * answered >= 600, "only {answered} of 600 answered");
    assert!(
        50 * differed <= 600,
        "{differed} of 600 walks differed beyond rounding"
    );
}

/// Whether two walks on `qp` differ beyond rounding, asserting that where they do, any answer
/// given is the QP's: a verdict at the edge of a tolerance may go either way, and dependent
/// rows leave the multipliers free.
fn differ_at_an_edge(qp: &Qp, walks: [&Walk; 2], trial: usize, kind: Kind) -> bool {
    if same_to_rounding(walks[0], walks[1]) {
        return false;
    }
    for answer in walks {
        if let Ok((u, y)) = answer {
            let e = kkt_error(qp, u, y);
            assert!(
                e < 1e-8,
                "trial {trial} ({kind:?}): {answer:?} off by {e:e}"
            );
        }
    }
    true
}

/// The workspace a solver keeps from one solve to the next (the same `C` and `H`, another `q`
/// and other bounds) changes no answer: each walk gives, to rounding, what it gives from an
/// empty workspace, and where a verdict on the edge of a tolerance goes the other way (at most
/// 1 in 100), any answer given is the QP's. (Not to the bit: where a row leaves, the kept
/// factor is updated for its loss, which rounds differently from a factor built anew.)
#[test]
fn a_kept_workspace_changes_no_answer() {
    let mut rng = Lcg(31);
    let (mut answered, mut differed) = (0, 0);
    for trial in 0..600 {
        let kind = KINDS[trial % KINDS.len()];
        let qp = random_qp(&mut rng, kind);
        let mut next = qp.clone();
        next.q = DVector::from_fn(N, |_, _| rng.uniform(-4.0, 4.0));
        for i in 0..M {
            let shift = rng.uniform(-0.3, 0.3);
            (next.lo[i], next.hi[i]) = (qp.lo[i] + shift, qp.hi[i] + shift);
        }
        let (first, then) = (random_guess(&mut rng), random_guess(&mut rng));
        set(&qp, Kept::Factor);
        let (kept, order) = soft_walk::run_after(
            (&first.0, &first.1),
            || set(&next, Kept::Factor),
            &then.0,
            &then.1,
        );
        // The same rows in the same order: the kept workspace orders a guess as it holds it.
        let mut sorted = order.clone();
        sorted.sort_unstable();
        let guessed: Vec<(usize, bool)> = (0..M)
            .filter(|&i| then.0[i] != 0)
            .map(|i| (i, then.0[i] > 0))
            .collect();
        assert_eq!(
            sorted, guessed,
            "trial {trial}: the guess's rows, reordered"
        );
        let fresh = soft_walk::run_in_order(&order, &then.1);
        differed += usize::from(differ_at_an_edge(&next, [&kept, &fresh], trial, kind));
        answered += usize::from(fresh.is_ok());
    }
    assert!(4 * answered >= 600, "only {answered} of 600 answered");
    println!("{differed} of 600 walks differed beyond rounding with the kept workspace");
    assert!(
        differed <= 6,
        "{differed} of 600 walks differed beyond rounding"
    );
}

/// A row leaving the set: the kept workspace with its slot rotated out holds the other columns
/// in order, their products, and the factor of their Gram matrix, to rounding, as one built
/// without it (the rank-one update against the factor computed anew).
#[test]
fn a_row_that_leaves_takes_its_part_of_the_factor_with_it() {
    let mut rng = Lcg(5);
    for trial in 0..200 {
        // At most N independent columns of N entries.
        let k = 2 + trial % (N - 1);
        let columns: Vec<Vec<f64>> = (0..k)
            .map(|_| (0..N).map(|_| rng.uniform(-2.0, 2.0)).collect())
            .collect();
        let a = trial % k;
        let (rows, gram, known, factored) = hard_walk::kept(&columns, Some(a));
        let mut rest = columns.clone();
        rest.remove(a);
        let (_, fresh, _, _) = hard_walk::kept(&rest, None);
        let expected: Vec<usize> = (0..k).filter(|&s| s != a).chain([a]).collect();
        assert_eq!(rows, expected, "trial {trial}: the slots");
        // The last column moves nowhere and keeps its products and factor row.
        let counts = if a + 1 == k { k } else { k - 1 };
        assert_eq!(
            (known, factored),
            (counts, counts),
            "trial {trial}: the counts"
        );
        let size = fresh.iter().flatten().fold(1.0_f64, |m, v| m.max(v.abs()));
        for i in 0..k - 1 {
            for j in 0..k - 1 {
                let e = (gram[i][j] - fresh[i][j]).abs();
                assert!(
                    e <= 1e-12 * size,
                    "trial {trial}: entry ({i}, {j}) off by {e:e}"
                );
            }
        }
    }
}

/// The soak's trial 15491 (cold walks, seed 11): soft row 4 joins a set whose hard rows at
/// their bounds already fix every variable, so it depends on them; along the dependence its
/// multiplier grows and no other reaches a limit. It reaches its own `w1`, where the row now
/// goes beyond its bound; the walk used to end with a ray that proved nothing ("Infeasible" on
/// a QP whose hard rows hold).
#[test]
#[rustfmt::skip]
fn a_soft_row_that_depends_on_hard_rows_at_their_bounds_goes_beyond_its_bound() {
    const INF: f64 = f64::INFINITY;
    let qp = Qp {
        h2: DMatrix::from_column_slice(4, 4, &[
            1.6298450075897206, 0.41404494070366116, -0.32537513964759496, 0.4554180306927983,
            0.41404494070366116, 1.6892798090428633, 0.21860275185899863, 0.49434143830431887,
            -0.32537513964759496, 0.21860275185899863, 1.4351964280615896, 0.3097226404108104,
            0.4554180306927983, 0.49434143830431887, 0.3097226404108104, 1.5562401655803053,
        ]),
        q: DVector::from_column_slice(&[
            0.17150611130923643, -2.3004486141464717, 3.201187882414085, -3.4609291664391835,
        ]),
        // By columns, each the four inputs' unit rows, then six general rows.
        c: DMatrix::from_column_slice(10, 4, &[
            1.0, 0.0, 0.0, 0.0,
            -0.8034467214816117, -0.31901627894722173, -0.5734083606038138,
            0.41660949024693683, -0.7633901231267035, -0.27688556937796016,
            0.0, 1.0, 0.0, 0.0,
            -0.44811492275724785, -0.8278554703386871, -0.9294967787422239,
            0.31361115314288446, 0.8916395996002897, -0.6330119253788373,
            0.0, 0.0, 1.0, 0.0,
            0.5463717122592655, -0.804203580735783, 0.5298061806472352,
            -0.5232022474373266, -0.2405662301666176, 0.3825184394154115,
            0.0, 0.0, 0.0, 1.0,
            0.28681524912180434, -0.746655264663387, -0.7767635395015633,
            0.0352615570000252, 0.07956973320608363, -0.6451136626360703,
        ]),
        lo: vec![
            -1.3851179731749328, -0.7170217468667355, -0.513085138871922,
            -0.37071097252105967, -0.18607905363081417, -0.5445279293843115,
            -1.4389958703995211, 0.4936819734311064, -0.7909511202261548,
            -0.8900503569198692,
        ],
        hi: vec![
            1.3851179731749328, 0.7170217468667355, 0.513085138871922,
            0.37071097252105967, -0.16666729573389127, 1.6250742941341114,
            0.4514129521606468, 1.9234054066565487, 1.9130478494825236,
            0.22827492713251563,
        ],
        w1: vec![
            INF, INF, INF, INF, 0.9705121674068804,
            0.0, 0.0, INF, 1.8501999616169211, 0.0,
        ],
        w2x2: vec![
            0.0, 0.0, 0.0, 0.0, 1.8929090252948095,
            1.867765625718628, 1.7587672860480426, 0.0, 0.0, 2.3439638401089997,
        ],
    };
    set(&qp, Kept::Factor);
    assert!(has_solution(&hard_part(&qp)));
    let none = [0i8; M];
    let (u, y) = soft_walk::run(&none, &[0.0; M]).expect("an answer");
    let e = kkt_error(&qp, &u, &y);
    assert!(e < 1e-8, "optimality off by {e:e}");
}
