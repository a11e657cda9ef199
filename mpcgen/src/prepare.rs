//! Stages 1 to 4 in a row: the problem file parsed, checked, condensed and its ladder
//! precomputed, which is all the emitter reads.

use crate::condense::Condensed;
use crate::conditioning::{self, Conditioning};
use crate::error::Error;
use crate::ladder::{self, Ladder};
use crate::spec;
use crate::validate::{self, Problem};

/// A problem carried through every offline stage: what the emitter consumes.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The validated problem.
    pub problem: Problem,
    /// Its condensed QP.
    pub condensed: Condensed,
    /// What the scalar type resolves of that QP.
    pub conditioning: Conditioning,
    /// The rho ladder with its factors.
    pub ladder: Ladder,
}

/// Parses, validates, condenses and precomputes the ladder for the TOML text `source`;
/// `file` is the name errors are reported under.
pub fn prepare(source: &str, file: &str) -> Result<Prepared, Error> {
    let spec = spec::parse(source, file)?;
    let problem = validate::validate(&spec, source, file)?;
    let (problem, condensed, conditioning) = conditioning::condition(problem)?;
    let ladder = ladder::build(&problem, &condensed, &conditioning)?;
    Ok(Prepared {
        problem,
        condensed,
        conditioning,
        ladder,
    })
}
