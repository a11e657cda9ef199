// The generated code needs nothing but `core`: it builds in a `#![no_std]` crate, where no
// `std` item (Vec, Box, String, f64::sqrt, ...) is in scope. `std` is linked only so that
// trybuild can run `main`.
#![no_std]
extern crate std;

mod osc {
    mpcgen_macros::mpc_solver!(inline = r#"
        horizon = 3
        [model]
        A = [[0.995, 0.0998], [-0.0998, 0.985]]
        B = [[0.005], [0.0998]]
        [cost]
        Q = [1.0, 1.0]
        R = [0.1]
        [constraints]
        x_min = [-0.5, -0.8]
        x_max = [0.5, 0.8]
        [solver]
        scalar = "f32"
    "#);
}

fn main() {
    let mut solver = osc::Solver::new();
    let info = solver.solve(&[0.3, 0.0]).unwrap();
    assert_eq!(info.status, osc::Status::Solved);
}
