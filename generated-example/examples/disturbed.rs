//! The controller on a plant that is not its model: the quadcopter's linear dynamics with an
//! unmodelled input disturbance (a thrust loss of 0.3 on rotor 1 from step 20, plus uniform
//! noise of ±0.05 on every rotor), a downdraft at step 60 that adds -10 m/s to the vertical
//! speed (no thrust can then keep z >= -1 at the next steps), and measurement noise (uniform,
//! ±0.01 on angles and positions, ±0.05 on rates). It flies the landing of the main example from 20 seeded starts
//! and reports how often a solve was infeasible or unfinished, and how far the *true* states
//! went past their bounds (the controller can only keep the bounds it can see).
//!
//! `cargo run --release -p generated-example --example disturbed`

mod common;

use common::Lcg;

use generated_example::quad::{self, NX, Solver, Status};

const ANGLE_MAX: f64 = core::f64::consts::PI / 6.0;
const Z_MIN: f64 = -1.0;
const STEPS: usize = 100;

fn main() {
    let mut rng = Lcg(7);
    let (mut solved, mut infeasible, mut unfinished) = (0usize, 0usize, 0usize);
    let mut worst_excess = 0.0f64;
    let mut final_distance = 0.0f64;
    for _ in 0..20 {
        let mut x: [f64; NX] = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        x[3] += rng.uniform(-0.5, 0.5);
        x[4] += rng.uniform(-0.5, 0.5);
        let mut solver = Solver::new();
        solver.settings_mut().warm_start = true;
        for k in 0..STEPS {
            let mut measured = x;
            for (i, m) in measured.iter_mut().enumerate() {
                let amplitude = if i < 6 { 0.01 } else { 0.05 };
                *m += rng.uniform(-amplitude, amplitude);
            }
            match solver.solve(&measured).expect("finite measurement").status {
                Status::Solved => solved += 1,
                Status::PrimalInfeasible => infeasible += 1,
                _ => unfinished += 1,
            }
            // Whatever the status, the (projected) first input is applied: it is the
            // solver's best attempt and within the actuator limits.
            let mut u = solver.first_input();
            for uj in &mut u {
                *uj += rng.uniform(-0.05, 0.05);
            }
            if k >= 20 {
                u[0] -= 0.3;
            }
            x = quad::predict(&x, &u);
            if k == 60 {
                x[11] -= 10.0;
            }
            let excess = (x[0].abs() - ANGLE_MAX)
                .max(x[1].abs() - ANGLE_MAX)
                .max(Z_MIN - x[5]);
            worst_excess = worst_excess.max(excess);
        }
        let target = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let d = x
            .iter()
            .zip(&target)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt();
        final_distance = final_distance.max(d);
    }
    println!(
        "solves                       {}",
        solved + infeasible + unfinished
    );
    println!("solved                       {solved}");
    println!("proved infeasible            {infeasible}");
    println!("unfinished (max_iter)        {unfinished}");
    println!("worst true-state bound excess {worst_excess:.2e} (positive = violated)");
    println!("worst final distance to x_ref {final_distance:.3} (the thrust loss is not modelled)");
}
