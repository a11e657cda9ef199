//! The KKT solve `K_rho x = b` with the precomputed factor of the current rung: one
//! signature, two implementations (see [`Kkt`]).

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::quote;

use super::model::{sparse_terms, sum};
use super::plan::{Kkt, Plan};
use super::runtime;
use super::tables::{Table, Values};

/// The KKT items: the solve, and for packed factors the sweeps and their sizes.
pub(super) fn items(plan: &Plan) -> Result<TokenStream, crate::Error> {
    Ok(match plan.kkt {
        Kkt::Unrolled => unrolled(plan),
        Kkt::Packed => {
            let sweeps = packed_sweeps(plan)?;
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
    })
}

/// `PACKED` and the sweeps with a packed factor, which the exact finish shares.
pub(super) fn packed_sweeps(plan: &Plan) -> Result<TokenStream, crate::Error> {
    let sweeps = runtime::sweeps(&plan.problem.locations.r.file)?;
    Ok(quote! {
        /// Entries of one packed factor, `NV (NV + 1) / 2`.
        const PACKED: usize = NV * (NV + 1) / 2;
        #sweeps
    })
}

/// The statement that solves in place for `self.ut` with the factor of `rung`.
pub(super) fn call(plan: &Plan) -> TokenStream {
    match plan.kkt {
        Kkt::Unrolled => quote!(solve_kkt(rung, &mut self.ut);),
        Kkt::Packed => quote!(solve_kkt(&FACTORS[rung], &mut self.ut);),
    }
}

/// The factor table, where the factors are data rather than code.
pub(super) fn table(plan: &Plan) -> Option<Table> {
    (plan.kkt == Kkt::Packed).then(|| Table {
        name: "FACTORS",
        doc: "Cholesky factors of `2H + sigma I + rho_i C'C`, one per rung: lower triangle by \
              columns, each column starting with the reciprocal of its diagonal entry.",
        public: false,
        ty: quote!([[Real; PACKED]; RUNGS]),
        values: Values::Rows(plan.ladder.factors.iter().map(packed_factor).collect()),
        bounds: false,
    })
}

/// Numbers the factors take, as a table or inline in the code.
pub(super) fn factor_numbers(plan: &Plan) -> usize {
    plan.ladder.len() * plan.ladder.packed_len()
}

/// Multiply-adds of the two sweeps.
pub(super) fn macs(plan: &Plan) -> usize {
    plan.condensed.n_vars * plan.condensed.n_vars
}

/// The packed, column-major factor of one rung with reciprocal diagonal.
pub(super) fn packed_factor(l: &DMatrix<f64>) -> Vec<f64> {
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

/// Straight-line sweeps, one block per rung, with the factor entries as literals.
fn unrolled(plan: &Plan) -> TokenStream {
    let (lits, nu, n) = (&plan.lits, plan.problem.nu(), plan.condensed.n_vars);
    let at = |i: usize| {
        let (k, j) = (Plan::int(i / nu), Plan::int(i % nu));
        quote!(b[#k][#j])
    };
    let arms = plan.ladder.factors.iter().enumerate().map(|(r, f)| {
        let r = Plan::int(r);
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
            let terms = sparse_terms(lits, (j + 1..n).map(|i| (f[(i, j)], at(i))));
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
    quote! {
        /// Solves `L L' x = b` in place for the factor of `rung`: the forward sweep `L y = b`
        /// column by column, then the backward sweep `L' x = y`, with the factors of all rungs
        /// written out as straight-line code (small problems only).
        fn solve_kkt(rung: usize, b: &mut [[Real; NU]; HORIZON]) {
            match rung {
                #(#arms)*
                _ => {}
            }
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
                pub fn solve(l: &[Real; PACKED], b: &mut [[Real; NU]; HORIZON]) {
                    let b = b.as_flattened_mut();
                    forward_sweep(l, b);
                    backward_sweep(l, b);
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
}
