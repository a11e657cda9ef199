//! Matrices as written: a list of rows, a list of numbers for a diagonal, or one number (`s I`
//! for a weight, 1x1 for the model); weights with their size, symmetry and definiteness.

use nalgebra::{DMatrix, DVector};
use toml::Spanned;

use super::{Ctx, count, num};
use crate::spec::{Entry, MatrixSpec};

/// Reads a matrix as written. `allow_diagonal` accepts a plain list as a diagonal.
pub(super) fn matrix(
    cx: &mut Ctx,
    name: &str,
    m: &Spanned<MatrixSpec>,
    allow_diagonal: bool,
) -> Option<DMatrix<f64>> {
    let spanned = Spanned::new(m.span(), ());
    read_matrix(cx, name, m.get_ref(), &spanned, allow_diagonal)
}

fn read_matrix(
    cx: &mut Ctx,
    name: &str,
    m: &MatrixSpec,
    whole: &Spanned<()>,
    allow_diagonal: bool,
) -> Option<DMatrix<f64>> {
    let entries = match m {
        MatrixSpec::Scalar(x) => {
            let what = if allow_diagonal { "weights" } else { "entries" };
            return finite(cx, || name.to_owned(), *x, whole.span(), what)
                .then(|| DMatrix::from_element(1, 1, *x));
        }
        MatrixSpec::List(entries) => entries,
    };
    if entries.is_empty() {
        cx.err(whole.span(), format!("{name} is empty"));
        return None;
    }
    let rows = entries
        .iter()
        .filter(|e| matches!(e.get_ref(), Entry::Row(_)))
        .count();
    if rows == 0 {
        if !allow_diagonal {
            cx.err(
                whole.span(),
                format!("{name} must be a list of rows, e.g. [[1.0, 0.0], [0.0, 1.0]]"),
            );
            return None;
        }
        let mut ok = true;
        let mut diag = Vec::with_capacity(entries.len());
        for (i, e) in entries.iter().enumerate() {
            if let Entry::Number(x) = *e.get_ref() {
                ok &= finite(cx, || format!("{name}[{i}]"), x, e.span(), "weights");
                diag.push(x);
            }
        }
        return ok.then(|| DMatrix::from_diagonal(&DVector::from_vec(diag)));
    }
    if rows != entries.len() {
        let first_number = entries
            .iter()
            .find(|e| matches!(e.get_ref(), Entry::Number(_)))
            .map_or(whole.span(), |e| e.span());
        cx.err(
            first_number,
            format!("{name} mixes numbers and rows; write a list of rows (or, for a diagonal, a list of numbers)"),
        );
        return None;
    }
    let mut ok = true;
    let mut width = None;
    let mut data = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let Entry::Row(row) = e.get_ref() else {
            continue;
        };
        match width {
            None => width = Some(row.len()),
            Some(w) if w != row.len() => {
                cx.err(
                    e.span(),
                    format!(
                        "{name} row {i} has {} but row 0 has {w}",
                        count(row.len(), "number")
                    ),
                );
                ok = false;
            }
            _ => {}
        }
        for (j, x) in row.iter().enumerate() {
            let v = *x.get_ref();
            ok &= finite(cx, || format!("{name}[{i}][{j}]"), v, x.span(), "entries");
            data.push(v);
        }
    }
    let ncols = width.unwrap_or(0);
    if ncols == 0 {
        cx.err(whole.span(), format!("{name} has empty rows"));
        return None;
    }
    ok.then(|| DMatrix::from_row_slice(entries.len(), ncols, &data))
}

/// Whether `x` (the entry `entry()` at `span`) is finite; reported as one of the `what` if not.
fn finite(
    cx: &mut Ctx,
    entry: impl FnOnce() -> String,
    x: f64,
    span: std::ops::Range<usize>,
    what: &str,
) -> bool {
    if !x.is_finite() {
        cx.err(span, format!("{} is {x}; {what} must be finite", entry()));
    }
    x.is_finite()
}

/// The definiteness a weight must have.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Definite {
    /// Positive semidefinite (`Q`, `P`).
    Semi,
    /// Positive definite (`R`).
    Strict,
}

/// A weight matrix of size `dim`, symmetric with the definiteness `def`.
pub(super) fn weight(
    cx: &mut Ctx,
    name: &str,
    m: &Spanned<MatrixSpec>,
    dim: Option<usize>,
    what: &str,
    def: Definite,
) -> Option<DMatrix<f64>> {
    let spanned = Spanned::new(m.span(), ());
    weight_matrix(cx, name, m.get_ref(), &spanned, dim, what, def)
}

/// [`weight`] for a matrix whose span is `whole` (as inside `cost.P`).
pub(super) fn weight_matrix(
    cx: &mut Ctx,
    name: &str,
    m: &MatrixSpec,
    whole: &Spanned<()>,
    dim: Option<usize>,
    what: &str,
    def: Definite,
) -> Option<DMatrix<f64>> {
    let mut w = read_matrix(cx, name, m, whole, true)?;
    if let (MatrixSpec::Scalar(s), Some(n)) = (m, dim) {
        w = DMatrix::identity(n, n) * *s;
    }
    let span = whole.span();
    if let Some(n) = dim {
        if w.nrows() != n || w.ncols() != n {
            cx.err(
                span,
                format!(
                    "{name} is {}x{} but the model has {}; it must be {n}x{n} (or a list of {n} diagonal entries)",
                    w.nrows(),
                    w.ncols(),
                    count(n, what)
                ),
            );
            return None;
        }
    } else if w.nrows() != w.ncols() {
        cx.err(
            span,
            format!(
                "{name} must be square, but it is {}x{}",
                w.nrows(),
                w.ncols()
            ),
        );
        return None;
    }
    let scale = w.amax().max(f64::MIN_POSITIVE);
    for i in 0..w.nrows() {
        for j in 0..i {
            if (w[(i, j)] - w[(j, i)]).abs() > 1e-12 * scale {
                cx.err(
                    span,
                    format!(
                        "{name} is not symmetric: entry [{i}][{j}] is {} but [{j}][{i}] is {}",
                        w[(i, j)],
                        w[(j, i)]
                    ),
                );
                return None;
            }
        }
    }
    let eig = w.clone().symmetric_eigenvalues();
    let min = eig.min();
    let max = eig.max();
    match def {
        Definite::Semi if min < -1e-10 * scale => {
            cx.err(
                span,
                format!(
                    "{name} must be positive semidefinite, but it has the eigenvalue {}",
                    num(min)
                ),
            );
            None
        }
        Definite::Strict if !(min > 0.0) => {
            cx.err(
                span,
                format!(
                    "{name} must be positive definite, but its smallest eigenvalue is {}",
                    num(min)
                ),
            );
            None
        }
        Definite::Strict if !(min > 1e-13 * max.abs()) => {
            cx.err(
                span,
                format!(
                    "{name} is positive definite but too ill-conditioned: its eigenvalues run \
                     from {} to {} (a ratio of {:.1e}, more than 1e13); rescale the inputs",
                    num(min),
                    num(max),
                    max / min
                ),
            );
            None
        }
        _ => Some(w),
    }
}

#[cfg(test)]
mod tests {
    const LISTS: &str = "horizon = 5\n[model]\nA = [[1.0, 0.1], [0.0, 1.0]]\nB = [[0.0], [0.1]]\n\
                         [cost]\nQ = [2.0, 2.0]\nR = [0.1]\nP = [[3.0, 0.0], [0.0, 3.0]]\n";

    #[test]
    fn a_number_is_a_multiple_of_the_identity_for_a_weight() {
        let numbers = LISTS
            .replace("Q = [2.0, 2.0]", "Q = 2")
            .replace("R = [0.1]", "R = 0.1")
            .replace("P = [[3.0, 0.0], [0.0, 3.0]]", "P = 3.0");
        let (a, b) = (
            crate::prepare(LISTS, "f.toml"),
            crate::prepare(&numbers, "f.toml"),
        );
        let (a, b) = (a.unwrap().problem, b.unwrap().problem);
        assert_eq!((&a.q, &a.r, &a.p), (&b.q, &b.r, &b.p));
        let generated = |s: &str| crate::generate(s, "f.toml").unwrap().items.to_string();
        assert_eq!(generated(LISTS), generated(&numbers));
    }

    #[test]
    fn a_number_is_a_one_by_one_model_matrix() {
        let source = "horizon = 5\n[model]\nA = 0.9\nB = 1\n[cost]\nQ = 1.0\nR = 0.1\n";
        let p = crate::prepare(source, "f.toml").unwrap().problem;
        assert_eq!((p.nx(), p.nu(), p.a[(0, 0)], p.b[(0, 0)]), (1, 1, 0.9, 1.0));
    }
}
