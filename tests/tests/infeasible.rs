//! States from which no input sequence can meet the bounds end with
//! `Status::PrimalInfeasible`, feasible ones never do, and the solver is back to normal on the
//! next feasible state.

use mpcgen_tests::{Accuracy, ClarabelQp};

use crate::solvers::oscillator as osc;
use crate::solvers::quad_n10 as quad;
use crate::solvers::quad_n10_lqr as quad_lqr;

macro_rules! infeasible_then_feasible {
    ($test:ident, $m:ident, $bad:expr, $good:expr) => {
        #[test]
        fn $test() {
            for warm in [false, true] {
                let mut solver = $m::Solver::new();
                solver.settings_mut().warm_start = warm;
                let first = solver.solve(&$good).unwrap();
                assert_eq!(first.status, $m::Status::Solved);
                let info = solver.solve(&$bad).unwrap();
                assert_eq!(info.status, $m::Status::PrimalInfeasible, "{info:?}");
                assert!(info.iterations < solver.settings_mut().max_iter);
                assert!(solver.inputs().as_flattened().iter().all(|u| u.is_finite()));
                // Afterwards the solver behaves like a fresh one (a cold start, the initial rung).
                let after = solver.solve(&$good).unwrap();
                let mut fresh = $m::Solver::new();
                fresh.settings_mut().warm_start = warm;
                let mut expected = fresh.solve(&$good).unwrap();
                // The same answer by the same steps; the finish's columns kept from the
                // solves before only make it cheaper.
                expected.finish_work = after.finish_work;
                assert_eq!(after, expected);
                assert_eq!(solver.inputs(), fresh.inputs());
                eprintln!(
                    "{}: infeasible after {} iterations (warm start {warm})",
                    stringify!($test),
                    info.iterations
                );
            }
        }
    };
}

// 1 cm above the altitude bound z >= -1, falling at 5 m/s: even full thrust cannot keep z_1
// above -1 (z_1 = z_0 + 0.0992 dz_0 + 0.0106 sum(u) <= -0.99 - 0.496 + 0.102).
infeasible_then_feasible!(
    quadcopter_falling_through_the_floor,
    quad,
    [
        0.0, 0.0, 0.0, 0.0, 0.0, -0.99, 0.0, 0.0, 0.0, 0.0, 0.0, -5.0
    ],
    [0.1, -0.1, 0.0, 0.5, 0.5, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
);

// The same state for the solver condensed in v (u_k = u_ref - K (x_k - x_ref) + v_k): the certificate is about
// the constraint rows, which do not change with the decision variable.
infeasible_then_feasible!(
    prestabilised_quadcopter_falling_through_the_floor,
    quad_lqr,
    [
        0.0, 0.0, 0.0, 0.0, 0.0, -0.99, 0.0, 0.0, 0.0, 0.0, 0.0, -5.0
    ],
    [0.1, -0.1, 0.0, 0.5, 0.5, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
);

// Near the position bound 0.5 at full speed: x_1 = 0.995 * 0.45 + 0.0998 * 0.8 + 0.005 u
// >= 0.5226 for |u| <= 1.
infeasible_then_feasible!(
    oscillator_past_its_position_bound,
    osc,
    [0.45, 0.8],
    [0.2, -0.3]
);

/// 1 cm above the floor, falling at `speed`: feasible down to about 1.13 m/s, where full
/// thrust stops keeping z_1 above -1.
fn falling(speed: f64) -> [f64; 12] {
    let mut x = [0.0; 12];
    x[5] = -0.99;
    x[11] = -speed;
    x
}

/// Both certificates are sound and the box one is quick: across the edge of feasibility the
/// solver's verdict is Clarabel's, and an infeasible state is proved so at the first check (at
/// the second within 2 mm of the edge).
macro_rules! verdict_matches_clarabel {
    ($test:ident, $m:ident, $file:literal) => {
        #[test]
        fn $test() {
            let source =
                std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/", $file)).unwrap();
            let p = mpcgen::prepare(&source, $file).unwrap();
            let x_ref: Vec<f64> = p.problem.x_ref.iter().copied().collect();
            let mut clarabel = ClarabelQp::new(&p, &x_ref, &[0.0; 4], Accuracy::Default).unwrap();
            let (mut feasible, mut infeasible) = (0, 0);
            for i in 0..40 {
                let x0 = falling(1.0 + 0.0125 * f64::from(i));
                // Too close to the edge for either solver to be asked for a verdict.
                let margin = $m::predict(&x0, &[2.4084; 4])[5] + 1.0;
                if margin.abs() < 1e-3 {
                    continue;
                }
                let truth = clarabel.feasible(&x0).expect("Clarabel gave a verdict");
                assert_eq!(truth, margin > 0.0, "x0 {x0:?}");
                let mut solver = $m::Solver::new();
                solver.settings_mut().max_iter = 20_000;
                let info = solver.solve(&x0).unwrap();
                if truth {
                    assert_eq!(info.status, $m::Status::Solved, "x0 {x0:?}: {info:?}");
                    feasible += 1;
                } else {
                    assert_eq!(
                        info.status,
                        $m::Status::PrimalInfeasible,
                        "x0 {x0:?}: {info:?}"
                    );
                    // At the first check (10 iterations); within 2 mm of the edge (1.15 m/s,
                    // where full thrust leaves z_1 2.0 mm below the floor), at the second.
                    let checks = if margin < -2e-3 { 10 } else { 20 };
                    assert!(info.iterations <= checks, "x0 {x0:?}: {info:?}");
                    infeasible += 1;
                }
            }
            assert!(
                feasible >= 5 && infeasible >= 5,
                "{feasible} feasible, {infeasible} infeasible"
            );
        }
    };
}

verdict_matches_clarabel!(
    quadcopter_verdicts_match_clarabel,
    quad,
    "../generated-example/quad.toml"
);
verdict_matches_clarabel!(
    prestabilised_quadcopter_verdicts_match_clarabel,
    quad_lqr,
    "../generated-example/feedback/quad_lqr.toml"
);
