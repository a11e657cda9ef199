//! Stage 3, second half: what the solver's scalar type can promise about the condensed QP.
//!
//! Rounding perturbs `H`, its factors and every solve with them by about one machine epsilon
//! `eps` of the scalar type, relative, and that moves the QP's answer by up to about
//! `cond(H) eps`, relative: no residual computed in that type can see the difference. Measured
//! on the exact finish's answers against an exact reference, the first input's error stayed
//! within `0.3 cond(H) eps` in f64 and in f32, from cond(H) = 65 to 2.3e11 (a scalar unstable
//! plant at horizons 5 to 32, and the quadcopter at horizons 10 to 40). So, with
//! `accuracy = cond(H) eps`:
//!
//! - the exact finish is generated where `accuracy` is at most [`finish_accuracy`] (1e-6 in
//!   f64, 1e-2 in f32): a polished answer is then exact to that, whatever the tolerances;
//! - beyond [`REFUSAL_ACCURACY`] the answer has no two digits in that type and generation is
//!   refused, unless the file says `solver.allow_ill_conditioned = true`;
//! - where the file does not choose `solver.feedback`, the QP is condensed again with
//!   `feedback = "lqr"` when its `H` is beyond the finish's limit (or not even positive
//!   definite), or when `A` is open-loop unstable and cond(H) above [`UNSTABLE_CONDITION`],
//!   and kept so when that conditions it better:
//!   the QP has the same minimiser, and the prediction in closed loop does not grow with the
//!   powers of `A` ([`Conditioning::cured_from`] says so, and so does every route that
//!   generates code). An unstable plant is cured even within the finish's limit because its
//!   open-loop QP slows ADMM down long before: on the AFTI-16 aircraft at N = 30 (cond(H) 7e8)
//!   1000 iterations did not prove an infeasible QP that the prestabilised one proved in 490.

use crate::condense::{Condensed, condense};
use crate::error::Error;
use crate::validate::{Feedback, Problem, Scalar, Settings};

/// How far past 1 the spectral radius of `A` must be for the plant to count as open-loop
/// unstable: a marginally stable one (integrators, whose eigenvalues at 1 are computed only to
/// about the square root of the machine epsilon) is not cured.
pub const UNSTABLE_MARGIN: f64 = 1e-6;

/// Above this cond(H) the QP of an open-loop unstable plant is prestabilised for the user: the
/// powers of `A` then dominate `H` (AFTI-16, spectral radius 1.31: 9.7e3 at N = 10, 3.0e6 at
/// N = 20, 7.1e8 at N = 30), and the closed-loop form's feedback is worth its multiply-adds.
pub const UNSTABLE_CONDITION: f64 = 1e6;

/// Beyond this `cond(H) eps` generation is refused (unless `solver.allow_ill_conditioned`): the
/// answer is then not resolved to two digits in the solver's scalar type.
pub const REFUSAL_ACCURACY: f64 = 1e-2;

/// The largest `cond(H) eps` at which the exact finish is generated: 1e-6 in f64, where it
/// makes answers exact to the 1e-6 a reference solver is held to; 1e-2 in f32, whose 24 bits
/// give no more (the quadcopter at N = 10, cond(H) 2.3e4, is 4e-4 off in f32 at worst, still
/// finer than ADMM's tolerance there).
pub fn finish_accuracy(scalar: Scalar) -> f64 {
    match scalar {
        Scalar::F64 => 1e-6,
        Scalar::F32 => 1e-2,
    }
}

/// The machine epsilon of the scalar type.
pub fn epsilon(scalar: Scalar) -> f64 {
    match scalar {
        Scalar::F64 => f64::EPSILON,
        Scalar::F32 => f64::from(f32::EPSILON),
    }
}

/// The open-loop QP that `feedback = "lqr"` replaced for the user.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cure {
    /// Its cond(H) (infinite where H was not even positive definite).
    pub condition: f64,
    /// The spectral radius of `A`.
    pub radius: f64,
}

/// What the scalar type can promise about one condensed QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditioning {
    /// `cond(H) eps`: about how far, relative, the QP's answer in the solver's scalar type can
    /// be from the exact one.
    pub accuracy: f64,
    /// Whether `accuracy` is within [`finish_accuracy`], so that the exact finish is
    /// generated (where the file asks for it).
    pub finish: bool,
    /// Where `feedback = "lqr"` was applied for the user: what it replaced.
    pub cured_from: Option<Cure>,
    /// A lower bound on the smallest eigenvalue of `2H` of the QP in the inputs (whatever the
    /// decision variable): how fast the cost grows away from its minimiser, which turns the
    /// verdict's duality gap into a distance. At least `2 lambda_min(R)`, as `H` is at least
    /// `R` on every stage.
    pub strong_convexity: f64,
}

impl Conditioning {
    /// The limits of `settings` applied to `condensed`; `open_loop` is the QP in the inputs
    /// where it could be condensed (`condensed` itself without feedback), for the strong
    /// convexity, and `r` the input weight.
    fn of(
        condensed: &Condensed,
        settings: &Settings,
        cured_from: Option<Cure>,
        open_loop: Option<&Condensed>,
        r: &nalgebra::DMatrix<f64>,
    ) -> Self {
        let accuracy = condensed.h_condition * epsilon(settings.scalar);
        let by_r = 2.0 * r.clone().symmetric_eigenvalues().min();
        // The computed eigenvalue errs by up to about n eps lambda_max.
        let by_h = open_loop.map_or(0.0, |c| {
            let slack = c.n_vars as f64 * f64::EPSILON * c.h_condition;
            2.0 * c.h_smallest * (1.0 - slack)
        });
        Self {
            accuracy,
            finish: accuracy <= finish_accuracy(settings.scalar),
            cured_from,
            strong_convexity: by_r.max(by_h),
        }
    }

    /// Whether `cond(H) eps` exceeds the tighter of the ADMM tolerances: then the tolerances ask
    /// for digits the scalar type does not have for this QP.
    pub fn costs_digits(&self, settings: &Settings) -> bool {
        self.accuracy > settings.eps_abs.min(settings.eps_rel)
    }
}

/// Condenses `problem` and judges what its scalar type resolves (module docs): the problem as
/// it will be generated (with `feedback = "lqr"` where that cure was applied), its QP and the
/// verdict, or the refusal.
pub fn condition(problem: Problem) -> Result<(Problem, Condensed, Conditioning), Error> {
    let finishes = |c: &Condensed, s: &Settings| {
        c.h_condition * epsilon(s.scalar) <= finish_accuracy(s.scalar)
    };
    let first = condense(&problem);
    let radius = crate::riccati::spectral_radius(&problem.a);
    let unstable = radius > 1.0 + UNSTABLE_MARGIN;
    let needs_cure = first
        .as_ref()
        .map_or(true, |c| unstable && c.h_condition > UNSTABLE_CONDITION)
        || first
            .as_ref()
            .map_or(true, |c| !finishes(c, &problem.settings));
    let cure = (needs_cure && !problem.settings.feedback_chosen)
        .then(|| with_lqr(&problem))
        .flatten();
    let (problem, condensed, open_loop, cured_from) = match (first, cure) {
        // Kept where the finish takes it and it is better conditioned, or where nothing else
        // has an H at all.
        (first, Some((cured, c)))
            if first.as_ref().map_or(true, |o| {
                finishes(&c, &cured.settings) && c.h_condition < o.h_condition
            }) =>
        {
            let condition = first.as_ref().map_or(f64::INFINITY, |o| o.h_condition);
            (cured, c, first.ok(), Some(Cure { condition, radius }))
        }
        (first, _) => {
            let c = first?;
            // The QP in the inputs, for the strong convexity, where the file asks for feedback.
            let open_loop = match problem.gain {
                Some(_) => {
                    let mut plain = problem.clone();
                    plain.gain = None;
                    condense(&plain).ok()
                }
                None => Some(c.clone()),
            };
            (problem, c, open_loop, None)
        }
    };
    let conditioning = Conditioning::of(
        &condensed,
        &problem.settings,
        cured_from,
        open_loop.as_ref(),
        &problem.r,
    );
    if conditioning.accuracy > REFUSAL_ACCURACY && !problem.settings.allow_ill_conditioned {
        return Err(refusal(&problem, &condensed, &conditioning));
    }
    Ok((problem, condensed, conditioning))
}

/// `problem` with the LQR gain of `(A, B, Q, R)` as its feedback, and its QP; `None` where the
/// Riccati equation has no stabilising solution or `H` is still not positive definite.
fn with_lqr(problem: &Problem) -> Option<(Problem, Condensed)> {
    let p = crate::riccati::solve_dare(&problem.a, &problem.b, &problem.q, &problem.r).ok()?;
    let gain = crate::riccati::lqr_gain(&problem.a, &problem.b, &problem.r, &p)?;
    let mut cured = problem.clone();
    cured.gain = Some(gain);
    cured.settings.feedback = Feedback::Lqr;
    let condensed = condense(&cured).ok()?;
    Some((cured, condensed))
}

/// Why a QP beyond [`REFUSAL_ACCURACY`] is not generated, at `horizon`, with the cures.
fn refusal(problem: &Problem, condensed: &Condensed, c: &Conditioning) -> Error {
    let s = &problem.settings;
    let name = match s.scalar {
        Scalar::F64 => "f64",
        Scalar::F32 => "f32",
    };
    let mut cures = vec![format!("a shorter horizon than {}", problem.horizon)];
    if s.feedback == Feedback::None {
        cures.push("solver.feedback = \"lqr\" (prestabilised condensing)".into());
    }
    if s.scalar == Scalar::F32 {
        cures.push("scalar = \"f64\"".into());
    }
    problem
        .locations
        .horizon
        .error(format!(
            "cond(H) = {:.3e}: in {name} this QP's answer is resolved only to about {:.0e} \
             (cond(H) times the machine epsilon), so no solver of it can keep what `Solved` \
             promises; use {}, or set solver.allow_ill_conditioned = true to generate it anyway",
            condensed.h_condition,
            c.accuracy,
            cures.join(" or ")
        ))
        .into()
}
