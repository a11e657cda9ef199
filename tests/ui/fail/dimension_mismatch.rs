mod m {
    mpcgen_macros::mpc_solver!(inline = r#"
horizon = 3
[model]
A = [[1.0, 0.1], [0.0, 1.0]]
B = [[0.005], [0.1], [0.0]]
[cost]
Q = [1.0, 1.0]
R = [1.0]
"#);
}

fn main() {}
