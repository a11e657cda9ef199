mod m {
    mpcgen_macros::mpc_solver!(inline = r#"
horizon = = 3
"#);
}

fn main() {}
