//! The model's matrices as code: `predict` and the products with `A`, `A'`, `B'`, `2Q`, `2P`,
//! `2R` and the gain, each a list of row expressions with the zero entries left out and the
//! unit ones not multiplied.

use nalgebra::DMatrix;
use proc_macro2::TokenStream;
use quote::{format_ident, quote};

use crate::emit::literal;
use crate::emit::literal::Literals;
use crate::emit::plan::Plan;

/// The signed terms of `sum coef * operand` over the nonzero coefficients: `(negative, term)`.
pub(in crate::emit) fn sparse_terms(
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

/// The terms of row-times-vector `sum_j coef[j] * v[j]`.
fn row_terms(
    lits: &Literals,
    coefs: impl Iterator<Item = f64>,
    v: &TokenStream,
) -> Vec<(bool, TokenStream)> {
    sparse_terms(
        lits,
        coefs.enumerate().map(|(j, a)| {
            let idx = Plan::int(j);
            (a, quote!(#v[#idx]))
        }),
    )
}

/// Joins signed terms into `a - 0.1 * b + ...` (IEEE negation is exact, so subtracting is the
/// same number as adding the negated product); no terms is `0.0`.
pub(in crate::emit) fn sum(terms: Vec<(bool, TokenStream)>) -> TokenStream {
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

/// `fn name(v: &[Real; COLS]) -> [Real; ROWS]` computing `M v` (or `M' v`).
fn matvec_fn(
    lits: &Literals,
    name: &str,
    doc: &str,
    m: &DMatrix<f64>,
    transpose: bool,
) -> TokenStream {
    let name = format_ident!("{name}");
    let mt;
    let m = if transpose {
        mt = m.transpose();
        &mt
    } else {
        m
    };
    let (rows, cols) = (Plan::int(m.nrows()), Plan::int(m.ncols()));
    let v = quote!(v);
    let exprs = m
        .row_iter()
        .map(|row| sum(row_terms(lits, row.iter().copied(), &v)));
    let doc = literal::attrs(doc);
    // An all-zero matrix (say, Q = 0) does not read its argument.
    let param = if m.iter().all(|&x| x == 0.0) {
        quote!(_v)
    } else {
        quote!(v)
    };
    quote! {
        #doc
        #[inline(always)]
        fn #name(#param: &[Real; #cols]) -> [Real; #rows] {
            [#(#exprs),*]
        }
    }
}

/// `predict` (public) and the private products the other sections call.
pub(in crate::emit) fn items(plan: &Plan) -> TokenStream {
    let (problem, lits) = (plan.problem, &plan.lits);
    let (x, u) = (quote!(x), quote!(u));
    let steps = (0..problem.nx()).map(|i| {
        let mut terms = row_terms(lits, problem.a.row(i).iter().copied(), &x);
        terms.extend(row_terms(lits, problem.b.row(i).iter().copied(), &u));
        sum(terms)
    });
    let product = |name, doc, m: &DMatrix<f64>, transpose| matvec_fn(lits, name, doc, m, transpose);
    let feedback = plan.gain.map(|k| {
        let neg = -k;
        let nk = product(
            "nk_mul",
            "`-K v` (the prestabilising feedback).",
            &neg,
            false,
        );
        let nkt = product("nkt_mul", "`-K' v` (adjoint of the feedback).", &neg, true);
        quote!(#nk #nkt)
    });
    let a = product("a_mul", "`A v` (free response).", &problem.a, false);
    let at = product("at_mul", "`A' v` (adjoint recursion).", &problem.a, true);
    let bt = product("bt_mul", "`B' v` (adjoint recursion).", &problem.b, true);
    let r2 = product(
        "r2_mul",
        "`2 R v` (input-reference term of q).",
        &(&problem.r * 2.0),
        false,
    );
    let q2_doc = if plan.terminal_is_stage {
        "`2 Q v` (stage and terminal weight: P = Q)."
    } else {
        "`2 Q v` (stage weight)."
    };
    let q2 = product("q2_mul", q2_doc, &(&problem.q * 2.0), false);
    let p2 = (!plan.terminal_is_stage).then(|| {
        product(
            "p2_mul",
            "`2 P v` (terminal weight).",
            &(&problem.p * 2.0),
            false,
        )
    });
    let predict_doc = if plan.affine {
        literal::attrs(
            "One step of the model's linear part, `A x + B u`, without the affine term `c` \
             (which the `Solver` keeps: add it for the full step); the model's zero entries are \
             left out.",
        )
    } else {
        quote! {
            /// One step of the model, `A x + B u` (for simulation, observers, or checking a
            /// plan); the model's zero entries are left out.
        }
    };
    let rd2 = problem.r_delta.as_ref().map(|rd| {
        product(
            "rd2_mul",
            "`2 R_delta v` (the rate weight's terms of q).",
            &(rd * 2.0),
            false,
        )
    });
    let outputs = plan.outputs.map(|e| {
        let e_mul = product("e_mul", "`E v` (the output rows).", e, false);
        let et_mul = product("et_mul", "`E' v` (adjoint of the output rows).", e, true);
        quote!(#e_mul #et_mul)
    });
    quote! {
        #predict_doc
        #[inline(always)]
        pub fn predict(x: &[Real; NX], u: &[Real; NU]) -> [Real; NX] {
            [#(#steps),*]
        }

        #feedback
        #a
        #at
        #bt
        #r2
        #q2
        #p2
        #rd2
        #outputs
    }
}
