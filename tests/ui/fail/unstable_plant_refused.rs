// An open-loop unstable plant at a horizon whose condensed QP f64 cannot resolve
// (cond(H) eps far above 1e-2), kept in the inputs by `feedback = "none"`: refused at
// `horizon`, with the cures named.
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
[solver]
feedback = "none"
"#);
}

fn main() {}
