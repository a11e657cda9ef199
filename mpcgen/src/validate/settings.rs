//! `[solver]` and `[solver.ladder]`: one table of rules, one loop that applies them, then the
//! checks that involve several keys.

use std::ops::Range;

use toml::Spanned;

use super::{Ctx, Kkt, MAX_RUNGS, Method, Settings};
use crate::spec::{LadderSpec, SolverSpec};

/// A rule a real setting must satisfy; written so that NaN fails it.
#[derive(Clone, Copy)]
enum Rule {
    /// `0 < x < inf`.
    Positive,
    /// `1 < x < inf`.
    AboveOne,
    /// `0 < x < 2`.
    Relaxation,
}

impl Rule {
    fn holds(self, x: f64) -> bool {
        match self {
            Rule::Positive => x > 0.0 && x.is_finite(),
            Rule::AboveOne => x > 1.0 && x.is_finite(),
            Rule::Relaxation => x > 0.0 && x < 2.0,
        }
    }

    fn says(self) -> &'static str {
        match self {
            Rule::Positive => "it must be positive and finite",
            Rule::AboveOne => "it must be greater than 1",
            Rule::Relaxation => "it must lie strictly between 0 and 2",
        }
    }
}

/// A real setting: its key under `solver.`, where the spec holds it, its rule, and where it
/// goes in [`Settings`].
type Real = (
    &'static str,
    fn(&SolverSpec) -> Option<&Spanned<f64>>,
    Rule,
    fn(&mut Settings) -> &mut f64,
);

fn ladder(s: &SolverSpec) -> Option<&LadderSpec> {
    s.ladder.as_ref().map(Spanned::get_ref)
}

#[rustfmt::skip]
const REALS: &[Real] = &[
    ("rho", |s| s.rho.as_ref(), Rule::Positive, |s| &mut s.rho),
    ("alpha", |s| s.alpha.as_ref(), Rule::Relaxation, |s| &mut s.alpha),
    ("sigma", |s| s.sigma.as_ref(), Rule::Positive, |s| &mut s.sigma),
    ("eps_abs", |s| s.eps_abs.as_ref(), Rule::Positive, |s| &mut s.eps_abs),
    ("eps_rel", |s| s.eps_rel.as_ref(), Rule::Positive, |s| &mut s.eps_rel),
    ("eps_prim_inf", |s| s.eps_prim_inf.as_ref(), Rule::Positive, |s| &mut s.eps_prim_inf),
    ("mu", |s| s.mu.as_ref(), Rule::AboveOne, |s| &mut s.mu),
    ("tau_incr", |s| s.tau_incr.as_ref(), Rule::AboveOne, |s| &mut s.tau_incr),
    ("tau_decr", |s| s.tau_decr.as_ref(), Rule::AboveOne, |s| &mut s.tau_decr),
    ("ladder.rho_min", |s| ladder(s)?.rho_min.as_ref(), Rule::Positive, |s| &mut s.rho_min),
    ("ladder.rho_max", |s| ladder(s)?.rho_max.as_ref(), Rule::Positive, |s| &mut s.rho_max),
];

/// The range rho moves in under `kkt = "eigen"`, widened to include the initial rho (OSQP's
/// bounds on its own rho).
pub const EIGEN_RHO_RANGE: (f64, f64) = (1e-6, 1e6);

/// The ladder through `rho`: the rungs `rho * 10^(k / steps_per_decade)` for the integers `k`
/// whose rung lies in `[rho_min, rho_max]` (up to rounding), as the first such `k` and their
/// number; `None` where they cannot be counted (no rung, or more than `usize::MAX`). Anchoring
/// at `rho` makes the initial rho a rung, whatever the ends.
pub fn rungs(steps_per_decade: u32, rho: f64, rho_min: f64, rho_max: f64) -> Option<(i64, usize)> {
    let steps = f64::from(steps_per_decade);
    let first = (steps * (rho_min / rho).log10() - 1e-9).ceil();
    let last = (steps * (rho_max / rho).log10() + 1e-9).floor();
    let count = last - first + 1.0;
    // Saturating float-to-int: a ratio of 1e308 must not wrap into a small count.
    let countable = first.abs() < 1e15 && count >= 1.0 && count < usize::MAX as f64;
    countable.then_some((first as i64, count as usize))
}

/// Reads and checks `[solver]`; `None` when any key is out of range (each one reported).
pub(super) fn settings(cx: &mut Ctx, s: &SolverSpec) -> Option<Settings> {
    let mut out = Settings::default();
    let mut ok = true;
    for &(key, read, rule, write) in REALS {
        if let Some(v) = read(s) {
            let x = *v.get_ref();
            if !rule.holds(x) {
                cx.err(
                    v.span(),
                    format!("solver.{key} = {x} is out of range: {}", rule.says()),
                );
                ok = false;
            }
            *write(&mut out) = x;
        }
    }
    let steps = ladder(s).and_then(|l| l.steps_per_decade.as_ref());
    ok &= integer(
        cx,
        "max_iter",
        s.max_iter.as_ref(),
        u32::MAX,
        &mut out.max_iter,
    );
    let mut room = super::MAX_ROOM;
    ok &= integer(
        cx,
        "max_active",
        s.max_active.as_ref(),
        super::MAX_ROOM,
        &mut room,
    );
    out.max_active = s.max_active.is_some().then_some(room);
    ok &= integer(
        cx,
        "ladder.steps_per_decade",
        steps,
        20,
        &mut out.steps_per_decade,
    );
    if let Some(m) = &s.method {
        out.method = *m.get_ref();
    }
    if let Some(w) = &s.warm_start {
        out.warm_start = *w.get_ref();
    }
    if let Some(p) = &s.polish {
        out.polish = *p.get_ref();
    }
    if let Some(x) = &s.scalar {
        out.scalar = *x.get_ref();
    }
    if let Some(f) = &s.feedback {
        out.feedback = *f.get_ref();
        out.feedback_chosen = true;
    }
    if let Some(a) = &s.allow_ill_conditioned {
        out.allow_ill_conditioned = *a.get_ref();
    }
    out.kkt = s
        .kkt
        .as_ref()
        .map_or(Kkt::default_for(out.scalar), |k| *k.get_ref());
    if out.kkt == Kkt::Eigen {
        // The basis diagonalises 2H + sigma I; with sigma = 0 its V V' is (2H)^-1, which the
        // exact finish needs (a positive sigma would cost it refinement passes, 3x its time).
        out.sigma = 0.0;
        // Continuous rho needs no table per value, only a range that keeps `rho` and `1 / rho`
        // far from overflow; it includes the initial rho, whatever that is.
        (out.rho_min, out.rho_max) = match out.method {
            Method::Adaptive => (
                EIGEN_RHO_RANGE.0.min(out.rho),
                EIGEN_RHO_RANGE.1.max(out.rho),
            ),
            Method::Fixed => (out.rho, out.rho),
        };
    }
    (ok && ladder_is_sound(cx, s, &out)).then_some(out)
}

/// Reads an integer setting that must lie in `1..=max` into `out`; false if it does not.
fn integer(cx: &mut Ctx, key: &str, v: Option<&Spanned<i64>>, max: u32, out: &mut u32) -> bool {
    let Some(v) = v else {
        return true;
    };
    let x = *v.get_ref();
    let fits = u32::try_from(x).is_ok_and(|x| (1..=max).contains(&x));
    if !fits {
        cx.err(
            v.span(),
            format!("solver.{key} = {x} is out of range: it must be between 1 and {max}"),
        );
    }
    *out = x.clamp(1, i64::from(max)) as u32;
    fits
}

/// The checks that involve several keys: the ladder's ends, its size, and the initial rho on it.
fn ladder_is_sound(cx: &mut Ctx, s: &SolverSpec, out: &Settings) -> bool {
    let l = ladder(s);
    let span = |v: Option<&Spanned<f64>>| v.map(Spanned::span);
    let (rho_min, rho_max) = (
        l.and_then(|l| l.rho_min.as_ref()),
        l.and_then(|l| l.rho_max.as_ref()),
    );
    let steps = l
        .and_then(|l| l.steps_per_decade.as_ref())
        .map(Spanned::span);
    let first =
        |spans: &[Option<Range<usize>>]| spans.iter().flatten().next().cloned().unwrap_or(0..0);
    if out.kkt == Kkt::Eigen {
        // A file that names no back end may have meant the ladder the f64 default would give.
        let cure = if s.kkt.is_none() {
            "remove it, or set solver.kkt = \"ladder\" (with scalar = \"f32\" the default back \
             end is kkt = \"eigen\")"
        } else {
            "remove it"
        };
        let mut ok = true;
        if let Some(table) = &s.ladder {
            cx.err(
                table.span(),
                format!(
                    "[solver.ladder] sets up the ladder of kkt = \"ladder\"; with kkt = \"eigen\" \
                     rho is continuous and there is no ladder: {cure}"
                ),
            );
            ok = false;
        }
        if let Some(sigma) = &s.sigma {
            cx.err(
                sigma.span(),
                format!(
                    "kkt = \"eigen\" takes no solver.sigma: its basis is that of 2H itself (H is \
                     positive definite), so that the exact finish solves with it too: {cure}"
                ),
            );
            ok = false;
        }
        return ok;
    }
    if out.rho_min >= out.rho_max {
        cx.err(
            first(&[span(rho_min), span(rho_max)]),
            format!(
                "solver.ladder.rho_min = {} must be smaller than rho_max = {}",
                out.rho_min, out.rho_max
            ),
        );
        return false;
    }
    if out.method == Method::Fixed {
        return true;
    }
    if !(out.rho_min..=out.rho_max).contains(&out.rho) {
        cx.err(
            first(&[span(s.rho.as_ref()), span(rho_min)]),
            format!(
                "solver.rho = {} lies outside the ladder [rho_min, rho_max] = [{}, {}]",
                out.rho, out.rho_min, out.rho_max
            ),
        );
        return false;
    }
    let rungs = out.rungs().map(|(_, count)| count);
    if rungs.is_none_or(|n| n > MAX_RUNGS) {
        let many = rungs.map_or_else(|| "too many".to_owned(), |n| n.to_string());
        cx.err(
            first(&[steps, span(rho_min), span(rho_max)]),
            format!("the ladder would have {many} rungs, more than the limit of {MAX_RUNGS}"),
        );
        return false;
    }
    true
}
