//! The terminal weight `P` and the prestabilising gain of `feedback = "lqr"`: both may need the
//! Riccati equation, solved once.

use nalgebra::DMatrix;
use toml::Spanned;

use super::matrix::{Definite, weight_matrix};
use super::{Ctx, Terminal};
use crate::riccati;
use crate::spec::{CostSpec, TerminalSpec};

/// The model and weights the Riccati equation needs, where each is valid.
pub(super) struct Lq<'a> {
    pub a: Option<&'a DMatrix<f64>>,
    pub b: Option<&'a DMatrix<f64>>,
    pub q: Option<&'a DMatrix<f64>>,
    pub r: Option<&'a DMatrix<f64>>,
    pub nx: Option<usize>,
}

impl Lq<'_> {
    /// The stabilising solution of the DARE, `None` where an input is broken (already reported).
    fn riccati(&self) -> Option<Result<DMatrix<f64>, String>> {
        match (self.a, self.b, self.q, self.r) {
            (Some(a), Some(b), Some(q), Some(r)) => Some(riccati::solve_dare(a, b, q, r)),
            _ => None,
        }
    }
}

/// `cost.P`: `"Q"` (the default), `"dare"`, or a matrix.
pub(super) fn terminal(cx: &mut Ctx, cost: &CostSpec, lq: &Lq) -> (Option<DMatrix<f64>>, Terminal) {
    let stage = || lq.q.cloned();
    let Some(p) = &cost.p else {
        return (stage(), Terminal::StageWeight);
    };
    match p.get_ref() {
        TerminalSpec::Keyword(k) if k == "Q" => (stage(), Terminal::StageWeight),
        TerminalSpec::Keyword(k) if k == "dare" => {
            let solved = lq.riccati().and_then(|p_dare| {
                p_dare
                    .map_err(|why| cx.err(p.span(), format!("cost.P = \"dare\": {why}")))
                    .ok()
            });
            (solved, Terminal::Riccati)
        }
        TerminalSpec::Keyword(k) => {
            cx.err(
                p.span(),
                format!("cost.P must be \"Q\", \"dare\" or a matrix, not \"{k}\""),
            );
            (None, Terminal::Given)
        }
        TerminalSpec::Matrix(m) => {
            let whole = Spanned::new(p.span(), ());
            let w = weight_matrix(cx, "cost.P", m, &whole, lq.nx, "state", Definite::Semi);
            (w, Terminal::Given)
        }
    }
}

/// The LQR gain `K` for `feedback = "lqr"`, reported at `span` when there is none. With
/// `P = "dare"` the Riccati solution is already at hand (or its failure already reported at
/// `cost.P`).
pub(super) fn gain(
    cx: &mut Ctx,
    lq: &Lq,
    terminal: (Option<&DMatrix<f64>>, Terminal),
    span: std::ops::Range<usize>,
) -> Option<DMatrix<f64>> {
    let p = match terminal {
        (Some(p), Terminal::Riccati) => Ok(p.clone()),
        (None, Terminal::Riccati) => return None,
        _ => lq.riccati()?,
    };
    let (a, b, r) = (lq.a?, lq.b?, lq.r?);
    let k = p.and_then(|p| {
        riccati::lqr_gain(a, b, r, &p).ok_or_else(|| "R + B'PB is singular".to_owned())
    });
    k.map_err(|why| cx.err(span, format!("solver.feedback = \"lqr\": {why}")))
        .ok()
}
