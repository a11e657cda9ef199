//! Shared helpers for mpcgen's integration tests: a reference interior-point solve of the
//! condensed QP (Clarabel), the MPC objective and bound violation of a candidate, and seeded
//! random initial states.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use mpcgen::Prepared;
use nalgebra::{DMatrix, DVector};

pub mod random;
pub mod sparse;
pub use random::{Lcg, chain_state, hover_state, quadcopter_starts, quadcopter_state};

/// The state reference of `generated-example/quad.toml`: yaw 1 rad, everything else 0.
pub const QUADCOPTER_X_REF: [f64; 12] =
    [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// The valid fixtures, as the paths `fixtures/NAME.toml` (relative to this crate) by which
/// the tests name them, sorted.
pub fn fixture_names() -> Vec<String> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .map(|p| format!("fixtures/{}", p.file_name().unwrap().to_str().unwrap()))
        .collect();
    names.sort();
    names
}

/// The file stem of a name from [`fixture_names`], by which the tests' module lists name it.
pub fn fixture_stem(name: &str) -> &str {
    name.trim_start_matches("fixtures/")
        .trim_end_matches(".toml")
}

pub(crate) fn csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
    let mut colptr = vec![0];
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)] != 0.0 {
                rowval.push(i);
                nzval.push(m[(i, j)]);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m.nrows(), m.ncols(), colptr, rowval, nzval)
}

/// How hard Clarabel works: `Exact` (the reference every test and the benchmark compare
/// against) or Clarabel's own defaults (1e-8), as a user would run it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// Tolerances 1e-10, then the answer polished on its active set (see [`polish`]).
    Exact,
    /// Clarabel's defaults.
    Default,
}

/// One problem's condensed QP with its references fixed: what every solver handed the QP needs
/// to form `q` and the bounds for a state (Clarabel here, OSQP in the benchmark).
#[derive(Debug, Clone)]
pub struct StateQp {
    /// The condensed QP, written out.
    pub dense: mpcgen::condense::DenseQp,
    x_ref: DVector<f64>,
    u_ref: DVector<f64>,
}

impl StateQp {
    /// The QP of `p` with these references.
    pub fn new(p: &Prepared, x_ref: &[f64], u_ref: &[f64]) -> Self {
        Self {
            dense: mpcgen::condense::DenseQp::new(&p.problem),
            x_ref: DVector::from_column_slice(x_ref),
            u_ref: DVector::from_column_slice(u_ref),
        }
    }

    /// `(q, l, u)` at the state `x0` (after a zero input, where the QP depends on the previous
    /// one).
    pub fn at(&self, x0: &[f64]) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
        let c = &self.dense;
        let x0 = DVector::from_column_slice(x0);
        let (lo, hi) = c.bounds(&x0);
        (c.linear_term(&x0, &self.x_ref, &self.u_ref), lo, hi)
    }

    /// `(q, l, u)` at the state `x0` after the input `u_prev`: the rate cost and the first
    /// rate rows measure `u_0 - u_prev`.
    pub fn after(&self, x0: &[f64], u_prev: &[f64]) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
        qp_after(
            &self.dense,
            &DVector::from_column_slice(x0),
            &DVector::from_column_slice(u_prev),
            (&self.x_ref, &self.u_ref),
        )
    }

    /// The stacked inputs the QP's decision variable `v` stands for at the state `x0` (`v`
    /// itself without feedback).
    pub fn inputs(&self, v: &[f64], x0: &[f64]) -> DVector<f64> {
        self.dense.inputs(
            &DVector::from_column_slice(v),
            &DVector::from_column_slice(x0),
        )
    }
}

/// The condensed QP `min U'HU + q'U s.t. l <= CU <= u` of one problem, set up in Clarabel once,
/// so that each solve only updates `q` and the bounds for the new state (what a controller
/// would do; the KKT structure stays).
pub struct ClarabelQp {
    qp: StateQp,
    /// For each Clarabel row: the row of `C` it comes from and whether it is an upper bound.
    rows: Vec<(usize, bool)>,
    b: Vec<f64>,
    q: Vec<f64>,
    nu: usize,
    accuracy: Accuracy,
    /// The input sequence of the last solve.
    inputs: Vec<f64>,
    solver: DefaultSolver<f64>,
}

impl ClarabelQp {
    /// Sets up the QP of `p` with these references; `None` if Clarabel refuses it.
    pub fn new(p: &Prepared, x_ref: &[f64], u_ref: &[f64], accuracy: Accuracy) -> Option<Self> {
        let qp = StateQp::new(p, x_ref, u_ref);
        let c = &qp.dense;
        // Clarabel minimises x'Px/2 + q'x subject to Ax + s = b, s >= 0: every finite bound is
        // a row. Which bounds are finite does not depend on x0, so the rows stay fixed.
        let mut rows = Vec::new();
        for i in 0..c.n_rows() {
            if c.upper[i].is_finite() {
                rows.push((i, true));
            }
            if c.lower[i].is_finite() {
                rows.push((i, false));
            }
        }
        let a = DMatrix::from_fn(rows.len(), c.n_vars, |k, j| {
            let (i, upper) = rows[k];
            if upper { c.c[(i, j)] } else { -c.c[(i, j)] }
        });
        let p_mat = csc(&(&c.h * 2.0).upper_triangle());
        let mut settings = DefaultSettingsBuilder::default();
        settings.verbose(false).presolve_enable(false);
        if accuracy == Accuracy::Exact {
            settings
                .tol_gap_abs(1e-10)
                .tol_gap_rel(1e-10)
                .tol_feas(1e-10);
        }
        let b = vec![0.0; rows.len()];
        let cones = [NonnegativeConeT(b.len())];
        let q = vec![0.0; c.n_vars];
        let solver =
            DefaultSolver::new(&p_mat, &q, &csc(&a), &b, &cones, settings.build().ok()?).ok()?;
        Some(Self {
            qp,
            rows,
            b,
            q,
            nu: p.problem.nu(),
            accuracy,
            inputs: Vec::new(),
            solver,
        })
    }

    /// Solves the QP for the state `x0`; `None` if Clarabel does not report success.
    pub fn solve(&mut self, x0: &[f64]) -> Option<&[f64]> {
        let (q, lo, hi) = self.qp.at(x0);
        self.q.copy_from_slice(q.as_slice());
        for (b, &(i, upper)) in self.b.iter_mut().zip(&self.rows) {
            *b = if upper { hi[i] } else { -lo[i] };
        }
        self.solver.update_q(&self.q).ok()?;
        self.solver.update_b(&self.b).ok()?;
        self.solver.solve();
        if !matches!(
            self.solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return None;
        }
        let mut v = DVector::from_column_slice(&self.solver.solution.x);
        if self.accuracy == Accuracy::Exact {
            // A reference that cannot be certified is no reference.
            v = polish(&self.qp.dense, &q, &lo, &hi, &v)?;
        }
        let u = self.qp.inputs(v.as_slice(), x0);
        self.inputs.clear();
        self.inputs.extend_from_slice(u.as_slice());
        Some(self.solution())
    }

    /// Whether the QP at the state `x0` has a solution, by Clarabel's verdict: `Some(false)`
    /// when Clarabel reports (almost) primal infeasibility, `None` when it reports neither.
    pub fn feasible(&mut self, x0: &[f64]) -> Option<bool> {
        if self.solve(x0).is_some() {
            return Some(true);
        }
        matches!(
            self.solver.solution.status,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible
        )
        .then_some(false)
    }

    /// The stacked inputs of the last successful solve (the QP's decision variable mapped to
    /// the inputs it stands for).
    pub fn solution(&self) -> &[f64] {
        &self.inputs
    }

    /// Interior-point iterations of the last solve.
    pub fn iterations(&self) -> u32 {
        self.solver.info.iterations
    }

    /// Inputs per stage: the first input is `solution()[..inputs_per_stage()]`.
    pub fn inputs_per_stage(&self) -> usize {
        self.nu
    }
}

/// Refines `u`, a near-solution of `min U'HU + q'U s.t. lo <= CU <= hi` (`U` being the decision
/// variable of the condensed QP, whatever its feedback), to the exact solution:
/// starting from the bounds `u` (nearly) touches, solves the KKT system of a working set of
/// active bounds, adds the most violated bound or drops the multiplier of the most wrong sign,
/// and stops when the point holds every bound and every multiplier has the right sign (to
/// 1e-9): then it satisfies the KKT conditions of the convex QP and is its solution. `None` if
/// that takes more than 200 changes of the working set.
///
/// Why: the QPs of long horizons are badly conditioned (cond(H) 1.7e8 at N = 40), and an
/// interior-point answer at tolerance 1e-10 was seen 3e-3 away from the solution in an input,
/// short of a bound it should touch, with an objective only 3e-7 (relative) too high. That
/// would make it a poor yardstick for first-input errors of 1e-3.
pub fn polish(
    c: &mpcgen::condense::DenseQp,
    q: &DVector<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
    u: &DVector<f64>,
) -> Option<DVector<f64>> {
    const TOL: f64 = 1e-9;
    let n = c.n_vars;
    let tol = |b: f64| TOL * (1.0 + b.abs());
    let cu = &c.c * u;
    // (row, upper?) of each bound in the working set.
    let mut working: Vec<(usize, bool)> = (0..c.n_rows())
        .filter_map(|i| {
            let near = |b: f64| b.is_finite() && (cu[i] - b).abs() <= 1e-6 * (1.0 + b.abs());
            if near(hi[i]) {
                Some((i, true))
            } else if near(lo[i]) {
                Some((i, false))
            } else {
                None
            }
        })
        .collect();
    for _ in 0..200 {
        let k = working.len();
        let mut kkt = DMatrix::zeros(n + k, n + k);
        kkt.view_mut((0, 0), (n, n)).copy_from(&(&c.h * 2.0));
        let mut rhs = DVector::zeros(n + k);
        rhs.rows_mut(0, n).copy_from(&(-q));
        for (j, &(i, upper)) in working.iter().enumerate() {
            for col in 0..n {
                kkt[(n + j, col)] = c.c[(i, col)];
                kkt[(col, n + j)] = c.c[(i, col)];
            }
            rhs[n + j] = if upper { hi[i] } else { lo[i] };
        }
        let sol = kkt.lu().solve(&rhs)?;
        let candidate = sol.rows(0, n).into_owned();
        let cc = &c.c * &candidate;
        // The most violated bound, if any.
        let violated = (0..c.n_rows())
            .flat_map(|i| {
                [
                    (i, true, cc[i] - hi[i] - tol(hi[i])),
                    (i, false, lo[i] - cc[i] - tol(lo[i])),
                ]
            })
            .filter(|&(_, _, v)| v > 0.0)
            .max_by(|a, b| a.2.total_cmp(&b.2));
        if let Some((i, upper, _)) = violated {
            working.push((i, upper));
            continue;
        }
        // Upper bounds need multipliers >= 0, lower bounds <= 0, each to a floor of its own
        // (a floor scaled by the largest multiplier lets a wrong sign pass on a row that hardly
        // couples to that one).
        let wrong = (0..k)
            .map(|j| {
                (
                    j,
                    if working[j].1 {
                        -sol[n + j]
                    } else {
                        sol[n + j]
                    },
                )
            })
            .filter(|&(_, w)| w > TOL)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match wrong {
            Some((j, _)) => {
                working.swap_remove(j);
            }
            None => return Some(candidate),
        }
    }
    None
}

/// How much of what `Solved` promises a solved plan `plan` uses up, against the exact plan
/// `exact` (1 is all of it; above 1 the promise is broken). A polished plan promises each of
/// its `nu` first inputs within `accuracy` relative to `max(1, |u*|)`; ADMM's promises the
/// whole plan within `sqrt(eps_abs) (1 + max |u_k|)` of the optimum, in the 2-norm.
pub fn share_of_promise(
    plan: &[f64],
    exact: &[f64],
    nu: usize,
    polished: bool,
    accuracy: f64,
    eps_abs: f64,
) -> f64 {
    if polished {
        plan.iter()
            .zip(exact)
            .take(nu)
            .map(|(a, b)| (a - b).abs() / b.abs().max(1.0) / accuracy)
            .fold(0.0, f64::max)
    } else {
        let distance = plan
            .iter()
            .zip(exact)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        let largest = plan.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        distance / (eps_abs.sqrt() * (1.0 + largest))
    }
}

/// How far, relative to `max(1, |u*|)`, a polished first input of `p`'s solver may be from
/// [`exact_plan`]'s: what the generated docs state, `max(cond(H) eps, check)` in the solver's
/// scalar type (the check's 1e-9, 1e-4 in f32), plus the reference's own `cond(H) eps` in f64.
pub fn polished_accuracy(p: &Prepared) -> f64 {
    let check = if p.problem.settings.scalar == mpcgen::validate::Scalar::F32 {
        1e-4
    } else {
        1e-9
    };
    p.conditioning.accuracy.max(check) + p.condensed.h_condition * f64::EPSILON
}

/// `(q, l, u)` of `dense` at the state `x0` after the input `u_prev`, with the references
/// `(x_ref, u_ref)`.
fn qp_after(
    dense: &mpcgen::condense::DenseQp,
    x0: &DVector<f64>,
    u_prev: &DVector<f64>,
    (x_ref, u_ref): (&DVector<f64>, &DVector<f64>),
) -> (DVector<f64>, DVector<f64>, DVector<f64>) {
    let q = dense.linear_term(x0, x_ref, u_ref) + &dense.q_from_u_prev * u_prev;
    let (lo, hi) = dense.bounds(x0);
    let shift = &dense.rows_from_u_prev * u_prev;
    (q, lo - &shift, hi - shift)
}

/// What Clarabel says of the QP from `x0` after the input `data.u_prev` (constant references,
/// no affine term), its plan refined to the exact solution: Clarabel's answer on the sparse QP,
/// refined on its active set ([`polish`]) in the condensed QP as generated, whose `H`
/// (prestabilised where mpcgen chose so) resolves it. `Unknown` where the refinement fails.
pub fn exact_plan(
    p: &mpcgen::validate::Problem,
    data: &sparse::Data,
    x0: &[f64],
) -> sparse::Verdict {
    let plan = match sparse::classify(p, data, x0) {
        sparse::Verdict::Feasible(plan) => plan,
        other => return other,
    };
    let dense = mpcgen::condense::DenseQp::new(p);
    let x0 = DVector::from_column_slice(x0);
    let (q, lo, hi) = qp_after(&dense, &x0, &data.u_prev, (&p.x_ref, &p.u_ref));
    let n = dense.n_vars;
    // The decision variable of the sparse answer: U = S x0 + T V.
    let t = dense.c.rows(0, n).into_owned();
    let free = dense.free.rows(0, n) * &x0;
    let refined = t
        .lu()
        .solve(&(DVector::from_vec(plan) - free))
        .and_then(|v| polish(&dense, &q, &lo, &hi, &v));
    match refined {
        Some(v) => sparse::Verdict::Feasible(dense.inputs(&v, &x0).as_slice().to_vec()),
        None => sparse::Verdict::Unknown,
    }
}

/// Solves the condensed QP `min U'HU + q'U s.t. l <= CU <= u` for this state and these
/// references with Clarabel at high accuracy, polished on its active set; `None` if Clarabel
/// does not report success or the polished point is not certified optimal.
pub fn reference_solution(
    p: &Prepared,
    x0: &[f64],
    x_ref: &[f64],
    u_ref: &[f64],
) -> Option<DVector<f64>> {
    let mut qp = ClarabelQp::new(p, x_ref, u_ref, Accuracy::Exact)?;
    qp.solve(x0).map(DVector::from_column_slice)
}

/// The MPC cost (`mpcgen::algorithm`, section 1) for the stacked inputs `u`, by simulation.
pub fn objective(p: &Prepared, x0: &[f64], u: &DVector<f64>, x_ref: &[f64], u_ref: &[f64]) -> f64 {
    mpcgen::condense::simulated_cost(
        &p.problem,
        &DVector::from_column_slice(x0),
        u,
        &DVector::from_column_slice(x_ref),
        &DVector::from_column_slice(u_ref),
    )
}

/// The largest amount by which the stacked inputs `u`, or the states they lead to from `x0`
/// (by simulation), violate a bound of the problem.
pub fn bound_violation(p: &Prepared, x0: &[f64], u: &DVector<f64>) -> f64 {
    let pr = &p.problem;
    let outside = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
    let mut x = DVector::from_column_slice(x0);
    let mut worst = 0.0f64;
    for k in 0..pr.horizon {
        let uk = u.rows(k * pr.nu(), pr.nu());
        for j in 0..pr.nu() {
            worst = worst.max(outside(uk[j], pr.u_min[j], pr.u_max[j]));
        }
        x = &pr.a * &x + &pr.b * uk;
        for i in 0..pr.nx() {
            worst = worst.max(outside(x[i], pr.x_min[i], pr.x_max[i]));
        }
    }
    worst
}
