//! Stage 3: eliminate the states and write the MPC problem as a dense QP.
//!
//! The decision variable is `V = [v_0; ...; v_{N-1}]` with `u_k = -K x_k + v_k`: with no
//! feedback (`K = 0`) `V` is the input sequence `U` itself; with
//! `feedback = "lqr"` the prediction runs in closed loop with the LQR gain, whose condensed
//! Hessian stays well conditioned at long horizons (the open-loop one of an unstable model
//! grows like the powers of `A`). With `A_K = A - B K`, `X = [x_1; ...; x_N]`:
//!
//! ```text
//! X = Phi x0 + Gamma V,   Phi = [A_K; ...; A_K^N],  Gamma block (i, j) = A_K^(i-j) B
//! U = S x0 + T V,         S block k = -K A_K^k,      T = I - K (Gamma shifted down a stage)
//! ```
//!
//! With `Qbar = blkdiag(Q, ..., Q, P)`, `Rbar = blkdiag(R, ..., R)`:
//!
//! ```text
//! cost(V) = V' H V + q' V + const,   H = Gamma' Qbar Gamma + T' Rbar T
//! q       = 2 Gamma' Qbar (Phi x0 - X_ref) + 2 T' Rbar (S x0 - U_ref)
//!         = F x0 + G_x x_ref + G_u u_ref
//! l <= C V <= u,   C = [T; Gamma_f],   l = [U_min; X_min_f] - [S; Phi_f] x0
//! ```
//!
//! `Gamma_f` keeps the rows of `Gamma` whose state has a finite bound on at least one side; the
//! same states are kept at every stage because the bounds do not depend on the stage. The
//! constraint rows are the inputs and the kept states whatever `K` is, so the bounds, the
//! multipliers and the residuals mean the same in both forms. (The generated solver's `v` is
//! this one less the feedforward `u_ref + K x_ref`, so that `v = 0` is the LQR law around the
//! reference: a translation, which changes no minimiser.)
//!
//! Generation needs only `H` and `C'C` (n x n, for the KKT factors) and the bounds, so
//! [`condense`] never writes out `Gamma`, `Qbar` or `C`, whose sizes grow like `(nx N)^2`: it
//! builds `H` and `C'C` a block column at a time by the same forward (states) and backward
//! (adjoint) recursions the generated solver uses, in `O(N^2 nx^2 nu)` operations and
//! `O(n^2 + N nx nu)` memory. [`DenseQp`] writes everything out, for reference solvers and as
//! the independent check of the recursions.

use nalgebra::{DMatrix, DVector};

use crate::error::Error;
use crate::validate::Problem;

/// The condensed QP as generation needs it: `H`, `C'C` and the bounds.
#[derive(Debug, Clone)]
pub struct Condensed {
    /// Number of decision variables `nu * N`.
    pub n_vars: usize,
    /// States (indices into x) whose bounds are kept, in order; the same at every stage.
    pub kept_states: Vec<usize>,
    /// Hessian `H` (n x n), symmetric positive definite; the cost is `V'HV + q'V + const`.
    pub h: DMatrix<f64>,
    /// `C'C` (n x n), the constraint matrix's Gram matrix, which the KKT matrices add rho times.
    pub ctc: DMatrix<f64>,
    /// Lower bounds of `C V` for x0 = 0 (m).
    pub lower: DVector<f64>,
    /// Upper bounds of `C V` for x0 = 0 (m).
    pub upper: DVector<f64>,
    /// Condition number of `H` (ratio of its extreme eigenvalues).
    pub h_condition: f64,
    /// The smallest eigenvalue of `H`, as computed.
    pub h_smallest: f64,
    /// Rows of the input rates `u_k - u_(k-1)`, after the state rows: `n` when the file
    /// bounds a rate, else 0.
    pub rate_rows: usize,
    /// Rows of the output constraints `E x_k`, k = 1..N, after the rate rows: `N` times the
    /// rows of `E`.
    pub output_rows: usize,
}

impl Condensed {
    /// Number of constraint rows `m = n + m_x + m_r`.
    pub fn n_rows(&self) -> usize {
        self.lower.len()
    }

    /// Number of state rows kept, `m_x = N * kept_states.len()`.
    pub fn state_rows(&self) -> usize {
        self.n_rows() - self.n_vars - self.rate_rows - self.output_rows
    }
}

/// Condenses a validated problem. Fails only if `H` is numerically not positive definite.
pub fn condense(p: &Problem) -> Result<Condensed, Error> {
    let kept_states = kept_states(p);
    // The state rows select the kept states at stages 1..N, the input rows are u itself.
    // The output rows add E'E to the weight of every stage's state.
    let mut select = DMatrix::from_fn(p.nx(), p.nx(), |r, c| {
        f64::from(u8::from(r == c && kept_states.contains(&r)))
    });
    if let Some((e, _, _)) = &p.outputs {
        select += e.transpose() * e;
    }
    let identity = DMatrix::identity(p.nu(), p.nu());
    let [h, ctc] = grams(
        p,
        [
            Weights {
                stage: &p.q,
                terminal: &p.p,
                input: &p.r,
            },
            Weights {
                stage: &select,
                terminal: &select,
                input: &identity,
            },
        ],
    );
    let (lower, upper) = bound_vectors(p, &kept_states);
    let (mut h, mut ctc) = (h, ctc);
    let rates = rate_map(p);
    if let Some(r_delta) = &p.r_delta {
        h += rates.transpose() * block_diagonal(r_delta, p.horizon) * &rates;
    }
    if p.rate_rows() {
        ctc += rates.transpose() * &rates;
    }

    if h.iter().chain(ctc.iter()).any(|x| !x.is_finite()) {
        return Err(p
            .locations
            .a
            .error(format!(
                "the condensed matrices overflow f64: the products of model.A and model.B over \
                 the horizon of {} reach infinity; rescale the states and inputs (or shorten the \
                 horizon)",
                p.horizon
            ))
            .into());
    }
    let eig = h.clone().symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    if !(lo > 0.0) || h.clone().cholesky().is_none() {
        return Err(not_positive_definite(p, lo));
    }
    Ok(Condensed {
        n_vars: p.nu() * p.horizon,
        kept_states,
        h,
        ctc,
        lower,
        upper,
        h_condition: hi / lo,
        h_smallest: lo,
        rate_rows: if p.rate_rows() { p.nu() * p.horizon } else { 0 },
        output_rows: p
            .outputs
            .as_ref()
            .map_or(0, |(e, _, _)| e.nrows() * p.horizon),
    })
}

/// Row `row` of `C` in the decision variable, `c_i` with `(C V)_i = c_i'V` from x0 = 0, by the
/// adjoint of the prediction: `O(N nx nu)` operations and `O(n)` memory, so that a stage may
/// go over the rows one at a time where `C` is not written out.
pub fn constraint_row(p: &Problem, c: &Condensed, row: usize) -> DVector<f64> {
    let (nu, horizon) = (p.nu(), p.horizon);
    let n = nu * horizon;
    let kept = c.kept_states.len();
    let (states, rates) = (n + kept * horizon, n + kept * horizon + c.rate_rows);
    let mut out = DVector::zeros(n);
    if row < n {
        add_input(p, &mut out, row / nu, row % nu, 1.0);
    } else if row < states {
        let (k, s) = ((row - n) / kept, (row - n) % kept);
        let g = DVector::from_fn(p.nx(), |i, _| f64::from(u8::from(i == c.kept_states[s])));
        add_state(p, &mut out, g, k + 1, 1.0);
    } else if row < rates {
        let (k, r) = ((row - states) / nu, (row - states) % nu);
        add_input(p, &mut out, k, r, 1.0);
        if k > 0 {
            add_input(p, &mut out, k - 1, r, -1.0);
        }
    } else if let Some((e, _, _)) = &p.outputs {
        let (k, r) = ((row - rates) / e.nrows(), (row - rates) % e.nrows());
        add_state(p, &mut out, e.row(r).transpose(), k + 1, 1.0);
    }
    out
}

/// Adds `sign` times the functional `g'x_t` of the response to `V` (`t >= 1`): its block `j < t`
/// is `B'(A_K')^(t-1-j) g`.
fn add_state(p: &Problem, out: &mut DVector<f64>, g: DVector<f64>, t: usize, sign: f64) {
    let nu = p.nu();
    let a_k = match &p.gain {
        Some(k) => &p.a - &p.b * k,
        None => p.a.clone(),
    };
    let mut lambda = g;
    for j in (0..t).rev() {
        let mut block = out.rows_mut(j * nu, nu);
        block.axpy(sign, &(p.b.transpose() * &lambda), 1.0);
        lambda = a_k.tr_mul(&lambda);
    }
}

/// Adds `sign` times the functional `u_k[r] = v_k[r] - (K x_k)[r]`.
fn add_input(p: &Problem, out: &mut DVector<f64>, k: usize, r: usize, sign: f64) {
    out[k * p.nu() + r] += sign;
    if let Some(gain) = &p.gain {
        add_state(p, out, gain.row(r).transpose(), k, -sign);
    }
}

/// `D T`: the input rates `u_k - u_(k-1)` (with `u_(-1) = 0`) of the decision variable, for
/// x0 = 0. `T` maps `V` to the inputs (the identity without feedback); it is `n x n`, small
/// next to the recursions' work, so it is formed by simulation.
fn rate_map(p: &Problem) -> DMatrix<f64> {
    let (nu, horizon) = (p.nu(), p.horizon);
    let n = nu * horizon;
    let mut t = DMatrix::<f64>::identity(n, n);
    if let Some(gain) = &p.gain {
        let a_k = &p.a - &p.b * gain;
        for j in 0..horizon {
            // The response to v_j = I: x_(j+1) = B, then the closed loop.
            let mut x = p.b.clone();
            for k in j + 1..horizon {
                t.view_mut((k * nu, j * nu), (nu, nu))
                    .copy_from(&(-(gain * &x)));
                x = &a_k * &x;
            }
        }
    }
    let mut rates = t.clone();
    for k in 1..horizon {
        let previous = t.rows((k - 1) * nu, nu).into_owned();
        let mut rows = rates.rows_mut(k * nu, nu);
        rows -= previous;
    }
    rates
}

/// `blkdiag(w, ..., w)` with `stages` blocks.
fn block_diagonal(w: &DMatrix<f64>, stages: usize) -> DMatrix<f64> {
    let d = w.nrows();
    let mut out = DMatrix::zeros(d * stages, d * stages);
    for k in 0..stages {
        out.view_mut((k * d, k * d), (d, d)).copy_from(w);
    }
    out
}

/// The weights of one quadratic form `sum_k x_k' W_k x_k + u_k' R u_k` of the prediction
/// (states k = 1..N with `W_k = stage` before N and `terminal` at N, inputs k = 0..N-1).
struct Weights<'a> {
    stage: &'a DMatrix<f64>,
    terminal: &'a DMatrix<f64>,
    input: &'a DMatrix<f64>,
}

/// For each set of weights, the matrix `M` (n x n) of its form as `V'MV` from x0 = 0: `H` for
/// the cost weights, `C'C` for the row selections.
///
/// Block column j is `M` applied to `V = e_j` (v_j = I, the other blocks 0): the states run
/// forward from `x_{j+1} = B` (once, for every set), the adjoint
/// `lambda_k = W_k x_k - K'R u_k + A_K' lambda_{k+1}` (from `lambda_N = W_N x_N`) runs back, and
/// block i of the column is `R u_i + B' lambda_{i+1}`. Only the blocks at and below the
/// diagonal are formed; the others are their mirror images, so `M` is exactly symmetric.
fn grams<const W: usize>(p: &Problem, weights: [Weights; W]) -> [DMatrix<f64>; W] {
    let (nx, nu, horizon) = (p.nx(), p.nu(), p.horizon);
    let a_k = match &p.gain {
        Some(k) => &p.a - &p.b * k,
        None => p.a.clone(),
    };
    let (a_kt, bt) = (a_k.transpose(), p.b.transpose());
    // -K'R, to carry the input weight of u_k = v_k - K x_k back to x_k.
    let input_back = weights
        .each_ref()
        .map(|w| p.gain.as_ref().map(|k| -(k.transpose() * w.input)));
    let mut out = weights
        .each_ref()
        .map(|_| DMatrix::zeros(nu * horizon, nu * horizon));
    // x[k] (nx x nu) and u[k] (nu x nu) of the response to v_j = I, for k >= j.
    let mut x = vec![DMatrix::zeros(nx, nu); horizon + 1];
    let mut u = vec![DMatrix::zeros(nu, nu); horizon];
    for j in 0..horizon {
        x[j].fill(0.0);
        for k in j..horizon {
            u[k] = match &p.gain {
                Some(gain) if k > j => -(gain * &x[k]),
                _ if k == j => DMatrix::identity(nu, nu),
                _ => DMatrix::zeros(nu, nu),
            };
            x[k + 1] = if k == j { p.b.clone() } else { &a_k * &x[k] };
        }
        for ((w, back), m) in weights.iter().zip(&input_back).zip(&mut out) {
            let mut lambda = w.terminal * &x[horizon];
            for k in (j..horizon).rev() {
                let block = w.input * &u[k] + &bt * &lambda;
                if k == j {
                    let symmetric = (&block + block.transpose()) * 0.5;
                    m.view_mut((j * nu, j * nu), (nu, nu)).copy_from(&symmetric);
                    break;
                }
                m.view_mut((k * nu, j * nu), (nu, nu)).copy_from(&block);
                m.view_mut((j * nu, k * nu), (nu, nu))
                    .copy_from(&block.transpose());
                let mut next = w.stage * &x[k] + &a_kt * &lambda;
                if let Some(back) = back {
                    next += back * &u[k];
                }
                lambda = next;
            }
        }
    }
    out
}

/// The states with a finite bound on at least one side: the state rows of `C`, at every stage.
fn kept_states(p: &Problem) -> Vec<usize> {
    (0..p.nx())
        .filter(|&i| p.x_min[i].is_finite() || p.x_max[i].is_finite())
        .collect()
}

/// The bounds `(l, u)` on `C V` for x0 = 0: the input bounds at every stage, then the kept
/// states' at every stage.
fn bound_vectors(p: &Problem, kept: &[usize]) -> (DVector<f64>, DVector<f64>) {
    let (nu, horizon) = (p.nu(), p.horizon);
    let rates = if p.rate_rows() { nu * horizon } else { 0 };
    let outputs = p.outputs.as_ref().map_or(0, |(e, _, _)| e.nrows());
    let rows = nu * horizon + kept.len() * horizon + rates + outputs * horizon;
    let (mut lower, mut upper) = (DVector::zeros(rows), DVector::zeros(rows));
    for k in 0..horizon {
        for j in 0..nu {
            lower[k * nu + j] = p.u_min[j];
            upper[k * nu + j] = p.u_max[j];
        }
        for (s, &i) in kept.iter().enumerate() {
            let row = nu * horizon + k * kept.len() + s;
            lower[row] = p.x_min[i];
            upper[row] = p.x_max[i];
        }
        if rates > 0 {
            for j in 0..nu {
                let row = nu * horizon + kept.len() * horizon + k * nu + j;
                lower[row] = p.du_min[j];
                upper[row] = p.du_max[j];
            }
        }
        if let Some((_, e_min, e_max)) = &p.outputs {
            for r in 0..outputs {
                let row = nu * horizon + kept.len() * horizon + rates + k * outputs + r;
                lower[row] = e_min[r];
                upper[row] = e_max[r];
            }
        }
    }
    (lower, upper)
}

/// The condensed QP with every matrix written out, as the formulas in the module docs state
/// them. Generation never builds it (its memory grows like `(nx N)^2`); reference solvers in
/// tests and benchmarks do, and it is the independent check of [`condense`]'s recursions.
#[derive(Debug, Clone)]
pub struct DenseQp {
    /// Number of decision variables `nu * N`.
    pub n_vars: usize,
    /// Hessian `H = Gamma' Qbar Gamma + T' Rbar T` (n x n).
    pub h: DMatrix<f64>,
    /// `Phi` (nx N x nx): free response of the stacked states.
    pub phi: DMatrix<f64>,
    /// `Gamma` (nx N x n): forced response of the stacked states.
    pub gamma: DMatrix<f64>,
    /// Constraint matrix `C = [T; Gamma_f]` (m x n); rows `0..n` are the inputs.
    pub c: DMatrix<f64>,
    /// `[S; Phi_f]` (m x nx): the constrained quantities for `V = 0`, which shift the bounds
    /// with x0 (the input rows are zero without feedback).
    pub free: DMatrix<f64>,
    /// `F` (n x nx) in `q = F x0 + G_x x_ref + G_u u_ref`.
    pub q_from_x0: DMatrix<f64>,
    /// `G_x` (n x nx).
    pub q_from_x_ref: DMatrix<f64>,
    /// `G_u` (n x nu).
    pub q_from_u_ref: DMatrix<f64>,
    /// Lower bounds of `C V` for x0 = 0 (m).
    pub lower: DVector<f64>,
    /// Upper bounds of `C V` for x0 = 0 (m).
    pub upper: DVector<f64>,
    /// `q`'s part from the previous input `u_(-1)` (n x nu), through `R_delta`.
    pub q_from_u_prev: DMatrix<f64>,
    /// The rows' shift by `u_(-1)` (m x nu): the first rate rows, `u_0 - u_(-1)`.
    pub rows_from_u_prev: DMatrix<f64>,
}

impl DenseQp {
    /// Writes out the condensed QP of a validated problem.
    pub fn new(p: &Problem) -> Self {
        let (nx, nu, horizon) = (p.nx(), p.nu(), p.horizon);
        let n_vars = nu * horizon;
        let gain = p.gain.clone().unwrap_or_else(|| DMatrix::zeros(nu, nx));
        let a_k = &p.a - &p.b * &gain;

        // Powers A_K^0..A_K^N, computed once.
        let mut powers = Vec::with_capacity(horizon + 1);
        powers.push(DMatrix::<f64>::identity(nx, nx));
        for k in 0..horizon {
            powers.push(&a_k * &powers[k]);
        }
        let mut phi = DMatrix::zeros(nx * horizon, nx);
        let mut gamma = DMatrix::zeros(nx * horizon, n_vars);
        for i in 0..horizon {
            phi.view_mut((i * nx, 0), (nx, nx))
                .copy_from(&powers[i + 1]);
            for j in 0..=i {
                gamma
                    .view_mut((i * nx, j * nu), (nx, nu))
                    .copy_from(&(&powers[i - j] * &p.b));
            }
        }
        // u_k = v_k - K x_k, where x_k is row block k - 1 of X (and x0 for k = 0).
        let mut t = DMatrix::<f64>::identity(n_vars, n_vars);
        let mut s = DMatrix::zeros(n_vars, nx);
        for k in 0..horizon {
            s.view_mut((k * nu, 0), (nu, nx))
                .copy_from(&(-&gain * &powers[k]));
            if k > 0 {
                let mut rows = t.view_mut((k * nu, 0), (nu, n_vars));
                rows -= &gain * gamma.view(((k - 1) * nx, 0), (nx, n_vars));
            }
        }

        let mut qbar = DMatrix::zeros(nx * horizon, nx * horizon);
        for i in 0..horizon {
            let w = if i + 1 == horizon { &p.p } else { &p.q };
            qbar.view_mut((i * nx, i * nx), (nx, nx)).copy_from(w);
        }
        let mut rbar = DMatrix::zeros(n_vars, n_vars);
        for i in 0..horizon {
            rbar.view_mut((i * nu, i * nu), (nu, nu)).copy_from(&p.r);
        }

        let gt_qbar = gamma.transpose() * &qbar;
        let tt_rbar = t.transpose() * &rbar;
        // The rates u_k - u_(k-1) of U = S x0 + T V, u_(-1) apart: D T and D S.
        let difference = |m: &DMatrix<f64>| {
            let mut d = m.clone();
            for k in 1..horizon {
                let previous = m.rows((k - 1) * nu, nu).into_owned();
                let mut rows = d.rows_mut(k * nu, nu);
                rows -= previous;
            }
            d
        };
        let (dt, ds) = (difference(&t), difference(&s));
        let mut first = DMatrix::zeros(n_vars, nu);
        first.view_mut((0, 0), (nu, nu)).fill_with_identity();
        let mut h = &gt_qbar * &gamma + &tt_rbar * &t;
        let mut q_from_x0 = (&gt_qbar * &phi + &tt_rbar * &s) * 2.0;
        let mut q_from_u_prev = DMatrix::zeros(n_vars, nu);
        if let Some(r_delta) = &p.r_delta {
            let dtt_rd = dt.transpose() * block_diagonal(r_delta, horizon);
            h += &dtt_rd * &dt;
            q_from_x0 += &dtt_rd * &ds * 2.0;
            q_from_u_prev = &dtt_rd * &first * -2.0;
        }
        let h = (&h + h.transpose()) * 0.5;

        let stack_x =
            DMatrix::from_fn(nx * horizon, nx, |r, c| if r % nx == c { 1.0 } else { 0.0 });
        let stack_u = DMatrix::from_fn(n_vars, nu, |r, c| if r % nu == c { 1.0 } else { 0.0 });
        let q_from_x_ref = &gt_qbar * &stack_x * -2.0;
        let q_from_u_ref = &tt_rbar * &stack_u * -2.0;

        let kept = kept_states(p);
        let (lower, upper) = bound_vectors(p, &kept);
        let mut rows_from_u_prev = DMatrix::zeros(lower.len(), nu);
        let mut c = DMatrix::zeros(lower.len(), n_vars);
        c.view_mut((0, 0), (n_vars, n_vars)).copy_from(&t);
        let mut free = DMatrix::zeros(lower.len(), nx);
        free.view_mut((0, 0), (n_vars, nx)).copy_from(&s);
        for k in 0..horizon {
            for (s, &i) in kept.iter().enumerate() {
                let row = n_vars + k * kept.len() + s;
                c.row_mut(row).copy_from(&gamma.row(k * nx + i));
                free.row_mut(row).copy_from(&phi.row(k * nx + i));
            }
        }
        if let Some((e, _, _)) = &p.outputs {
            let rates = if p.rate_rows() { n_vars } else { 0 };
            let base = n_vars + kept.len() * horizon + rates;
            let ne = e.nrows();
            for k in 0..horizon {
                let (g, f) = (gamma.rows(k * nx, nx), phi.rows(k * nx, nx));
                c.rows_mut(base + k * ne, ne).copy_from(&(e * g));
                free.rows_mut(base + k * ne, ne).copy_from(&(e * f));
            }
        }
        if p.rate_rows() {
            let base = n_vars + kept.len() * horizon;
            c.rows_mut(base, n_vars).copy_from(&dt);
            free.rows_mut(base, n_vars).copy_from(&ds);
            rows_from_u_prev
                .view_mut((base, 0), (nu, nu))
                .copy_from(&-DMatrix::<f64>::identity(nu, nu));
        }
        Self {
            n_vars,
            h,
            phi,
            gamma,
            c,
            free,
            q_from_x0,
            q_from_x_ref,
            q_from_u_ref,
            lower,
            upper,
            q_from_u_prev,
            rows_from_u_prev,
        }
    }

    /// Number of constraint rows `m = n + m_x + m_r`.
    pub fn n_rows(&self) -> usize {
        self.c.nrows()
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

    /// The bounds `(l, u)` on `C V` for this state.
    pub fn bounds(&self, x0: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let shift = &self.free * x0;
        (&self.lower - &shift, &self.upper - &shift)
    }

    /// The input sequence `U = S x0 + T V` of the decision variable `v` from the state `x0`.
    pub fn inputs(&self, v: &DVector<f64>, x0: &DVector<f64>) -> DVector<f64> {
        self.c.rows(0, self.n_vars) * v + self.free.rows(0, self.n_vars) * x0
    }
}

/// A solver's setup written out as maps of its data: `q`, the shift of every row's bounds and,
/// with feedback, every row's offset (the open-loop rows of the free input, by which the rows
/// in `v` differ from those in the inputs), each a matrix with one column per number of
/// `[x0; ff; x_ref; r2u; u_prev]` ([`Datum::columns`]): the state, the feedforward
/// `u_ref + K x_ref` of `feedback = "lqr"`, the state reference, `2 R u_ref` and the previous
/// input. With them a generated solver forms each number of `q` and each shift as an
/// independent product, where its forward and adjoint passes are chains of `N` dependent
/// steps. `None` with an affine term, which the solver may change at run time.
#[derive(Debug, Clone)]
pub struct SetupMaps {
    /// `q` (n rows).
    pub q: DMatrix<f64>,
    /// The rows' shifts: the bounds of row `i` are `lo_i - shift_i` and `hi_i - shift_i` (m
    /// rows; zero for the input rows without feedback).
    pub shift: DMatrix<f64>,
    /// The rows' offsets (m rows; zero without feedback).
    pub offset: DMatrix<f64>,
}

/// One vector of a solve's data, a block of [`SetupMaps`]'s columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Datum {
    /// `x0`.
    State,
    /// The feedforward `u_ref + K x_ref` of `feedback = "lqr"`.
    Feedforward,
    /// `x_ref`.
    StateReference,
    /// `2 R u_ref`.
    InputReference,
    /// `u_(-1)`.
    PreviousInput,
}

impl Datum {
    /// Where its block starts among the columns `[x0; ff; x_ref; 2 R u_ref; u_(-1)]` of a
    /// problem with `nx` states and `nu` inputs, and how many columns it has.
    pub fn columns(self, nx: usize, nu: usize) -> (usize, usize) {
        match self {
            Datum::State => (0, nx),
            Datum::Feedforward => (nx, nu),
            Datum::StateReference => (nx + nu, nx),
            Datum::InputReference => (2 * nx + nu, nu),
            Datum::PreviousInput => (2 * nx + 2 * nu, nu),
        }
    }
}

/// [`SetupMaps`] of a validated problem, by the generated setup's own recursions run on
/// matrices, one column per number of the data: the free response forward (in closed loop with
/// feedback, with the open-loop one beside it for the offsets), the rates of the free input,
/// the adjoint back, and with feedback `T'` to take the gradient to `v`.
pub fn setup_maps(p: &Problem, c: &Condensed) -> Option<SetupMaps> {
    if p.c.is_some() {
        return None;
    }
    let (nx, nu, horizon) = (p.nx(), p.nu(), p.horizon);
    let n = nu * horizon;
    let width = 2 * nx + 3 * nu;
    let unit = |d: Datum| {
        let (start, len) = d.columns(nx, nu);
        DMatrix::from_fn(len, width, |r, col| f64::from(u8::from(col == start + r)))
    };
    let gain = p.gain.clone().unwrap_or_else(|| DMatrix::zeros(nu, nx));
    let feedforward = if p.gain.is_some() {
        unit(Datum::Feedforward)
    } else {
        DMatrix::zeros(nu, width)
    };
    let kept = &c.kept_states;
    let m = c.n_rows();
    let states_at = n;
    let rates_at = n + kept.len() * horizon;
    let outputs_at = m - c.output_rows;
    let (mut q, mut shift, mut offset) = (
        DMatrix::zeros(n, width),
        DMatrix::zeros(m, width),
        DMatrix::zeros(m, width),
    );
    let (mut xf, mut xo) = (unit(Datum::State), unit(Datum::State));
    let mut free_inputs = Vec::with_capacity(horizon);
    let mut weighted = Vec::with_capacity(horizon);
    for k in 0..horizon {
        let uf = -&gain * &xf + &feedforward;
        q.rows_mut(k * nu, nu)
            .copy_from(&(&p.r * &uf * 2.0 - unit(Datum::InputReference)));
        if p.gain.is_some() {
            shift.rows_mut(k * nu, nu).copy_from(&uf);
            offset.rows_mut(k * nu, nu).copy_from(&uf);
        }
        xf = &p.a * &xf + &p.b * &uf;
        xo = &p.a * &xo;
        let w = if k + 1 == horizon { &p.p } else { &p.q };
        weighted.push(w * (&xf - unit(Datum::StateReference)) * 2.0);
        for (s, &i) in kept.iter().enumerate() {
            let row = states_at + k * kept.len() + s;
            shift.row_mut(row).copy_from(&xf.row(i));
            if p.gain.is_some() {
                offset.row_mut(row).copy_from(&(xf.row(i) - xo.row(i)));
            }
        }
        if let Some((e, _, _)) = &p.outputs {
            let ne = e.nrows();
            shift
                .rows_mut(outputs_at + k * ne, ne)
                .copy_from(&(e * &xf));
            if p.gain.is_some() {
                offset
                    .rows_mut(outputs_at + k * ne, ne)
                    .copy_from(&(e * (&xf - &xo)));
            }
        }
        free_inputs.push(uf);
    }
    if p.previous_input() {
        let rates: Vec<DMatrix<f64>> = (0..horizon)
            .map(|k| {
                let before = if k > 0 {
                    free_inputs[k - 1].clone()
                } else {
                    unit(Datum::PreviousInput)
                };
                &free_inputs[k] - before
            })
            .collect();
        if p.rate_rows() {
            for (k, rate) in rates.iter().enumerate() {
                shift.rows_mut(rates_at + k * nu, nu).copy_from(rate);
                if p.gain.is_some() {
                    let first = if k == 0 {
                        unit(Datum::PreviousInput)
                    } else {
                        DMatrix::zeros(nu, width)
                    };
                    offset
                        .rows_mut(rates_at + k * nu, nu)
                        .copy_from(&(rate + first));
                }
            }
        }
        if let Some(r_delta) = &p.r_delta {
            for k in 0..horizon {
                let mut d = rates[k].clone();
                if k + 1 < horizon {
                    d -= &rates[k + 1];
                }
                let mut rows = q.rows_mut(k * nu, nu);
                rows += r_delta * d * 2.0;
            }
        }
    }
    let (at, bt) = (p.a.transpose(), p.b.transpose());
    let mut lam = DMatrix::zeros(nx, width);
    for k in (0..horizon).rev() {
        lam = &at * &lam + &weighted[k];
        let mut rows = q.rows_mut(k * nu, nu);
        rows += &bt * &lam;
    }
    if p.gain.is_some() {
        // `T'`: g_k = q_k + B' lambda_k, lambda_k = A' lambda_(k+1) - K' g_(k+1).
        let kt = gain.transpose();
        let (mut lam, mut g) = (DMatrix::zeros(nx, width), DMatrix::zeros(nu, width));
        for k in (0..horizon).rev() {
            lam = &at * &lam - &kt * &g;
            g = &bt * &lam + q.rows(k * nu, nu);
            q.rows_mut(k * nu, nu).copy_from(&g);
        }
    }
    Some(SetupMaps { q, shift, offset })
}

/// Why `H` is not positive definite, at the key to change: with an open-loop unstable `A` and
/// no prestabilisation, the powers of `A` over the horizon swamp `R`, whatever its size.
fn not_positive_definite(p: &Problem, smallest: f64) -> Error {
    let radius = crate::riccati::spectral_radius(&p.a);
    let (at, advice) = if p.gain.is_none() && radius > 1.0 {
        (
            &p.locations.horizon,
            format!(
                "model.A is open-loop unstable (spectral radius {radius:.4}) and its powers over \
                 the horizon of {} swamp the weights; set solver.feedback = \"lqr\" \
                 (prestabilised condensing) or shorten the horizon",
                p.horizon
            ),
        )
    } else {
        (
            &p.locations.r,
            "make cost.R larger or better scaled".to_owned(),
        )
    };
    at.error(format!(
        "the condensed Hessian H is not positive definite (smallest eigenvalue {smallest:.1e}); \
         {advice}"
    ))
    .into()
}

/// The MPC cost ([`crate::algorithm`], section 1) for inputs `u` (stacked), evaluated by simulating the
/// dynamics: the independent reference the condensed QP is tested against.
pub fn simulated_cost(
    p: &Problem,
    x0: &DVector<f64>,
    u: &DVector<f64>,
    x_ref: &DVector<f64>,
    u_ref: &DVector<f64>,
) -> f64 {
    let (nu, horizon) = (p.nu(), p.horizon);
    let mut x = x0.clone();
    let mut cost = 0.0;
    for k in 0..horizon {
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

    /// The inputs and stacked states `(U, X)` the decision variable `v` gives from `x0`, by
    /// simulating `u_k = v_k - K x_k`, `x_{k+1} = A x_k + B u_k` directly.
    fn simulate(p: &Problem, x0: &DVector<f64>, v: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let (nx, nu) = (p.nx(), p.nu());
        let mut u = DVector::zeros(nu * p.horizon);
        let mut xs = DVector::zeros(nx * p.horizon);
        let mut x = x0.clone();
        for k in 0..p.horizon {
            let mut uk = v.rows(k * nu, nu).clone_owned();
            if let Some(gain) = &p.gain {
                uk -= gain * &x;
            }
            x = &p.a * &x + &p.b * &uk;
            u.rows_mut(k * nu, nu).copy_from(&uk);
            xs.rows_mut(k * nx, nx).copy_from(&x);
        }
        (u, xs)
    }

    /// A random problem, its dense QP, a state and a decision variable in [-1, 1).
    fn draw(rng: &mut Lcg, trial: usize) -> (Problem, DenseQp, DVector<f64>, DVector<f64>) {
        let p = random_problem(rng, trial);
        let c = DenseQp::new(&p);
        let x0 = DVector::from_fn(p.nx(), |_, _| rng.uniform(-1.0, 1.0));
        let v = DVector::from_fn(c.n_vars, |_, _| rng.uniform(-1.0, 1.0));
        (p, c, x0, v)
    }

    #[test]
    fn random_problems_cover_both_decision_variables() {
        let mut rng = Lcg(7);
        let gains: Vec<bool> = (0..4)
            .map(|t| random_problem(&mut rng, t).gain.is_some())
            .collect();
        assert!(gains.contains(&true) && gains.contains(&false));
    }

    /// `condense`'s recursions and the written-out `DenseQp` of `p`, checked to agree on `H`,
    /// `C'C` and the bounds.
    fn recursions_against_dense(p: &Problem, trial: usize) -> (Condensed, DenseQp) {
        let (c, dense) = (condense(p).unwrap(), DenseQp::new(p));
        let close = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() <= 1e-12 * b.amax();
        assert!(close(&c.h, &dense.h), "trial {trial}: H");
        assert!(
            close(&c.ctc, &(dense.c.transpose() * &dense.c)),
            "trial {trial}: C'C"
        );
        assert_eq!((&c.lower, &c.upper), (&dense.lower, &dense.upper));
        for i in 0..c.n_rows() {
            let row = constraint_row(p, &c, i);
            let written = dense.c.row(i).transpose();
            assert!(
                (&row - &written).amax() <= 1e-12 * written.amax().max(1.0),
                "trial {trial}: row {i} of C"
            );
        }
        (c, dense)
    }

    #[test]
    fn recursions_match_the_dense_products() {
        let mut rng = Lcg(3);
        for trial in 0..20 {
            let p = random_problem(&mut rng, trial);
            let (c, _) = recursions_against_dense(&p, trial);
            assert_eq!(c.h, c.h.transpose());
        }
    }

    #[test]
    fn rate_rows_and_weights_match_the_dense_products_and_a_simulation() {
        let mut rng = Lcg(9);
        for trial in 0..12 {
            let mut p = random_problem(&mut rng, trial);
            let nu = p.nu();
            p.r_delta = Some(DMatrix::from_fn(nu, nu, |i, j| {
                if i == j { 0.5 + i as f64 } else { 0.0 }
            }));
            p.du_min = DVector::from_element(nu, -0.3);
            p.du_max = DVector::from_element(nu, f64::INFINITY);
            let (c, dense) = recursions_against_dense(&p, trial);
            assert_eq!(c.rate_rows, nu * p.horizon);
            // The rate rows of C V plus the free response's, with u_(-1), are the simulated
            // inputs' differences.
            let x0 = DVector::from_fn(p.nx(), |_, _| rng.uniform(-1.0, 1.0));
            let v = DVector::from_fn(c.n_vars, |_, _| rng.uniform(-1.0, 1.0));
            let u_prev = DVector::from_fn(nu, |_, _| rng.uniform(-1.0, 1.0));
            let (u, _) = simulate(&p, &x0, &v);
            let rows = &dense.c * &v + &dense.free * &x0 + &dense.rows_from_u_prev * &u_prev;
            let base = c.n_vars + c.state_rows();
            for k in 0..p.horizon {
                for j in 0..nu {
                    let before = if k > 0 {
                        u[(k - 1) * nu + j]
                    } else {
                        u_prev[j]
                    };
                    let rate = u[k * nu + j] - before;
                    assert!(
                        (rows[base + k * nu + j] - rate).abs() < 1e-9,
                        "trial {trial}"
                    );
                }
            }
            // The cost with the rate term: its quadratic model agrees with a simulation.
            let r_delta = p.r_delta.clone().unwrap();
            let cost = |v: &DVector<f64>| {
                let (u, _) = simulate(&p, &x0, v);
                let zero = DVector::zeros(p.nx());
                let mut total = simulated_cost(&p, &x0, &u, &zero, &DVector::zeros(nu));
                for k in 0..p.horizon {
                    let now = u.rows(k * nu, nu).into_owned();
                    let before = if k > 0 {
                        u.rows((k - 1) * nu, nu).into_owned()
                    } else {
                        u_prev.clone()
                    };
                    let d = now - before;
                    total += d.dot(&(&r_delta * &d));
                }
                total
            };
            let q = dense.linear_term(&x0, &DVector::zeros(p.nx()), &DVector::zeros(nu))
                + &dense.q_from_u_prev * &u_prev;
            assert_quadratic_model(&c.h, &q, cost, &v, trial);
        }
    }

    /// `V'HV + q'V + cost(0)` is `cost(V)` at `v` (the constant is the cost at V = 0).
    fn assert_quadratic_model(
        h: &DMatrix<f64>,
        q: &DVector<f64>,
        cost: impl Fn(&DVector<f64>) -> f64,
        v: &DVector<f64>,
        trial: usize,
    ) {
        let model = v.dot(&(h * v)) + q.dot(v) + cost(&DVector::zeros(v.len()));
        let truth = cost(v);
        assert!(
            (model - truth).abs() <= 1e-9 * truth.abs().max(1.0),
            "trial {trial}: {model} vs {truth}"
        );
    }

    #[test]
    fn output_rows_match_the_dense_products_and_a_simulation() {
        let mut rng = Lcg(17);
        for trial in 0..12 {
            let mut p = random_problem(&mut rng, trial);
            let e = DMatrix::from_fn(2, p.nx(), |_, _| rng.uniform(-1.0, 1.0));
            p.outputs = Some((
                e.clone(),
                DVector::from_element(2, -1.0),
                DVector::from_element(2, 2.0),
            ));
            let (c, dense) = recursions_against_dense(&p, trial);
            let x0 = DVector::from_fn(p.nx(), |_, _| rng.uniform(-1.0, 1.0));
            let v = DVector::from_fn(c.n_vars, |_, _| rng.uniform(-1.0, 1.0));
            let (_, xs) = simulate(&p, &x0, &v);
            let rows = &dense.c * &v + &dense.free * &x0;
            let base = c.n_rows() - c.output_rows;
            for k in 0..p.horizon {
                let y = &e * xs.rows(k * p.nx(), p.nx());
                for r in 0..2 {
                    assert!(
                        (rows[base + k * 2 + r] - y[r]).abs() < 1e-9,
                        "trial {trial}"
                    );
                }
            }
        }
    }

    #[test]
    fn stacked_states_and_inputs_match_a_direct_simulation() {
        let mut rng = Lcg(7);
        for trial in 0..20 {
            let (p, c, x0, v) = draw(&mut rng, trial);
            let (u, xs) = simulate(&p, &x0, &v);
            let stacked = &c.phi * &x0 + &c.gamma * &v;
            let err = (&xs - &stacked).amax();
            assert!(
                err <= 1e-9 * xs.amax().max(1.0),
                "trial {trial}: states {err}"
            );
            let err = (&u - c.inputs(&v, &x0)).amax();
            assert!(
                err <= 1e-9 * u.amax().max(1.0),
                "trial {trial}: inputs {err}"
            );
        }
    }

    #[test]
    fn quadratic_form_matches_the_simulated_cost() {
        let mut rng = Lcg(11);
        for trial in 0..20 {
            let (p, c, x0, _) = draw(&mut rng, trial);
            let (nx, nu) = (p.nx(), p.nu());
            let x_ref = DVector::from_fn(nx, |_, _| rng.uniform(-1.0, 1.0));
            let u_ref = DVector::from_fn(nu, |_, _| rng.uniform(-1.0, 1.0));
            let q = c.linear_term(&x0, &x_ref, &u_ref);
            let at =
                |v: &DVector<f64>| simulated_cost(&p, &x0, &simulate(&p, &x0, v).0, &x_ref, &u_ref);
            for _ in 0..5 {
                let v = DVector::from_fn(c.n_vars, |_, _| rng.uniform(-2.0, 2.0));
                assert_quadratic_model(&c.h, &q, at, &v, trial);
            }
        }
    }

    #[test]
    fn bounds_shift_with_the_free_response() {
        let mut rng = Lcg(5);
        for trial in 0..8 {
            let (p, c, x0, v) = draw(&mut rng, trial);
            let (l, up) = c.bounds(&x0);
            // Each row's slack to its bounds is the simulated input's or state's slack.
            let cv = &c.c * &v;
            let (u, xs) = simulate(&p, &x0, &v);
            let mut rows = Vec::new();
            for k in 0..p.horizon {
                for j in 0..p.nu() {
                    rows.push((k * p.nu() + j, u[k * p.nu() + j], p.u_min[j], p.u_max[j]));
                }
            }
            for k in 0..p.horizon {
                let kept = kept_states(&p);
                for (s, &i) in kept.iter().enumerate() {
                    let row = c.n_vars + k * kept.len() + s;
                    rows.push((row, xs[k * p.nx() + i], p.x_min[i], p.x_max[i]));
                }
            }
            assert_eq!(rows.len(), c.n_rows());
            for (row, value, min, max) in rows {
                assert!(min.is_infinite() || ((cv[row] - l[row]) - (value - min)).abs() < 1e-9);
                assert!(max.is_infinite() || ((up[row] - cv[row]) - (max - value)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn setup_maps_match_the_dense_products() {
        let mut rng = Lcg(23);
        let mut kinds = [0; 2];
        for trial in 0..24 {
            let mut p = random_problem(&mut rng, trial);
            let (nx, nu) = (p.nx(), p.nu());
            if trial % 2 == 0 {
                let e = DMatrix::from_fn(2, nx, |_, _| rng.uniform(-1.0, 1.0));
                p.outputs = Some((
                    e,
                    DVector::from_element(2, -1.0),
                    DVector::from_element(2, 2.0),
                ));
            }
            if trial % 3 == 0 {
                p.r_delta = Some(DMatrix::from_fn(nu, nu, |i, j| {
                    if i == j { 0.5 + i as f64 } else { 0.0 }
                }));
                p.du_min = DVector::from_element(nu, -0.3);
                p.du_max = DVector::from_element(nu, f64::INFINITY);
            }
            let (c, dense) = recursions_against_dense(&p, trial);
            let Some(maps) = setup_maps(&p, &c) else {
                assert!(p.c.is_some(), "trial {trial}");
                continue;
            };
            kinds[usize::from(p.gain.is_some())] += 1;
            let block = |m: &DMatrix<f64>, d: Datum| {
                let (start, len) = d.columns(nx, nu);
                m.columns(start, len).into_owned()
            };
            let close = |a: DMatrix<f64>, b: DMatrix<f64>, what: &str| {
                assert_eq!(a.shape(), b.shape(), "trial {trial}: {what}");
                assert!(
                    (&a - &b).amax() <= 1e-11 * b.amax().max(1.0),
                    "trial {trial}: {what}"
                );
            };
            // The dense QP's `v` is the solver's plus the feedforward at every stage, so at
            // zero feedforward the two agree; the feedforward adds `2 H` times its stack.
            close(block(&maps.q, Datum::State), dense.q_from_x0.clone(), "F");
            close(
                block(&maps.q, Datum::StateReference),
                dense.q_from_x_ref.clone(),
                "G_x",
            );
            close(
                block(&maps.q, Datum::PreviousInput),
                dense.q_from_u_prev.clone(),
                "u_prev",
            );
            close(
                block(&maps.q, Datum::InputReference) * (&p.r * 2.0),
                dense.q_from_u_ref.clone(),
                "G_u",
            );
            close(block(&maps.shift, Datum::State), dense.free.clone(), "rows");
            close(
                block(&maps.shift, Datum::PreviousInput),
                dense.rows_from_u_prev.clone(),
                "rows from u_prev",
            );
            if p.gain.is_some() {
                let stack =
                    DMatrix::from_fn(c.n_vars, nu, |r, col| f64::from(u8::from(r % nu == col)));
                close(
                    block(&maps.q, Datum::Feedforward),
                    &dense.h * stack * 2.0,
                    "feedforward",
                );
            } else {
                assert_eq!(
                    block(&maps.q, Datum::Feedforward).amax(),
                    0.0,
                    "trial {trial}"
                );
                assert_eq!(maps.offset.amax(), 0.0, "trial {trial}");
            }
        }
        assert!(kinds.iter().all(|&k| k >= 4), "{kinds:?}");
    }
}
