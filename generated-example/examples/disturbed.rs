//! The controller on a plant that is not its model: the quadcopter's linear dynamics with an
//! unmodelled input disturbance (a thrust loss of 0.3 on rotor 1 from step 20, plus uniform
//! noise of ±0.05 on every rotor), a downdraft at step 60 that adds -10 m/s to the vertical
//! speed (no thrust can then keep z >= -1 at the next steps), and measurement noise (uniform,
//! ±0.01 on angles and positions, ±0.05 on rates). It flies the landing of the main example
//! from 20 seeded starts, once with the altitude bound hard (`quad.toml`) and once with it soft
//! (`soft/quad_soft_altitude.toml`), and reports how often a solve was infeasible or
//! unfinished, and how far the *true* states went past their bounds (the controller can only
//! keep the bounds it can see).
//!
//! `cargo run --release -p generated-example --example disturbed`

mod common;

use common::Lcg;

use generated_example::quad;

mod soft {
    mpcgen_macros::mpc_solver!("soft/quad_soft_altitude.toml");
}

const NX: usize = quad::NX;
const ANGLE_MAX: f64 = core::f64::consts::PI / 6.0;
const Z_MIN: f64 = -1.0;
const STEPS: usize = 100;

/// What the flights of one controller came to.
#[derive(Default)]
struct Flights {
    solved: usize,
    infeasible: usize,
    unfinished: usize,
    /// Worst excess of the true attitude over its bounds.
    attitude_excess: f64,
    /// Worst depth of the true altitude below z = -1.
    altitude_excess: f64,
    final_distance: f64,
}

/// Flies the 20 disturbed landings with module `$m`'s solver (same seeds, so the same noise
/// for both controllers until their inputs differ).
macro_rules! fly {
    ($m:ident) => {{
        let mut rng = Lcg(7);
        let mut out = Flights::default();
        for _ in 0..20 {
            let mut x: [f64; NX] = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            x[3] += rng.uniform(-0.5, 0.5);
            x[4] += rng.uniform(-0.5, 0.5);
            let mut solver = $m::Solver::new();
            solver.settings_mut().warm_start = true;
            for k in 0..STEPS {
                let mut measured = x;
                for (i, m) in measured.iter_mut().enumerate() {
                    let amplitude = if i < 6 { 0.01 } else { 0.05 };
                    *m += rng.uniform(-amplitude, amplitude);
                }
                match solver.solve(&measured).expect("finite measurement").status {
                    $m::Status::Solved => out.solved += 1,
                    $m::Status::PrimalInfeasible => out.infeasible += 1,
                    _ => out.unfinished += 1,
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
                let attitude = (x[0].abs() - ANGLE_MAX).max(x[1].abs() - ANGLE_MAX);
                out.attitude_excess = out.attitude_excess.max(attitude);
                out.altitude_excess = out.altitude_excess.max(Z_MIN - x[5]);
            }
            let target = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
            let d = x
                .iter()
                .zip(&target)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            out.final_distance = out.final_distance.max(d);
        }
        out
    }};
}

fn main() {
    let hard = fly!(quad);
    let soft = fly!(soft);
    let row = |label: &str, f: &dyn Fn(&Flights) -> String| {
        println!("{label:<34}{:>14}{:>14}", f(&hard), f(&soft));
    };
    println!("{:<34}{:>14}{:>14}", "altitude bound", "hard", "soft");
    row("solves", &|f| {
        (f.solved + f.infeasible + f.unfinished).to_string()
    });
    row("solved", &|f| f.solved.to_string());
    row("proved infeasible", &|f| f.infeasible.to_string());
    row("unfinished (max_iter)", &|f| f.unfinished.to_string());
    row("worst true attitude excess (rad)", &|f| {
        format!("{:.2e}", f.attitude_excess)
    });
    row("worst true altitude excess (m)", &|f| {
        format!("{:.3}", f.altitude_excess)
    });
    row("worst final distance to x_ref", &|f| {
        format!("{:.3}", f.final_distance)
    });
    println!("(positive excess = violated; the thrust loss is not modelled)");
}
