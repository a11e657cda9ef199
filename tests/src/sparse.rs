//! The MPC problem as written, before condensing: states and inputs both decision variables,
//! the dynamics as equality rows, one slack per soft state row. Solved by Clarabel, it is the
//! reference for the features that condensing and the generated solver's z step handle in
//! their own way (soft bounds, an affine term, per-stage references), so that the two share
//! nothing but the problem.

use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, ZeroConeT,
};
use mpcgen::validate::Problem;
use nalgebra::{DMatrix, DVector};

/// What a solve is given besides the problem's matrices: the references per stage, the
/// affine term and the bounds, as a user may set them at run time.
#[derive(Debug, Clone)]
pub struct Data {
    /// `x_ref` of `x_1 .. x_N`.
    pub x_ref: Vec<DVector<f64>>,
    /// `u_ref` of `u_0 .. u_(N-1)`.
    pub u_ref: Vec<DVector<f64>>,
    /// The affine term `c`.
    pub c: DVector<f64>,
    /// The previous input `u_(-1)` of the rates.
    pub u_prev: DVector<f64>,
}

impl Data {
    /// The problem file's references (the same at every stage) and affine term.
    pub fn of(p: &Problem) -> Self {
        Self {
            x_ref: vec![p.x_ref.clone(); p.horizon],
            u_ref: vec![p.u_ref.clone(); p.horizon],
            c: p.c.clone().unwrap_or_else(|| DVector::zeros(p.nx())),
            u_prev: DVector::zeros(p.nu()),
        }
    }
}

/// The states `x_1 .. x_N` the stacked inputs `u` lead to from `x0`.
pub fn simulate(p: &Problem, data: &Data, x0: &[f64], u: &[f64]) -> Vec<DVector<f64>> {
    let mut x = DVector::from_column_slice(x0);
    (0..p.horizon)
        .map(|k| {
            let uk = DVector::from_column_slice(&u[k * p.nu()..(k + 1) * p.nu()]);
            x = &p.a * &x + &p.b * uk + &data.c;
            x.clone()
        })
        .collect()
}

/// The cost the solver minimises, of the stacked inputs `u` from `x0`, by simulation: the
/// state terms of `x_1 .. x_N` (that of `x_0` is a constant), the input and rate terms and the
/// soft bounds' penalties.
pub fn cost(p: &Problem, data: &Data, x0: &[f64], u: &[f64]) -> f64 {
    let xs = simulate(p, data, x0, u);
    let mut total = 0.0;
    for k in 0..p.horizon {
        let uk = DVector::from_column_slice(&u[k * p.nu()..(k + 1) * p.nu()]);
        let du = &uk - &data.u_ref[k];
        total += du.dot(&(&p.r * &du));
        if let Some(r_delta) = &p.r_delta {
            let before = if k > 0 {
                DVector::from_column_slice(&u[(k - 1) * p.nu()..k * p.nu()])
            } else {
                data.u_prev.clone()
            };
            let rate = uk - before;
            total += rate.dot(&(r_delta * &rate));
        }
        let dx = &xs[k] - &data.x_ref[k];
        let w = if k + 1 == p.horizon { &p.p } else { &p.q };
        total += dx.dot(&(w * &dx));
        for (i, soft) in p.soft.iter().enumerate() {
            if let Some((w1, w2)) = soft {
                let e = (xs[k][i] - p.x_max[i]).max(p.x_min[i] - xs[k][i]).max(0.0);
                total += w1 * e + w2 * e * e;
            }
        }
        if let Some((e_mat, e_min, e_max)) = &p.outputs {
            let y = e_mat * &xs[k];
            for (r, soft) in p.output_soft.iter().enumerate() {
                if let Some((w1, w2)) = soft {
                    let e = (y[r] - e_max[r]).max(e_min[r] - y[r]).max(0.0);
                    total += w1 * e + w2 * e * e;
                }
            }
        }
    }
    total
}

/// The largest violation of a hard bound by the inputs `u`, their rates or the states they
/// lead to.
pub fn hard_violation(p: &Problem, data: &Data, x0: &[f64], u: &[f64]) -> f64 {
    let outside = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
    let mut worst = 0.0f64;
    for (k, x) in simulate(p, data, x0, u).iter().enumerate() {
        for j in 0..p.nu() {
            worst = worst.max(outside(u[k * p.nu() + j], p.u_min[j], p.u_max[j]));
            let before = if k > 0 {
                u[(k - 1) * p.nu() + j]
            } else {
                data.u_prev[j]
            };
            worst = worst.max(outside(
                u[k * p.nu() + j] - before,
                p.du_min[j],
                p.du_max[j],
            ));
        }
        for i in (0..p.nx()).filter(|&i| p.soft.get(i).is_none_or(Option::is_none)) {
            worst = worst.max(outside(x[i], p.x_min[i], p.x_max[i]));
        }
        if let Some((e, e_min, e_max)) = &p.outputs {
            let y = e * x;
            for r in (0..e.nrows()).filter(|&r| p.output_soft.get(r).is_none_or(Option::is_none)) {
                worst = worst.max(outside(y[r], e_min[r], e_max[r]));
            }
        }
    }
    worst
}

/// The stacked inputs of the exact solution from `x0`, by Clarabel at tolerances 1e-10;
/// `None` unless Clarabel reports success.
pub fn solve(p: &Problem, data: &Data, x0: &[f64]) -> Option<Vec<f64>> {
    match classify(p, data, x0) {
        Verdict::Feasible(u) => Some(u),
        _ => None,
    }
}

/// What Clarabel says of the QP from `x0`.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Solved: the stacked inputs of its solution.
    Feasible(Vec<f64>),
    /// (Almost) primal infeasible.
    Infeasible,
    /// Neither: Clarabel gave up or could not set the problem up.
    Unknown,
}

/// [`solve`], with Clarabel's verdict on a QP it does not solve.
pub fn classify(p: &Problem, data: &Data, x0: &[f64]) -> Verdict {
    classified(p, data, x0).unwrap_or(Verdict::Unknown)
}

fn classified(p: &Problem, data: &Data, x0: &[f64]) -> Option<Verdict> {
    let (nx, nu, horizon) = (p.nx(), p.nu(), p.horizon);
    let soft: Vec<(usize, f64, f64)> = p
        .soft
        .iter()
        .enumerate()
        .filter_map(|(i, w)| w.map(|(w1, w2)| (i, w1, w2)))
        .collect();
    let soft_outputs: Vec<(usize, f64, f64)> = p
        .output_soft
        .iter()
        .enumerate()
        .filter_map(|(r, w)| w.map(|(w1, w2)| (r, w1, w2)))
        .collect();
    let (n_u, n_x) = (nu * horizon, nx * horizon);
    let n_t = (soft.len() + soft_outputs.len()) * horizon;
    let n = n_u + n_x + n_t;
    let (u_at, x_at) = (
        |k: usize, j: usize| k * nu + j,
        |k: usize, i: usize| n_u + k * nx + i,
    );
    // The slacks of a stage: the soft states', then the soft output rows'.
    let t_at = |k: usize, s: usize| n_u + n_x + k * (soft.len() + soft_outputs.len()) + s;

    let mut hess = DMatrix::zeros(n, n);
    let mut lin = DVector::zeros(n);
    for k in 0..horizon {
        let r_ref = &p.r * &data.u_ref[k] * -2.0;
        let w = if k + 1 == horizon { &p.p } else { &p.q };
        let x_ref = w * &data.x_ref[k] * -2.0;
        for a in 0..nu {
            lin[u_at(k, a)] = r_ref[a];
            for b in 0..nu {
                hess[(u_at(k, a), u_at(k, b))] = 2.0 * p.r[(a, b)];
            }
        }
        // (u_k - u_(k-1))' R_delta (u_k - u_(k-1)), u_(-1) given.
        if let Some(rd) = &p.r_delta {
            for a in 0..nu {
                for b in 0..nu {
                    hess[(u_at(k, a), u_at(k, b))] += 2.0 * rd[(a, b)];
                    if k > 0 {
                        hess[(u_at(k - 1, a), u_at(k - 1, b))] += 2.0 * rd[(a, b)];
                        hess[(u_at(k, a), u_at(k - 1, b))] -= 2.0 * rd[(a, b)];
                        hess[(u_at(k - 1, a), u_at(k, b))] -= 2.0 * rd[(a, b)];
                    }
                }
            }
            if k == 0 {
                let g = rd * &data.u_prev * -2.0;
                for a in 0..nu {
                    lin[u_at(0, a)] += g[a];
                }
            }
        }
        for a in 0..nx {
            lin[x_at(k, a)] = x_ref[a];
            for b in 0..nx {
                hess[(x_at(k, a), x_at(k, b))] = 2.0 * w[(a, b)];
            }
        }
        for (s, &(_, w1, w2)) in soft.iter().chain(&soft_outputs).enumerate() {
            lin[t_at(k, s)] = w1;
            hess[(t_at(k, s), t_at(k, s))] = 2.0 * w2;
        }
    }

    // Rows: the dynamics (equalities), then `row . w <= b` for every finite bound.
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = Vec::new();
    let x0 = DVector::from_column_slice(x0);
    let free0 = &p.a * &x0 + &data.c;
    for k in 0..horizon {
        for i in 0..nx {
            let mut row = vec![(x_at(k, i), 1.0)];
            for j in 0..nu {
                row.push((u_at(k, j), -p.b[(i, j)]));
            }
            let rhs = if k == 0 {
                free0[i]
            } else {
                for l in 0..nx {
                    row.push((x_at(k - 1, l), -p.a[(i, l)]));
                }
                data.c[i]
            };
            rows.push((row, rhs));
        }
    }
    let equalities = rows.len();
    for k in 0..horizon {
        for j in 0..nu {
            if p.u_max[j].is_finite() {
                rows.push((vec![(u_at(k, j), 1.0)], p.u_max[j]));
            }
            if p.u_min[j].is_finite() {
                rows.push((vec![(u_at(k, j), -1.0)], -p.u_min[j]));
            }
            let (rate, shift) = if k > 0 {
                (vec![(u_at(k, j), 1.0), (u_at(k - 1, j), -1.0)], 0.0)
            } else {
                (vec![(u_at(k, j), 1.0)], data.u_prev[j])
            };
            if p.du_max[j].is_finite() {
                rows.push((rate.clone(), p.du_max[j] + shift));
            }
            if p.du_min[j].is_finite() {
                let negated = rate.iter().map(|&(c, v)| (c, -v)).collect();
                rows.push((negated, -(p.du_min[j] + shift)));
            }
        }
        for i in 0..nx {
            let slack = soft
                .iter()
                .position(|&(s, _, _)| s == i)
                .map(|s| t_at(k, s));
            let with_slack = |mut row: Vec<(usize, f64)>| {
                row.extend(slack.map(|t| (t, -1.0)));
                row
            };
            if p.x_max[i].is_finite() {
                rows.push((with_slack(vec![(x_at(k, i), 1.0)]), p.x_max[i]));
            }
            if p.x_min[i].is_finite() {
                rows.push((with_slack(vec![(x_at(k, i), -1.0)]), -p.x_min[i]));
            }
            if let Some(t) = slack {
                rows.push((vec![(t, -1.0)], 0.0));
            }
        }
        if let Some((e, e_min, e_max)) = &p.outputs {
            for r in 0..e.nrows() {
                let slack = soft_outputs
                    .iter()
                    .position(|&(q, _, _)| q == r)
                    .map(|s| t_at(k, soft.len() + s));
                let mut row: Vec<(usize, f64)> = (0..nx).map(|i| (x_at(k, i), e[(r, i)])).collect();
                let mut lower: Vec<(usize, f64)> = row.iter().map(|&(c, v)| (c, -v)).collect();
                if let Some(t) = slack {
                    row.push((t, -1.0));
                    lower.push((t, -1.0));
                    rows.push((vec![(t, -1.0)], 0.0));
                }
                if e_max[r].is_finite() {
                    rows.push((row, e_max[r]));
                }
                if e_min[r].is_finite() {
                    rows.push((lower, -e_min[r]));
                }
            }
        }
    }
    let mut a = DMatrix::zeros(rows.len(), n);
    let mut b = vec![0.0; rows.len()];
    for (r, (row, rhs)) in rows.iter().enumerate() {
        for &(col, v) in row {
            a[(r, col)] += v;
        }
        b[r] = *rhs;
    }
    let cones = [
        ZeroConeT(equalities),
        NonnegativeConeT(rows.len() - equalities),
    ];
    let mut settings = DefaultSettingsBuilder::default();
    settings
        .verbose(false)
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10);
    let mut solver = DefaultSolver::new(
        &crate::csc(&hess.upper_triangle()),
        lin.as_slice(),
        &crate::csc(&a),
        &b,
        &cones,
        settings.build().ok()?,
    )
    .ok()?;
    solver.solve();
    Some(match solver.solution.status {
        SolverStatus::Solved => Verdict::Feasible(solver.solution.x[..n_u].to_vec()),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Verdict::Infeasible
        }
        _ => Verdict::Unknown,
    })
}
