//! Stage 4: the ladder of penalties and the Cholesky factor of each rung's KKT matrix.
//!
//! The generated solver never factorises anything: a change of rho moves an index along
//! `rho * ratio^k` (the rungs in `[rho_min, rho_max]`, so the initial rho is one of them),
//! `ratio = 10^(1/steps_per_decade)`, and uses the factor of
//!
//! ```text
//! K_i = 2H + sigma I + rho_i C'C
//! ```
//!
//! precomputed here. Each factor is checked twice: the factorisation must succeed, and
//! `||K - L L'||_F / ||K||_F` must be at rounding level, so a badly conditioned rung is an
//! error at generation time rather than a wrong answer in flight.
//!
//! For `method = "fixed"` the ladder has the single rung `rho` (no snapping).

use nalgebra::DMatrix;

use crate::condense::Condensed;
use crate::error::Error;
use crate::validate::{Method, Problem};

/// Largest accepted relative factorisation residual `||K - LL'|| / ||K||`.
pub const MAX_FACTOR_RESIDUAL: f64 = 1e-12;

/// The rungs and their factors.
#[derive(Debug, Clone)]
pub struct Ladder {
    /// The penalties, increasing.
    pub rhos: Vec<f64>,
    /// For each rung, the lower-triangular Cholesky factor `L` of `K_i` (n x n).
    pub factors: Vec<DMatrix<f64>>,
    /// For each rung, the achieved `||K - LL'||_F / ||K||_F`.
    pub residuals: Vec<f64>,
    /// Index of the rung the solver starts on: the requested rho.
    pub initial: usize,
    /// Rungs moved up when rho is raised (at least one, zero for a single rung).
    pub steps_up: usize,
    /// Rungs moved down when rho is lowered (at least one, zero for a single rung).
    pub steps_down: usize,
    /// The ratio between neighbouring rungs (1 for a single rung).
    pub ratio: f64,
    /// With `polish` on and cond(H) within what the scalar type resolves
    /// ([`crate::validate::Settings::precision_limit`]), the factor `L` of `2H` for the exact
    /// finish and its achieved `||2H - LL'||_F / ||2H||_F`.
    pub exact: Option<(DMatrix<f64>, f64)>,
}

impl Ladder {
    /// Number of rungs.
    pub fn len(&self) -> usize {
        self.rhos.len()
    }

    /// Whether the ladder is empty (never, for a built ladder).
    pub fn is_empty(&self) -> bool {
        self.rhos.is_empty()
    }

    /// The factor by which one raise actually multiplies rho.
    pub fn effective_tau_incr(&self) -> f64 {
        self.ratio.powi(self.steps_up as i32)
    }

    /// The factor by which one lowering actually divides rho.
    pub fn effective_tau_decr(&self) -> f64 {
        self.ratio.powi(self.steps_down as i32)
    }

    /// Entries of one packed triangular factor: `n (n + 1) / 2`.
    pub fn packed_len(&self) -> usize {
        let n = self.factors.first().map_or(0, |f| f.nrows());
        n * (n + 1) / 2
    }

    /// Bytes all rungs' packed factors take when stored with `scalar_bytes`-wide numbers.
    pub fn table_bytes(&self, scalar_bytes: usize) -> usize {
        self.len() * self.packed_len() * scalar_bytes
    }
}

/// The rung values from the settings (before any factorisation).
pub fn rung_values(p: &Problem) -> (Vec<f64>, f64) {
    let s = &p.settings;
    if s.method == Method::Fixed {
        return (vec![s.rho], 1.0);
    }
    let ratio = 10f64.powf(1.0 / s.steps_per_decade as f64);
    // Validation refused a ladder whose rungs cannot be counted or exceed MAX_RUNGS.
    let (first, count) = s.rungs().unwrap_or((0, 1));
    // Each rung from its exponent (not by repeated multiplication) so rounding does not drift;
    // the exponent 0 is rho itself, exactly.
    let rhos = (first..)
        .take(count)
        .map(|k| s.rho * 10f64.powf(k as f64 / f64::from(s.steps_per_decade)))
        .collect();
    (rhos, ratio)
}

/// Builds the ladder for a condensed problem.
pub fn build(p: &Problem, c: &Condensed) -> Result<Ladder, Error> {
    let s = &p.settings;
    let (rhos, ratio) = rung_values(p);
    let n = c.n_vars;
    let base = &c.h * 2.0 + DMatrix::<f64>::identity(n, n) * s.sigma;
    let mut factors = Vec::with_capacity(rhos.len());
    let mut residuals = Vec::with_capacity(rhos.len());
    for &rho in &rhos {
        let k = &base + &c.ctc * rho;
        let Some(chol) = k.clone().cholesky() else {
            return Err(p
                .locations
                .sigma
                .error(format!(
                    "the KKT matrix for rho = {rho:e} is not positive definite; increase solver.sigma"
                ))
                .into());
        };
        let l = chol.l();
        let residual = (&k - &l * l.transpose()).norm() / k.norm();
        if !(residual <= MAX_FACTOR_RESIDUAL) {
            return Err(p
                .locations
                .sigma
                .error(format!(
                    "the Cholesky factor for rho = {rho:e} is inaccurate (relative residual {residual:e}); \
                     the problem is too badly scaled for this ladder"
                ))
                .into());
        }
        factors.push(l);
        residuals.push(residual);
    }
    let exact = if s.polish && c.h_condition <= s.precision_limit() {
        let h2 = &c.h * 2.0;
        let l = h2.clone().cholesky().map(|c| c.l());
        let residual = l.as_ref().map_or(f64::INFINITY, |l| {
            (&h2 - l * l.transpose()).norm() / h2.norm()
        });
        let Some(l) = l.filter(|_| residual <= MAX_FACTOR_RESIDUAL) else {
            return Err(p
                .locations
                .r
                .error(format!(
                    "the exact finish needs the Cholesky factor of 2H, which is too inaccurate here \
                     (relative residual {residual:e}); set solver.polish = false"
                ))
                .into());
        };
        Some((l, residual))
    } else {
        None
    };
    let initial = nearest_rung(&rhos, s.rho);
    let (steps_up, steps_down) = if rhos.len() == 1 {
        (0, 0)
    } else {
        let steps = |tau: f64| ((tau.ln() / ratio.ln()).round() as usize).max(1);
        (steps(s.tau_incr), steps(s.tau_decr))
    };
    Ok(Ladder {
        rhos,
        factors,
        residuals,
        initial,
        steps_up,
        steps_down,
        ratio,
        exact,
    })
}

/// The rung nearest to `rho` on a log scale.
fn nearest_rung(rhos: &[f64], rho: f64) -> usize {
    let mut best = 0;
    for (i, r) in rhos.iter().enumerate() {
        if (r.ln() - rho.ln()).abs() < (rhos[best].ln() - rho.ln()).abs() {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{Lcg, random_problem};

    #[test]
    fn the_default_ladder_runs_through_the_initial_rho() {
        let mut rng = Lcg(3);
        let mut p = random_problem(&mut rng, 0);
        let c = crate::condense::condense(&p).unwrap();
        let l = build(&p, &c).unwrap();
        // 0.7 * 10^(k/3) for k = -8..=9: 1.508e-3 .. 700, inside [1e-3, 1e3].
        assert_eq!(p.settings.rho, 0.7);
        assert_eq!((l.len(), l.initial), (18, 8));
        assert_eq!(l.rhos[l.initial], 0.7);
        assert!((l.rhos[0] / (0.7 * 10f64.powf(-8.0 / 3.0)) - 1.0).abs() < 1e-15);
        assert!((l.rhos[17] - 700.0).abs() < 1e-12);
        assert_eq!((l.steps_up, l.steps_down), (1, 3));
        assert!((l.effective_tau_decr() - 10.0).abs() < 1e-12);
        // rho = 1 gives the decades themselves, both ends included.
        p.settings.rho = 1.0;
        let l = build(&p, &c).unwrap();
        assert_eq!((l.len(), l.initial, l.rhos[9]), (19, 9, 1.0));
        assert!((l.rhos[0] - 1e-3).abs() < 1e-18 && (l.rhos[18] - 1e3).abs() < 1e-9);
    }

    #[test]
    fn every_factor_reproduces_its_matrix() {
        let mut rng = Lcg(9);
        for trial in 0..10 {
            let p = random_problem(&mut rng, trial);
            let c = crate::condense::condense(&p).unwrap();
            let l = build(&p, &c).unwrap();
            for (i, f) in l.factors.iter().enumerate() {
                let k = &c.h * 2.0
                    + DMatrix::identity(c.n_vars, c.n_vars) * p.settings.sigma
                    + &c.ctc * l.rhos[i];
                let err = (&k - f * f.transpose()).norm() / k.norm();
                assert!(err < 1e-13, "trial {trial} rung {i}: {err}");
                assert!(
                    f.upper_triangle()
                        .iter()
                        .enumerate()
                        .all(|(j, &x)| x == 0.0 || j % (c.n_vars + 1) == 0)
                );
            }
        }
    }
}
