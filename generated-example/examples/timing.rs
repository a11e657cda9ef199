//! Time per solve and per iteration of the generated quadcopter solver at N = 10, 20, 30, 40,
//! and with `feedback = "lqr"` at N = 10 and 40 (f64 at the same eps 1e-4, and f32 at 1e-3):
//! ADMM alone cold (whose time per iteration is the iteration's cost), and with the exact
//! finish (the default) cold and warm.
//!
//! The benchmark's protocol (BENCHMARKS.md): closed loop on the linear model, 50 steps from x0 = 0 and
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
mod n10_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_lqr.toml");
}
mod n40_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_n40_lqr.toml");
}
mod n40_f32_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_n40_f32_lqr.toml");
}

const STEPS: usize = 50;

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

macro_rules! run {
    ($m:ident, $warm:expr, $polish:expr) => {
        run!($m, $warm, $polish, "f64", "none")
    };
    ($m:ident, $warm:expr, $polish:expr, $scalar:expr, $feedback:expr) => {{
        let mut times = Vec::new();
        let mut iterations = Vec::new();
        let mut unsolved = 0;
        for x0 in starts() {
            let mut solver = $m::Solver::new();
            solver.settings_mut().warm_start = $warm;
            solver.settings_mut().polish = $polish;
            let mut x = x0;
            for _ in 0..STEPS {
                let xm = x.map(|v| v as $m::Real);
                let t = Instant::now();
                let info = solver.solve(&xm).expect("finite state");
                times.push(t.elapsed().as_secs_f64() * 1e6);
                iterations.push(info.iterations as f64);
                if info.status != $m::Status::Solved {
                    unsolved += 1;
                }
                // Every file has the same model; the plant runs in f64 whatever the solver's
                // scalar type.
                let u = solver.first_input().map(f64::from);
                x = n40::predict(&x, &u);
            }
        }
        // Polished solves spend time outside the iterations (warm ones often run none).
        let per_iter = if $polish {
            "-".to_owned()
        } else {
            format!("{:.3}", times.iter().sum::<f64>() / iterations.iter().sum::<f64>())
        };
        times.sort_by(f64::total_cmp);
        iterations.sort_by(f64::total_cmp);
        println!(
            "| {:3} | {} | {} | {:5} | {:3} | {:8.2} | {:8.2} | {:8.2} | {:5.0} | {:5.0} | {:4.0} | {:>8} | {:6} | {} |",
            $m::HORIZON,
            $scalar,
            $feedback,
            if $warm { "warm" } else { "cold" },
            if $polish { "on" } else { "off" },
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
        "| N | scalar | feedback | start | polish | median µs | p95 µs | max µs | median it | p95 it | max it | µs/iter | MACs/iter | unsolved |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    // One untimed pass first, so page faults on the tables are not counted.
    run!(n10, false, false);
    macro_rules! rows {
        ($m:ident $(, $scalar:expr, $feedback:expr)?) => {
            run!($m, false, false $(, $scalar, $feedback)?);
            run!($m, false, true $(, $scalar, $feedback)?);
            run!($m, true, true $(, $scalar, $feedback)?);
        };
    }
    rows!(n10);
    rows!(n20);
    rows!(n30);
    rows!(n40);
    rows!(n10_lqr, "f64", "lqr");
    rows!(n40_lqr, "f64", "lqr");
    rows!(n40_f32_lqr, "f32", "lqr");
}
