//! The KKT solve `K_rho x = b`: with the precomputed factor of the current rung, or through
//! the eigenbasis for the current rho (see [`Kkt`]).

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use super::model::{sparse_terms, sum};
use super::runtime;
use crate::emit::part::{Table, Values};
use crate::emit::plan::{Kkt, Plan};

/// The KKT items: the solve, and for packed factors the sweeps and their sizes.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    match plan.kkt {
        Kkt::Unrolled => unrolled(plan),
        Kkt::Packed => {
            let sweeps = packed_sweeps();
            quote! {
                /// Solves `L L' x = b` in place with one packed factor.
                fn solve_kkt(l: &[Real; PACKED], b: &mut [[Real; NU]; HORIZON]) {
                    let b = b.as_flattened_mut();
                    forward_sweep(l, b);
                    backward_sweep(l, b);
                }
                #sweeps
            }
        }
        Kkt::Eigen => runtime::basis(),
    }
}

/// `PACKED` and the sweeps with a packed factor, which the exact finish shares.
pub(in crate::emit) fn packed_sweeps() -> TokenStream {
    let sweeps = runtime::sweeps();
    quote! {
        /// Entries of one packed factor, `NV (NV + 1) / 2`.
        const PACKED: usize = NV * (NV + 1) / 2;
        #sweeps
    }
}

/// The statement that solves in place for `self.ut` with the factor of `rung`.
pub(in crate::emit) fn call(plan: &Plan) -> TokenStream {
    match plan.kkt {
        Kkt::Unrolled => quote!(solve_kkt(rung, &mut self.ut);),
        Kkt::Packed => quote!(solve_kkt(&FACTORS[rung], &mut self.ut);),
        Kkt::Eigen => quote!(solve_kkt(&self.shrink, &mut self.ut);),
    }
}

/// The factor table, where the factors are data rather than code, or the basis and its
/// eigenvalues.
pub(in crate::emit) fn tables(plan: &Plan) -> Vec<Table> {
    match (plan.kkt, &plan.ladder.basis) {
        (Kkt::Packed, _) => vec![Table {
            name: "FACTORS",
            doc: "Cholesky factors of `2H + sigma I + rho_i C'C`, one per rung: lower triangle by \
                  columns, each column starting with the reciprocal of its diagonal entry.",
            public: false,
            ty: quote!([[Real; PACKED]; RUNGS]),
            values: Values::Rows(plan.ladder.factors.iter().map(packed_factor).collect()),
            bounds: false,
        }],
        (Kkt::Eigen, Some(basis)) => vec![
            Table {
                name: "BASIS",
                doc: "The eigenbasis `V`, one column per row: `V'(2H)V = I` and `V'C'CV = D`, \
                      so `K_rho^-1 = V (I + rho D)^-1 V'` for every rho.",
                public: false,
                ty: quote!([[Real; NV]; NV]),
                values: Values::Rows(
                    basis
                        .v
                        .column_iter()
                        .map(|c| c.iter().copied().collect())
                        .collect(),
                ),
                bounds: false,
            },
            Table::vector(
                "EIGENVALUES",
                "The diagonal `D` of `V'C'CV`, one per column of [`BASIS`].",
                quote!([Real; NV]),
                basis.d.iter().copied().collect(),
            ),
        ],
        _ => Vec::new(),
    }
}

/// Numbers the KKT solve takes inline in the code (the unrolled factors), not in [`tables`].
pub(in crate::emit) fn inline_numbers(plan: &Plan) -> usize {
    match plan.kkt {
        Kkt::Unrolled => plan.ladder.numbers(plan.condensed.n_vars),
        Kkt::Packed | Kkt::Eigen => 0,
    }
}

/// Multiply-adds of the KKT solve: two triangular sweeps, or two products with the basis and
/// the diagonal between them.
pub(in crate::emit) fn macs(plan: &Plan) -> usize {
    let n = plan.condensed.n_vars;
    match plan.kkt {
        Kkt::Unrolled | Kkt::Packed => n * n,
        Kkt::Eigen => 2 * n * n + n,
    }
}

/// The packed, column-major factor of one rung with reciprocal diagonal.
pub(in crate::emit) fn packed_factor(l: &DMatrix<f64>) -> Vec<f64> {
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

/// The columns `L^-1 e_i` of every unit vector, packed as [`packed_factor`] packs `L` (entries
/// `i..n` of column `i`; those above are zero), from the packed factor `l` of `n` variables by
/// the generated `forward_sweep_from` (`runtime/sweeps.rs`): its operations in its order, two
/// columns of `L` per pass from the pair that holds entry `i`, so that a column read from this
/// table is the one that sweep forms, to the bit.
pub(in crate::emit) fn unit_columns(l: &[f64], n: usize) -> Vec<f64> {
    // Where column `j` of the packed factor starts: its reciprocal diagonal, then the entries
    // below it.
    let column = |j: usize| &l[j * n - j * j.saturating_sub(1) / 2..][..n - j];
    let mut out = Vec::with_capacity(l.len());
    for i in 0..n {
        let mut b = vec![0.0; n];
        b[i] = 1.0;
        let mut j = i - i % 2;
        while j + 1 < n {
            let (c0, c1) = (column(j), column(j + 1));
            let y0 = b[j] * c0[0];
            let y1 = (b[j + 1] - c0[1] * y0) * c1[0];
            (b[j], b[j + 1]) = (y0, y1);
            for r in j + 2..n {
                b[r] = (b[r] - c0[r - j] * y0) - c1[r - j - 1] * y1;
            }
            j += 2;
        }
        if j < n {
            b[j] *= column(j)[0];
        }
        out.extend_from_slice(&b[i..]);
    }
    out
}

/// Straight-line sweeps, one block per rung, with the factor entries as literals.
///
/// The sweeps work on one local per variable, loaded from `b` before the rung's block and
/// stored after it, rather than on `b[k][j]` in place: the arithmetic is the same, in the same
/// order, but an indexing expression costs the compiler's type check and borrow check several
/// times what a local does, and these blocks are `n^2` statements per rung (on 80 small
/// solvers, checking took 176 s with indexing and 71 s with locals).
fn unrolled(plan: &Plan) -> TokenStream {
    let (lits, nu, n) = (&plan.lits, plan.problem.nu(), plan.condensed.n_vars);
    let var = |i: usize| {
        let x = format_ident!("x{i}");
        quote!(#x)
    };
    let stages = |each: &dyn Fn(usize) -> TokenStream| {
        let stages = (0..n / nu).map(|k| {
            let vars = (k * nu..(k + 1) * nu).map(each);
            quote!([#(#vars),*])
        });
        quote!([#(#stages),*])
    };
    let load = stages(&|i| {
        let x = var(i);
        quote!(mut #x)
    });
    let store = stages(&var);
    let arms = plan
        .ladder
        .factors
        .iter()
        .enumerate()
        .map(|(r, f)| {
            let r = Plan::int(r);
            let mut body = TokenStream::new();
            for j in 0..n {
                let (xj, d) = (var(j), lits.real(1.0 / f[(j, j)]));
                body.extend(quote!(#xj *= #d;));
                for i in j + 1..n {
                    if f[(i, j)] != 0.0 {
                        let (xi, lij) = (var(i), lits.real(f[(i, j)]));
                        body.extend(quote!(#xi -= #lij * #xj;));
                    }
                }
            }
            for j in (0..n).rev() {
                let terms = sparse_terms(lits, (j + 1..n).map(|i| (f[(i, j)], var(i))));
                let (xj, d) = (var(j), lits.real(1.0 / f[(j, j)]));
                if terms.is_empty() {
                    body.extend(quote!(#xj *= #d;));
                } else {
                    let s = sum(terms);
                    body.extend(quote!(#xj = (#xj - (#s)) * #d;));
                }
            }
            (r, body)
        })
        .collect::<Vec<_>>();
    // One rung (fixed rho) needs no dispatch, and a `match` with one arm is a lint in the code
    // users include; nor does it read the rung, which it then names `_rung`.
    let (rung, sweeps) = match arms.as_slice() {
        [(_, body)] => (quote!(_rung), body.clone()),
        arms => {
            let arms = arms.iter().map(|(r, body)| quote!(#r => { #body }));
            let sweeps = quote! {
                match rung {
                    #(#arms)*
                    _ => {}
                }
            };
            (quote!(rung), sweeps)
        }
    };
    quote! {
        /// Solves `L L' x = b` in place for the factor of `rung`: the forward sweep `L y = b`
        /// column by column, then the backward sweep `L' x = y`, with the factors of all rungs
        /// written out as straight-line code (small problems only) over one local per entry
        /// of `b`.
        fn solve_kkt(#rung: usize, b: &mut [[Real; NU]; HORIZON]) {
            let #load = *b;
            #sweeps
            *b = #store;
        }
    }
}

#[cfg(test)]
mod tests {
    //! The packed sweeps, compiled as ordinary code against nalgebra's solve.

    use nalgebra::DMatrix;

    macro_rules! packed {
        ($name:ident, $nu:expr, $horizon:expr) => {
            mod $name {
                #![allow(dead_code, reason = "only the sweeps are exercised")]
                pub type Real = f64;
                pub const NU: usize = $nu;
                pub const HORIZON: usize = $horizon;
                pub const NV: usize = NU * HORIZON;
                pub const PACKED: usize = NV * (NV + 1) / 2;
                include!("runtime/sweeps.rs");
                include!("runtime/dot.rs");
                pub fn solve(l: &[Real; PACKED], b: &mut [[Real; NU]; HORIZON]) {
                    let b = b.as_flattened_mut();
                    forward_sweep(l, b);
                    backward_sweep(l, b);
                }
                pub fn forward_from(l: &[Real; PACKED], b: &mut [Real], start: usize) {
                    forward_sweep_from(l, b, start);
                }
                pub fn column_start(j: usize) -> usize {
                    packed_start(j)
                }
            }
        };
    }
    packed!(odd, 1, 7);
    packed!(even, 2, 5);
    packed!(one, 1, 1);

    /// `M M' + n I`, symmetric positive definite.
    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut rng = crate::testing::Lcg(seed);
        let m = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0));
        &m * m.transpose() + DMatrix::identity(n, n) * n as f64
    }

    macro_rules! check {
        ($m:ident, $seed:expr) => {{
            let k = spd($m::NV, $seed);
            let packed: Vec<f64> = super::packed_factor(&k.clone().cholesky().unwrap().l());
            let mut b = [[0.0; $m::NU]; $m::HORIZON];
            for (i, v) in b.as_flattened_mut().iter_mut().enumerate() {
                *v = i as f64 - 2.5;
            }
            let rhs = nalgebra::DVector::from_column_slice(b.as_flattened());
            $m::solve(&packed.try_into().unwrap(), &mut b);
            let x = k.cholesky().unwrap().solve(&rhs);
            let err = (nalgebra::DVector::from_column_slice(b.as_flattened()) - x).amax();
            assert!(err < 1e-12, "{}: {err}", stringify!($m));
        }};
    }

    #[test]
    fn packed_sweeps_solve_the_kkt_system() {
        check!(odd, 1);
        check!(even, 2);
        check!(one, 3);
    }

    /// A sweep of a unit vector from its one nonzero entry gives the full sweep's result, to
    /// the bit, at every entry (even and odd, so both ways the pairs fall) and past the end, and
    /// so does the generator's table of them ([`super::unit_columns`]).
    macro_rules! from {
        ($m:ident, $seed:expr) => {{
            let k = spd($m::NV, $seed);
            let packed: Vec<f64> = super::packed_factor(&k.cholesky().unwrap().l());
            let packed: [f64; $m::PACKED] = packed.try_into().unwrap();
            for i in 0..=$m::NV {
                let (mut full, mut from) = ([0.0; $m::NV], [0.0; $m::NV]);
                if i < $m::NV {
                    (full[i], from[i]) = (1.0, 1.0);
                }
                $m::forward_from(&packed, &mut full, 0);
                $m::forward_from(&packed, &mut from, i);
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&full), bits(&from), "{} from {i}", stringify!($m));
                // The generator's table of these columns holds the same bits.
                if i < $m::NV {
                    let table = super::unit_columns(&packed, $m::NV);
                    let start = $m::column_start(i);
                    let column = &table[start..start + $m::NV - i];
                    assert_eq!(
                        bits(column),
                        bits(&from[i..]),
                        "{} table {i}",
                        stringify!($m)
                    );
                    assert!(from[..i].iter().all(|&v| v == 0.0));
                }
            }
        }};
    }

    #[test]
    fn a_unit_vector_swept_from_its_entry_is_swept_in_full() {
        from!(odd, 4);
        from!(even, 5);
        from!(one, 6);
    }

    /// The eigenbasis solve of `runtime/basis.rs`, compiled as ordinary code over a basis and
    /// eigenvalues made up by a `const fn` (any `V` and `D >= 0` will do for the products).
    macro_rules! basis {
        ($name:ident, $nu:expr, $horizon:expr) => {
            mod $name {
                #![allow(dead_code, reason = "only the solve is exercised")]
                pub type Real = f64;
                pub const NU: usize = $nu;
                pub const HORIZON: usize = $horizon;
                pub const NV: usize = NU * HORIZON;
                const fn made_up() -> [[Real; NV]; NV] {
                    let mut v = [[0.0; NV]; NV];
                    let mut i = 0;
                    while i < NV {
                        let mut j = 0;
                        while j < NV {
                            v[i][j] = ((i * 7 + j * 3 + i * j) % 11) as Real / 11.0 - 0.4;
                            j += 1;
                        }
                        i += 1;
                    }
                    v
                }
                const fn eigenvalues() -> [Real; NV] {
                    let mut d = [0.0; NV];
                    let mut i = 0;
                    while i < NV {
                        d[i] = (i % 4) as Real * 0.75;
                        i += 1;
                    }
                    d
                }
                pub static BASIS: [[Real; NV]; NV] = made_up();
                pub const EIGENVALUES: [Real; NV] = eigenvalues();
                include!("runtime/basis.rs");
                include!("runtime/dot.rs");
                pub fn solve(rho: Real, b: &mut [[Real; NU]; HORIZON]) {
                    solve_kkt(&shrink_for(rho), b);
                }
            }
        };
    }
    basis!(basis_odd, 1, 7);
    basis!(basis_even, 2, 5);
    basis!(basis_one, 1, 1);

    macro_rules! check_basis {
        ($m:ident) => {{
            let n = $m::NV;
            // BASIS holds V by columns, one per row of the table.
            let v = DMatrix::from_fn(n, n, |i, j| $m::BASIS[j][i]);
            for rho in [1e-3, 0.7, 250.0] {
                let middle = DMatrix::from_fn(n, n, |i, j| {
                    if i == j {
                        1.0 / (1.0 + rho * $m::EIGENVALUES[i])
                    } else {
                        0.0
                    }
                });
                let mut b = [[0.0; $m::NU]; $m::HORIZON];
                for (i, x) in b.as_flattened_mut().iter_mut().enumerate() {
                    *x = 1.5 - i as f64 * 0.25;
                }
                let want = &v
                    * middle
                    * v.transpose()
                    * nalgebra::DVector::from_column_slice(b.as_flattened());
                $m::solve(rho, &mut b);
                let got = nalgebra::DVector::from_column_slice(b.as_flattened());
                let err = (got - &want).amax() / want.amax();
                assert!(err < 1e-14, "{} at rho {rho}: {err}", stringify!($m));
            }
        }};
    }

    #[test]
    fn the_basis_solve_is_v_times_the_shrunk_coordinates() {
        check_basis!(basis_odd);
        check_basis!(basis_even);
        check_basis!(basis_one);
    }
}
