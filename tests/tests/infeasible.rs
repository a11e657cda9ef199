//! States from which no input sequence can meet the bounds end with
//! `Status::PrimalInfeasible`, and the solver is back to normal on the next feasible state.

mod quad {
    mpcgen_macros::mpc_solver!("../generated-example/quad.toml");
}
mod osc {
    mpcgen_macros::mpc_solver!("fixtures/oscillator.toml");
}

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
                let expected = fresh.solve(&$good).unwrap();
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
// above -1 (z_1 = z_0 + 0.0992 dz_0 + 0.0106 sum(u) <= -0.99 - 0.496 + 0.102). (At 2 m/s the
// certificate needs about 2600 iterations at the default eps_prim_inf: a barely infeasible
// problem takes longer to prove so.)
infeasible_then_feasible!(
    quadcopter_falling_through_the_floor,
    quad,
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
