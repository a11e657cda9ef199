// A solver from inline TOML, with every item of the API contract used.
mod di {
    mpcgen_macros::mpc_solver!(inline = r#"
        horizon = 4
        [model]
        A = [[1.0, 0.1], [0.0, 1.0]]
        B = [[0.005], [0.1]]
        [cost]
        Q = [1.0, 0.1]
        R = [0.01]
        [constraints]
        u_min = [-2.0]
        u_max = [2.0]
    "#);
}

fn main() {
    use di::*;
    let _: [Real; RUNGS] = RHO_LADDER;
    let mut solver = Solver::new();
    let settings: &mut Settings = solver.settings_mut();
    settings.warm_start = true;
    solver.set_state_reference(&[1.0, 0.0]);
    solver.set_input_reference(&[0.0]);
    let info: Info = solver.solve(&[0.0; NX]).unwrap();
    assert_eq!(info.status, Status::Solved);
    let _: &[[Real; NU]; HORIZON] = solver.inputs();
    assert!(solver.first_input()[0] > 0.0);
    assert_eq!(solver.solve(&[f64::NAN, 0.0]), Err(SolveError::NonFiniteState));
}
