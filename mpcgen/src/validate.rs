//! Stage 2: from the file as written ([`Spec`]) to a checked [`Problem`].
//!
//! Every check that fails adds a located diagnostic and validation carries on, so one run
//! reports every problem it can see. A check that needs an earlier value (say, Q's size needs
//! nx) is skipped when that value is itself broken, so a single mistake does not fan out into
//! a cascade of follow-on errors.

mod matrix;
mod range;
mod settings;
mod terminal;
mod vectors;

use std::ops::Range;

use nalgebra::{DMatrix, DVector};
use toml::Spanned;

use crate::error::{Error, Location};
use crate::spec::Spec;

pub use crate::spec::{Feedback, Kkt, Method, Scalar};
pub use settings::{EIGEN_RHO_RANGE, rungs};

/// Largest number of states accepted. Condensing costs `O(N^2 nx^2 nu)` operations (about 10 s
/// in release at the limits nx = 400, nu = 2, N = 200), and the model's tables, emitted as
/// source, grow like `nx^2`.
pub const MAX_STATES: usize = 400;
/// Longest horizon accepted; beyond it the factor tables grow past what an embedded target can
/// hold (and what rustc compiles in reasonable time).
pub const MAX_HORIZON: usize = 200;
/// Largest number of decision variables `nu * N` accepted, for the same reason: the KKT tables
/// hold `n (n + 1) / 2` numbers per rung.
pub const MAX_VARIABLES: usize = 400;
/// Largest number of ladder rungs accepted.
pub const MAX_RUNGS: usize = 64;
/// Largest number of constraint rows `NC` accepted (inputs, kept states, rates and outputs over
/// the horizon). The `Solver` keeps about ten numbers per row and every iteration touches each
/// of them: without a limit a 20,000-row `E` over 200 stages made 4 million rows, a 192 MB
/// `Solver` and a 149 MB file that took 47 s and 7.4 GB to emit. With the other limits this
/// bounds the `Solver` too: the largest one they allow (392 bounded states, 8 inputs, N = 50,
/// the finish's default room of 400 rows) takes 3.5 MB.
pub const MAX_ROWS: usize = 20_000;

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
    /// The weight on the input rates `u_k - u_(k-1)` (`cost.R_delta`), symmetric PSD.
    pub r_delta: Option<DMatrix<f64>>,
    /// The output constraints `e_min <= E x_k <= e_max` (k = 1..N), if any.
    pub outputs: Option<Outputs>,
    /// Lower bounds on the input rates (may be `-inf`).
    pub du_min: DVector<f64>,
    /// Upper bounds on the input rates (may be `+inf`).
    pub du_max: DVector<f64>,
    /// The affine term `c` of the dynamics, when the file gives one (then the solver has
    /// `set_affine_term`).
    pub c: Option<DVector<f64>>,
    /// Per state, the penalty weights `(w1, w2)` on a violation of its bounds, for the states
    /// with a soft bound (a finite bound and a weight above zero); empty when every bound is
    /// hard.
    pub soft: Vec<Option<(f64, f64)>>,
    /// Per output row (of `E`), the penalty weights `(w1, w2)` on a violation of its bounds,
    /// for the rows with a soft bound; empty when every output row is hard.
    pub output_soft: Vec<Option<(f64, f64)>>,
    /// Solver settings with defaults filled in.
    pub settings: Settings,
    /// The run-time data the solver takes (`[runtime]`).
    pub runtime: Runtime,
    /// The prefix of the C interface's names (`c_api.prefix`), when the file asks for one.
    pub c_prefix: Option<String>,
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
    /// Whether the input rates have rows in the QP: a finite `du_min` or `du_max`.
    pub fn rate_rows(&self) -> bool {
        self.du_min
            .iter()
            .chain(self.du_max.iter())
            .any(|b| b.is_finite())
    }
    /// Whether the QP depends on the previous input `u_(-1)`: through rate rows or a rate cost.
    pub fn previous_input(&self) -> bool {
        self.rate_rows() || self.r_delta.is_some()
    }
}

/// `(E, e_min, e_max)` of the output constraints: `E` with `nx` columns and no zero row, the
/// bounds one entry per row of `E`.
pub type Outputs = (DMatrix<f64>, DVector<f64>, DVector<f64>);

/// `[runtime]` with its defaults: which setters and getters beyond the basic ones the solver
/// has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Runtime {
    /// References per stage (`set_state_reference_trajectory`, `set_input_reference_trajectory`).
    pub trajectories: bool,
    /// Bounds changeable at run time (`set_input_bounds`, `set_state_bounds`).
    pub bounds: bool,
    /// `predicted_states()`.
    pub predicted_states: bool,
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

/// The most rows `solver.max_active` may give the exact finish, and the most its default gives
/// it: with [`MAX_VARIABLES`] this bounds the finish's workspace (about `2 k^2` numbers).
pub const MAX_ROOM: u32 = MAX_VARIABLES as u32;

/// `[solver]` with defaults applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Adaptive or fixed rho.
    pub method: Method,
    /// Initial (adaptive) or constant (fixed) rho.
    pub rho: f64,
    /// Relaxation, in (0, 2).
    pub alpha: f64,
    /// Proximal regularisation, > 0; 0 under `kkt = "eigen"`, whose basis is that of `2H`.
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
    /// Whether the solver carries the exact finish (polish), on by default at run time.
    pub polish: bool,
    /// The most active rows the exact finish takes on, 1..=[`MAX_ROOM`]; each costs the `Solver`
    /// `NV + max_active + 1` numbers of workspace. `None` (the default): every row the QP can
    /// hold, `NV` plus its soft rows plus one, up to [`MAX_ROOM`].
    pub max_active: Option<u32>,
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
    /// Whether the file chose `feedback` (else mpcgen may apply `"lqr"` where it conditions a
    /// QP that open-loop is beyond what the scalar type resolves; see [`crate::conditioning`]).
    pub feedback_chosen: bool,
    /// Whether a solver is generated even where its scalar type does not resolve the QP
    /// (`solver.allow_ill_conditioned`, default false).
    pub allow_ill_conditioned: bool,
    /// How the KKT system is solved.
    pub kkt: Kkt,
    /// No rung lies below it, > 0; under `kkt = "eigen"` the least rho (see
    /// [`EIGEN_RHO_RANGE`]).
    pub rho_min: f64,
    /// No rung lies above it, > rho_min; under `kkt = "eigen"` the largest rho.
    pub rho_max: f64,
    /// Rungs per decade, >= 1.
    pub steps_per_decade: u32,
}

impl Settings {
    /// The adaptive ladder these settings describe, as `(first exponent, rungs)` (see
    /// [`rungs`]).
    pub fn rungs(&self) -> Option<(i64, usize)> {
        rungs(self.steps_per_decade, self.rho, self.rho_min, self.rho_max)
    }

    /// Bytes of one number of the generated solver.
    pub fn scalar_bytes(&self) -> usize {
        match self.scalar {
            Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
}

impl Default for Settings {
    /// The a-ADMM paper's Table 1 (mu = 10, tau_incr = 2, tau_decr = 10, eps_rel = 1e-4,
    /// max_iter = 1000), except eps_abs = 1e-4 instead of 1e-2 (on the quadcopter closed loop
    /// 1e-2 leaves first-input errors of several 1e-2) and a warm start instead of the zero
    /// start (on the quadcopter closed loop it cuts p95 iterations from 25 to 15 at N = 10 and
    /// to 2 at N = 40; on unrelated states it costs nothing); BENCHMARKS.md has the figures.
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
            warm_start: true,
            polish: true,
            max_active: None,
            mu: 10.0,
            tau_incr: 2.0,
            tau_decr: 10.0,
            scalar: Scalar::F64,
            feedback: Feedback::None,
            feedback_chosen: false,
            allow_ill_conditioned: false,
            kkt: Kkt::default_for(Scalar::F64),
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
    /// `horizon`.
    pub horizon: Location,
    /// `model.A` (its powers over the horizon make the condensed matrices).
    pub a: Location,
    /// `solver.kkt`, else `cost.R` (the eigenbasis's accuracy rests on both).
    pub kkt: Location,
}

struct Ctx<'a> {
    file: &'a str,
    source: &'a str,
    /// Problems found so far, located only when reported (see [`Error::at_spans`]).
    found: Vec<(Range<usize>, String)>,
}

impl Ctx<'_> {
    fn loc(&self, span: Range<usize>) -> Location {
        Location::new(self.file, self.source, Some(span))
    }
    fn err(&mut self, span: Range<usize>, msg: impl Into<String>) {
        self.found.push((span, msg.into()));
    }
}

/// Checks a parsed spec; on failure returns every problem found.
pub fn validate(spec: &Spec, source: &str, file: &str) -> Result<Problem, Error> {
    let mut cx = Ctx {
        file,
        source,
        found: Vec::new(),
    };
    let (model, cost) = (spec.model.get_ref(), spec.cost.get_ref());
    if let Some(name) = &spec.name {
        check_name(&mut cx, name);
    }
    if let Some(c_api) = &spec.c_api {
        check_c_prefix(&mut cx, &c_api.get_ref().prefix);
    }
    let a = matrix::matrix(&mut cx, "model.A", &model.a, false);
    let nx = state_count(&mut cx, a.as_ref(), &model.a);
    let b = matrix::matrix(&mut cx, "model.B", &model.b, false);
    let nu = input_count(&mut cx, b.as_ref(), &model.b, nx);
    let horizon = check_horizon(&mut cx, &spec.horizon, nu);

    let q = matrix::weight(
        &mut cx,
        "cost.Q",
        &cost.q,
        nx,
        "state",
        matrix::Definite::Semi,
    );
    let r = matrix::weight(
        &mut cx,
        "cost.R",
        &cost.r,
        nu,
        "input",
        matrix::Definite::Strict,
    );
    // The Riccati equation only sees a model whose sizes are known to agree.
    let lq = terminal::Lq {
        a: a.as_ref().filter(|_| nx.is_some() && nu.is_some()),
        b: b.as_ref().filter(|_| nx.is_some() && nu.is_some()),
        q: q.as_ref(),
        r: r.as_ref(),
        nx,
    };
    let (p, terminal) = terminal::terminal(&mut cx, cost, &lq);

    let x_ref = vectors::reference(&mut cx, "cost.x_ref", &cost.x_ref, nx, "state");
    let u_ref = vectors::reference(&mut cx, "cost.u_ref", &cost.u_ref, nu, "input");
    let c = &spec.constraints;
    let (x_min, x_max) = vectors::bounds(&mut cx, "constraints.x", &c.x_min, &c.x_max, nx, "state");
    let (u_min, u_max) = vectors::bounds(&mut cx, "constraints.u", &c.u_min, &c.u_max, nu, "input");
    let outputs = outputs(&mut cx, c, nx);
    let (du_min, du_max) =
        vectors::bounds(&mut cx, "constraints.du", &c.du_min, &c.du_max, nu, "input");
    let r_delta = match &cost.r_delta {
        Some(m) => matrix::weight(
            &mut cx,
            "cost.R_delta",
            m,
            nu,
            "input",
            matrix::Definite::Semi,
        )
        .map(Some),
        None => Some(None),
    };
    let affine = match &model.c {
        Some(v) => vectors::finite(&mut cx, "model.c", v, nx, "state", "affine terms").map(Some),
        None => Some(None),
    };
    let soft = vectors::soft(
        &mut cx,
        &vectors::SoftKeys {
            prefix: "constraints.x_soft",
            weights: [&c.x_soft_l1, &c.x_soft_l2],
            what: "state",
            bounds_keys: "constraints.x_min or x_max",
        },
        nx,
        x_min.as_ref().zip(x_max.as_ref()),
    );
    let output_soft = match outputs.as_ref() {
        Some(Some((e, lo, hi))) => vectors::soft(
            &mut cx,
            &vectors::SoftKeys {
                prefix: "constraints.e_soft",
                weights: [&c.e_soft_l1, &c.e_soft_l2],
                what: "output row",
                bounds_keys: "constraints.e_min or e_max",
            },
            Some(e.nrows()),
            Some((lo, hi)),
        ),
        Some(None) => {
            for (name, v) in [("e_soft_l1", &c.e_soft_l1), ("e_soft_l2", &c.e_soft_l2)] {
                if let Some(v) = v {
                    cx.err(
                        v.span(),
                        format!(
                            "constraints.{name} softens outputs, but there is no constraints.E"
                        ),
                    );
                }
            }
            Some(Vec::new())
        }
        None => None,
    };
    if let (Some(n), Some(nu), Some(lo), Some(hi), Some(outputs), Some(du_lo), Some(du_hi)) = (
        horizon,
        nu,
        x_min.as_ref(),
        x_max.as_ref(),
        outputs.as_ref(),
        du_min.as_ref(),
        du_max.as_ref(),
    ) {
        let kept = lo
            .iter()
            .zip(hi)
            .filter(|(l, h)| l.is_finite() || h.is_finite());
        let rated = du_lo.iter().chain(du_hi).any(|b| b.is_finite());
        let stage = Rows {
            inputs: nu,
            states: kept.count(),
            rates: if rated { nu } else { 0 },
            outputs: outputs.as_ref().map_or(0, |(e, _, _)| e.nrows()),
        };
        check_rows(&mut cx, spec, n, &stage);
    }
    let settings = settings::settings(&mut cx, &spec.solver);
    if let Some(s) = &settings {
        if s.scalar == Scalar::F32 {
            range::check_range(&mut cx, spec);
        }
        // A P of the Riccati equation has no key of its own to blame.
        let given_p = p.as_ref().filter(|_| terminal == Terminal::Given);
        let p_span = cost.p.as_ref().map_or(0..0, Spanned::span);
        let weights = [
            ("cost.Q", cost.q.span(), q.as_ref()),
            ("cost.R", cost.r.span(), r.as_ref()),
            ("cost.P", p_span, given_p),
            (
                "cost.R_delta",
                cost.r_delta.as_ref().map_or(0..0, Spanned::span),
                r_delta.as_ref().and_then(Option::as_ref),
            ),
        ];
        range::check_weights(&mut cx, s.scalar, weights);
    }
    let gain = settings
        .as_ref()
        .filter(|s| s.feedback == Feedback::Lqr)
        .and_then(|_| {
            let span = spec.solver.feedback.as_ref().map_or(0..0, |f| f.span());
            terminal::gain(&mut cx, &lq, (p.as_ref(), terminal), span)
        });
    let locations = Locations {
        r: cx.loc(cost.r.span()),
        sigma: cx.loc(sigma_span(spec)),
        horizon: cx.loc(spec.horizon.span()),
        a: cx.loc(model.a.span()),
        kkt: cx.loc(
            spec.solver
                .kkt
                .as_ref()
                .map_or_else(|| cost.r.span(), |k| k.span()),
        ),
    };
    if !cx.found.is_empty() {
        return Err(Error::at_spans(file, source, cx.found));
    }
    // Every `None` above came with a diagnostic, so all are present here.
    let problem = || {
        Some(Problem {
            name: spec.name.as_ref().map(|n| n.get_ref().clone()),
            horizon: horizon?,
            a: a?,
            b: b?,
            q: q?,
            r: r?,
            p: p?,
            terminal,
            gain,
            x_ref: x_ref?,
            u_ref: u_ref?,
            x_min: x_min?,
            x_max: x_max?,
            u_min: u_min?,
            u_max: u_max?,
            outputs: outputs?,
            r_delta: r_delta?,
            du_min: du_min?,
            du_max: du_max?,
            c: affine?,
            soft: soft?,
            output_soft: output_soft?,
            settings: settings?,
            runtime: Runtime {
                trajectories: spec.runtime.trajectories.unwrap_or(false),
                bounds: spec.runtime.bounds.unwrap_or(false),
                predicted_states: spec.runtime.predicted_states.unwrap_or(false),
            },
            c_prefix: spec
                .c_api
                .as_ref()
                .map(|c| c.get_ref().prefix.get_ref().clone()),
            locations,
        })
    };
    problem().ok_or_else(|| {
        Location::whole_file(file)
            .error("internal error: a check failed without a message (please report)")
            .into()
    })
}

/// The name goes into doc comments of the generated code: a control character (a newline, or
/// a bidirectional override such as U+202E) would break them or make them read other than
/// they compile.
fn check_name(cx: &mut Ctx, name: &Spanned<String>) {
    let bidi = |c: char| matches!(c, '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}');
    if let Some(c) = name.get_ref().chars().find(|&c| c.is_control() || bidi(c)) {
        cx.err(
            name.span(),
            format!(
                "name holds the control character U+{:04X}; write it without",
                u32::from(c)
            ),
        );
    }
}

/// The C names are the prefix and a suffix, in C and in the symbols the linker sees: it must
/// be an identifier that C leaves to programs (not `_` and a capital or `__`, which C reserves)
/// and short enough for the linkers of small targets.
fn check_c_prefix(cx: &mut Ctx, prefix: &Spanned<String>) {
    if let Some(message) = c_prefix_problem(prefix.get_ref()) {
        cx.err(prefix.span(), message);
    }
}

/// What is wrong with `p` as the prefix of C names, if anything (see [`Problem::c_prefix`]).
pub fn c_prefix_problem(p: &str) -> Option<String> {
    const MAX: usize = 24;
    let identifier = p.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && p.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !identifier {
        Some(format!(
            "c_api.prefix must be a C identifier (ASCII letters, digits and `_`, not starting \
             with a digit), but it is {p:?}"
        ))
    } else if p
        .strip_prefix('_')
        .is_some_and(|rest| rest.starts_with(|c: char| c == '_' || c.is_ascii_uppercase()))
    {
        Some(format!(
            "c_api.prefix {p:?} starts with `__` or `_` and a capital, which C reserves for the \
             implementation; start it with a letter"
        ))
    } else if p.len() > MAX {
        Some(format!(
            "c_api.prefix is {} characters long; at most {MAX} keep every C name short",
            p.len()
        ))
    } else {
        None
    }
}

/// `nx` from `model.A`, which must be square.
fn state_count(
    cx: &mut Ctx,
    a: Option<&DMatrix<f64>>,
    at: &Spanned<crate::spec::MatrixSpec>,
) -> Option<usize> {
    let a = a?;
    if a.nrows() != a.ncols() {
        cx.err(
            at.span(),
            format!(
                "model.A must be square, but it is {}x{}",
                a.nrows(),
                a.ncols()
            ),
        );
        return None;
    }
    if a.nrows() > MAX_STATES {
        cx.err(
            at.span(),
            format!(
                "model.A has {} states, more than the limit of {MAX_STATES}",
                a.nrows()
            ),
        );
        return None;
    }
    Some(a.nrows())
}

/// `nu` from `model.B`, which must have `nx` rows.
fn input_count(
    cx: &mut Ctx,
    b: Option<&DMatrix<f64>>,
    at: &Spanned<crate::spec::MatrixSpec>,
    nx: Option<usize>,
) -> Option<usize> {
    let b = b?;
    if let Some(nx) = nx
        && b.nrows() != nx
    {
        cx.err(
            at.span(),
            format!(
                "model.B has {} but model.A is {nx}x{nx}",
                count(b.nrows(), "row")
            ),
        );
        return None;
    }
    Some(b.ncols())
}

/// Where a failed factorisation is reported: `solver.sigma`, else `solver.rho`, else (when
/// neither is written, the weights are what scale the KKT matrices) `cost.R`.
fn sigma_span(spec: &Spec) -> Range<usize> {
    let s = &spec.solver;
    s.sigma
        .as_ref()
        .or(s.rho.as_ref())
        .map_or_else(|| spec.cost.get_ref().r.span(), Spanned::span)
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

/// The horizon: at least 1, at most [`MAX_HORIZON`], and with at most [`MAX_VARIABLES`]
/// variables.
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

/// The constraint rows of one stage, by kind.
struct Rows {
    inputs: usize,
    states: usize,
    rates: usize,
    outputs: usize,
}

/// At most [`MAX_ROWS`] constraint rows over the horizon, reported at `constraints.E` when the
/// output rows are the larger share, else at `horizon`.
fn check_rows(cx: &mut Ctx, spec: &Spec, horizon: usize, stage: &Rows) {
    let per_stage = stage.inputs + stage.states + stage.rates + stage.outputs;
    let rows = per_stage * horizon;
    if rows <= MAX_ROWS {
        return;
    }
    let message = format!(
        "{rows} constraint rows over the horizon of {horizon} ({} per stage: {} input, {} state, \
         {} rate and {} output rows), more than the limit of {MAX_ROWS}",
        per_stage, stage.inputs, stage.states, stage.rates, stage.outputs
    );
    let span = match &spec.constraints.e {
        Some(e) if 2 * stage.outputs >= per_stage => e.span(),
        _ => spec.horizon.span(),
    };
    cx.err(span, message);
}

/// `constraints.E`, `e_min` and `e_max`: `E` with `nx` columns and no zero row (its row would
/// bound nothing), bounds of one entry per row, and at least one of them given.
fn outputs(
    cx: &mut Ctx,
    c: &crate::spec::ConstraintsSpec,
    nx: Option<usize>,
) -> Option<Option<Outputs>> {
    let Some(spec) = &c.e else {
        for (name, v) in [("e_min", &c.e_min), ("e_max", &c.e_max)] {
            if let Some(v) = v {
                cx.err(
                    v.span(),
                    format!("constraints.{name} bounds outputs, but there is no constraints.E"),
                );
            }
        }
        return (c.e_min.is_none() && c.e_max.is_none()).then_some(None);
    };
    let e = matrix::matrix(cx, "constraints.E", spec, false)?;
    let mut ok = true;
    if let Some(nx) = nx
        && e.ncols() != nx
    {
        cx.err(
            spec.span(),
            format!(
                "constraints.E has {} but the model has {}",
                count(e.ncols(), "column"),
                count(nx, "state")
            ),
        );
        ok = false;
    }
    if let Some(r) = (0..e.nrows()).find(|&r| e.row(r).iter().all(|&x| x == 0.0)) {
        cx.err(
            spec.span(),
            format!("constraints.E row {r} is zero: it bounds no state; remove it"),
        );
        ok = false;
    }
    if c.e_min.is_none() && c.e_max.is_none() {
        cx.err(
            spec.span(),
            "constraints.E needs e_min or e_max (or both): without them it bounds nothing",
        );
        ok = false;
    }
    let (lo, hi) = vectors::bounds(
        cx,
        "constraints.e",
        &c.e_min,
        &c.e_max,
        Some(e.nrows()),
        "output row",
    );
    let (lo, hi) = (lo?, hi?);
    ok.then_some(Some((e, lo, hi)))
}
