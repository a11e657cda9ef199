//! The build-script route (`build.rs`, `mpcgen::Builder`) gives the solver the macro gives:
//! the same closed loop, bit for bit.

mod built {
    include!(concat!(env!("OUT_DIR"), "/quad_built.rs"));
}

use generated_example::quad;

#[test]
fn the_built_solver_is_the_macro_solver() {
    let (mut a, mut b) = (built::Solver::new(), quad::Solver::new());
    a.settings_mut().warm_start = true;
    b.settings_mut().warm_start = true;
    let mut x = [0.0; quad::NX];
    x[3..6].copy_from_slice(&[0.5, -0.5, 1.0]);
    for step in 0..20 {
        let (ia, ib) = (a.solve(&x).unwrap(), b.solve(&x).unwrap());
        assert_eq!(
            (
                ia.iterations,
                ia.rho.to_bits(),
                ia.primal_residual.to_bits()
            ),
            (
                ib.iterations,
                ib.rho.to_bits(),
                ib.primal_residual.to_bits()
            ),
            "step {step}"
        );
        let (ua, ub) = (a.inputs().as_flattened(), b.inputs().as_flattened());
        assert!(
            ua.iter().zip(ub).all(|(p, q)| p.to_bits() == q.to_bits()),
            "step {step}"
        );
        x = quad::predict(&x, &b.first_input());
    }
    assert_eq!(built::TABLE_BYTES, quad::TABLE_BYTES);
}
