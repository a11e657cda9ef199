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
//!
//! Under `kkt = "eigen"` one table serves every rho instead. There sigma is 0 (H is positive
//! definite): with `L L' = 2H` and the symmetric eigendecomposition `W D W' = L^-1 C'C L^-T`,
//! the basis `V = L^-T W` satisfies `V'(2H)V = I` and `V'C'CV = D`, so
//! `K_rho^-1 = V (I + rho D)^-1 V'` for all rho > 0 ([`Basis`]), and `V V' = (2H)^-1` also
//! serves the exact finish. Both identities are checked here, as the factors are.

use nalgebra::{DMatrix, DVector};

use crate::condense::Condensed;
use crate::conditioning::Conditioning;
use crate::error::Error;
use crate::validate::{Kkt, Method, Problem};

/// Largest accepted relative factorisation residual `||K - LL'|| / ||K||`.
pub const MAX_FACTOR_RESIDUAL: f64 = 1e-12;

/// Largest cond(H) at which the ladder's exact finish takes the answer without active rows
/// from a dense `(2H)^-1` rather than two sweeps with its factor (see [`dense_inverse`]). The
/// product errs by about cond(H) machine epsilons: on the quadcopter at N = 40 (cond 1.7e8)
/// its worst first input was 5.7e-8 off, the sweeps' 4.9e-9.
pub const MAX_INVERSE_CONDITION: f64 = 1e8;

/// Most variables for which the exact finish keeps a dense `(2H)^-1`. The product beats the
/// two dependent sweeps while its table sits in the L1 data cache: on the benchmark machine
/// (48 KiB) a warm quadcopter solve took 0.83 µs instead of 0.96 at 40 variables (12.8 kB of
/// inverse), and 2.85 µs instead of 2.44 at 80 (51 kB).
pub const MAX_INVERSE_VARIABLES: usize = 48;

/// Largest accepted residual of the eigenbasis, `||V'(2H)V - I||_F / sqrt(n)` and
/// `||V'C'CV - D||_F / ||D||_F`. Unlike a factor's, these are forward errors: computed in f64,
/// they carry its rounding times about cond(H) (7e-10 on the quadcopter at N = 40,
/// cond 1.7e8), and past 1e-6 the basis leaves no digit for the tolerances.
pub const MAX_BASIS_RESIDUAL: f64 = 1e-6;

/// Residual of the eigenbasis above which `check` and the generated docs warn that its solves
/// lose digits (the quadcopter at N = 40, cond(H) 1.7e8, has 7e-10).
pub const WARN_BASIS_RESIDUAL: f64 = 1e-8;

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
    /// With `polish` on and cond(H) within what the exact finish can be exact to
    /// ([`Conditioning::finish`]), what the exact finish solves with.
    pub exact: Option<Finish>,
    /// Under `kkt = "eigen"`, the basis that serves every rho; the ladder then has no factors
    /// and its one "rung" is the initial rho.
    pub basis: Option<Basis>,
    /// With the exact finish, per row of `C`, `1 / sqrt(c_i'(2H)^-1 c_i)` ([`row_scales`]);
    /// empty without it.
    pub row_scales: Vec<f64>,
    /// With the exact finish, per row of `C`, its column of the finish's small system:
    /// `L^-1 c_i` through the factor, `V'c_i` through the eigenbasis (either way
    /// `m_i'm_j = c_i'(2H)^-1 c_j`); empty without it.
    pub columns: Vec<DVector<f64>>,
    /// Where the finish keeps `(2H)^-1` beside its factor, per row of `C`, its direction
    /// `(2H)^-1 c_i = L^-T m_i`, the change of the answer per unit of its multiplier; empty
    /// otherwise. With them a repair forms its answer as a sum of kept vectors, where the sweep
    /// back with `L` waited on each entry it had solved.
    pub directions: Vec<DVector<f64>>,
}

/// What the exact finish solves its equality-constrained QPs with.
#[derive(Debug, Clone)]
pub enum Finish {
    /// The factor `L` of `2H`, for the active rows' columns, and where [`dense_inverse`]
    /// allows, the inverse `(2H)^-1`, for the answer without active rows, which a dense
    /// product gives faster than two dependent sweeps (most warm solves end there).
    Factor {
        /// `L`, with its achieved `||2H - LL'||_F / ||2H||_F`.
        l: DMatrix<f64>,
        /// `(2H)^-1`, with its achieved `||2H (2H)^-1 - I||_F / sqrt(n)`, a forward error like
        /// the eigenbasis's (checked against [`MAX_BASIS_RESIDUAL`]).
        inverse: Option<DMatrix<f64>>,
        /// The larger of the two residuals.
        residual: f64,
    },
    /// The eigenbasis, whose `V V'` is `(2H)^-1` (`sigma` is 0 under `kkt = "eigen"`).
    Basis,
}

/// The eigenbasis of `kkt = "eigen"`.
#[derive(Debug, Clone)]
pub struct Basis {
    /// `V` (n x n), with `V'(2H)V = I` and `V'C'CV = D`.
    pub v: DMatrix<f64>,
    /// The diagonal of `D`, each entry `>= 0`.
    pub d: DVector<f64>,
    /// The achieved `||V'(2H)V - I||_F / sqrt(n)`.
    pub identity_residual: f64,
    /// The achieved `||V'C'CV - D||_F / ||D||_F`.
    pub diagonal_residual: f64,
    /// The factors rho is raised and lowered by: exactly `tau_incr`, `tau_decr`.
    pub tau: (f64, f64),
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
        self.basis
            .as_ref()
            .map_or_else(|| self.ratio.powi(self.steps_up as i32), |b| b.tau.0)
    }

    /// The factor by which one lowering actually divides rho.
    pub fn effective_tau_decr(&self) -> f64 {
        self.basis
            .as_ref()
            .map_or_else(|| self.ratio.powi(self.steps_down as i32), |b| b.tau.1)
    }

    /// Entries of one packed triangular factor of the `n` variables: `n (n + 1) / 2`.
    pub fn packed_len(n: usize) -> usize {
        n * (n + 1) / 2
    }

    /// Numbers of the KKT tables: every rung's packed factor, or the basis and its diagonal.
    pub fn numbers(&self, n: usize) -> usize {
        match &self.basis {
            None => self.len() * Self::packed_len(n),
            Some(_) => n * n + n,
        }
    }

    /// The worst residual of the KKT tables and the exact finish's factor.
    pub fn worst_residual(&self) -> f64 {
        let basis = self
            .basis
            .iter()
            .flat_map(|b| [b.identity_residual, b.diagonal_residual]);
        let finish = self.exact.iter().filter_map(|f| match f {
            Finish::Factor { residual, .. } => Some(*residual),
            Finish::Basis => None,
        });
        self.residuals
            .iter()
            .copied()
            .chain(basis)
            .chain(finish)
            .fold(0.0, f64::max)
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

/// Builds the ladder (or under `kkt = "eigen"` the basis) for a condensed problem.
pub fn build(p: &Problem, c: &Condensed, k: &Conditioning) -> Result<Ladder, Error> {
    let s = &p.settings;
    if s.kkt == Kkt::Eigen {
        let basis = basis(p, c)?;
        let finish = finish_allowed(p, k);
        let columns = if finish {
            finish_columns(p, c, |ci| basis.v.tr_mul(ci))
        } else {
            Vec::new()
        };
        return Ok(Ladder {
            rhos: vec![s.rho],
            factors: Vec::new(),
            residuals: Vec::new(),
            initial: 0,
            steps_up: 0,
            steps_down: 0,
            ratio: 1.0,
            row_scales: row_scales(&columns),
            columns,
            directions: Vec::new(),
            exact: finish.then_some(Finish::Basis),
            basis: Some(basis),
        });
    }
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
    let exact = if finish_allowed(p, k) {
        Some(finish_factor(p, c)?)
    } else {
        None
    };
    let columns = match &exact {
        Some(Finish::Factor { l, .. }) => finish_columns(p, c, |ci| {
            l.solve_lower_triangular(ci)
                .unwrap_or_else(|| DVector::zeros(ci.len()))
        }),
        _ => Vec::new(),
    };
    let directions = match &exact {
        Some(Finish::Factor {
            l,
            inverse: Some(_),
            ..
        }) => columns
            .iter()
            .map(|m| {
                l.tr_solve_lower_triangular(m)
                    .unwrap_or_else(|| DVector::zeros(m.len()))
            })
            .collect(),
        _ => Vec::new(),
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
        basis: None,
        row_scales: row_scales(&columns),
        columns,
        directions,
    })
}

/// Per row `i` of `C`, `column(c_i)`, the finish's column of the row, from the rows of `C` one
/// at a time (`O(n)` memory beyond the columns themselves). Tabulated, the walk reads a row's
/// column where it would otherwise run the adjoint of the prediction and a sweep with `L`:
/// on the quadcopter's state rows and the AFTI-16's output rows, most of a repair.
pub fn finish_columns(
    p: &Problem,
    c: &Condensed,
    column: impl Fn(&DVector<f64>) -> DVector<f64>,
) -> Vec<DVector<f64>> {
    (0..c.n_rows())
        .map(|i| column(&crate::condense::constraint_row(p, c, i)))
        .collect()
}

/// Per row, `1 / sqrt(c_i'(2H)^-1 c_i)` from its column `m_i` ([`finish_columns`]), whose
/// norm is the square root: the exact finish measures how far a row is outside its bounds in
/// these units, so that the row to join is the one whose dual step gains most (Goldfarb and
/// Idnani's choice on normalised rows, as DAQP makes it). In the problem's own units the
/// AFTI-16 aircraft's attack angle (within 0.5 degrees) lost every comparison to its inputs
/// (within 25), and its cold walks at N = 10 took 15 to 39 repairs where this order takes 14.
/// A row that no input moves (size 0) is given the largest scale, so a violation of it is taken
/// in first.
pub fn row_scales(columns: &[DVector<f64>]) -> Vec<f64> {
    let sizes: Vec<f64> = columns.iter().map(|m| m.norm()).collect();
    let largest = sizes.iter().copied().fold(0.0, f64::max);
    let floor = if largest > 0.0 {
        f64::EPSILON * largest
    } else {
        1.0
    };
    sizes.iter().map(|&s| 1.0 / s.max(floor)).collect()
}

/// The exact finish's `L` and `(2H)^-1`, checked.
fn finish_factor(p: &Problem, c: &Condensed) -> Result<Finish, Error> {
    let h2 = &c.h * 2.0;
    let n = c.n_vars;
    let refuse = |what: &str, residual: f64| -> Error {
        p.locations
            .r
            .error(format!(
                "the exact finish needs {what} of 2H, which is too inaccurate here \
                 (relative residual {residual:e}); set solver.polish = false"
            ))
            .into()
    };
    let Some(chol) = h2.clone().cholesky() else {
        return Err(refuse("the Cholesky factor", f64::INFINITY));
    };
    let l = chol.l();
    let factor_residual = (&h2 - &l * l.transpose()).norm() / h2.norm();
    if !(factor_residual <= MAX_FACTOR_RESIDUAL) {
        return Err(refuse("the Cholesky factor", factor_residual));
    }
    if !dense_inverse(c) {
        return Ok(Finish::Factor {
            l,
            inverse: None,
            residual: factor_residual,
        });
    }
    // Made exactly symmetric, so that its rows are its columns.
    let inverse = chol.inverse();
    let inverse = (&inverse + inverse.transpose()) * 0.5;
    let inverse_residual =
        (&h2 * &inverse - DMatrix::<f64>::identity(n, n)).norm() / (n as f64).sqrt();
    if !(inverse_residual <= MAX_BASIS_RESIDUAL) {
        return Err(refuse("the inverse", inverse_residual));
    }
    Ok(Finish::Factor {
        l,
        inverse: Some(inverse),
        residual: factor_residual.max(inverse_residual),
    })
}

/// Whether the ladder's exact finish keeps `(2H)^-1` beside its factor: with at most
/// [`MAX_INVERSE_VARIABLES`] variables and cond(H) at most [`MAX_INVERSE_CONDITION`].
pub fn dense_inverse(c: &Condensed) -> bool {
    c.n_vars <= MAX_INVERSE_VARIABLES && c.h_condition <= MAX_INVERSE_CONDITION
}

/// Whether the exact finish is generated: asked for, and its answers exact to what the scalar
/// type can promise ([`Conditioning::finish`]).
fn finish_allowed(p: &Problem, k: &Conditioning) -> bool {
    p.settings.polish && k.finish
}

/// The eigenbasis `V`, `D` of `2H` and `C'C`, checked (sigma is 0 under `kkt = "eigen"`).
fn basis(p: &Problem, c: &Condensed) -> Result<Basis, Error> {
    let s = &p.settings;
    let n = c.n_vars;
    let m = &c.h * 2.0;
    // Condensing proved H positive definite; a factor that still fails is H at rounding level.
    let Some(chol) = m.clone().cholesky() else {
        return Err(p
            .locations
            .r
            .error(
                "2H has no Cholesky factor for the eigenbasis; make cost.R larger or better scaled",
            )
            .into());
    };
    let l = chol.l();
    // X = L^-1 C'C L^-T, from two triangular solves (C'C is symmetric), made exactly symmetric.
    let y = l
        .solve_lower_triangular(&c.ctc)
        .expect("a Cholesky factor has a nonzero diagonal");
    let x = l
        .solve_lower_triangular(&y.transpose())
        .expect("a Cholesky factor has a nonzero diagonal");
    let x = (&x + x.transpose()) * 0.5;
    let eigen = x.symmetric_eigen();
    // D is positive semidefinite; a rounding-level negative eigenvalue is zero.
    let d = eigen.eigenvalues.map(|e| e.max(0.0));
    let v = l
        .transpose()
        .solve_upper_triangular(&eigen.eigenvectors)
        .expect("a Cholesky factor has a nonzero diagonal");
    let vt = v.transpose();
    let identity_residual =
        (&vt * &m * &v - DMatrix::<f64>::identity(n, n)).norm() / (n as f64).sqrt();
    let diagonal = DMatrix::from_diagonal(&d);
    let diagonal_residual =
        (&vt * &c.ctc * &v - &diagonal).norm() / diagonal.norm().max(f64::MIN_POSITIVE);
    let worst = identity_residual.max(diagonal_residual);
    if !(worst <= MAX_BASIS_RESIDUAL) {
        return Err(p
            .locations
            .kkt
            .error(format!(
                "the eigenbasis of kkt = \"eigen\" is inaccurate here (residual {worst:.1e}, \
                 cond(H) {:.1e}); use kkt = \"ladder\", or feedback = \"lqr\" to condition H",
                c.h_condition
            ))
            .into());
    }
    Ok(Basis {
        v,
        d,
        identity_residual,
        diagonal_residual,
        tau: (s.tau_incr, s.tau_decr),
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

    /// What the conditioning stage says of `c`, the QP of `p` (these random problems need no
    /// cure, so the stage's QP is `c`).
    fn conditioned(p: &Problem, c: &Condensed) -> Conditioning {
        let (_, same, k) = crate::conditioning::condition(p.clone()).unwrap();
        assert_eq!(same.h, c.h);
        k
    }

    #[test]
    fn the_default_ladder_runs_through_the_initial_rho() {
        let mut rng = Lcg(3);
        let mut p = random_problem(&mut rng, 0);
        let c = crate::condense::condense(&p).unwrap();
        let l = build(&p, &c, &conditioned(&p, &c)).unwrap();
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
        let l = build(&p, &c, &conditioned(&p, &c)).unwrap();
        assert_eq!((l.len(), l.initial, l.rhos[9]), (19, 9, 1.0));
        assert!((l.rhos[0] - 1e-3).abs() < 1e-18 && (l.rhos[18] - 1e3).abs() < 1e-9);
    }

    /// The rows' columns through the factor and through the eigenbasis both have the products
    /// `c_i'(2H)^-1 c_j` of the written-out `C`, and the rows' scales are
    /// `1 / sqrt(c_i'(2H)^-1 c_i)`.
    #[test]
    fn the_rows_columns_and_scales_are_those_of_the_written_out_c() {
        let mut rng = Lcg(5);
        for trial in 0..8 {
            let mut p = random_problem(&mut rng, trial);
            let c = crate::condense::condense(&p).unwrap();
            let dense = crate::condense::DenseQp::new(&p);
            let inverse = (&c.h * 2.0).try_inverse().unwrap();
            let expected: Vec<f64> = (0..c.n_rows())
                .map(|i| {
                    let ci = dense.c.row(i).transpose();
                    1.0 / ci.dot(&(&inverse * &ci)).sqrt()
                })
                .collect();
            for kkt in [Kkt::Ladder, Kkt::Eigen] {
                p.settings.kkt = kkt;
                let l = build(&p, &c, &conditioned(&p, &c)).unwrap();
                assert_eq!(l.row_scales.len(), c.n_rows(), "trial {trial}");
                assert_eq!(l.columns.len(), c.n_rows(), "trial {trial}");
                for i in 0..c.n_rows() {
                    let ci = dense.c.row(i).transpose();
                    for j in 0..c.n_rows() {
                        let cj = dense.c.row(j).transpose();
                        let want = ci.dot(&(&inverse * &cj));
                        let scale = (ci.dot(&(&inverse * &ci)) * cj.dot(&(&inverse * &cj))).sqrt();
                        let got = l.columns[i].dot(&l.columns[j]);
                        assert!(
                            (got - want).abs() <= 1e-9 * scale.max(f64::MIN_POSITIVE),
                            "trial {trial} {kkt:?} rows {i}, {j}: {got} {want}"
                        );
                    }
                }
                for (i, (a, b)) in l.row_scales.iter().zip(&expected).enumerate() {
                    assert!(
                        (a / b - 1.0).abs() < 1e-9,
                        "trial {trial} {kkt:?} row {i}: {a} {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn every_factor_reproduces_its_matrix() {
        let mut rng = Lcg(9);
        for trial in 0..10 {
            let p = random_problem(&mut rng, trial);
            let c = crate::condense::condense(&p).unwrap();
            let l = build(&p, &c, &conditioned(&p, &c)).unwrap();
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

    #[test]
    fn the_eigenbasis_inverts_every_kkt_matrix() {
        let mut rng = Lcg(21);
        for trial in 0..10 {
            let mut p = random_problem(&mut rng, trial);
            p.settings.kkt = Kkt::Eigen;
            let c = crate::condense::condense(&p).unwrap();
            let l = build(&p, &c, &conditioned(&p, &c)).unwrap();
            let b = l.basis.as_ref().unwrap();
            let n = c.n_vars;
            assert!(l.factors.is_empty() && matches!(l.exact, Some(Finish::Basis)));
            assert!(b.d.iter().all(|&d| d >= 0.0));
            assert!(
                b.identity_residual < 1e-12 && b.diagonal_residual < 1e-12,
                "trial {trial}"
            );
            // V (I + rho D)^-1 V' is the inverse of 2H + rho C'C at any rho, and V V' that of 2H.
            for rho in [0.0, 1e-4, 0.7, 3e3] {
                let k = &c.h * 2.0 + &c.ctc * rho;
                let middle = DMatrix::from_diagonal(&b.d.map(|d| 1.0 / (1.0 + rho * d)));
                let inverse = &b.v * middle * b.v.transpose();
                let err = (&k * inverse - DMatrix::<f64>::identity(n, n)).amax();
                assert!(err < 1e-10, "trial {trial}, rho {rho}: {err:e}");
            }
        }
    }
}
