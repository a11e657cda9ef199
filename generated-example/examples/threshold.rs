//! Time per iteration on double integrators with 3 to 24 variables, the measurement behind
//! `mpcgen::emit::UNROLL_MAX_VARIABLES` (straight-line triangular solves up to that size,
//! loops over packed tables above it). To compare both forms, rebuild with the constant set
//! to 0 and to 100: `cargo run --release -p generated-example --example threshold`.

use std::time::Instant;
mod d3 {
    mpcgen_macros::mpc_solver!("threshold/di_3.toml");
}
mod d6 {
    mpcgen_macros::mpc_solver!("threshold/di_6.toml");
}
mod d12 {
    mpcgen_macros::mpc_solver!("threshold/di_12.toml");
}
mod d16 {
    mpcgen_macros::mpc_solver!("threshold/di_16.toml");
}
mod d24 {
    mpcgen_macros::mpc_solver!("threshold/di_24.toml");
}
/// 20,000 solves from states on a grid, by ADMM alone (the exact finish answers most of them
/// without an iteration, which would leave nothing to time); prints ns per iteration and per
/// solve.
macro_rules! run {
    ($m:ident) => {{
        let mut s = $m::Solver::new();
        s.settings_mut().polish = false;
        let mut iters = 0u64;
        let t = Instant::now();
        for k in 0..20000 {
            let x0 = [((k % 17) as f64) * 0.2 - 1.6, ((k % 7) as f64) * 0.2 - 0.6];
            iters += s.solve(&x0).unwrap().iterations as u64;
        }
        let e = t.elapsed().as_secs_f64() * 1e9;
        println!(
            "n={:3} ns/iter {:8.1}  ns/solve {:8.1}  iterations {iters}",
            $m::NV,
            e / iters.max(1) as f64,
            e / 20000.0
        );
    }};
}
fn main() {
    run!(d3);
    run!(d6);
    run!(d12);
    run!(d16);
    run!(d24);
}
