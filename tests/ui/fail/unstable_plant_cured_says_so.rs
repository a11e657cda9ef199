// The same plant with `solver.feedback` unset: mpcgen condenses it with `feedback = "lqr"`
// and says so as a compile-time warning at the macro's argument, which `deny(deprecated)`
// turns into this error.
#![deny(deprecated)]

mod m {
    mpcgen_macros::mpc_solver!(inline = r#"
horizon = 45
[model]
A = [[1.5]]
B = [[1.0]]
[cost]
Q = [1.0]
R = [1.0]
[constraints]
u_min = [-1.0]
u_max = [1.0]
x_min = [-5.0]
x_max = [5.0]
"#);
}

fn main() {}
