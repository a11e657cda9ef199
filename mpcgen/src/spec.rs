//! Stage 1: the TOML file as written, before any checking.
//!
//! These structs mirror the problem file's schema (`docs/problem-file.md`) one to one. Every value
//! a later stage may want to complain about is wrapped in [`Spanned`] so that its byte range in the
//! file survives deserialisation; `deny_unknown_fields` turns a typo into an error instead of a
//! silently ignored key. Nothing here judges values: that is [`crate::validate`]'s job, which can
//! then report every problem at once.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};
use toml::Spanned;

use crate::error::{Diagnostic, Error};

/// The whole problem file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    /// Optional problem name, used in generated docs.
    pub name: Option<Spanned<String>>,
    /// Prediction horizon `N`; signed so that a negative value is a located validation error.
    pub horizon: Spanned<i64>,
    /// `[model]`: the discrete-time dynamics.
    pub model: Spanned<ModelSpec>,
    /// `[cost]`: stage and terminal weights and references.
    pub cost: Spanned<CostSpec>,
    /// `[constraints]`: box bounds on states and inputs.
    #[serde(default)]
    pub constraints: ConstraintsSpec,
    /// `[solver]`: ADMM settings.
    #[serde(default)]
    pub solver: SolverSpec,
    /// `[runtime]`: which data beyond `x0` and the references the solver takes at run time.
    #[serde(default)]
    pub runtime: RuntimeSpec,
    /// `[c_api]`: a C interface for the solver, with its names' prefix.
    pub c_api: Option<Spanned<CApiSpec>>,
}

/// `[c_api]`: the solver's functions exported for C, each named `PREFIX_...`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CApiSpec {
    /// The prefix of every C name: `quad` gives `quad_solve`, `quad_solver`, `QUAD_NX`.
    pub prefix: Spanned<String>,
}

/// `[runtime]`; every key optional, false by default (each costs memory or time).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuntimeSpec {
    /// References per stage: `set_state_reference_trajectory`, `set_input_reference_trajectory`.
    pub trajectories: Option<bool>,
    /// Bounds set at run time: `set_input_bounds`, `set_state_bounds`.
    pub bounds: Option<bool>,
    /// `predicted_states()`: the states the last plan leads to.
    pub predicted_states: Option<bool>,
}

/// `[model]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelSpec {
    /// State matrix, `nx` rows of `nx` numbers.
    #[serde(rename = "A")]
    pub a: Spanned<MatrixSpec>,
    /// Input matrix, `nx` rows of `nu` numbers.
    #[serde(rename = "B")]
    pub b: Spanned<MatrixSpec>,
    /// Affine term `c` of `x_{k+1} = A x_k + B u_k + c`; absent means none (and no
    /// `set_affine_term`).
    pub c: Option<Spanned<Vec<Spanned<f64>>>>,
}

/// `[cost]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// Stage state weight (diagonal list or full matrix).
    #[serde(rename = "Q")]
    pub q: Spanned<MatrixSpec>,
    /// Stage input weight (diagonal list or full matrix).
    #[serde(rename = "R")]
    pub r: Spanned<MatrixSpec>,
    /// Terminal weight: `"Q"`, `"dare"` or a matrix.
    #[serde(rename = "P")]
    pub p: Option<Spanned<TerminalSpec>>,
    /// State reference (default zero).
    pub x_ref: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Input reference (default zero).
    pub u_ref: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Weight on the input rates `u_k - u_(k-1)` (diagonal list or full matrix; default none).
    #[serde(rename = "R_delta")]
    pub r_delta: Option<Spanned<MatrixSpec>>,
}

/// `[constraints]`; an absent key means unbounded.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// Lower state bounds, applied at stages 1..=N.
    pub x_min: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Upper state bounds, applied at stages 1..=N.
    pub x_max: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Lower input bounds, applied at stages 0..N.
    pub u_min: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Upper input bounds, applied at stages 0..N.
    pub u_max: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Output matrix `E` of the output constraints `e_min <= E x_k <= e_max`, k = 1..N.
    #[serde(rename = "E")]
    pub e: Option<Spanned<MatrixSpec>>,
    /// Lower bounds of the outputs.
    pub e_min: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Upper bounds of the outputs.
    pub e_max: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Lower bounds on the input rates `u_k - u_(k-1)`, k = 0..N-1.
    pub du_min: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Upper bounds on the input rates.
    pub du_max: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Per state, the exact (L1) penalty weight on a violation of its bounds.
    pub x_soft_l1: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Per state, the quadratic penalty weight on a violation of its bounds.
    pub x_soft_l2: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Per output row, the exact (L1) penalty weight on a violation of its bounds.
    pub e_soft_l1: Option<Spanned<Vec<Spanned<f64>>>>,
    /// Per output row, the quadratic penalty weight on a violation of its bounds.
    pub e_soft_l2: Option<Spanned<Vec<Spanned<f64>>>>,
}

/// `[solver]`; every key optional.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// `"adaptive"` or `"fixed"`.
    pub method: Option<Spanned<Method>>,
    /// Initial (adaptive) or constant (fixed) penalty.
    pub rho: Option<Spanned<f64>>,
    /// Over-relaxation factor.
    pub alpha: Option<Spanned<f64>>,
    /// Proximal regularisation.
    pub sigma: Option<Spanned<f64>>,
    /// Absolute tolerance.
    pub eps_abs: Option<Spanned<f64>>,
    /// Relative tolerance.
    pub eps_rel: Option<Spanned<f64>>,
    /// Tolerance of the primal infeasibility certificate.
    pub eps_prim_inf: Option<Spanned<f64>>,
    /// Iteration limit.
    pub max_iter: Option<Spanned<i64>>,
    /// Default warm-start setting.
    pub warm_start: Option<Spanned<bool>>,
    /// Whether the solver carries the exact finish (and its default run-time setting).
    pub polish: Option<Spanned<bool>>,
    /// The most active rows the exact finish takes on.
    pub max_active: Option<Spanned<i64>>,
    /// Residual-balancing threshold.
    pub mu: Option<Spanned<f64>>,
    /// Factor by which rho is raised.
    pub tau_incr: Option<Spanned<f64>>,
    /// Factor by which rho is lowered.
    pub tau_decr: Option<Spanned<f64>>,
    /// `"f64"` or `"f32"`.
    pub scalar: Option<Spanned<Scalar>>,
    /// `"none"` or `"lqr"`: what the condensed QP's decision variable is.
    pub feedback: Option<Spanned<Feedback>>,
    /// Generate a solver even where its scalar type does not resolve the condensed QP.
    pub allow_ill_conditioned: Option<Spanned<bool>>,
    /// `"ladder"` or `"eigen"`: how the KKT system is solved for each rho (by default
    /// [`Kkt::default_for`] the scalar type).
    pub kkt: Option<Spanned<Kkt>>,
    /// `[solver.ladder]`.
    pub ladder: Option<Spanned<LadderSpec>>,
}

/// `[solver.ladder]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LadderSpec {
    /// Smallest rung.
    pub rho_min: Option<Spanned<f64>>,
    /// Largest rung (inclusive, up to rounding).
    pub rho_max: Option<Spanned<f64>>,
    /// Rungs per factor of ten.
    pub steps_per_decade: Option<Spanned<i64>>,
}

/// ADMM variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// a-ADMM: rho follows the residual balance along the ladder.
    Adaptive,
    /// ADMM (alpha = 1) or relaxed ADMM with a constant rho.
    Fixed,
}

/// How the generated solver solves `(2H + sigma I + rho C'C) x = b`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kkt {
    /// One Cholesky factor per rung of a ladder of rho values; rho moves between rungs.
    Ladder,
    /// One eigenbasis `V` with `V'(2H + sigma I)V = I` and `V'C'CV = D` for every rho; rho is
    /// continuous.
    Eigen,
}

impl Kkt {
    /// The back end a file that names none gets: the ladder in f64, where time is what counts,
    /// and the eigenbasis in f32, chosen for small targets, where one table for every rho
    /// instead of a factor per rung is what lets the solver fit (the quadcopter at N = 10:
    /// 24,680 bytes of tables and `Solver` instead of 96,424).
    pub fn default_for(scalar: Scalar) -> Self {
        match scalar {
            Scalar::F64 => Self::Ladder,
            Scalar::F32 => Self::Eigen,
        }
    }
}

/// Floating-point type of the generated solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scalar {
    /// `f64`.
    F64,
    /// `f32`; factors are computed in f64 and rounded once.
    F32,
}

/// The decision variable of the condensed QP.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Feedback {
    /// The inputs themselves, `U`.
    None,
    /// `v` in `u_k = u_ref - K (x_k - x_ref) + v_k`, with `K` the LQR gain of `(A, B, Q, R)`:
    /// the prediction runs in closed loop, which keeps the condensed Hessian well conditioned
    /// at long horizons.
    Lqr,
}

/// A weight or model matrix as written: a number, a list of numbers (a diagonal) or a list of
/// rows.
///
/// The two list forms cannot be told apart before the first element is read, and an untagged
/// enum would lose the per-entry spans, so the entries are kept as written and
/// [`crate::validate`] decides (and reports a list that mixes numbers and rows).
#[derive(Debug)]
pub enum MatrixSpec {
    /// One number `s`: `s I` for a weight (of the size the model gives it), a 1x1 matrix for
    /// `A` or `B`.
    Scalar(f64),
    /// A list of numbers or of rows.
    List(Vec<Spanned<Entry>>),
}

/// One element of a [`MatrixSpec`].
#[derive(Debug)]
pub enum Entry {
    /// A number: the list is a diagonal.
    Number(f64),
    /// A row of numbers: the list is a full matrix.
    Row(Vec<Spanned<f64>>),
}

/// `cost.P`.
#[derive(Debug)]
pub enum TerminalSpec {
    /// A keyword (`"Q"` or `"dare"`; anything else is a validation error).
    Keyword(String),
    /// An explicit matrix.
    Matrix(MatrixSpec),
}

fn entries<'de, A: SeqAccess<'de>>(mut seq: A) -> Result<MatrixSpec, A::Error> {
    let mut out = Vec::new();
    while let Some(e) = seq.next_element::<Spanned<Entry>>()? {
        out.push(e);
    }
    Ok(MatrixSpec::List(out))
}

struct MatrixVisitor;

impl<'de> Visitor<'de> for MatrixVisitor {
    type Value = MatrixSpec;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a list of numbers (a diagonal) or a list of rows")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<MatrixSpec, E> {
        Ok(MatrixSpec::Scalar(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<MatrixSpec, E> {
        Ok(MatrixSpec::Scalar(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<MatrixSpec, E> {
        Ok(MatrixSpec::Scalar(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<MatrixSpec, A::Error> {
        entries(seq)
    }
}

impl<'de> Deserialize<'de> for MatrixSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(MatrixVisitor)
    }
}

struct EntryVisitor;

impl<'de> Visitor<'de> for EntryVisitor {
    type Value = Entry;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number or a row of numbers")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Entry, E> {
        Ok(Entry::Number(v))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Entry, E> {
        Ok(Entry::Number(v as f64))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Entry, E> {
        Ok(Entry::Number(v as f64))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Entry, A::Error> {
        let mut row = Vec::new();
        while let Some(x) = seq.next_element::<Spanned<f64>>()? {
            row.push(x);
        }
        Ok(Entry::Row(row))
    }
}

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(EntryVisitor)
    }
}

struct TerminalVisitor;

impl<'de> Visitor<'de> for TerminalVisitor {
    type Value = TerminalSpec;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(r#""Q", "dare", or a matrix"#)
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<TerminalSpec, E> {
        MatrixVisitor.visit_f64(v).map(TerminalSpec::Matrix)
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<TerminalSpec, E> {
        MatrixVisitor.visit_i64(v).map(TerminalSpec::Matrix)
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<TerminalSpec, E> {
        MatrixVisitor.visit_u64(v).map(TerminalSpec::Matrix)
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<TerminalSpec, E> {
        Ok(TerminalSpec::Keyword(v.to_owned()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<TerminalSpec, A::Error> {
        entries(seq).map(TerminalSpec::Matrix)
    }
}

impl<'de> Deserialize<'de> for TerminalSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(TerminalVisitor)
    }
}

/// Parses the TOML text. Syntax errors, unknown keys and wrongly typed values are reported
/// here, located; serde stops at the first of these, so they come one at a time.
pub fn parse(source: &str, file: &str) -> Result<Spec, Error> {
    toml::from_str(source).map_err(|e| {
        let message = tidy_toml_message(e.message());
        Error::from(Diagnostic::new(file, source, e.span(), message))
    })
}

/// The toml crate's messages name Rust types ("invalid type: string, expected f64"); say
/// "a number" instead, on one line, as compiler messages are.
fn tidy_toml_message(msg: &str) -> String {
    msg.trim()
        .replace('\n', "; ")
        .replace("expected f64", "expected a number")
        .replace("expected i64", "expected an integer")
}
