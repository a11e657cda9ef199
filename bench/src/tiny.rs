//! tinympc-rs, the closest prior art: ADMM on the uncondensed problem with a Riccati cache per
//! rho. It solves its own formulation of the same MPC problem: the same model, stage costs,
//! reference and bounds, but its terminal cost is the infinite-horizon LQR cost of the
//! rho-augmented weights (not `P = Q`), so its exact answer differs slightly from the
//! condensed QP's; the benchmark reports its first-input error against the latter anyway,
//! because that is the answer a user wants.

use nalgebra034::{SMatrix, SVector};
use tinympc_rs::policy::FixedPolicy;
use tinympc_rs::project::time::{Fixed, Ranged};
use tinympc_rs::{Constraint, Solver, TerminationReason};

use crate::{Outcome, QpSolver};

/// How tinympc-rs is configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TinySettings {
    /// The penalty (one Riccati cache).
    pub rho: f64,
    /// `None`: tinympc-rs's defaults (tolerances 1e-2, 50 iterations); `Some(eps)`: primal and
    /// dual tolerance `eps` and 1000 iterations, the class of mpcgen's defaults.
    pub tolerance: Option<f64>,
}

impl TinySettings {
    /// tinympc-rs's defaults with rho = 1, as TinyMPC's quadrotor example.
    pub const DEFAULT: Self = Self {
        rho: 1.0,
        tolerance: None,
    };
}

type StateBounds<const NX: usize, const HX: usize> =
    Constraint<f64, Ranged<tinympc_rs::Box<f64, NX>>, NX, HX>;
type InputBounds<const NU: usize, const HU: usize> =
    Constraint<f64, Fixed<tinympc_rs::Box<f64, NU>>, NU, HU>;

/// tinympc-rs on an MPC problem with `HX = N + 1` states and `HU = N` inputs per prediction.
pub struct Tiny<const NX: usize, const NU: usize, const HX: usize, const HU: usize> {
    mpc: Solver<f64, FixedPolicy<f64, NX, NU>, NX, NU, HX, HU>,
    x_ref: SMatrix<f64, NX, HX>,
    x_con: [StateBounds<NX, HX>; 1],
    u_con: [InputBounds<NU, HU>; 1],
    u0: SVector<f64, NU>,
}

fn to_static<const R: usize, const C: usize>(m: &nalgebra::DMatrix<f64>) -> SMatrix<f64, R, C> {
    SMatrix::from_fn(|i, j| m[(i, j)])
}

fn to_vector<const R: usize>(v: &nalgebra::DVector<f64>) -> SVector<f64, R> {
    SVector::from_fn(|i, _| v[i])
}

impl<const NX: usize, const NU: usize, const HX: usize, const HU: usize> Tiny<NX, NU, HX, HU> {
    /// tinympc-rs for the problem `p` (whose horizon must be `HU`), or its setup error.
    pub fn new(p: &mpcgen::Problem, settings: TinySettings) -> Result<Self, tinympc_rs::Error> {
        assert_eq!(p.horizon, HU, "tinympc-rs predicts HU = N inputs");
        let (a, b) = (to_static(&p.a), to_static(&p.b));
        // 1000 Riccati sweeps: the infinite-horizon LQR of the augmented weights, converged.
        let policy = FixedPolicy::new(
            settings.rho,
            1000,
            &a,
            &b,
            &to_static(&p.q),
            &to_static(&p.r),
            &SMatrix::zeros(),
        )?;
        let mut mpc = Solver::new(a, b, policy);
        if let Some(eps) = settings.tolerance {
            mpc.config.prim_tol = eps;
            mpc.config.dual_tol = eps;
            mpc.config.max_iter = 1000;
        }
        let x_box = tinympc_rs::Box {
            lower: to_vector(&p.x_min),
            upper: to_vector(&p.x_max),
        };
        let u_box = tinympc_rs::Box {
            lower: to_vector(&p.u_min),
            upper: to_vector(&p.u_max),
        };
        let x_ref = to_vector::<NX>(&p.x_ref);
        Ok(Self {
            mpc,
            x_ref: SMatrix::from_fn(|i, _| x_ref[i]),
            // The state bounds hold from x_1 on, as in mpcgen's formulation (x_0 is given).
            x_con: [Constraint::new(Ranged::new(x_box, 1..HX))],
            u_con: [Constraint::new(Fixed::new(u_box))],
            u0: SVector::zeros(),
        })
    }
}

impl<const NX: usize, const NU: usize, const HX: usize, const HU: usize> QpSolver
    for Tiny<NX, NU, HX, HU>
{
    fn solve(&mut self, x0: &[f64]) -> Outcome {
        let solution = self.mpc.solve(
            SVector::from_column_slice(x0),
            Some(&self.x_ref),
            None,
            Some(&mut self.x_con),
            Some(&mut self.u_con),
        );
        self.u0 = solution.u_now();
        Outcome {
            solved: solution.reason == TerminationReason::Converged,
            iterations: solution.iterations as u32,
            polished: false,
        }
    }

    fn first_input(&self) -> Vec<f64> {
        self.u0.iter().copied().collect()
    }
}
