//! Vectors as written: references and bounds.

use nalgebra::DVector;
use toml::Spanned;

use super::{Ctx, count};

/// A list of `dim` numbers, none NaN.
fn numbers(
    cx: &mut Ctx,
    name: &str,
    v: &Spanned<Vec<Spanned<f64>>>,
    dim: Option<usize>,
    what: &str,
) -> Option<Vec<f64>> {
    let list = v.get_ref();
    if let Some(n) = dim
        && list.len() != n
    {
        cx.err(
            v.span(),
            format!(
                "{name} has {} but the model has {}",
                count(list.len(), "entry"),
                count(n, what)
            ),
        );
        return None;
    }
    let mut ok = true;
    for (i, x) in list.iter().enumerate() {
        if x.get_ref().is_nan() {
            cx.err(x.span(), format!("{name}[{i}] is NaN"));
            ok = false;
        }
    }
    ok.then(|| list.iter().map(|x| *x.get_ref()).collect())
}

/// A reference of `dim` finite entries; zero when absent.
pub(super) fn reference(
    cx: &mut Ctx,
    name: &str,
    v: &Option<Spanned<Vec<Spanned<f64>>>>,
    dim: Option<usize>,
    what: &str,
) -> Option<DVector<f64>> {
    match v {
        None => dim.map(DVector::zeros),
        Some(v) => finite(cx, name, v, dim, what, "references"),
    }
}

/// `dim` finite entries, `kind` naming them in the message for one that is not.
pub(super) fn finite(
    cx: &mut Ctx,
    name: &str,
    v: &Spanned<Vec<Spanned<f64>>>,
    dim: Option<usize>,
    what: &str,
    kind: &str,
) -> Option<DVector<f64>> {
    let values = numbers(cx, name, v, dim, what)?;
    let mut ok = true;
    for (i, x) in v.get_ref().iter().enumerate() {
        if x.get_ref().is_infinite() {
            cx.err(
                x.span(),
                format!("{name}[{i}] is {}; {kind} must be finite", x.get_ref()),
            );
            ok = false;
        }
    }
    ok.then(|| DVector::from_vec(values))
}

/// The bounds `{prefix}_min` and `{prefix}_max` of `dim` entries, each satisfiable; infinite
/// when absent.
pub(super) fn bounds(
    cx: &mut Ctx,
    prefix: &str,
    lo: &Option<Spanned<Vec<Spanned<f64>>>>,
    hi: &Option<Spanned<Vec<Spanned<f64>>>>,
    dim: Option<usize>,
    what: &str,
) -> (Option<DVector<f64>>, Option<DVector<f64>>) {
    let lo_name = format!("{prefix}_min");
    let hi_name = format!("{prefix}_max");
    let read =
        |cx: &mut Ctx, name: &str, v: &Option<Spanned<Vec<Spanned<f64>>>>, default: f64| match v {
            None => dim.map(|n| vec![default; n]),
            Some(v) => numbers(cx, name, v, dim, what),
        };
    let l = read(cx, &lo_name, lo, f64::NEG_INFINITY);
    let h = read(cx, &hi_name, hi, f64::INFINITY);
    let mut ok = l.is_some() && h.is_some();
    let entry_span = |v: &Option<Spanned<Vec<Spanned<f64>>>>, i: usize| {
        v.as_ref().map(|v| v.get_ref()[i].span())
    };
    // The lengths can differ only while the model's size is unknown (itself an error); the
    // pairs are compared once they line up.
    if let (Some(l), Some(h)) = (&l, &h)
        && l.len() == h.len()
    {
        for i in 0..l.len() {
            if l[i] == f64::INFINITY {
                let span = entry_span(lo, i).unwrap_or(0..0);
                cx.err(
                    span,
                    format!("{lo_name}[{i}] is inf: no value can satisfy it"),
                );
                ok = false;
            } else if h[i] == f64::NEG_INFINITY {
                let span = entry_span(hi, i).unwrap_or(0..0);
                cx.err(
                    span,
                    format!("{hi_name}[{i}] is -inf: no value can satisfy it"),
                );
                ok = false;
            } else if l[i] > h[i] {
                let span = entry_span(lo, i)
                    .or_else(|| entry_span(hi, i))
                    .unwrap_or(0..0);
                cx.err(
                    span,
                    format!(
                        "{lo_name}[{i}] = {} is greater than {hi_name}[{i}] = {}",
                        l[i], h[i]
                    ),
                );
                ok = false;
            }
        }
    }
    if !ok {
        return (None, None);
    }
    (l.map(DVector::from_vec), h.map(DVector::from_vec))
}

/// Soft-bound weights: the exact (L1) and quadratic (L2) penalty weights of one kind of row,
/// `constraints.x_soft_l1` and `x_soft_l2` per state or `e_soft_l1` and `e_soft_l2` per output
/// row.
pub(super) struct SoftKeys<'a> {
    /// The key prefix, `"constraints.x_soft"` or `"constraints.e_soft"`.
    pub prefix: &'a str,
    /// The L1 and the L2 weights as written.
    pub weights: [&'a Option<Spanned<Vec<Spanned<f64>>>>; 2],
    /// What one entry weighs: `"state"` or `"output row"`.
    pub what: &'a str,
    /// The keys that bound it, for the message where it has no finite bound.
    pub bounds_keys: &'a str,
}

/// The soft-bound weights of `keys`: `dim` finite entries, none negative, and none above zero
/// on a row with no finite bound (a weight there would do nothing). Per entry `Some((w1, w2))`
/// when either is above zero; empty when both keys are absent or all zero.
pub(super) fn soft(
    cx: &mut Ctx,
    keys: &SoftKeys,
    dim: Option<usize>,
    bounds: Option<(&DVector<f64>, &DVector<f64>)>,
) -> Option<Vec<Option<(f64, f64)>>> {
    let names = [format!("{}_l1", keys.prefix), format!("{}_l2", keys.prefix)];
    let keys_and_values = [
        (names[0].as_str(), keys.weights[0]),
        (names[1].as_str(), keys.weights[1]),
    ];
    let (what, bounds_keys) = (keys.what, keys.bounds_keys);
    let mut weights = Vec::new();
    for (name, v) in keys_and_values {
        let Some(v) = v else {
            weights.push(dim.map(|n| vec![0.0; n]));
            continue;
        };
        let values = numbers(cx, name, v, dim, what);
        let mut ok = values.is_some();
        for (i, x) in v.get_ref().iter().enumerate() {
            let w = *x.get_ref();
            let unbounded = bounds.is_some_and(|(lo, hi)| {
                lo.get(i).is_some_and(|l| l.is_infinite())
                    && hi.get(i).is_some_and(|h| h.is_infinite())
            });
            let problem = if !w.is_finite() || w < 0.0 {
                Some(format!(
                    "{name}[{i}] is {w}; a penalty weight must be finite and at least 0"
                ))
            } else if !(2.0 * w <= f64::MAX) {
                Some(format!(
                    "{name}[{i}] is {w:e}: the solver works with twice it, which overflows f64"
                ))
            } else if w > 0.0 && unbounded {
                Some(format!(
                    "{name}[{i}] is {w}, but {what} {i} has no finite bound to soften; give it \
                     {bounds_keys}, or set the weight to 0"
                ))
            } else {
                None
            };
            if let Some(msg) = problem {
                cx.err(x.span(), msg);
                ok = false;
            }
        }
        weights.push(values.filter(|_| ok));
    }
    let (l1, l2) = (weights[0].take()?, weights[1].take()?);
    if l1.iter().chain(&l2).all(|&w| w == 0.0) {
        return Some(Vec::new());
    }
    Some(
        l1.into_iter()
            .zip(l2)
            .map(|(w1, w2)| (w1 > 0.0 || w2 > 0.0).then_some((w1, w2)))
            .collect(),
    )
}
