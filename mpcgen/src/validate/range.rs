//! Numbers the generated code must hold: every number of the file in an f32 solver, and the
//! doubled weights `2Q`, `2R`, `2P` it computes with in either scalar type. A finite value
//! beyond the range would become infinite in the generated code.

use std::ops::Range;

use nalgebra::DMatrix;
use toml::Spanned;

use super::{Ctx, Scalar};
use crate::spec::{Entry, MatrixSpec, Spec, TerminalSpec};

/// A weight's key, its span in the file, and the matrix where it is valid.
pub(super) type Weight<'a> = (&'a str, Range<usize>, Option<&'a DMatrix<f64>>);

/// Reports every weight, given as `(key, its span, its matrix)`, whose double (which the solver
/// computes with) overflows `scalar`.
pub(super) fn check_weights(cx: &mut Ctx, scalar: Scalar, weights: [Weight; 4]) {
    let (max, name) = match scalar {
        Scalar::F64 => (f64::MAX, "f64"),
        Scalar::F32 => (f64::from(f32::MAX), "f32"),
    };
    for (key, span, w) in weights {
        let Some(w) = w else {
            continue;
        };
        let largest = w.amax();
        if !(2.0 * largest <= max) {
            cx.err(
                span,
                format!(
                    "{key} has an entry of {largest:e}: the solver works with twice it, which \
                     overflows {name}; rescale the weights"
                ),
            );
        }
    }
}

/// Reports every number of `spec` that does not fit in an f32.
pub(super) fn check_range(cx: &mut Ctx, spec: &Spec) {
    let mut values: Vec<Spanned<f64>> = Vec::new();
    let (model, cost) = (spec.model.get_ref(), spec.cost.get_ref());
    let terminal = cost.p.as_ref().and_then(|p| match p.get_ref() {
        TerminalSpec::Matrix(m) => Some((m, p.span())),
        TerminalSpec::Keyword(_) => None,
    });
    let matrices = [&model.a, &model.b, &cost.q, &cost.r].map(|m| (m.get_ref(), m.span()));
    let rate = cost.r_delta.as_ref().map(|m| (m.get_ref(), m.span()));
    let output = spec.constraints.e.as_ref().map(|m| (m.get_ref(), m.span()));
    for (m, span) in matrices
        .into_iter()
        .chain(terminal)
        .chain(rate)
        .chain(output)
    {
        matrix_entries(m, span, &mut values);
    }
    let c = &spec.constraints;
    let vectors = [
        &cost.x_ref,
        &cost.u_ref,
        &c.x_min,
        &c.x_max,
        &c.u_min,
        &c.u_max,
        &model.c,
        &c.du_min,
        &c.du_max,
        &c.e_min,
        &c.e_max,
        &c.x_soft_l1,
        &c.x_soft_l2,
    ];
    for v in vectors.into_iter().flatten() {
        values.extend(v.get_ref().iter().cloned());
    }
    let s = &spec.solver;
    let ladder = s.ladder.as_ref().map(Spanned::get_ref);
    let reals = [
        &s.rho,
        &s.alpha,
        &s.sigma,
        &s.eps_abs,
        &s.eps_rel,
        &s.eps_prim_inf,
        &s.mu,
        &s.tau_incr,
        &s.tau_decr,
    ];
    values.extend(reals.into_iter().flatten().cloned());
    if let Some(l) = ladder {
        values.extend([&l.rho_min, &l.rho_max].into_iter().flatten().cloned());
    }
    for v in values {
        let x = *v.get_ref();
        if x.is_finite() && x.abs() > f64::from(f32::MAX) {
            cx.err(
                v.span(),
                format!(
                    "{x:e} does not fit in an f32 solver (largest f32 is {:e})",
                    f32::MAX
                ),
            );
        }
    }
}

/// Every number of a matrix as written (at `span`), each with its place: the entries of its
/// rows, the numbers of a diagonal, or the one number.
fn matrix_entries(m: &MatrixSpec, span: Range<usize>, out: &mut Vec<Spanned<f64>>) {
    let entries = match m {
        MatrixSpec::Scalar(x) => return out.push(Spanned::new(span, *x)),
        MatrixSpec::List(entries) => entries,
    };
    for e in entries {
        match e.get_ref() {
            Entry::Row(row) => out.extend(row.iter().cloned()),
            Entry::Number(x) => out.push(Spanned::new(e.span(), *x)),
        }
    }
}
