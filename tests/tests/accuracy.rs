//! With the default tolerances the first input, the one a controller applies, is close to the
//! exact QP solution along closed-loop trajectories (eps_abs = 1e-4 is mpcgen's default for
//! this, see BENCHMARKS.md), cold and warm started.

use mpcgen_tests::{Lcg, quadcopter_state, reference_solution};

mod quad10 {
    mpcgen_macros::mpc_solver!("../generated-example/quad.toml");
}
mod quad40 {
    mpcgen_macros::mpc_solver!("../generated-example/quad_n40.toml");
}

const X_REF: [f64; 12] = mpcgen_tests::QUADCOPTER_X_REF;
/// What a user gets at the default tolerances on this problem: a few 1e-3.
const FIRST_INPUT_TOLERANCE: f64 = 5e-3;

macro_rules! closed_loop_accuracy {
    ($name:ident, $module:ident, $file:literal, $warm:expr) => {
        #[test]
        fn $name() {
            let source =
                std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/", $file)).unwrap();
            let prepared = mpcgen::prepare(&source, $file).unwrap();
            let mut rng = Lcg(99);
            let mut worst = 0.0f64;
            for start in 0..4 {
                let mut x = if start == 0 {
                    [0.0; 12]
                } else {
                    quadcopter_state(&mut rng)
                };
                let mut solver = $module::Solver::new();
                solver.settings_mut().warm_start = $warm;
                for step in 0..15 {
                    solver.solve(&x).unwrap();
                    let u = solver.first_input();
                    let exact = reference_solution(&prepared, &x, &X_REF, &[0.0; 4]).unwrap();
                    let err = (0..4).map(|j| (u[j] - exact[j]).abs()).fold(0.0, f64::max);
                    assert!(
                        err <= FIRST_INPUT_TOLERANCE,
                        "start {start} step {step}: first-input error {err:e}"
                    );
                    worst = worst.max(err);
                    x = $module::predict(&x, &u);
                }
            }
            eprintln!(
                "{} warm={}: worst first-input error {worst:e}",
                $file, $warm
            );
        }
    };
}

closed_loop_accuracy!(n10_cold, quad10, "../generated-example/quad.toml", false);
closed_loop_accuracy!(n10_warm, quad10, "../generated-example/quad.toml", true);
closed_loop_accuracy!(
    n40_cold,
    quad40,
    "../generated-example/quad_n40.toml",
    false
);
closed_loop_accuracy!(n40_warm, quad40, "../generated-example/quad_n40.toml", true);
