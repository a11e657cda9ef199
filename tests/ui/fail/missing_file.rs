mod m {
    mpcgen_macros::mpc_solver!("no_such_problem.toml");
}

fn main() {}
