//! The two KKT back ends agree on every fixture: each valid fixture is compiled with
//! `kkt = "ladder"` and `kkt = "eigen"` (by `build.rs`), both solve the same seeded states at
//! tight tolerances: both end with the same status (a random state of a fixture may be
//! infeasible, which both must prove), and where they solve, their first inputs must match.

use mpcgen_tests::Lcg;

use mpcgen_test_solvers::pairs::PAIRS;

const STATES: usize = 10;

#[test]
fn both_back_ends_give_the_same_answer_on_every_fixture() {
    assert_eq!(PAIRS.len(), mpcgen_tests::fixture_names().len());
    let (mut worst, mut compared) = (0.0f64, 0);
    let mut others = std::collections::BTreeMap::new();
    for pair in PAIRS {
        let mut rng = Lcg(17);
        // f32 resolves the QP to about its polish tolerance; f64 to far below these.
        let (eps, tol) = if pair.f32 { (1e-4, 2e-3) } else { (1e-8, 1e-6) };
        for trial in 0..STATES {
            let x0: Vec<f64> = (0..pair.nx).map(|_| rng.uniform(-0.8, 0.8)).collect();
            let ((by_ladder, by_eigen), ladder, eigen) =
                (pair.solve)(&x0, eps).expect("a finite state");
            assert_eq!(by_ladder, by_eigen, "{} trial {trial}", pair.name);
            if by_ladder != "Solved" {
                *others.entry(by_ladder).or_insert(0) += 1;
                continue;
            }
            compared += 1;
            for (a, b) in ladder.iter().zip(&eigen) {
                let gap = (a - b).abs() / (1.0 + a.abs());
                assert!(
                    gap <= tol,
                    "{} trial {trial}: ladder {ladder:?} against eigen {eigen:?}",
                    pair.name
                );
                worst = worst.max(gap);
            }
        }
    }
    // Most of the states are feasible: the comparison is not vacuous.
    assert!(compared >= PAIRS.len() * STATES / 2, "{compared} compared");
    eprintln!(
        "{} fixtures, {STATES} states each, {compared} solved by both (the others, the same by \
         both: {others:?}): largest first-input gap {worst:e}",
        PAIRS.len()
    );
}

use crate::solvers::quad_n10_f32 as f32_n10;
use crate::solvers::quad_n40 as ladder_n40;
use crate::solvers::quad_n40_eigen as eigen_n40;
use crate::solvers::quad_n40_f32_lqr as ladder_f32_lqr;
use crate::solvers::quad_n40_f32_lqr_eigen as eigen_f32_lqr;

// The memory the eigenbasis is for: the quadcopter at N = 40 in f64 in an eighth of the
// ladder's tables, and in f32 with `feedback = "lqr"` in 128 kB, tables and `Solver` together
// (checked when this file compiles).
const _: () = assert!(eigen_n40::TABLE_BYTES * 8 <= ladder_n40::TABLE_BYTES);
const _: () = assert!(eigen_f32_lqr::TABLE_BYTES + eigen_f32_lqr::SOLVER_BYTES <= 128_000);
// And what f32's default back end is for: the quadcopter at N = 10 as its file says it (no
// `kkt`, the finish's default room for every active set) in a 64 kB part, tables and `Solver`
// together.
const _: () = assert!(f32_n10::TABLE_BYTES + f32_n10::SOLVER_BYTES <= 64 * 1024);

/// The byte counts those checks rest on are the real sizes.
#[test]
fn the_eigenbasis_solvers_are_the_size_they_say() {
    assert_eq!(
        core::mem::size_of::<eigen_n40::Solver>(),
        eigen_n40::SOLVER_BYTES
    );
    assert_eq!(
        core::mem::size_of::<eigen_f32_lqr::Solver>(),
        eigen_f32_lqr::SOLVER_BYTES
    );
    assert_eq!(
        core::mem::size_of::<ladder_n40::Solver>(),
        ladder_n40::SOLVER_BYTES
    );
    assert_eq!(
        core::mem::size_of::<f32_n10::Solver>(),
        f32_n10::SOLVER_BYTES
    );
}

/// In f32 with `feedback = "lqr"` at N = 40, along closed loops from seeded states, the
/// eigenbasis's first inputs are as close to the exact (f64) answer as the ladder's.
#[test]
fn in_f32_the_eigenbasis_is_as_accurate_as_the_ladder() {
    let file = "../generated-example/feedback/quad_n40_f32_lqr.toml";
    let source = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../generated-example/feedback/quad_n40_f32_lqr.toml"
    ))
    .unwrap();
    let prepared = mpcgen::prepare(&source, file).unwrap();
    let mut reference = mpcgen_tests::ClarabelQp::new(
        &prepared,
        &mpcgen_tests::QUADCOPTER_X_REF,
        &[0.0; 4],
        mpcgen_tests::Accuracy::Exact,
    )
    .unwrap();
    let mut rng = Lcg(5);
    let (mut worst_ladder, mut worst_eigen, mut polished) = (0.0f64, 0.0f64, 0);
    for _ in 0..4 {
        let mut x = mpcgen_tests::quadcopter_state(&mut rng);
        let (mut ladder, mut eigen) = (ladder_f32_lqr::Solver::new(), eigen_f32_lqr::Solver::new());
        for _ in 0..15 {
            let exact = reference.solve(&x).unwrap();
            let x32 = x.map(|v| v as f32);
            let (a, b) = (ladder.solve(&x32).unwrap(), eigen.solve(&x32).unwrap());
            assert_eq!(a.status, ladder_f32_lqr::Status::Solved);
            assert_eq!(b.status, eigen_f32_lqr::Status::Solved);
            polished += usize::from(b.polished);
            let error = |u: [f32; 4]| {
                (0..4)
                    .map(|j| (f64::from(u[j]) - exact[j]).abs())
                    .fold(0.0, f64::max)
            };
            worst_ladder = worst_ladder.max(error(ladder.first_input()));
            worst_eigen = worst_eigen.max(error(eigen.first_input()));
            // Both fly the exact plan, so every step is the same QP for both.
            let u: [f64; 4] = core::array::from_fn(|j| exact[j]);
            x = ladder_f32_lqr::predict(&x32, &u.map(|v| v as f32)).map(f64::from);
        }
    }
    eprintln!(
        "f32, lqr, N = 40: worst first-input error {worst_ladder:e} (ladder), {worst_eigen:e} \
         (eigen), {polished} of 60 polished by the eigenbasis"
    );
    assert_eq!(polished, 60);
    assert!(
        worst_eigen <= 2.0 * worst_ladder,
        "{worst_eigen:e} against {worst_ladder:e}"
    );
}
