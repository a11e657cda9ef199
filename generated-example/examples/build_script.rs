//! The third route: the quadcopter solver that `build.rs` wrote into `OUT_DIR` with
//! `mpcgen::Builder`, included as a module. It is the same solver as `mpc_solver!("quad.toml")`
//! (`tests/build_script.rs` checks that, bit for bit); this prints its first few steps.

mod quad {
    include!(concat!(env!("OUT_DIR"), "/quad_built.rs"));
}

fn main() {
    let mut x = [0.0; quad::NX];
    x[3..6].copy_from_slice(&[0.5, -0.5, 1.0]);
    let mut solver = quad::Solver::new();
    println!("step  status          iterations  first input");
    for step in 0..5 {
        let info = solver.solve(&x).expect("the state is finite");
        let u = solver.first_input();
        println!(
            "{step:4}  {:<14}  {:10}  {u:.4?}",
            format!("{:?}", info.status),
            info.iterations
        );
        x = quad::predict(&x, &u);
    }
}
