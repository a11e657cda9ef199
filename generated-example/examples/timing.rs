//! Time per solve and per iteration of the generated quadcopter solver at N = 10, 20, 30, 40.
//!
//! The protocol of PERFORMANCE.md: closed loop on the linear model, 50 steps from x0 = 0 and
//! from 20 seeded random states (roll, pitch, yaw in ±0.2, x and y in ±1, z in ±0.5, rates 0),
//! 1050 QPs per horizon; only the `solve` call is timed. Run with
//! `cargo run --release -p generated-example --example timing`.

use std::time::Instant;

mod common;

use common::starts;

mod n10 {
    mpcgen_macros::mpc_solver!("quad.toml");
}
mod n20 {
    mpcgen_macros::mpc_solver!("quad_n20.toml");
}
mod n30 {
    mpcgen_macros::mpc_solver!("quad_n30.toml");
}
mod n40 {
    mpcgen_macros::mpc_solver!("quad_n40.toml");
}

const STEPS: usize = 50;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

macro_rules! run {
    ($m:ident, $warm:expr) => {{
        let mut times = Vec::new();
        let mut iterations = Vec::new();
        let mut unsolved = 0;
        for x0 in starts() {
            let mut solver = $m::Solver::new();
            solver.settings_mut().warm_start = $warm;
            let mut x = x0;
            for _ in 0..STEPS {
                let t = Instant::now();
                let info = solver.solve(&x).expect("finite state");
                times.push(t.elapsed().as_secs_f64() * 1e6);
                iterations.push(info.iterations as f64);
                if info.status != $m::Status::Solved {
                    unsolved += 1;
                }
                x = $m::predict(&x, &solver.first_input());
            }
        }
        let per_iter: f64 = times.iter().sum::<f64>() / iterations.iter().sum::<f64>();
        times.sort_by(f64::total_cmp);
        iterations.sort_by(f64::total_cmp);
        println!(
            "| {:3} | {:5} | {:8.2} | {:8.2} | {:8.2} | {:5.0} | {:5.0} | {:4.0} | {:8.3} | {:6} | {} |",
            $m::HORIZON,
            if $warm { "warm" } else { "cold" },
            percentile(&times, 0.5),
            percentile(&times, 0.95),
            times[times.len() - 1],
            percentile(&iterations, 0.5),
            percentile(&iterations, 0.95),
            iterations[iterations.len() - 1],
            per_iter,
            $m::MACS_PER_ITERATION,
            unsolved,
        );
    }};
}

fn main() {
    println!(
        "| N | start | median µs | p95 µs | max µs | median it | p95 it | max it | µs/iter | MACs/iter | unsolved |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // One untimed pass first, so page faults on the tables are not counted.
    run!(n10, false);
    run!(n10, false);
    run!(n10, true);
    run!(n20, false);
    run!(n20, true);
    run!(n30, false);
    run!(n30, true);
    run!(n40, false);
    run!(n40, true);
}
