//! The generated solver against an interior-point reference (Clarabel) on the same condensed
//! QP: the paper's quadcopter at N = 10 and N = 40 from seeded random states, with either KKT
//! back end.

use mpcgen_tests::{Accuracy, ClarabelQp, Lcg, bound_violation, objective, quadcopter_state};
use nalgebra::DVector;

use crate::solvers::quad_n10 as quad10;
use crate::solvers::quad_n40 as quad40;
use crate::solvers::quad_n40_lqr as quad40_lqr;

use crate::solvers::quad_n10_eigen as quad10_eigen;
use crate::solvers::quad_n40_eigen as quad40_eigen;

const X_REF: [f64; 12] = mpcgen_tests::QUADCOPTER_X_REF;
const U_REF: [f64; 4] = [0.0; 4];
const STATES: usize = 20;

macro_rules! compare_with_clarabel {
    ($name:ident, $module:ident, $file:literal) => {
        #[test]
        fn $name() {
            let source = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/", $file)).unwrap();
            let prepared = mpcgen::prepare(&source, $file).unwrap();
            let mut clarabel = ClarabelQp::new(&prepared, &X_REF, &U_REF, Accuracy::Exact).unwrap();
            let mut rng = Lcg(2024);
            let mut solver = $module::Solver::new();
            let s = solver.settings_mut();
            s.eps_abs = 1e-6;
            s.eps_rel = 1e-6;
            s.max_iter = 20_000;
            let (mut worst_obj, mut worst_viol) = (0.0f64, 0.0f64);
            for trial in 0..STATES {
                let x0 = quadcopter_state(&mut rng);
                let info = solver.solve(&x0).unwrap();
                assert_eq!(info.status, $module::Status::Solved, "trial {trial}: {info:?}");
                let u = DVector::from_column_slice(solver.inputs().as_flattened());
                let reference = DVector::from_column_slice(clarabel.solve(&x0).expect("clarabel failed"));
                let ours = objective(&prepared, &x0, &u, &X_REF, &U_REF);
                let theirs = objective(&prepared, &x0, &reference, &X_REF, &U_REF);
                let rel = (ours - theirs).abs() / theirs.abs().max(1e-12);
                let viol = bound_violation(&prepared, &x0, &u);
                assert!(rel <= 1e-4, "trial {trial}: objective {ours} vs clarabel {theirs} (rel {rel:e})");
                assert!(viol <= 1e-5, "trial {trial}: bound violation {viol:e}");
                worst_obj = worst_obj.max(rel);
                worst_viol = worst_viol.max(viol);
            }
            eprintln!("{}: worst objective rel. error {worst_obj:e}, worst bound violation {worst_viol:e}", $file);
        }
    };
}

compare_with_clarabel!(
    quadcopter_n10_matches_clarabel,
    quad10,
    "../generated-example/quad.toml"
);
compare_with_clarabel!(
    quadcopter_n40_matches_clarabel,
    quad40,
    "../generated-example/quad_n40.toml"
);
compare_with_clarabel!(
    prestabilised_quadcopter_n40_matches_clarabel,
    quad40_lqr,
    "../generated-example/feedback/quad_n40_lqr.toml"
);
compare_with_clarabel!(
    eigenbasis_quadcopter_n10_matches_clarabel,
    quad10_eigen,
    "../generated-example/eigen/quad.toml"
);
compare_with_clarabel!(
    eigenbasis_quadcopter_n40_matches_clarabel,
    quad40_eigen,
    "../generated-example/eigen/quad_n40.toml"
);
