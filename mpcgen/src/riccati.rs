//! The discrete algebraic Riccati equation, for `P = "dare"` and `feedback = "lqr"`.
//!
//! ```text
//! P = Q + A'PA - A'PB (R + B'PB)^{-1} B'PA
//! ```
//!
//! Solved with the structure-preserving doubling algorithm (Chu, Fan, Lin, Wang 2004), which
//! converges quadratically to the stabilising solution when (A, B) is stabilisable and
//! (Q^{1/2}, A) detectable:
//!
//! ```text
//! A_0 = A, G_0 = B R^{-1} B', H_0 = Q, W_k = I + G_k H_k
//! A_{k+1} = A_k W_k^{-1} A_k
//! G_{k+1} = G_k + A_k W_k^{-1} G_k A_k'
//! H_{k+1} = H_k + A_k' H_k W_k^{-1} A_k          -> P
//! ```
//!
//! The result is not trusted on convergence alone: the Riccati residual and the closed-loop
//! spectral radius are checked before it is returned.

use nalgebra::DMatrix;

const MAX_DOUBLINGS: usize = 200;

/// The stabilising solution of the DARE, or why there is none.
pub fn solve_dare(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, String> {
    let n = a.nrows();
    let r_inv = r
        .clone()
        .cholesky()
        .ok_or("R is not positive definite")?
        .inverse();
    let mut ak = a.clone();
    let mut g = b * &r_inv * b.transpose();
    let mut h = q.clone();
    let eye = DMatrix::<f64>::identity(n, n);
    // P scales with (Q, R) scaled together, so the thresholds do too: a double integrator with
    // weights of 1e16 is as stabilisable as one with weights of 1.
    let scale = q.norm().max(r.norm());
    let mut converged = false;
    for _ in 0..MAX_DOUBLINGS {
        let w = &eye + &g * &h;
        let w_inv = w
            .try_inverse()
            .ok_or("the doubling iteration broke down (singular I + GH)")?;
        let a_next = &ak * &w_inv * &ak;
        let g_next = &g + &ak * &w_inv * &g * ak.transpose();
        let h_next = &h + ak.transpose() * &h * &w_inv * &ak;
        let change = (&h_next - &h).norm();
        let size = h_next.norm();
        ak = a_next;
        g = g_next;
        h = h_next;
        if !size.is_finite() || size > 1e15 * scale.max(1.0) {
            return Err(
                "the Riccati iteration diverges; (A, B) is probably not stabilisable".into(),
            );
        }
        if change <= 1e-14 * size.max(scale.min(1.0)) {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(format!(
            "the Riccati iteration did not converge in {MAX_DOUBLINGS} doublings; \
             (A, B) may not be stabilisable or (Q, A) not detectable"
        ));
    }
    let p = (&h + h.transpose()) * 0.5;
    let residual = riccati_residual(a, b, q, r, &p);
    if residual > 1e-8 * p.norm().max(scale.min(1.0)) {
        return Err(format!(
            "the Riccati solution is inaccurate (residual {residual:e}); the problem is badly conditioned"
        ));
    }
    let radius = closed_loop_radius(a, b, r, &p);
    if !(radius < 1.0) {
        return Err(format!(
            "the Riccati solution does not stabilise the system (closed-loop spectral radius {radius}); \
             (A, B) is not stabilisable or (Q, A) not detectable"
        ));
    }
    Ok(p)
}

/// Frobenius norm of `Q + A'PA - A'PB (R + B'PB)^{-1} B'PA - P`.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let bpa = b.transpose() * p * a;
    let s = r + b.transpose() * p * b;
    let Some(s_inv) = s.try_inverse() else {
        return f64::INFINITY;
    };
    let rhs = q + a.transpose() * p * a - bpa.transpose() * s_inv * &bpa;
    (rhs - p).norm()
}

/// The LQR gain `K = (R + B'PB)^{-1} B'PA` for the Riccati solution `P`; `None` if
/// `R + B'PB` is singular.
pub fn lqr_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let s = r + b.transpose() * p * b;
    Some(s.try_inverse()? * b.transpose() * p * a)
}

/// Spectral radius of `A - B K` with the LQR gain `K`.
fn closed_loop_radius(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let Some(k) = lqr_gain(a, b, r, p) else {
        return f64::INFINITY;
    };
    spectral_radius(&(a - b * k))
}

/// The largest modulus of the eigenvalues of the square matrix `m`.
pub fn spectral_radius(m: &DMatrix<f64>) -> f64 {
    m.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_satisfies_the_riccati_equation() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.005, 0.1]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 0.5]));
        let r = DMatrix::from_element(1, 1, 0.1);
        let p = solve_dare(&a, &b, &q, &r).unwrap();
        assert!(riccati_residual(&a, &b, &q, &r, &p) < 1e-9 * p.norm());
        assert!(p.clone().symmetric_eigenvalues().min() > 0.0);
        assert!(closed_loop_radius(&a, &b, &r, &p) < 1.0);
    }

    /// Weights of 1e16 were called "probably not stabilisable" (an absolute threshold); the
    /// Riccati solution scales with the weights, in both directions.
    #[test]
    fn the_solution_scales_with_the_weights() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.1, 0.0, 1.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.005, 0.1]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![1.0, 0.1]));
        let r = DMatrix::from_element(1, 1, 0.01);
        let p = solve_dare(&a, &b, &q, &r).unwrap();
        for scale in [1e16, 1e-12] {
            let scaled = solve_dare(&a, &b, &(&q * scale), &(&r * scale)).unwrap();
            let err = (&scaled / scale - &p).norm() / p.norm();
            assert!(err < 1e-9, "scale {scale}: relative difference {err}");
        }
    }

    #[test]
    fn scalar_case_matches_the_closed_form() {
        // a = 2, b = 1, q = 1, r = 1: p^2 - 4p - 1 = 0 -> p = 2 + sqrt(5).
        let one = |x| DMatrix::from_element(1, 1, x);
        let p = solve_dare(&one(2.0), &one(1.0), &one(1.0), &one(1.0)).unwrap();
        assert!((p[(0, 0)] - (2.0 + 5f64.sqrt())).abs() < 1e-10);
    }

    #[test]
    fn unstabilisable_pair_is_an_error() {
        // The second state is unstable and not reached by the input.
        let a = DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 1.5]);
        let b = DMatrix::from_row_slice(2, 1, &[1.0, 0.0]);
        let q = DMatrix::identity(2, 2);
        let r = DMatrix::from_element(1, 1, 1.0);
        let err = solve_dare(&a, &b, &q, &r).unwrap_err();
        assert!(err.contains("stabilis"), "{err}");
    }
}
