//! Stage 5: the solver module, as tokens.
//!
//! The emitted code implements the iteration of DESIGN.md §3 for one problem and nothing
//! else: sizes are constants, the ladder's factors are `static` tables, and the products with
//! `C` and `C'` run through the dynamics recursion with the model's zero entries left out, so
//! they cost `N (nnz(A) + nnz(B))` instead of a dense `m n`. With a prestabilising gain `K`
//! (`u_k = v_k - K x_k`) the product with `C` runs in closed loop, `C'z` and `C'y` stay those of
//! the open-loop QP (so residuals and certificates measure the same in both forms), and one
//! closed-loop adjoint, `T'`, takes the right-hand side to `v`. It uses `core` only and never
//! allocates.
//!
//! Layout of the factor tables: each rung's `L` is stored column by column, lower triangle
//! only, with the diagonal entry replaced by its reciprocal. Both triangular sweeps then walk
//! contiguous memory: the forward sweep `L y = b` as axpys down each column, the backward
//! sweep `L' x = y` as dot products with each column.

mod literal;

use nalgebra::DMatrix;
use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::Prepared;
use crate::validate::{Feedback, Method, Scalar, Terminal, count};
pub use literal::Literals;

/// Counts the emitter reports in the generated docs (and `mpcgen check` prints).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Costs {
    /// Multiply-adds of the two triangular sweeps.
    pub sweep_macs: usize,
    /// Multiply-adds of one product with `C` or `C'` of the open-loop QP (structural nonzeros
    /// only).
    pub product_macs: usize,
    /// Multiply-adds of the feedback `-K x` along one closed-loop recursion (0 without gain).
    pub feedback_macs: usize,
    /// Multiply-adds of one whole iteration (sweeps, three products, vector work).
    pub iteration_macs: usize,
    /// Bytes of all constant tables (factors, ladder, initial bounds).
    pub table_bytes: usize,
    /// Bytes of the `Solver` struct, as `core::mem::size_of` will report it.
    pub solver_bytes: usize,
}

/// The sizes and costs of what [`emit`] produces for `p`.
pub fn costs(p: &Prepared) -> Costs {
    let (pr, c, l) = (&p.problem, &p.condensed, &p.ladder);
    let w = Literals::new(pr.settings.scalar).bytes();
    let (n, m, nx, nu, big_n) = (c.n, c.m(), pr.nx(), pr.nu(), pr.horizon);
    let nnz = |a: &DMatrix<f64>| a.iter().filter(|&&x| x != 0.0).count();
    let sweep_macs = n * n;
    let product_macs = big_n * (nnz(&pr.a) + nnz(&pr.b));
    let feedback_macs = big_n * pr.gain.as_ref().map_or(0, nnz);
    // C V, C'z and C'y; with feedback C V runs in closed loop and the right-hand side takes one
    // more closed-loop recursion, T'.
    let products = if pr.gain.is_some() {
        4 * product_macs + 2 * feedback_macs
    } else {
        3 * product_macs
    };
    // rhs (3 per variable), relaxation (2 per variable and 4 per row when alpha != 1),
    // projection, dual update and norms (about 6 per row), dual-residual norms (2 per variable).
    let vector_macs = 5 * n
        + 6 * m
        + if pr.settings.alpha != 1.0 {
            2 * n + 4 * m
        } else {
            0
        };
    let table_bytes = (l.len() * l.packed_len() + 2 * l.len() + 2 * m) * w;
    // Fields of `Solver`: six n-vectors, six m-vectors, x_ref, u_ref and 2 R u_ref, the
    // settings (three reals, a u32 and a bool, padded to their alignment), the rung (usize) and
    // the warm flag (bool); rustc orders fields so that only the tail is padded.
    // With feedback, one more m-vector (the offset of the rows between the two forms) and the
    // feedforward input.
    let offsets = if pr.gain.is_some() { m + nu } else { 0 };
    let reals = 6 * n + 6 * m + offsets + nx + 2 * nu;
    let settings = (3 * w + 4 + 1).next_multiple_of(w.max(4));
    let solver_bytes = (reals * w + settings + 8 + 1).next_multiple_of(8);
    Costs {
        sweep_macs,
        product_macs,
        feedback_macs,
        iteration_macs: sweep_macs + products + vector_macs,
        table_bytes,
        solver_bytes,
    }
}

/// An unsuffixed integer literal (`12`, not `12usize`), for readable output.
fn int(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

/// The terms of a sparse row-times-vector product `sum_j coef[j] * v[j]`: zero coefficients
/// left out, unit ones not multiplied; each term with its sign.
fn sparse_terms(
    lits: &Literals,
    coefs: impl Iterator<Item = f64>,
    v: &TokenStream,
) -> Vec<(bool, TokenStream)> {
    sparse_terms_at(
        lits,
        coefs.enumerate().map(|(j, a)| {
            let idx = int(j);
            (a, quote!(#v[#idx]))
        }),
    )
}

/// The signed terms of `sum coef * operand` over the nonzero coefficients.
fn sparse_terms_at(
    lits: &Literals,
    pairs: impl Iterator<Item = (f64, TokenStream)>,
) -> Vec<(bool, TokenStream)> {
    pairs
        .filter(|(a, _)| *a != 0.0)
        .map(|(a, operand)| {
            let magnitude = a.abs();
            let term = if magnitude == 1.0 {
                operand
            } else {
                let lit = lits.real(magnitude);
                quote!(#lit * #operand)
            };
            (a < 0.0, term)
        })
        .collect()
}

/// Joins signed terms into `a - 0.1 * b + ...` (IEEE negation is exact, so subtracting is the
/// same number as adding the negated product); no terms is `0.0`.
fn sum(terms: Vec<(bool, TokenStream)>) -> TokenStream {
    let mut out = TokenStream::new();
    for (negative, term) in terms {
        out.extend(match (out.is_empty(), negative) {
            (true, false) => term,
            (true, true) => quote!(-#term),
            (false, false) => quote!(+ #term),
            (false, true) => quote!(- #term),
        });
    }
    if out.is_empty() { quote!(0.0) } else { out }
}

/// `fn name(arg: &[Real; COLS]) -> [Real; ROWS]` computing `M arg` (or `M' arg`).
fn matvec_fn(
    lits: &Literals,
    name: &str,
    doc: &str,
    m: &DMatrix<f64>,
    transpose: bool,
) -> TokenStream {
    let name = format_ident!("{name}");
    let (rows, cols) = if transpose {
        (m.ncols(), m.nrows())
    } else {
        (m.nrows(), m.ncols())
    };
    let v = quote!(v);
    let (rows_lit, cols_lit) = (int(rows), int(cols));
    let exprs = (0..rows).map(|i| {
        let coefs: Vec<f64> = (0..cols)
            .map(|j| if transpose { m[(j, i)] } else { m[(i, j)] })
            .collect();
        sum(sparse_terms(lits, coefs.into_iter(), &v))
    });
    let doc = format!(" {doc}");
    // An all-zero matrix (say, Q = 0) does not read its argument.
    let param = if m.iter().all(|&x| x == 0.0) {
        quote!(_v)
    } else {
        quote!(v)
    };
    quote! {
        #[doc = #doc]
        #[inline(always)]
        fn #name(#param: &[Real; #cols_lit]) -> [Real; #rows_lit] {
            [#(#exprs),*]
        }
    }
}

/// `x_next = A x + B u`, one row expression per state.
fn step_fn(lits: &Literals, a: &DMatrix<f64>, b: &DMatrix<f64>) -> TokenStream {
    let (x, u) = (quote!(x), quote!(u));
    let exprs = (0..a.nrows()).map(|i| {
        let mut terms = sparse_terms(lits, a.row(i).iter().copied(), &x);
        terms.extend(sparse_terms(lits, b.row(i).iter().copied(), &u));
        sum(terms)
    });
    quote! {
        /// One step of the model, `A x + B u` (for simulation, observers, or checking a
        /// plan); the model's zero entries are left out.
        #[inline(always)]
        pub fn predict(x: &[Real; NX], u: &[Real; NU]) -> [Real; NX] {
            [#(#exprs),*]
        }
    }
}

/// Largest number of variables for which the triangular solves are emitted as straight-line
/// code with the factors inline (one block per rung); above it they are loops over packed
/// tables. Chosen from measurements (see the README's performance notes).
pub const UNROLL_MAX_VARIABLES: usize = 24;

/// The KKT solve: the items to emit and the statement that calls it for the current `rung`
/// on `self.ut`.
fn kkt_solver(p: &Prepared, lits: &Literals) -> (TokenStream, TokenStream) {
    let l = &p.ladder;
    let n = p.condensed.n;
    let nu = p.problem.nu();
    if n <= UNROLL_MAX_VARIABLES {
        let at = |i: usize| {
            let (k, j) = (int(i / nu), int(i % nu));
            quote!(b[#k][#j])
        };
        let arms = l.factors.iter().enumerate().map(|(r, f)| {
            let r = int(r);
            let mut body = TokenStream::new();
            for j in 0..n {
                let (bj, d) = (at(j), lits.real(1.0 / f[(j, j)]));
                body.extend(quote!(#bj *= #d;));
                for i in j + 1..n {
                    if f[(i, j)] != 0.0 {
                        let (bi, lij) = (at(i), lits.real(f[(i, j)]));
                        body.extend(quote!(#bi -= #lij * #bj;));
                    }
                }
            }
            for j in (0..n).rev() {
                let terms = sparse_terms_at(lits, (j + 1..n).map(|i| (f[(i, j)], at(i))));
                let (bj, d) = (at(j), lits.real(1.0 / f[(j, j)]));
                if terms.is_empty() {
                    body.extend(quote!(#bj *= #d;));
                } else {
                    let s = sum(terms);
                    body.extend(quote!(#bj = (#bj - (#s)) * #d;));
                }
            }
            quote!(#r => { #body })
        });
        let items = quote! {
            /// Solves `L L' x = b` in place for the factor of `rung`, with the factors of all
            /// rungs written out as straight-line code (small problems only).
            fn solve_kkt(rung: usize, b: &mut [[Real; NU]; HORIZON]) {
                match rung {
                    #(#arms)*
                    _ => {}
                }
            }
        };
        return (items, quote!(solve_kkt(rung, &mut self.ut);));
    }
    let factors = l.factors.iter().map(|f| {
        let body = lits.list(packed_factor(f));
        quote!([#body])
    });
    let items = quote! {
        const PACKED: usize = NV * (NV + 1) / 2;
        /// Cholesky factors of `2H + sigma I + rho_i C'C`, one per rung: lower triangle by
        /// columns, each column starting with the reciprocal of its diagonal entry.
        static FACTORS: [[Real; PACKED]; RUNGS] = [#(#factors),*];

        /// Solves `L L' x = b` in place with one packed factor (layout above).
        fn solve_kkt(l: &[Real; PACKED], b: &mut [[Real; NU]; HORIZON]) {
            let b = b.as_flattened_mut();
            // Forward, L y = b: columns in pairs, so each entry of b below them is loaded
            // and stored once per two columns; the arithmetic is in the same order as one
            // column at a time.
            let mut rest: &[Real] = l;
            let mut j = 0;
            while j + 1 < NV {
                let Some((c0, tail)) = rest.split_at_checked(NV - j) else { return };
                let Some((c1, tail)) = tail.split_at_checked(NV - j - 1) else { return };
                rest = tail;
                let (Some((d0, below0)), Some((d1, below1))) = (c0.split_first(), c1.split_first()) else { return };
                let Some((l10, below0)) = below0.split_first() else { return };
                let Some([b0, b1, after @ ..]) = b.get_mut(j..) else { return };
                let y0 = *b0 * *d0;
                let y1 = (*b1 - *l10 * y0) * *d1;
                *b0 = y0;
                *b1 = y1;
                for ((bi, a), c) in after.iter_mut().zip(below0).zip(below1) {
                    *bi = (*bi - *a * y0) - *c * y1;
                }
                j += 2;
            }
            if let (Some(bj), Some(d)) = (b.get_mut(j), rest.first()) {
                *bj *= *d;
            }
            // Backward, L' x = y, last column first, two columns per pass: both dot products
            // run over the same entries of x below the pair, so each is loaded once per two
            // columns and the two sums are independent.
            let mut rest: &[Real] = l;
            let mut j = NV;
            while j >= 2 {
                j -= 2;
                // Columns j and j + 1 are the last 2 (NV - j) - 1 entries of `rest`.
                let Some(at) = rest.len().checked_sub(2 * (NV - j) - 1) else { return };
                let Some((head, pair)) = rest.split_at_checked(at) else { return };
                rest = head;
                let Some((c0, c1)) = pair.split_at_checked(NV - j) else { return };
                let (Some((d0, below0)), Some((d1, below1))) = (c0.split_first(), c1.split_first()) else { return };
                let Some((l10, below0)) = below0.split_first() else { return };
                let Some([b0, b1, after @ ..]) = b.get_mut(j..) else { return };
                let (s0, s1) = dot2(below0, below1, after);
                let x1 = (*b1 - s1) * *d1;
                *b0 = (*b0 - s0 - *l10 * x1) * *d0;
                *b1 = x1;
            }
            if j == 1 {
                // Column 0, the first entry of the factor, with the rest of x below it.
                let (Some((d0, below0)), Some((b0, after))) = (l.get(..NV).and_then(<[Real]>::split_first), b.split_first_mut()) else { return };
                *b0 = (*b0 - dot(below0, after)) * *d0;
            }
        }

        /// Dot product with four independent accumulators, so the compiler can vectorise it
        /// without reassociating a single sum.
        #[inline(always)]
        fn dot(a: &[Real], b: &[Real]) -> Real {
            let (ac, ar) = a.as_chunks::<4>();
            let (bc, br) = b.as_chunks::<4>();
            let mut acc = [0.0; 4];
            for (x, y) in ac.iter().zip(bc) {
                for t in 0..4 {
                    acc[t] += x[t] * y[t];
                }
            }
            let mut tail = 0.0;
            for (x, y) in ar.iter().zip(br) {
                tail += x * y;
            }
            (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
        }

        /// `(dot(a, v), dot(c, v))` in one pass over `v`, accumulated as [`dot`] does.
        #[inline(always)]
        fn dot2(a: &[Real], c: &[Real], v: &[Real]) -> (Real, Real) {
            let (ac, ar) = a.as_chunks::<4>();
            let (cc, cr) = c.as_chunks::<4>();
            let (vc, vr) = v.as_chunks::<4>();
            let mut sa = [0.0; 4];
            let mut sc = [0.0; 4];
            for ((x, z), y) in ac.iter().zip(cc).zip(vc) {
                for t in 0..4 {
                    sa[t] += x[t] * y[t];
                    sc[t] += z[t] * y[t];
                }
            }
            let (mut ta, mut tc) = (0.0, 0.0);
            for ((x, z), y) in ar.iter().zip(cr).zip(vr) {
                ta += x * y;
                tc += z * y;
            }
            (
                (sa[0] + sa[2]) + (sa[1] + sa[3]) + ta,
                (sc[0] + sc[2]) + (sc[1] + sc[3]) + tc,
            )
        }
    };
    (items, quote!(solve_kkt(&FACTORS[rung], &mut self.ut);))
}

/// The packed, column-major factor of one rung with reciprocal diagonal (see module docs).
fn packed_factor(l: &DMatrix<f64>) -> Vec<f64> {
    let n = l.nrows();
    let mut out = Vec::with_capacity(n * (n + 1) / 2);
    for j in 0..n {
        out.push(1.0 / l[(j, j)]);
        for i in j + 1..n {
            out.push(l[(i, j)]);
        }
    }
    out
}

/// Splits text into `///` lines of at most 96 characters (paragraphs kept), each with the
/// leading space rustdoc expects.
fn doc_lines(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (i, para) in text.split("\n\n").enumerate() {
        if i > 0 {
            out.push(String::new());
        }
        let mut line = String::new();
        for word in para.split_whitespace() {
            if !line.is_empty() && line.len() + 1 + word.len() > 96 {
                out.push(std::mem::take(&mut line));
            }
            line.push(' ');
            line.push_str(word);
        }
        out.push(line);
    }
    out
}

/// A warning when the solver's scalar type cannot resolve the condensed QP, else `None`.
///
/// In f32 a Hessian whose condition number exceeds 1/eps (8.4e6) leaves rounding in the KKT
/// solves as large as the steps along its stiffest directions. On the quadcopter this is the
/// difference between N = 10 (cond(H) 2.3e4, f32 as good as f64) and N = 40 (1.7e8, 32 of 1050
/// closed-loop QPs stopped at max_iter with inputs up to 0.8 off). The cure is in the
/// formulation, not in equilibration (diagonal scaling of this H raises its condition number):
/// with `feedback = "lqr"` cond(H) at N = 40 is 29.4 and f32 solves every one of those QPs.
pub fn precision_warning(p: &Prepared) -> Option<String> {
    let cond = p.condensed.h_condition;
    let limit = 1.0 / f64::from(f32::EPSILON);
    let cure = match p.problem.settings.feedback {
        Feedback::None => "set solver.feedback = \"lqr\" (prestabilised condensing)",
        Feedback::Lqr => "prefer scalar = \"f64\" or a shorter horizon",
    };
    (p.problem.settings.scalar == Scalar::F32 && cond > limit).then(|| {
        format!(
            "cond(H) = {cond:.3e} is beyond what f32 resolves (1/eps = {limit:.1e}): some solves \
             may stop at max_iter with inaccurate inputs; {cure}"
        )
    })
}

/// The human-readable summary at the top of the `Solver` docs.
fn overview(p: &Prepared, costs: &Costs) -> String {
    let (pr, c, l) = (&p.problem, &p.condensed, &p.ladder);
    let s = &pr.settings;
    let name = pr.name.as_deref().unwrap_or("MPC problem");
    let scalar = match s.scalar {
        Scalar::F64 => "f64",
        Scalar::F32 => "f32",
    };
    let terminal = match pr.terminal {
        Terminal::StageWeight => "P = Q",
        Terminal::Riccati => "P from the discrete algebraic Riccati equation",
        Terminal::Given => "P as given",
    };
    let method = match s.method {
        Method::Adaptive => format!(
            "adaptive ADMM (residual balancing, mu = {}): {} rungs rho = {:e} .. {:e}, ratio {:.4}; \
             a raise moves {} rung(s) (x{:.4}, asked tau_incr = {}), a lowering {} rung(s) \
             (/{:.4}, asked tau_decr = {}); starts on rung {} (rho = {}, asked {})",
            s.mu,
            l.len(),
            l.rhos[0],
            l.rhos[l.len() - 1],
            l.ratio,
            l.steps_up,
            l.effective_tau_incr(),
            s.tau_incr,
            l.steps_down,
            l.effective_tau_decr(),
            s.tau_decr,
            l.initial,
            l.rhos[l.initial],
            s.rho
        ),
        Method::Fixed => format!("ADMM with fixed rho = {}", s.rho),
    };
    let variable = match s.feedback {
        Feedback::None => "the inputs U themselves",
        Feedback::Lqr => {
            "V in u_k = u_ref - K (x_k - x_ref) + v_k, K the LQR gain of (A, B, Q, R), so that the prediction \
             runs in closed loop and H stays well conditioned; `inputs` returns the u_k"
        }
    };
    let kept: Vec<String> = c.kept_states.iter().map(|i| i.to_string()).collect();
    format!(
        "Solver for {name}, generated by mpcgen.\n\n\
         Problem: {nx}, {nu}, horizon {n_h}; {terminal}. The condensed QP has \
         {n} variables ({variable}; cond(H) = {cond:.3e}) and {m} constraint rows: {n} input rows \
         and {mx} state rows (states [{kept}] at each of the {n_h} stages; states unbounded on both \
         sides are dropped).\n\n\
         Method: {method}; alpha = {alpha}, sigma = {sigma:e}, {scalar}.\n\n\
         Memory: {tb} bytes of constant tables ({rungs} packed factors of {pl} entries), \
         {sb} bytes for a `Solver`.\n\n\
         Work per iteration: about {it} multiply-adds ({sw} in the two triangular sweeps, \
         {products} through the dynamics recursion).",
        nx = count(pr.nx(), "state"),
        nu = count(pr.nu(), "input"),
        n_h = pr.horizon,
        n = c.n,
        m = c.m(),
        mx = c.state_rows(),
        kept = kept.join(", "),
        cond = c.h_condition,
        alpha = s.alpha,
        sigma = s.sigma,
        tb = costs.table_bytes,
        rungs = l.len(),
        pl = l.packed_len(),
        sb = costs.solver_bytes,
        it = costs.iteration_macs,
        sw = costs.sweep_macs,
        products = if costs.feedback_macs > 0 {
            format!(
                "4 x {} in the products with C, C' and T' and 2 x {} in the feedback",
                costs.product_macs, costs.feedback_macs
            )
        } else {
            format!("3 x {} in the products with C and C'", costs.product_macs)
        },
    ) + &precision_warning(p).map_or_else(String::new, |w| format!("\n\nPrecision: {w}."))
}

/// Emits the solver items (to be placed inside a module) for a prepared problem. Fails only
/// for an f32 solver whose computed constants (factors, scaled weights) leave f32's range.
pub fn emit(p: &Prepared) -> Result<TokenStream, crate::Error> {
    let (pr, c, l) = (&p.problem, &p.condensed, &p.ladder);
    let s = &pr.settings;
    let lits = Literals::new(s.scalar);
    let costs = costs(p);
    let real_ty = match s.scalar {
        Scalar::F64 => quote!(f64),
        Scalar::F32 => quote!(f32),
    };
    let (nx, nu, horizon, nv, nc) = (
        int(pr.nx()),
        int(pr.nu()),
        int(pr.horizon),
        int(c.n),
        int(c.m()),
    );
    let ns = c.kept_states.len();
    let rungs = int(l.len());

    let rho_ladder = lits.list(l.rhos.iter().copied());
    let inv_rho = lits.list(l.rhos.iter().map(|r| 1.0 / r));
    let (kkt_items, kkt_call) = kkt_solver(p, &lits);
    let initial_rung = int(l.initial);
    let steps_up = int(l.steps_up);
    let steps_down = int(l.steps_down);

    // Bounds for x0 = 0: the input rows are final, the state rows are shifted by the free
    // response in `setup`.
    let lo_init = lits.list(c.lower.iter().copied());
    let hi_init = lits.list(c.upper.iter().copied());
    let x_lo = lits.list(c.kept_states.iter().map(|&i| pr.x_min[i]));
    let x_hi = lits.list(c.kept_states.iter().map(|&i| pr.x_max[i]));
    let kept_idx: Vec<Literal> = c.kept_states.iter().map(|&i| int(i)).collect();
    // `base`, `base + 1`, ...: the kept state rows of one stage (no `+ 0`, which clippy flags
    // in the code users include).
    let kept_pos: Vec<TokenStream> = (0..ns)
        .map(|s| {
            if s == 0 {
                quote!(base)
            } else {
                let s = int(s);
                quote!(base + #s)
            }
        })
        .collect();
    let kept_at: Vec<Literal> = (0..ns).map(int).collect();
    let base = if ns > 0 {
        quote!(let base = NV + k * NS;)
    } else {
        quote!()
    };
    let ns = int(ns);

    let x_ref = lits.list(pr.x_ref.iter().copied());
    let u_ref = lits.list(pr.u_ref.iter().copied());
    let r2 = &pr.r * 2.0;
    let r2u: Vec<f64> = (&r2 * &pr.u_ref).iter().copied().collect();
    let r2u = lits.list(r2u);

    let eps_abs = lits.real(s.eps_abs);
    let eps_rel = lits.real(s.eps_rel);
    let eps_prim_inf = lits.real(s.eps_prim_inf);
    let max_iter = Literal::u32_unsuffixed(s.max_iter);
    let warm_start = s.warm_start;
    let sqrt_nc = lits.real((c.m() as f64).sqrt());
    let sqrt_nv = lits.real((c.n as f64).sqrt());
    let sigma = lits.real(s.sigma);
    let mu2 = lits.real(s.mu * s.mu);

    let a_fn = matvec_fn(&lits, "a_mul", "`A v` (free response).", &pr.a, false);
    let at_fn = matvec_fn(&lits, "at_mul", "`A' v` (adjoint recursion).", &pr.a, true);
    let bt_fn = matvec_fn(&lits, "bt_mul", "`B' v` (adjoint recursion).", &pr.b, true);
    let r2_fn = matvec_fn(
        &lits,
        "r2_mul",
        "`2 R v` (input-reference term of q).",
        &r2,
        false,
    );
    let q2_fn = matvec_fn(
        &lits,
        "q2_mul",
        "`2 Q v` (stage weight).",
        &(&pr.q * 2.0),
        false,
    );
    let p2_fn = matvec_fn(
        &lits,
        "p2_mul",
        "`2 P v` (terminal weight).",
        &(&pr.p * 2.0),
        false,
    );
    let step = step_fn(&lits, &pr.a, &pr.b);

    // With a prestabilising gain the products with C run the closed loop u_k = v_k - K x_k:
    // the pieces below add the feedback to the recursions and are empty without one.
    let has_gain = pr.gain.is_some();
    let feedback_fns = pr
        .gain
        .as_ref()
        .map(|k| {
            let neg = -k;
            let nk = matvec_fn(
                &lits,
                "nk_mul",
                "`-K v` (the prestabilising feedback).",
                &neg,
                false,
            );
            let nkt = matvec_fn(
                &lits,
                "nkt_mul",
                "`-K' v` (adjoint of the feedback).",
                &neg,
                true,
            );
            quote!(#nk #nkt)
        })
        .unwrap_or_default();
    // The tolerances scale with ||C U|| and ||z|| of the open-loop QP (DESIGN.md §3). In v the
    // rows are shifted by the open-loop rows of the free input u_ref - K (x_k - x_ref), kept
    // per solve in `offset`, so that the stopping test is the same whatever the decision
    // variable.
    let (setup_open_init, setup_offset_state, row_sizes, offset_field, offset_init) = if has_gain {
        (
            quote! {
                // The feedback acts on the distance to the reference:
                // u_k = u_ref - K (x_k - x_ref) + v_k.
                let kr = nk_mul(&self.x_ref);
                for j in 0..NU {
                    self.feedforward[j] = self.u_ref[j] - kr[j];
                }
                let mut xo = *x0;
            },
            kept_pos
                .iter()
                .zip(&kept_idx)
                .map(|(pos, idx)| quote!(self.offset[#pos] = xf[#idx] - xo[#idx];))
                .collect::<Vec<_>>(),
            quote!(let (cv, zv) = (self.cu[i] + self.offset[i], znew + self.offset[i]);),
            quote! {
                /// `C U_free`: the open-loop rows of the free input, by which this form's
                /// rows differ from those of the QP in the inputs.
                offset: [Real; NC],
                /// `u_ref + K x_ref`, the input the feedback adds to `v_k - K x_k`.
                feedforward: [Real; NU],
            },
            quote!(offset: [0.0; NC], feedforward: [0.0; NU],),
        )
    } else {
        (
            quote!(),
            vec![TokenStream::new(); kept_pos.len()],
            quote!(let (cv, zv) = (self.cu[i], znew);),
            quote!(),
            quote!(),
        )
    };
    // setup: the free input -K x_k shifts the input rows' bounds and enters q through R.
    let (setup_free_input, q_to_v) = if has_gain {
        (
            quote! {
                let mut uf = nk_mul(&xf);
                for j in 0..NU {
                    uf[j] += self.feedforward[j];
                }
                let r = r2_mul(&uf);
                for j in 0..NU {
                    self.lo[k * NU + j] = LO_INIT[k * NU + j] - uf[j];
                    self.hi[k * NU + j] = HI_INIT[k * NU + j] - uf[j];
                    self.q[k][j] = r[j] - self.r2u[j];
                    self.offset[k * NU + j] = uf[j];
                }
                xf = predict(&xf, &uf);
                xo = a_mul(&xo);
            },
            quote!(tt_mul(&mut self.q);),
        )
    } else {
        (
            quote! {
                for j in 0..NU {
                    self.q[k][j] = -self.r2u[j];
                }
                xf = a_mul(&xf);
            },
            quote!(),
        )
    };
    // c_mul, the right-hand side (through T') and the inputs of a solution.
    let (c_mul_input, plan, rhs, tt_fn) = if has_gain {
        (
            quote! {
                let fb = nk_mul(&x);
                let mut uk = u[k];
                for j in 0..NU {
                    uk[j] += fb[j];
                }
            },
            quote! {
                // u_k = v_k - K x_k along the predicted trajectory from x0.
                let mut plan = self.u;
                let mut x = *x0;
                for stage in plan.iter_mut() {
                    let fb = nk_mul(&x);
                    for j in 0..NU {
                        stage[j] += fb[j] + self.feedforward[j];
                    }
                    x = predict(&x, stage);
                }
            },
            // In v the right-hand side is T'(rho C'z - C'y) with T = dU/dV, the C' products
            // being the open-loop ones.
            quote! {
                let mut w = [[0.0; NU]; HORIZON];
                for k in 0..HORIZON {
                    for j in 0..NU {
                        w[k][j] = rho * self.ctz[k][j] - self.cty[k][j];
                    }
                }
                tt_mul(&mut w);
                for k in 0..HORIZON {
                    for j in 0..NU {
                        self.ut[k][j] = SIGMA * self.u[k][j] - self.q[k][j] + w[k][j];
                    }
                }
            },
            quote! {
                /// `T' w` in place: a gradient with respect to the inputs `U` turned into one
                /// with respect to `V`, by the adjoint of `u_k = v_k - K x_k` along the
                /// closed-loop prediction from x0 = 0.
                fn tt_mul(w: &mut [[Real; NU]; HORIZON]) {
                    let mut lam = [0.0; NX];
                    let mut g = [0.0; NU];
                    for k in (0..HORIZON).rev() {
                        lam = at_mul(&lam);
                        let fb = nkt_mul(&g);
                        for i in 0..NX {
                            lam[i] += fb[i];
                        }
                        g = bt_mul(&lam);
                        for j in 0..NU {
                            g[j] += w[k][j];
                        }
                        w[k] = g;
                    }
                }
            },
        )
    } else {
        (
            quote!(let uk = u[k];),
            quote!(let plan = &self.u;),
            quote! {
                for k in 0..HORIZON {
                    for j in 0..NU {
                        self.ut[k][j] = SIGMA * self.u[k][j] - self.q[k][j]
                            + rho * self.ctz[k][j] - self.cty[k][j];
                    }
                }
            },
            TokenStream::new(),
        )
    };

    // Relaxation: with alpha = 1 the relaxed point is the new point itself, and C U is the
    // product just computed, so the extra vectors are not touched at all.
    let alpha = s.alpha;
    let relax_u = if alpha == 1.0 {
        quote! { self.u = self.ut; }
    } else {
        let a = lits.real(alpha);
        let b = lits.real(1.0 - alpha);
        quote! {
            for k in 0..HORIZON {
                for j in 0..NU {
                    self.u[k][j] = #a * self.ut[k][j] + #b * self.u[k][j];
                }
            }
        }
    };
    let relax_row = if alpha == 1.0 {
        quote! {
            let zr = self.zt[i];
            self.cu[i] = zr;
        }
    } else {
        let a = lits.real(alpha);
        let b = lits.real(1.0 - alpha);
        quote! {
            let zr = #a * self.zt[i] + #b * self.z[i];
            self.cu[i] = #a * self.zt[i] + #b * self.cu[i];
        }
    };
    let adapt = match s.method {
        Method::Adaptive => quote! {
            // Residual balancing (DESIGN.md §3): move along the ladder; with an unscaled dual
            // nothing else has to change.
            if rr > MU2 * ss {
                self.rung = if self.rung + STEPS_UP < RUNGS { self.rung + STEPS_UP } else { RUNGS - 1 };
            } else if ss > MU2 * rr {
                self.rung = self.rung.saturating_sub(STEPS_DOWN);
            }
        },
        Method::Fixed => quote! {},
    };

    // With every input bounded, the state rows' multipliers alone give a certificate that
    // needs no tolerance on C' dy (see the emitted docs).
    let boxed = c.state_rows() > 0
        && pr
            .u_min
            .iter()
            .chain(pr.u_max.iter())
            .all(|b| b.is_finite());
    let (box_x0, box_call, box_fn) = if boxed {
        (
            quote!(x0),
            quote!(self.infeasible_in_box(x0, &dy, eps)),
            quote! {
                /// The certificate for bounded inputs: a feasible plan keeps the states within
                /// their bounds, so `dy_x' X <= x_max' max(dy_x, 0) + x_min' min(dy_x, 0)` for
                /// the state rows `dy_x` of `dy`. With `X = Phi x0 + Gamma U` (open loop, the
                /// same states whatever the decision variable), the left side is at least
                /// `(Phi' dy_x)' x0 + min over the input box of (Gamma' dy_x)' U`; if even that
                /// exceeds the right side (by `eps`), no plan in the box is feasible. Unlike
                /// Banjac's test it asks nothing of `C' dy`, so it holds as soon as `dy` points
                /// at the bounds that conflict.
                fn infeasible_in_box(&self, x0: &[Real; NX], dy: &[Real; NC], eps: Real) -> bool {
                    let mut lam = [0.0; NX];
                    let (mut least, mut support) = (0.0, 0.0);
                    for k in (0..HORIZON).rev() {
                        lam = at_mul(&lam);
                        #base
                        #(
                            let d = dy[#kept_pos];
                            lam[#kept_idx] += d;
                            support += if d > 0.0 { X_HI[#kept_at] * d } else if d < 0.0 { X_LO[#kept_at] * d } else { 0.0 };
                        )*
                        let g = bt_mul(&lam);
                        for j in 0..NU {
                            least += if g[j] > 0.0 { g[j] * LO_INIT[k * NU + j] } else { g[j] * HI_INIT[k * NU + j] };
                        }
                    }
                    let free = at_mul(&lam);
                    for i in 0..NX {
                        least += free[i] * x0[i];
                    }
                    least > support + eps
                }
            },
        )
    } else {
        (quote!(_x0), quote!(false), TokenStream::new())
    };

    let doc = doc_lines(&overview(p, &costs));
    let real_doc = format!(" The scalar type of this solver ({}).", real_ty);
    let table_bytes = int(costs.table_bytes);
    let solver_bytes = int(costs.solver_bytes);
    let macs = int(costs.iteration_macs);

    let items = quote! {
        #[doc = #real_doc]
        pub type Real = #real_ty;
        /// Number of states.
        pub const NX: usize = #nx;
        /// Number of inputs.
        pub const NU: usize = #nu;
        /// Prediction horizon.
        pub const HORIZON: usize = #horizon;
        /// Decision variables of the condensed QP, `NU * HORIZON`.
        pub const NV: usize = #nv;
        /// Constraint rows of the condensed QP: `NV` input rows, then the kept state rows.
        pub const NC: usize = #nc;
        /// State rows kept per stage (states with a finite bound).
        pub const NS: usize = #ns;
        /// Rungs on the rho ladder.
        pub const RUNGS: usize = #rungs;
        /// Bytes of this module's constant tables.
        pub const TABLE_BYTES: usize = #table_bytes;
        /// Bytes of a [`Solver`] (checked against `core::mem::size_of` by mpcgen's tests).
        pub const SOLVER_BYTES: usize = #solver_bytes;
        /// Multiply-adds per ADMM iteration (approximate for the vector work).
        pub const MACS_PER_ITERATION: usize = #macs;
        /// The penalties the solver can use, increasing.
        pub const RHO_LADDER: [Real; RUNGS] = [#rho_ladder];
        const INV_RHO: [Real; RUNGS] = [#inv_rho];
        const INITIAL_RUNG: usize = #initial_rung;
        const STEPS_UP: usize = #steps_up;
        const STEPS_DOWN: usize = #steps_down;
        const MU2: Real = #mu2;
        /// Iterations between two checks of the infeasibility certificate.
        const INFEASIBILITY_CHECK_EVERY: u32 = 10;
        const SIGMA: Real = #sigma;
        const SQRT_NC: Real = #sqrt_nc;
        const SQRT_NV: Real = #sqrt_nv;
        const LO_INIT: [Real; NC] = [#lo_init];
        const HI_INIT: [Real; NC] = [#hi_init];
        const X_LO: [Real; NS] = [#x_lo];
        const X_HI: [Real; NS] = [#x_hi];

        /// Run-time settings; [`Settings::DEFAULT`] holds the values from the problem file.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Settings {
            /// Absolute tolerance on the primal and dual residuals.
            pub eps_abs: Real,
            /// Relative tolerance on the primal and dual residuals.
            pub eps_rel: Real,
            /// Tolerance of the primal infeasibility certificate (see [`Status::PrimalInfeasible`]).
            pub eps_prim_inf: Real,
            /// Iteration limit per solve.
            pub max_iter: u32,
            /// Start each solve from the previous solution shifted by one stage.
            pub warm_start: bool,
        }

        impl Settings {
            /// The settings written in the problem file.
            pub const DEFAULT: Settings = Settings {
                eps_abs: #eps_abs,
                eps_rel: #eps_rel,
                eps_prim_inf: #eps_prim_inf,
                max_iter: #max_iter,
                warm_start: #warm_start,
            };
        }

        impl Default for Settings {
            fn default() -> Self {
                Self::DEFAULT
            }
        }

        /// How a solve ended.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum Status {
            /// Both residuals met their tolerances.
            Solved,
            /// `max_iter` iterations ran first; the last iterate is still available.
            MaxIterations,
            /// No input sequence meets the bounds from this state: the change `dy` of the dual
            /// iterate over the last few iterations is a certificate, checked every few
            /// iterations: Banjac et al. 2019, `||C' dy|| <= eps ||dy||` and
            /// `u' max(dy, 0) + l' min(dy, 0) < -eps ||dy||` (infinity norms), or, when every
            /// input is bounded, the state rows of `dy` alone conflict with the input box. The
            /// last iterate is still available; the next solve starts cold.
            PrimalInfeasible,
        }

        /// What a solve did.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Info {
            /// How it ended.
            pub status: Status,
            /// Iterations run.
            pub iterations: u32,
            /// The penalty in use at the end.
            pub rho: Real,
            /// Final `||C U - z||`.
            pub primal_residual: Real,
            /// Final `||rho C'(z - z_prev)||`.
            pub dual_residual: Real,
        }

        /// Why a solve was refused. The solver's state is left as it was.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[non_exhaustive]
        pub enum SolveError {
            /// The initial state has a NaN or infinite entry.
            NonFiniteState,
            /// A reference set at run time has a NaN or infinite entry.
            NonFiniteReference,
        }

        impl ::core::fmt::Display for SolveError {
            fn fmt(&self, f: &mut ::core::fmt::Formatter<'_>) -> ::core::fmt::Result {
                f.write_str(match self {
                    SolveError::NonFiniteState => "the initial state is not finite",
                    SolveError::NonFiniteReference => "a reference is not finite",
                })
            }
        }

        #(#[doc = #doc])*
        #[derive(Clone, Debug)]
        pub struct Solver {
            settings: Settings,
            x_ref: [Real; NX],
            u_ref: [Real; NU],
            /// `2 R u_ref`, kept up to date by `set_input_reference`.
            r2u: [Real; NU],
            u: [[Real; NU]; HORIZON],
            /// `u` projected on the input bounds: what `inputs` returns.
            out: [[Real; NU]; HORIZON],
            ut: [[Real; NU]; HORIZON],
            q: [[Real; NU]; HORIZON],
            ctz: [[Real; NU]; HORIZON],
            cty: [[Real; NU]; HORIZON],
            z: [Real; NC],
            y: [Real; NC],
            cu: [Real; NC],
            zt: [Real; NC],
            lo: [Real; NC],
            hi: [Real; NC],
            #offset_field
            rung: usize,
            warm: bool,
        }

        impl Default for Solver {
            fn default() -> Self {
                Self::new()
            }
        }

        impl Solver {
            /// A solver with the problem file's settings and references and a cold start.
            #[inline]
            pub const fn new() -> Self {
                Self {
                    settings: Settings::DEFAULT,
                    x_ref: [#x_ref],
                    u_ref: [#u_ref],
                    r2u: [#r2u],
                    u: [[0.0; NU]; HORIZON],
                    out: [[0.0; NU]; HORIZON],
                    ut: [[0.0; NU]; HORIZON],
                    q: [[0.0; NU]; HORIZON],
                    ctz: [[0.0; NU]; HORIZON],
                    cty: [[0.0; NU]; HORIZON],
                    z: [0.0; NC],
                    y: [0.0; NC],
                    cu: [0.0; NC],
                    zt: [0.0; NC],
                    lo: LO_INIT,
                    hi: HI_INIT,
                    #offset_init
                    rung: INITIAL_RUNG,
                    warm: false,
                }
            }

            /// Solves the MPC problem for the current state `x0`.
            ///
            /// A non-finite `x0` (or reference) is refused and leaves the solver untouched,
            /// warm-start state included. `Ok` does not mean converged: check
            /// [`Info::status`]. The input sequence is then in [`Solver::inputs`].
            #[inline]
            pub fn solve(&mut self, x0: &[Real; NX]) -> Result<Info, SolveError> {
                if !x0.iter().all(|v| v.is_finite()) {
                    return Err(SolveError::NonFiniteState);
                }
                if !self.x_ref.iter().chain(self.u_ref.iter()).all(|v| v.is_finite()) {
                    return Err(SolveError::NonFiniteReference);
                }
                self.setup(x0);
                if self.settings.warm_start && self.warm {
                    self.shift();
                } else {
                    self.cold_start();
                }

                let eps_abs = self.settings.eps_abs;
                let eps_rel = self.settings.eps_rel;
                let mut status = Status::MaxIterations;
                let mut iterations = 0;
                let (mut rr, mut ss) = (0.0, 0.0);
                // y and C'y at the last infeasibility check: the certificate is tried on the
                // dual step since then, which averages out the oscillation of single steps.
                let mut checkpoint = (self.y, self.cty);
                while iterations < self.settings.max_iter {
                    iterations += 1;
                    let (r2, s2, cuz, yy) = self.iterate();
                    rr = r2;
                    ss = s2;
                    // Squared norms throughout; one square root per threshold.
                    let tp = SQRT_NC * eps_abs + eps_rel * sqrt(cuz);
                    let td = SQRT_NV * eps_abs + eps_rel * sqrt(yy);
                    if rr <= tp * tp && ss <= td * td {
                        status = Status::Solved;
                        break;
                    }
                    if iterations % INFEASIBILITY_CHECK_EVERY == 0 {
                        if self.primal_infeasible(x0, &checkpoint.0, &checkpoint.1) {
                            status = Status::PrimalInfeasible;
                            break;
                        }
                        checkpoint = (self.y, self.cty);
                    }
                    #adapt
                }
                // An unfinished solve is no start for the next one: its iterates may be far
                // off (or, when infeasible, growing).
                self.warm = status == Status::Solved;
                // The iterate meets the input bounds only up to the primal residual; actuators
                    // get its projection on them, which moves it by no more than that residual.
                #plan
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let (v, lo, hi) = (plan[k][j], LO_INIT[k * NU + j], HI_INIT[k * NU + j]);
                        self.out[k][j] = if v < lo { lo } else if v > hi { hi } else { v };
                    }
                }
                Ok(Info {
                    status,
                    iterations,
                    rho: RHO_LADDER[self.rung()],
                    primal_residual: sqrt(rr),
                    dual_residual: sqrt(ss),
                })
            }

            /// The first input of the last solution: the one to apply now. Like
            /// [`Solver::inputs`], it lies within the input bounds.
            #[inline]
            pub fn first_input(&self) -> [Real; NU] {
                self.out[0]
            }

            /// The whole input sequence of the last solution, projected on the input bounds
            /// (the ADMM iterate meets them up to the primal residual; the projection moves
            /// it by no more than that).
            #[inline]
            pub fn inputs(&self) -> &[[Real; NU]; HORIZON] {
                &self.out
            }

            /// The multipliers `y` of the last solution, one per constraint row: the `NV` input
            /// rows (stage by stage), then the kept state rows (`NS` per stage). Positive at an
            /// upper bound, negative at a lower one, zero in between; together with the
            /// inputs they satisfy `2 H U + q + C' y = 0` of the open-loop QP (DESIGN.md §2) up
            /// to the dual residual, whatever the decision variable.
            #[inline]
            pub fn constraint_duals(&self) -> &[Real; NC] {
                &self.y
            }

            /// Changes the state reference for the following solves.
            #[inline]
            pub fn set_state_reference(&mut self, x_ref: &[Real; NX]) {
                self.x_ref = *x_ref;
            }

            /// Changes the input reference for the following solves.
            #[inline]
            pub fn set_input_reference(&mut self, u_ref: &[Real; NU]) {
                self.u_ref = *u_ref;
                self.r2u = r2_mul(u_ref);
            }

            /// The run-time settings.
            #[inline]
            pub fn settings_mut(&mut self) -> &mut Settings {
                &mut self.settings
            }

            /// `q` and the bounds shifted by the free response, from one forward pass of the free
            /// response and one adjoint pass: `q = 2 Gamma' Qbar (Phi x0 - X_ref) - 2 Rbar U_ref`
            /// in the inputs, and with feedback `T'` times the same gradient taken along the
            /// closed-loop free response.
            fn setup(&mut self, x0: &[Real; NX]) {
                let mut xf = *x0;
                #setup_open_init
                let mut w = [[0.0; NX]; HORIZON];
                for k in 0..HORIZON {
                    #setup_free_input
                    let mut d = [0.0; NX];
                    for i in 0..NX {
                        d[i] = xf[i] - self.x_ref[i];
                    }
                    w[k] = if k + 1 < HORIZON { q2_mul(&d) } else { p2_mul(&d) };
                    #base
                    #(
                        self.lo[#kept_pos] = X_LO[#kept_at] - xf[#kept_idx];
                        self.hi[#kept_pos] = X_HI[#kept_at] - xf[#kept_idx];
                        #setup_offset_state
                    )*
                }
                // The gradient with respect to the inputs along the free response: its input
                // terms are in q already, the adjoint of the states adds the rest.
                let mut lam = [0.0; NX];
                for k in (0..HORIZON).rev() {
                    lam = at_mul(&lam);
                    for i in 0..NX {
                        lam[i] += w[k][i];
                    }
                    let g = bt_mul(&lam);
                    for j in 0..NU {
                        self.q[k][j] += g[j];
                    }
                }
                #q_to_v
            }

            /// Primal infeasibility certificates on the dual step `dy = y - y_old` (by Farkas'
            /// lemma any such `dy` proves infeasibility, however it was found), first projected
            /// on the cone the bounds allow (no positive part where the upper bound is
            /// infinite, no negative part where the lower one is): Banjac et al.'s test, then,
            /// when every input is bounded, the sharper one of [`Solver::infeasible_in_box`].
            fn primal_infeasible(&self, #box_x0: &[Real; NX], y_old: &[Real; NC], cty_old: &[[Real; NU]; HORIZON]) -> bool {
                let mut dy = [0.0; NC];
                let mut projected = false;
                let (mut dy_max, mut support) = (0.0, 0.0);
                for i in 0..NC {
                    let mut d = self.y[i] - y_old[i];
                    if (d > 0.0 && self.hi[i] == Real::INFINITY) || (d < 0.0 && self.lo[i] == Real::NEG_INFINITY) {
                        d = 0.0;
                        projected = true;
                    }
                    dy[i] = d;
                    let a = if d < 0.0 { -d } else { d };
                    if a > dy_max {
                        dy_max = a;
                    }
                    support += if d > 0.0 { self.hi[i] * d } else if d < 0.0 { self.lo[i] * d } else { 0.0 };
                }
                if !(dy_max > 0.0) {
                    return false;
                }
                let eps = self.settings.eps_prim_inf * dy_max;
                if support < -eps {
                    // C' dy: from the C'y already computed unless the projection changed dy.
                    let mut ct_dy = [[0.0; NU]; HORIZON];
                    if projected {
                        ct_mul(&dy, &mut ct_dy);
                    } else {
                        for k in 0..HORIZON {
                            for j in 0..NU {
                                ct_dy[k][j] = self.cty[k][j] - cty_old[k][j];
                            }
                        }
                    }
                    if ct_dy.as_flattened().iter().all(|v| (if *v < 0.0 { -*v } else { *v }) <= eps) {
                        return true;
                    }
                }
                #box_call
            }

            #box_fn

            /// The current rung, provably on the ladder (so indexing with it cannot fail).
            fn rung(&self) -> usize {
                if self.rung < RUNGS { self.rung } else { RUNGS - 1 }
            }

            fn cold_start(&mut self) {
                self.u = [[0.0; NU]; HORIZON];
                self.z = [0.0; NC];
                self.y = [0.0; NC];
                self.cu = [0.0; NC];
                self.ctz = [[0.0; NU]; HORIZON];
                self.cty = [[0.0; NU]; HORIZON];
                self.rung = INITIAL_RUNG;
            }

            /// Warm start: every stage of `u` and `y` takes the next one's values, the last is
            /// repeated; the rung is kept. `z` is not shifted but set to the shifted inputs' rows
            /// clamped to the new bounds: the rows are measured from the free response of x0,
            /// which moved, so a shifted `z` would be off by the response to the applied input
            /// (on the quadcopter at N = 40 this halved the warm p95 time).
            fn shift(&mut self) {
                self.u.copy_within(1.., 0);
                self.y.copy_within(NU..NV, 0);
                self.y.copy_within(NV + NS.., NV);
                c_mul(&self.u, &mut self.cu);
                for i in 0..NC {
                    let v = self.cu[i];
                    self.z[i] = if v < self.lo[i] { self.lo[i] } else if v > self.hi[i] { self.hi[i] } else { v };
                }
                ct_mul(&self.z, &mut self.ctz);
                ct_mul(&self.y, &mut self.cty);
            }

            /// One ADMM iteration; returns `||r||^2`, `||s||^2`, `max(||CU||^2, ||z||^2)` and
            /// `||C'y||^2`.
            fn iterate(&mut self) -> (Real, Real, Real, Real) {
                let rung = self.rung();
                let rho = RHO_LADDER[rung];
                let inv_rho = INV_RHO[rung];
                // U~ = K^{-1} (sigma U - q + C'(rho z - y))
                #rhs
                #kkt_call
                c_mul(&self.ut, &mut self.zt);
                #relax_u
                let (mut rr, mut cc, mut zz) = (0.0, 0.0, 0.0);
                for i in 0..NC {
                    #relax_row
                    let v = zr + inv_rho * self.y[i];
                    let znew = if v < self.lo[i] { self.lo[i] } else if v > self.hi[i] { self.hi[i] } else { v };
                    self.y[i] += rho * (zr - znew);
                    self.z[i] = znew;
                    let r = self.cu[i] - znew;
                    rr += r * r;
                    #row_sizes
                    cc += cv * cv;
                    zz += zv * zv;
                }
                // s = rho C'(z+ - z): C'z+ is needed for the next right-hand side anyway.
                let old = self.ctz;
                ct_mul(&self.z, &mut self.ctz);
                ct_mul(&self.y, &mut self.cty);
                let (mut ss, mut yy) = (0.0, 0.0);
                for k in 0..HORIZON {
                    for j in 0..NU {
                        let d = self.ctz[k][j] - old[k][j];
                        ss += d * d;
                        yy += self.cty[k][j] * self.cty[k][j];
                    }
                }
                (rr, rho * rho * ss, if cc > zz { cc } else { zz }, yy)
            }
        }

        /// `C V`: the inputs, then the kept states of the simulated trajectory from x0 = 0.
        fn c_mul(u: &[[Real; NU]; HORIZON], out: &mut [Real; NC]) {
            let mut x = [0.0; NX];
            for k in 0..HORIZON {
                #c_mul_input
                x = predict(&x, &uk);
                for j in 0..NU {
                    out[k * NU + j] = uk[j];
                }
                #base
                #( out[#kept_pos] = x[#kept_idx]; )*
            }
        }

        /// `C' v` with `C = [I; Gamma_f]` of the open-loop QP (DESIGN.md §2): the adjoint
        /// recursion over the state rows of `v`, its input rows added where the inputs enter.
        /// Whatever the decision variable, `C'z` and `C'y` are kept in these coordinates, so
        /// that the dual residual and the certificates measure the same as without feedback.
        fn ct_mul(v: &[Real; NC], out: &mut [[Real; NU]; HORIZON]) {
            let mut lam = [0.0; NX];
            for k in (0..HORIZON).rev() {
                lam = at_mul(&lam);
                #base
                #( lam[#kept_idx] += v[#kept_pos]; )*
                let g = bt_mul(&lam);
                for j in 0..NU {
                    out[k][j] = g[j] + v[k * NU + j];
                }
            }
        }

        #tt_fn

        #kkt_items

        /// Square root for `core`-only code (no `std`): an exponent-halving first guess and
        /// Newton steps, to full precision for the stopping thresholds.
        fn sqrt(x: Real) -> Real {
            if !(x > 0.0) {
                return 0.0;
            }
            if x == Real::INFINITY {
                return x;
            }
            let mut y = Real::from_bits((x.to_bits() >> 1) + ((1.0 as Real).to_bits() >> 1));
            let mut i = 0;
            while i < 5 {
                y = 0.5 * (y + x / y);
                i += 1;
            }
            y
        }

        #step
        #feedback_fns
        #a_fn
        #at_fn
        #bt_fn
        #r2_fn
        #q2_fn
        #p2_fn
    };
    if let Some(x) = lits.overflow() {
        return Err(p
            .problem
            .locations
            .r
            .error(format!(
                "a computed constant of the f32 solver ({x:e}) is beyond f32's range; \
                 rescale the problem or use scalar = \"f64\""
            ))
            .into());
    }
    // The items live in a private module whose attribute can silence, for the whole generated
    // code, lints that are noise there (unused helpers when a user calls only part of the
    // API; clippy reading a computed constant such as pi/6 or sqrt(2) as a hand-typed
    // approximation); an `include!`d file could not carry an inner `#![allow]`.
    Ok(quote! {
        #[allow(
            dead_code,
            clippy::approx_constant,
            clippy::excessive_precision,
            clippy::unreadable_literal,
            clippy::too_many_lines
        )]
        mod solver {
            #items
        }
        pub use self::solver::*;
    })
}
