//! OSQP 0.6 (C, through the `osqp` crate) on the condensed QP, set up once per closed loop;
//! each solve forms q and the bounds for the state, updates them and solves. Building it needs
//! `cmake` (see the README), hence the `osqp` feature.

use nalgebra::DVector;
use osqp::{CscMatrix, Problem, Settings, Status};

use mpcgen_tests::StateQp;

use crate::{Outcome, QpSolver};

/// OSQP's stand-in for an infinite bound.
const OSQP_INFTY: f64 = 1e30;

/// How OSQP is configured beyond the shared tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OsqpSettings {
    /// OSQP's own adaptive rho (which refactors its KKT matrix when rho changes).
    pub adaptive_rho: bool,
    /// Start from the previous solution.
    pub warm_start: bool,
}

/// OSQP on the condensed QP `min U'HU + q'U s.t. l <= CU <= u`.
pub struct Osqp {
    qp: StateQp,
    nu: usize,
    problem: Problem,
    u0: Vec<f64>,
}

impl Osqp {
    /// OSQP for `p` with tolerances `eps_abs`, `eps_rel`, `max_iter` 1000 and otherwise its
    /// defaults (initial rho 0.1, relaxation 1.6, Ruiz scaling, termination checked every 25
    /// iterations). With adaptive rho, it is adapted every 25 iterations rather than on
    /// OSQP's default timer, so that runs are repeatable.
    pub fn new(p: &mpcgen::Prepared, eps_abs: f64, eps_rel: f64, how: OsqpSettings) -> Self {
        let qp = StateQp::new(p, p.problem.x_ref.as_slice(), p.problem.u_ref.as_slice());
        let c = &qp.dense;
        let dense = |m: &nalgebra::DMatrix<f64>| {
            CscMatrix::from_column_iter_dense(m.nrows(), m.ncols(), m.iter().copied())
        };
        // OSQP minimises x'Px/2 + q'x.
        let p_mat = dense(&(&c.h * 2.0)).into_upper_tri();
        let settings = Settings::default()
            .verbose(false)
            .eps_abs(eps_abs)
            .eps_rel(eps_rel)
            .max_iter(1000)
            .adaptive_rho(how.adaptive_rho)
            .adaptive_rho_interval(Some(25))
            .warm_start(how.warm_start);
        let problem = Problem::new(
            p_mat,
            &vec![0.0; c.n_vars],
            dense(&c.c),
            &clip(&c.lower),
            &clip(&c.upper),
            &settings,
        )
        .expect("OSQP accepts the condensed QP");
        Self {
            qp,
            nu: p.problem.nu(),
            problem,
            u0: vec![0.0; p.problem.nu()],
        }
    }
}

fn clip(v: &DVector<f64>) -> Vec<f64> {
    v.iter().map(|x| x.clamp(-OSQP_INFTY, OSQP_INFTY)).collect()
}

impl QpSolver for Osqp {
    fn solve(&mut self, x0: &[f64]) -> Outcome {
        let (q, lo, hi) = self.qp.at(x0);
        self.problem.update_lin_cost(q.as_slice());
        self.problem.update_bounds(&clip(&lo), &clip(&hi));
        let status = self.problem.solve();
        // Whatever the status, the iterate it ended on is the input a controller would apply.
        if let Some(v) = status.x() {
            self.u0
                .copy_from_slice(&self.qp.inputs(v, x0).as_slice()[..self.nu]);
        }
        Outcome {
            solved: matches!(status, Status::Solved(_)),
            iterations: status.iter(),
            polished: false,
        }
    }

    fn first_input(&self) -> Vec<f64> {
        self.u0.clone()
    }
}
