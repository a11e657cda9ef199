//! Stage 2: from the file as written ([`Spec`]) to a checked [`Problem`].
//!
//! Every check that fails adds a located diagnostic and validation carries on, so one run
//! reports every problem it can see. A check that needs an earlier value (say, Q's size needs
//! nx) is skipped when that value is itself broken, so a single mistake does not fan out into
//! a cascade of follow-on errors.

use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use toml::Spanned;

use crate::error::{Diagnostic, Error, Location};
use crate::riccati;
use crate::spec::{self, Entry, MatrixSpec, Spec, TerminalSpec};

pub use crate::spec::{Feedback, Method, Scalar};

/// Longest horizon accepted; beyond it the dense condensed matrices and the factor tables grow
/// past what an embedded target can hold (and what rustc compiles in reasonable time).
pub const MAX_HORIZON: usize = 200;
/// Largest number of decision variables `nu * N` accepted, for the same reason.
pub const MAX_VARIABLES: usize = 400;
/// Largest number of ladder rungs accepted.
pub const MAX_RUNGS: usize = 64;

/// A problem that passed every check: sizes agree, numbers are finite where they must be,
/// weights have the definiteness the method needs.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Name for documentation, if given.
    pub name: Option<String>,
    /// Horizon `N >= 1`.
    pub horizon: usize,
    /// State matrix, `nx x nx`.
    pub a: DMatrix<f64>,
    /// Input matrix, `nx x nu`.
    pub b: DMatrix<f64>,
    /// Stage state weight, symmetric PSD.
    pub q: DMatrix<f64>,
    /// Stage input weight, symmetric PD.
    pub r: DMatrix<f64>,
    /// Terminal state weight, symmetric PSD.
    pub p: DMatrix<f64>,
    /// Where `p` came from.
    pub terminal: Terminal,
    /// The prestabilising gain `K` (nu x nx) of `u_k = -K x_k + v_k`, for `feedback = "lqr"`.
    pub gain: Option<DMatrix<f64>>,
    /// Default state reference.
    pub x_ref: DVector<f64>,
    /// Default input reference.
    pub u_ref: DVector<f64>,
    /// State lower bounds (may be `-inf`).
    pub x_min: DVector<f64>,
    /// State upper bounds (may be `+inf`).
    pub x_max: DVector<f64>,
    /// Input lower bounds (may be `-inf`).
    pub u_min: DVector<f64>,
    /// Input upper bounds (may be `+inf`).
    pub u_max: DVector<f64>,
    /// Solver settings with defaults filled in.
    pub settings: Settings,
    /// Places in the file that later stages may need to point at.
    pub locations: Locations,
}

impl Problem {
    /// Number of states.
    pub fn nx(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn nu(&self) -> usize {
        self.b.ncols()
    }
}

/// The origin of the terminal weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Terminal {
    /// `P = "Q"` (the default).
    StageWeight,
    /// `P = "dare"`: the infinite-horizon LQR cost-to-go.
    Riccati,
    /// An explicit matrix.
    Given,
}

/// `[solver]` with defaults applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Adaptive or fixed rho.
    pub method: Method,
    /// Initial (adaptive) or constant (fixed) rho.
    pub rho: f64,
    /// Relaxation, in (0, 2).
    pub alpha: f64,
    /// Proximal regularisation, > 0.
    pub sigma: f64,
    /// Absolute tolerance, > 0.
    pub eps_abs: f64,
    /// Relative tolerance, > 0.
    pub eps_rel: f64,
    /// Tolerance of the primal infeasibility certificate, > 0.
    pub eps_prim_inf: f64,
    /// Iteration limit, >= 1.
    pub max_iter: u32,
    /// Default warm start.
    pub warm_start: bool,
    /// Residual balancing threshold, > 1.
    pub mu: f64,
    /// Raise factor, > 1.
    pub tau_incr: f64,
    /// Lower factor, > 1.
    pub tau_decr: f64,
    /// Scalar type of the generated code.
    pub scalar: Scalar,
    /// Decision variable of the condensed QP.
    pub feedback: Feedback,
    /// Smallest rung, > 0.
    pub rho_min: f64,
    /// Largest rung, > rho_min.
    pub rho_max: f64,
    /// Rungs per decade, >= 1.
    pub steps_per_decade: u32,
}

impl Default for Settings {
    /// DESIGN.md §3: the paper's Table 1, except eps_abs = 1e-4.
    fn default() -> Self {
        Self {
            method: Method::Adaptive,
            rho: 0.7,
            alpha: 1.0,
            sigma: 1e-6,
            eps_abs: 1e-4,
            eps_rel: 1e-4,
            eps_prim_inf: 1e-4,
            max_iter: 1000,
            warm_start: false,
            mu: 10.0,
            tau_incr: 2.0,
            tau_decr: 10.0,
            scalar: Scalar::F64,
            feedback: Feedback::None,
            rho_min: 1e-3,
            rho_max: 1e3,
            steps_per_decade: 3,
        }
    }
}

/// Places later stages point at when a numerical step fails.
#[derive(Debug, Clone)]
pub struct Locations {
    /// `cost.R` (the Hessian's definiteness rests on it).
    pub r: Location,
    /// `solver.sigma`, else `solver.rho`, else `cost.R`.
    pub sigma: Location,
}

struct Ctx<'a> {
    file: &'a str,
    source: &'a str,
    diags: Vec<Diagnostic>,
}

impl Ctx<'_> {
    fn loc(&self, span: Range<usize>) -> Location {
        Location::new(self.file, self.source, Some(span))
    }
    fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        let d = self.loc(span).error(msg);
        self.diags.push(d);
    }
}

/// Checks a parsed spec; on failure returns every problem found.
pub fn validate(spec: &Spec, source: &str, file: &str) -> Result<Problem, Error> {
    let mut cx = Ctx {
        file,
        source,
        diags: Vec::new(),
    };
    let model = spec.model.get_ref();
    let cost = spec.cost.get_ref();

    let a = matrix(&mut cx, "model.A", &model.a, false);
    let nx = match &a {
        Some(a) if a.nrows() != a.ncols() => {
            cx.err(
                model.a.span(),
                format!(
                    "model.A must be square, but it is {}x{}",
                    a.nrows(),
                    a.ncols()
                ),
            );
            None
        }
        Some(a) => Some(a.nrows()),
        None => None,
    };
    let b = matrix(&mut cx, "model.B", &model.b, false);
    let nu = match (&b, nx) {
        (Some(b), Some(nx)) if b.nrows() != nx => {
            cx.err(
                model.b.span(),
                format!(
                    "model.B has {} but model.A is {nx}x{nx}",
                    count(b.nrows(), "row")
                ),
            );
            None
        }
        (Some(b), _) => Some(b.ncols()),
        _ => None,
    };

    let horizon = check_horizon(&mut cx, &spec.horizon, nu);

    let q = weight(&mut cx, "cost.Q", &cost.q, nx, "state", Definite::Semi);
    let r = weight(&mut cx, "cost.R", &cost.r, nu, "input", Definite::Strict);
    let (p, terminal) = match &cost.p {
        None => (q.clone(), Terminal::StageWeight),
        Some(p) => match p.get_ref() {
            TerminalSpec::Keyword(k) if k == "Q" => (q.clone(), Terminal::StageWeight),
            TerminalSpec::Keyword(k) if k == "dare" => {
                let solved = match (&a, &b, &q, &r) {
                    (Some(a), Some(b), Some(q), Some(r)) if nx.is_some() && nu.is_some() => {
                        match riccati::solve_dare(a, b, q, r) {
                            Ok(p) => Some(p),
                            Err(why) => {
                                cx.err(p.span(), format!("cost.P = \"dare\": {why}"));
                                None
                            }
                        }
                    }
                    _ => None,
                };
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
                let spanned = Spanned::new(p.span(), ());
                (
                    weight_matrix(&mut cx, "cost.P", m, &spanned, nx, "state", Definite::Semi),
                    Terminal::Given,
                )
            }
        },
    };

    let x_ref = reference(&mut cx, "cost.x_ref", &cost.x_ref, nx, "state");
    let u_ref = reference(&mut cx, "cost.u_ref", &cost.u_ref, nu, "input");
    let c = &spec.constraints;
    let (x_min, x_max) = bounds(&mut cx, "constraints.x", &c.x_min, &c.x_max, nx, "state");
    let (u_min, u_max) = bounds(&mut cx, "constraints.u", &c.u_min, &c.u_max, nu, "input");
    let settings = settings(&mut cx, &spec.solver);
    if settings.as_ref().is_some_and(|s| s.scalar == Scalar::F32) {
        check_f32_range(&mut cx, spec);
    }

    let gain = match (&settings, &a, &b, &q, &r) {
        (Some(s), Some(a), Some(b), Some(q), Some(r))
            if s.feedback == Feedback::Lqr && nx.is_some() && nu.is_some() =>
        {
            // With P = "dare" the Riccati solution is already at hand (or its failure already
            // reported at cost.P).
            let riccati = match (&p, terminal) {
                (Some(p), Terminal::Riccati) => Some(Ok(p.clone())),
                (None, Terminal::Riccati) => None,
                _ => Some(riccati::solve_dare(a, b, q, r)),
            };
            let span = spec.solver.feedback.as_ref().map_or(0..0, |f| f.span());
            match riccati.map(|p| {
                p.and_then(|p| {
                    riccati::lqr_gain(a, b, r, &p).ok_or_else(|| "R + B'PB is singular".into())
                })
            }) {
                Some(Ok(k)) => Some(k),
                Some(Err(why)) => {
                    cx.err(span, format!("solver.feedback = \"lqr\": {why}"));
                    None
                }
                None => None,
            }
        }
        _ => None,
    };

    let sigma_span = spec
        .solver
        .sigma
        .as_ref()
        .map(|s| s.span())
        .or_else(|| spec.solver.rho.as_ref().map(|s| s.span()))
        // Without either key, the weights are what scale the KKT matrices.
        .unwrap_or_else(|| cost.r.span());
    let locations = Locations {
        r: cx.loc(cost.r.span()),
        sigma: cx.loc(sigma_span),
    };

    if !cx.diags.is_empty() {
        return Err(Error::new(cx.diags));
    }
    // Every `None` above came with a diagnostic, so all are present here.
    match (
        a, b, horizon, q, r, p, x_ref, u_ref, x_min, x_max, u_min, u_max, settings,
    ) {
        (
            Some(a),
            Some(b),
            Some(horizon),
            Some(q),
            Some(r),
            Some(p),
            Some(x_ref),
            Some(u_ref),
            Some(x_min),
            Some(x_max),
            Some(u_min),
            Some(u_max),
            Some(settings),
        ) => Ok(Problem {
            name: spec.name.as_ref().map(|n| n.get_ref().clone()),
            horizon,
            a,
            b,
            q,
            r,
            p,
            terminal,
            gain,
            x_ref,
            u_ref,
            x_min,
            x_max,
            u_min,
            u_max,
            settings,
            locations,
        }),
        _ => Err(Location::whole_file(file)
            .error("internal error: a check failed without a message (please report)")
            .into()),
    }
}

/// "1 input", "2 inputs" (with the few irregular plurals the messages need).
pub(crate) fn count(n: usize, noun: &str) -> String {
    match (n, noun) {
        (1, _) => format!("1 {noun}"),
        (_, "entry") => format!("{n} entries"),
        _ => format!("{n} {noun}s"),
    }
}

/// A number for a message: plain where that reads well, scientific otherwise.
fn num(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// An f32 solver must be able to hold every number of the file: a finite value beyond f32's
/// range would become infinite in the generated code.
fn check_f32_range(cx: &mut Ctx, spec: &Spec) {
    fn matrix<'a>(m: &'a MatrixSpec, out: &mut Vec<&'a Spanned<f64>>) {
        for e in &m.0 {
            if let Entry::Row(row) = e.get_ref() {
                out.extend(row.iter());
            }
        }
    }
    let mut values: Vec<&Spanned<f64>> = Vec::new();
    let (model, cost) = (spec.model.get_ref(), spec.cost.get_ref());
    let mut diagonal = Vec::new();
    for m in [&model.a, &model.b, &cost.q, &cost.r] {
        matrix(m.get_ref(), &mut values);
        diagonal.extend(
            m.get_ref()
                .0
                .iter()
                .filter(|e| matches!(e.get_ref(), Entry::Number(_))),
        );
    }
    if let Some(p) = &cost.p
        && let TerminalSpec::Matrix(m) = p.get_ref()
    {
        matrix(m, &mut values);
        diagonal.extend(
            m.0.iter()
                .filter(|e| matches!(e.get_ref(), Entry::Number(_))),
        );
    }
    let c = &spec.constraints;
    for v in [
        &cost.x_ref,
        &cost.u_ref,
        &c.x_min,
        &c.x_max,
        &c.u_min,
        &c.u_max,
    ]
    .into_iter()
    .flatten()
    {
        values.extend(v.get_ref().iter());
    }
    let s = &spec.solver;
    let ladder = s.ladder.as_ref().map(|l| l.get_ref());
    values.extend(
        [
            &s.rho,
            &s.alpha,
            &s.sigma,
            &s.eps_abs,
            &s.eps_rel,
            &s.eps_prim_inf,
            &s.mu,
            &s.tau_incr,
            &s.tau_decr,
        ]
        .into_iter()
        .flatten(),
    );
    if let Some(l) = ladder {
        values.extend([&l.rho_min, &l.rho_max].into_iter().flatten());
    }
    let too_big = |x: f64| x.is_finite() && x.abs() > f32::MAX as f64;
    for v in values {
        let x = *v.get_ref();
        if too_big(x) {
            cx.err(
                v.span(),
                format!(
                    "{x:e} does not fit in an f32 solver (largest f32 is {:e})",
                    f32::MAX
                ),
            );
        }
    }
    for e in diagonal {
        if let Entry::Number(x) = *e.get_ref()
            && too_big(x)
        {
            cx.err(
                e.span(),
                format!(
                    "{x:e} does not fit in an f32 solver (largest f32 is {:e})",
                    f32::MAX
                ),
            );
        }
    }
}

fn check_horizon(cx: &mut Ctx, h: &Spanned<i64>, nu: Option<usize>) -> Option<usize> {
    let n = *h.get_ref();
    if n < 1 {
        cx.err(h.span(), format!("horizon must be at least 1, not {n}"));
        return None;
    }
    if n as u64 > MAX_HORIZON as u64 {
        cx.err(
            h.span(),
            format!("horizon {n} is larger than the limit of {MAX_HORIZON}"),
        );
        return None;
    }
    let n = n as usize;
    if let Some(nu) = nu
        && nu * n > MAX_VARIABLES
    {
        cx.err(
            h.span(),
            format!(
                "horizon {n} with {} gives {} variables, more than the limit of {MAX_VARIABLES}",
                count(nu, "input"),
                nu * n
            ),
        );
        return None;
    }
    Some(n)
}

/// Reads a matrix as written. `allow_diagonal` accepts a plain list as a diagonal.
fn matrix(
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
    let entries = &m.0;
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
                if !x.is_finite() {
                    cx.err(
                        e.span(),
                        format!("{name}[{i}] is {x}; weights must be finite"),
                    );
                    ok = false;
                }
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
            if !v.is_finite() {
                cx.err(
                    x.span(),
                    format!("{name}[{i}][{j}] is {v}; entries must be finite"),
                );
                ok = false;
            }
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

#[derive(Clone, Copy, PartialEq, Eq)]
enum Definite {
    Semi,
    Strict,
}

fn weight(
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

fn weight_matrix(
    cx: &mut Ctx,
    name: &str,
    m: &MatrixSpec,
    whole: &Spanned<()>,
    dim: Option<usize>,
    what: &str,
    def: Definite,
) -> Option<DMatrix<f64>> {
    let w = read_matrix(cx, name, m, whole, true)?;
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
        Definite::Strict if !(min > 1e-13 * max.abs()) || min <= 0.0 => {
            cx.err(
                span,
                format!(
                    "{name} must be positive definite, but its smallest eigenvalue is {}",
                    num(min)
                ),
            );
            None
        }
        _ => Some(w),
    }
}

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

fn reference(
    cx: &mut Ctx,
    name: &str,
    v: &Option<Spanned<Vec<Spanned<f64>>>>,
    dim: Option<usize>,
    what: &str,
) -> Option<DVector<f64>> {
    let Some(v) = v else {
        return dim.map(DVector::zeros);
    };
    let values = numbers(cx, name, v, dim, what)?;
    let mut ok = true;
    for (i, x) in v.get_ref().iter().enumerate() {
        if x.get_ref().is_infinite() {
            cx.err(
                x.span(),
                format!("{name}[{i}] is {}; references must be finite", x.get_ref()),
            );
            ok = false;
        }
    }
    ok.then(|| DVector::from_vec(values))
}

fn bounds(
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
    if let (Some(l), Some(h)) = (&l, &h) {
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

fn settings(cx: &mut Ctx, s: &spec::SolverSpec) -> Option<Settings> {
    let d = Settings::default();
    let mut ok = true;
    // `check` is written so that NaN fails it, whatever the comparison.
    let mut real = |cx: &mut Ctx,
                    v: &Option<Spanned<f64>>,
                    default: f64,
                    name: &str,
                    check: fn(f64) -> bool,
                    rule: &str| {
        match v {
            None => default,
            Some(v) => {
                let x = *v.get_ref();
                if !check(x) {
                    cx.err(
                        v.span(),
                        format!("solver.{name} = {x} is out of range: {rule}"),
                    );
                    ok = false;
                }
                x
            }
        }
    };
    let rho = real(
        cx,
        &s.rho,
        d.rho,
        "rho",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let alpha = real(
        cx,
        &s.alpha,
        d.alpha,
        "alpha",
        |x| x > 0.0 && x < 2.0,
        "it must lie strictly between 0 and 2",
    );
    let sigma = real(
        cx,
        &s.sigma,
        d.sigma,
        "sigma",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let eps_abs = real(
        cx,
        &s.eps_abs,
        d.eps_abs,
        "eps_abs",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let eps_rel = real(
        cx,
        &s.eps_rel,
        d.eps_rel,
        "eps_rel",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let eps_prim_inf = real(
        cx,
        &s.eps_prim_inf,
        d.eps_prim_inf,
        "eps_prim_inf",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let mu = real(
        cx,
        &s.mu,
        d.mu,
        "mu",
        |x| x > 1.0 && x.is_finite(),
        "it must be greater than 1",
    );
    let tau_incr = real(
        cx,
        &s.tau_incr,
        d.tau_incr,
        "tau_incr",
        |x| x > 1.0 && x.is_finite(),
        "it must be greater than 1",
    );
    let tau_decr = real(
        cx,
        &s.tau_decr,
        d.tau_decr,
        "tau_decr",
        |x| x > 1.0 && x.is_finite(),
        "it must be greater than 1",
    );
    let ladder = s.ladder.as_ref().map(|l| l.get_ref());
    let no = None;
    let rho_min_v = ladder.map_or(&no, |l| &l.rho_min);
    let rho_max_v = ladder.map_or(&no, |l| &l.rho_max);
    let rho_min = real(
        cx,
        rho_min_v,
        d.rho_min,
        "ladder.rho_min",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );
    let rho_max = real(
        cx,
        rho_max_v,
        d.rho_max,
        "ladder.rho_max",
        |x| x > 0.0 && x.is_finite(),
        "it must be positive and finite",
    );

    let mut int = |cx: &mut Ctx,
                   v: &Option<Spanned<i64>>,
                   default: u32,
                   name: &str,
                   lo: i64,
                   hi: i64| match v {
        None => default,
        Some(v) => {
            let x = *v.get_ref();
            if x < lo || x > hi {
                cx.err(
                    v.span(),
                    format!(
                        "solver.{name} = {x} is out of range: it must be between {lo} and {hi}"
                    ),
                );
                ok = false;
            }
            x.clamp(lo, hi) as u32
        }
    };
    let max_iter = int(cx, &s.max_iter, d.max_iter, "max_iter", 1, u32::MAX as i64);
    let spd_v = ladder.map_or(&None, |l| &l.steps_per_decade);
    let steps_per_decade = int(
        cx,
        spd_v,
        d.steps_per_decade,
        "ladder.steps_per_decade",
        1,
        20,
    );

    let method = s.method.as_ref().map_or(d.method, |m| *m.get_ref());
    if ok && rho_min >= rho_max {
        let span = rho_min_v
            .as_ref()
            .or(rho_max_v.as_ref())
            .map(|v| v.span())
            .unwrap_or(0..0);
        cx.err(
            span,
            format!("solver.ladder.rho_min = {rho_min} must be smaller than rho_max = {rho_max}"),
        );
        ok = false;
    }
    if ok {
        let rungs =
            (steps_per_decade as f64 * (rho_max / rho_min).log10() + 1e-9).floor() as usize + 1;
        if rungs > MAX_RUNGS {
            let span = spd_v
                .as_ref()
                .map(|v| v.span())
                .or(rho_min_v.as_ref().map(|v| v.span()))
                .or(rho_max_v.as_ref().map(|v| v.span()))
                .unwrap_or(0..0);
            cx.err(
                span,
                format!("the ladder would have {rungs} rungs, more than the limit of {MAX_RUNGS}"),
            );
            ok = false;
        }
    }
    if ok && method == Method::Adaptive && !(rho_min..=rho_max).contains(&rho) {
        let span = s
            .rho
            .as_ref()
            .map(|v| v.span())
            .or(rho_min_v.as_ref().map(|v| v.span()))
            .unwrap_or(0..0);
        cx.err(
            span,
            format!("solver.rho = {rho} lies outside the ladder [rho_min, rho_max] = [{rho_min}, {rho_max}]"),
        );
        ok = false;
    }
    ok.then_some(Settings {
        method,
        rho,
        alpha,
        sigma,
        eps_abs,
        eps_rel,
        eps_prim_inf,
        max_iter,
        warm_start: s.warm_start.as_ref().map_or(d.warm_start, |w| *w.get_ref()),
        mu,
        tau_incr,
        tau_decr,
        scalar: s.scalar.as_ref().map_or(d.scalar, |x| *x.get_ref()),
        feedback: s.feedback.as_ref().map_or(d.feedback, |x| *x.get_ref()),
        rho_min,
        rho_max,
        steps_per_decade,
    })
}
