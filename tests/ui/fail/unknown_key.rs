mod m {
    mpcgen_macros::mpc_solver!(inline = r#"
horizon = 3
[model]
A = [[1.0]]
B = [[1.0]]
[cost]
Q = [1.0]
R = [1.0]
[solver]
rh0 = 0.7
"#);
}

fn main() {}
