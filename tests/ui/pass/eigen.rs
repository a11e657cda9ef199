// A solver with the eigenbasis back end: no ladder, a continuous rho within its range.
mod di {
    mpcgen_macros::mpc_solver!(inline = r#"
        horizon = 6
        [model]
        A = [[1.0, 0.1], [0.0, 1.0]]
        B = [[0.005], [0.1]]
        [cost]
        Q = [1.0, 0.1]
        R = [0.01]
        [constraints]
        x_min = [-inf, -1.0]
        x_max = [inf, 1.0]
        u_min = [-2.0]
        u_max = [2.0]
        [solver]
        kkt = "eigen"
        rho = 5000.0
    "#);
}

fn main() {
    use di::*;
    let (lo, hi): (Real, Real) = (RHO_MIN, RHO_MAX);
    assert!(lo <= 5000.0 && 5000.0 <= hi);
    let mut solver = Solver::new();
    let info: Info = solver.solve(&[0.5, 0.2]).unwrap();
    assert_eq!(info.status, Status::Solved);
    assert!(lo <= info.rho && info.rho <= hi);
    assert_eq!(core::mem::size_of::<Solver>(), SOLVER_BYTES);
}
