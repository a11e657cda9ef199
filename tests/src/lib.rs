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
pub use random::Lcg;

/// The random quadcopter states of PERFORMANCE.md: roll, pitch and yaw in ±0.2 rad, x and y
/// in ±1 m, z in ±0.5 m, all rates zero. All are feasible (the angles are inside ±pi/6 and
/// z above -1).
pub fn quadcopter_state(rng: &mut Lcg) -> [f64; 12] {
    let mut x = [0.0; 12];
    for i in 0..3 {
        x[i] = rng.uniform(-0.2, 0.2);
    }
    x[3] = rng.uniform(-1.0, 1.0);
    x[4] = rng.uniform(-1.0, 1.0);
    x[5] = rng.uniform(-0.5, 0.5);
    x
}

fn csc(m: &DMatrix<f64>) -> CscMatrix<f64> {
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

/// Solves the condensed QP `min U'HU + q'U s.t. l <= CU <= u` for this state and these
/// references with Clarabel at high accuracy; `None` if Clarabel does not report success.
pub fn reference_solution(
    p: &Prepared,
    x0: &[f64],
    x_ref: &[f64],
    u_ref: &[f64],
) -> Option<DVector<f64>> {
    let c = &p.condensed;
    let x0 = DVector::from_column_slice(x0);
    let q = c.linear_term(
        &x0,
        &DVector::from_column_slice(x_ref),
        &DVector::from_column_slice(u_ref),
    );
    let (lo, hi) = c.bounds(&x0);
    // Clarabel minimises x'Px/2 + q'x subject to Ax + s = b, s >= 0: every finite bound is a row.
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut b = Vec::new();
    for i in 0..c.m() {
        let row: Vec<f64> = c.c.row(i).iter().copied().collect();
        if hi[i].is_finite() {
            rows.push(row.clone());
            b.push(hi[i]);
        }
        if lo[i].is_finite() {
            rows.push(row.iter().map(|v| -v).collect());
            b.push(-lo[i]);
        }
    }
    let a = DMatrix::from_fn(rows.len(), c.n, |i, j| rows[i][j]);
    let p_mat = csc(&(&c.h * 2.0).upper_triangle());
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .build()
        .ok()?;
    let cones = [NonnegativeConeT(b.len())];
    let mut solver =
        DefaultSolver::new(&p_mat, q.as_slice(), &csc(&a), &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some(DVector::from_vec(solver.solution.x.clone()))
        }
        _ => None,
    }
}

/// The MPC cost of DESIGN.md §1 for the stacked inputs `u` (by simulation).
pub fn objective(p: &Prepared, x0: &[f64], u: &DVector<f64>, x_ref: &[f64], u_ref: &[f64]) -> f64 {
    mpcgen::condense::simulated_cost(
        &p.problem,
        &DVector::from_column_slice(x0),
        u,
        &DVector::from_column_slice(x_ref),
        &DVector::from_column_slice(u_ref),
    )
}

/// The largest amount by which `u` violates a bound of the condensed QP at this state.
pub fn bound_violation(p: &Prepared, x0: &[f64], u: &DVector<f64>) -> f64 {
    let c = &p.condensed;
    let (lo, hi) = c.bounds(&DVector::from_column_slice(x0));
    let cu = &c.c * u;
    (0..c.m())
        .map(|i| (lo[i] - cu[i]).max(cu[i] - hi[i]).max(0.0))
        .fold(0.0, f64::max)
}
