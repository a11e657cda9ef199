//! Stage 3: eliminate the states and write the MPC problem as a dense QP in the inputs.
//!
//! With `X = [x_1; ...; x_N]`, `U = [u_0; ...; u_{N-1}]` the dynamics give `X = Phi x0 + Gamma U`,
//! `Phi = [A; A^2; ...; A^N]`, `Gamma` block lower triangular with block (i, j) = `A^(i-j) B`.
//! With `Qbar = blkdiag(Q, ..., Q, P)`, `Rbar = blkdiag(R, ..., R)` (DESIGN.md §2):
//!
//! ```text
//! cost(U) = U' H U + q' U + const,   H = Gamma' Qbar Gamma + Rbar
//! q       = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref
//!         = F x0 + G_x x_ref + G_u u_ref
//! l <= C U <= u,   C = [I; Gamma_f],   l = [U_min; X_min_f - Phi_f x0]
//! ```
//!
//! `Gamma_f` keeps the rows of `Gamma` whose state has a finite bound on at least one side; the
//! same states are kept at every stage because the bounds do not depend on the stage.

use nalgebra::{DMatrix, DVector};

use crate::error::Error;
use crate::validate::Problem;

/// The condensed QP and the maps from run-time data (x0, references) to its vectors.
#[derive(Debug, Clone)]
pub struct Condensed {
    /// Number of decision variables `nu * N`.
    pub n: usize,
    /// States (indices into x) whose bounds are kept, in order; the same at every stage.
    pub kept_states: Vec<usize>,
    /// Hessian `H` (n x n), symmetric positive definite; the cost is `U'HU + q'U + const`.
    pub h: DMatrix<f64>,
    /// `Phi` (nx N x nx): free response of the stacked states.
    pub phi: DMatrix<f64>,
    /// `Gamma` (nx N x n): forced response of the stacked states.
    pub gamma: DMatrix<f64>,
    /// Constraint matrix `C = [I; Gamma_f]` (m x n); rows `0..n` are the inputs.
    pub c: DMatrix<f64>,
    /// `Phi_f` (m_x x nx): the kept rows of `Phi`, which shift the state bounds with x0.
    pub phi_f: DMatrix<f64>,
    /// `F` (n x nx) in `q = F x0 + G_x x_ref + G_u u_ref`.
    pub q_from_x0: DMatrix<f64>,
    /// `G_x` (n x nx).
    pub q_from_x_ref: DMatrix<f64>,
    /// `G_u` (n x nu).
    pub q_from_u_ref: DMatrix<f64>,
    /// Lower bounds of `C U` for x0 = 0 (m).
    pub lower: DVector<f64>,
    /// Upper bounds of `C U` for x0 = 0 (m).
    pub upper: DVector<f64>,
    /// Condition number of `H` (ratio of its extreme eigenvalues).
    pub h_condition: f64,
}

impl Condensed {
    /// Number of constraint rows `m = n + m_x`.
    pub fn m(&self) -> usize {
        self.c.nrows()
    }

    /// Number of state rows kept, `m_x = N * kept_states.len()`.
    pub fn state_rows(&self) -> usize {
        self.c.nrows() - self.n
    }

    /// The linear cost term `q` for this state and these references.
    pub fn linear_term(
        &self,
        x0: &DVector<f64>,
        x_ref: &DVector<f64>,
        u_ref: &DVector<f64>,
    ) -> DVector<f64> {
        &self.q_from_x0 * x0 + &self.q_from_x_ref * x_ref + &self.q_from_u_ref * u_ref
    }

    /// The bounds `(l, u)` on `C U` for this state.
    pub fn bounds(&self, x0: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let mut shift = DVector::zeros(self.m());
        shift
            .rows_mut(self.n, self.state_rows())
            .copy_from(&(&self.phi_f * x0));
        (&self.lower - &shift, &self.upper - &shift)
    }
}

/// Condenses a validated problem. Fails only if `H` is numerically not positive definite.
pub fn condense(p: &Problem) -> Result<Condensed, Error> {
    let (nx, nu, big_n) = (p.nx(), p.nu(), p.horizon);
    let n = nu * big_n;

    // Powers A^0..A^N, computed once.
    let mut powers = Vec::with_capacity(big_n + 1);
    powers.push(DMatrix::<f64>::identity(nx, nx));
    for k in 0..big_n {
        powers.push(&p.a * &powers[k]);
    }
    let mut phi = DMatrix::zeros(nx * big_n, nx);
    let mut gamma = DMatrix::zeros(nx * big_n, n);
    for i in 0..big_n {
        phi.view_mut((i * nx, 0), (nx, nx))
            .copy_from(&powers[i + 1]);
        for j in 0..=i {
            gamma
                .view_mut((i * nx, j * nu), (nx, nu))
                .copy_from(&(&powers[i - j] * &p.b));
        }
    }

    let mut qbar = DMatrix::zeros(nx * big_n, nx * big_n);
    for i in 0..big_n {
        let w = if i + 1 == big_n { &p.p } else { &p.q };
        qbar.view_mut((i * nx, i * nx), (nx, nx)).copy_from(w);
    }
    let mut rbar = DMatrix::zeros(n, n);
    for i in 0..big_n {
        rbar.view_mut((i * nu, i * nu), (nu, nu)).copy_from(&p.r);
    }

    let gt_qbar = gamma.transpose() * &qbar;
    let mut h = &gt_qbar * &gamma + &rbar;
    // Symmetrise away the rounding of the product so the factorisations see an exact
    // symmetric matrix.
    h = (&h + h.transpose()) * 0.5;

    let q_from_x0 = &gt_qbar * &phi * 2.0;
    let stack_x = DMatrix::from_fn(nx * big_n, nx, |r, c| if r % nx == c { 1.0 } else { 0.0 });
    let stack_u = DMatrix::from_fn(n, nu, |r, c| if r % nu == c { 1.0 } else { 0.0 });
    let q_from_x_ref = &gt_qbar * &stack_x * -2.0;
    let q_from_u_ref = &rbar * &stack_u * -2.0;

    let kept_states: Vec<usize> = (0..nx)
        .filter(|&i| p.x_min[i].is_finite() || p.x_max[i].is_finite())
        .collect();
    let m_x = big_n * kept_states.len();
    let m = n + m_x;
    let mut c = DMatrix::zeros(m, n);
    c.view_mut((0, 0), (n, n)).fill_with_identity();
    let mut phi_f = DMatrix::zeros(m_x, nx);
    let mut lower = DVector::zeros(m);
    let mut upper = DVector::zeros(m);
    for k in 0..big_n {
        for j in 0..nu {
            lower[k * nu + j] = p.u_min[j];
            upper[k * nu + j] = p.u_max[j];
        }
        for (s, &i) in kept_states.iter().enumerate() {
            let row = k * kept_states.len() + s;
            c.row_mut(n + row).copy_from(&gamma.row(k * nx + i));
            phi_f.row_mut(row).copy_from(&phi.row(k * nx + i));
            lower[n + row] = p.x_min[i];
            upper[n + row] = p.x_max[i];
        }
    }

    let eig = h.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0) || h.clone().cholesky().is_none() {
        return Err(p
            .locations
            .r
            .error(format!(
                "the condensed Hessian H is not positive definite (smallest eigenvalue {lo:e}); \
                 make cost.R larger or better scaled"
            ))
            .into());
    }

    Ok(Condensed {
        n,
        kept_states,
        h,
        phi,
        gamma,
        c,
        phi_f,
        q_from_x0,
        q_from_x_ref,
        q_from_u_ref,
        lower,
        upper,
        h_condition: hi / lo,
    })
}

/// The MPC cost of DESIGN.md §1 for inputs `u` (stacked), evaluated by simulating the
/// dynamics: the independent reference the condensed QP is tested against.
pub fn simulated_cost(
    p: &Problem,
    x0: &DVector<f64>,
    u: &DVector<f64>,
    x_ref: &DVector<f64>,
    u_ref: &DVector<f64>,
) -> f64 {
    let (nu, big_n) = (p.nu(), p.horizon);
    let mut x = x0.clone();
    let mut cost = 0.0;
    for k in 0..big_n {
        let uk = u.rows(k * nu, nu).clone_owned();
        let dx = &x - x_ref;
        let du = &uk - u_ref;
        cost += dx.dot(&(&p.q * &dx)) + du.dot(&(&p.r * &du));
        x = &p.a * &x + &p.b * &uk;
    }
    let dx = &x - x_ref;
    cost + dx.dot(&(&p.p * &dx))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Lcg, random_problem};

    #[test]
    fn stacked_states_match_a_direct_simulation() {
        let mut rng = Lcg(7);
        for trial in 0..20 {
            let p = random_problem(&mut rng, trial);
            let c = condense(&p).unwrap();
            let (nx, nu) = (p.nx(), p.nu());
            let x0 = DVector::from_fn(nx, |_, _| rng.uniform(-1.0, 1.0));
            let u = DVector::from_fn(c.n, |_, _| rng.uniform(-1.0, 1.0));
            let stacked = &c.phi * &x0 + &c.gamma * &u;
            let mut x = x0.clone();
            for k in 0..p.horizon {
                x = &p.a * &x + &p.b * u.rows(k * nu, nu);
                let err = (&x - stacked.rows(k * nx, nx)).amax();
                assert!(
                    err <= 1e-9 * x.amax().max(1.0),
                    "trial {trial} stage {k}: {err}"
                );
            }
        }
    }

    #[test]
    fn quadratic_form_matches_the_simulated_cost() {
        let mut rng = Lcg(11);
        for trial in 0..20 {
            let p = random_problem(&mut rng, trial);
            let c = condense(&p).unwrap();
            let (nx, nu) = (p.nx(), p.nu());
            let x0 = DVector::from_fn(nx, |_, _| rng.uniform(-1.0, 1.0));
            let x_ref = DVector::from_fn(nx, |_, _| rng.uniform(-1.0, 1.0));
            let u_ref = DVector::from_fn(nu, |_, _| rng.uniform(-1.0, 1.0));
            let q = c.linear_term(&x0, &x_ref, &u_ref);
            let at = |u: &DVector<f64>| simulated_cost(&p, &x0, u, &x_ref, &u_ref);
            // The constant is the cost at U = 0; then the quadratic model must agree everywhere.
            let zero = DVector::zeros(c.n);
            let constant = at(&zero);
            for _ in 0..5 {
                let u = DVector::from_fn(c.n, |_, _| rng.uniform(-2.0, 2.0));
                let model = u.dot(&(&c.h * &u)) + q.dot(&u) + constant;
                let truth = at(&u);
                assert!(
                    (model - truth).abs() <= 1e-9 * truth.abs().max(1.0),
                    "trial {trial}: {model} vs {truth}"
                );
            }
        }
    }

    #[test]
    fn bounds_shift_with_the_free_response() {
        let mut rng = Lcg(5);
        let p = random_problem(&mut rng, 3);
        let c = condense(&p).unwrap();
        let x0 = DVector::from_fn(p.nx(), |_, _| rng.uniform(-1.0, 1.0));
        let u = DVector::from_fn(c.n, |_, _| rng.uniform(-1.0, 1.0));
        let (l, up) = c.bounds(&x0);
        // C U is within [l, u] exactly when the simulated states are within the state bounds.
        let cu = &c.c * &u;
        let stacked = &c.phi * &x0 + &c.gamma * &u;
        for k in 0..p.horizon {
            for (s, &i) in c.kept_states.iter().enumerate() {
                let row = c.n + k * c.kept_states.len() + s;
                let x = stacked[k * p.nx() + i];
                assert!(
                    ((cu[row] - l[row]) - (x - p.x_min[i])).abs() < 1e-9
                        || p.x_min[i].is_infinite()
                );
                assert!(
                    ((up[row] - cu[row]) - (p.x_max[i] - x)).abs() < 1e-9
                        || p.x_max[i].is_infinite()
                );
            }
        }
    }
}
