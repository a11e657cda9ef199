mod m {
    mpcgen_macros::mpc_solver!(quad_toml);
}

fn main() {}
