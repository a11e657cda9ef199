//! At the defaults the first input, the one a controller applies, is the exact QP solution
//! along closed-loop trajectories (the exact finish), cold and warm started; without the finish
//! it is close to it (eps_abs = 1e-4 is mpcgen's default for this, see BENCHMARKS.md).

use mpcgen_tests::{Accuracy, ClarabelQp, Lcg, quadcopter_state};

use crate::solvers::quad_n10 as quad10;
use crate::solvers::quad_n40 as quad40;

const X_REF: [f64; 12] = mpcgen_tests::QUADCOPTER_X_REF;
/// What ADMM alone gives at the default tolerances on this problem: a few 1e-3.
const FIRST_INPUT_TOLERANCE: f64 = 5e-3;
/// What a polished answer must meet.
const EXACT: f64 = 1e-6;

macro_rules! closed_loop_accuracy {
    ($name:ident, $module:ident, $file:literal, $warm:expr, $polish:expr) => {
        #[test]
        fn $name() {
            let source =
                std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/", $file)).unwrap();
            let prepared = mpcgen::prepare(&source, $file).unwrap();
            let mut reference = ClarabelQp::new(&prepared, &X_REF, &[0.0; 4], Accuracy::Exact).unwrap();
            let mut rng = Lcg(99);
            let (mut worst, mut polished) = (0.0f64, 0);
            for start in 0..4 {
                let mut x = if start == 0 {
                    [0.0; 12]
                } else {
                    quadcopter_state(&mut rng)
                };
                let mut solver = $module::Solver::new();
                solver.settings_mut().warm_start = $warm;
                solver.settings_mut().polish = $polish;
                for step in 0..15 {
                    let info = solver.solve(&x).unwrap();
                    assert_eq!(info.status, $module::Status::Solved);
                    let u = solver.first_input();
                    let exact = reference.solve(&x).unwrap();
                    let err = (0..4).map(|j| (u[j] - exact[j]).abs()).fold(0.0, f64::max);
                    let tolerance = if info.polished { EXACT } else { FIRST_INPUT_TOLERANCE };
                    assert!(
                        err <= tolerance,
                        "start {start} step {step}: first-input error {err:e}, {info:?}"
                    );
                    polished += usize::from(info.polished);
                    worst = worst.max(err);
                    x = $module::predict(&x, &u);
                }
            }
            eprintln!(
                "{} warm={} polish={}: worst first-input error {worst:e}, {polished} of 60 polished",
                $file, $warm, $polish
            );
            // With the finish on, every answer here is the exact one.
            assert_eq!(polished, if $polish { 60 } else { 0 });
        }
    };
}

closed_loop_accuracy!(
    n10_cold,
    quad10,
    "../generated-example/quad.toml",
    false,
    true
);
closed_loop_accuracy!(
    n10_warm,
    quad10,
    "../generated-example/quad.toml",
    true,
    true
);
closed_loop_accuracy!(
    n10_warm_admm_alone,
    quad10,
    "../generated-example/quad.toml",
    true,
    false
);
closed_loop_accuracy!(
    n40_cold,
    quad40,
    "../generated-example/quad_n40.toml",
    false,
    true
);
closed_loop_accuracy!(
    n40_warm,
    quad40,
    "../generated-example/quad_n40.toml",
    true,
    true
);
closed_loop_accuracy!(
    n40_warm_admm_alone,
    quad40,
    "../generated-example/quad_n40.toml",
    true,
    false
);
