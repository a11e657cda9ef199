//! The README's main command: the generated quadcopter controller in closed loop.
//!
//! Landing scenario: the quadcopter hovers level at x = 0.5 m, y = -0.5 m, 1 m above the
//! landing point (z = 1), at rest. The reference of `quad.toml` is the landing point with a yaw
//! of 1 rad. The plant is the controller's own linear model (`quad::predict`), 100 steps of
//! 0.1 s; each step solves the MPC problem from the measured state and applies the first
//! input, and says what answered: the exact finish on the previous step's active set shifted
//! by one stage, the finish after repairing that guess, or ADMM iterations (then the finish on
//! ADMM's guess, or ADMM alone).

use generated_example::quad::{self, NX, Solver};

/// Bounds from quad.toml, to check the closed loop against (the solver has its own copy).
const ANGLE_MAX: f64 = core::f64::consts::PI / 6.0;
const Z_MIN: f64 = -1.0;
const U_MIN: f64 = -0.9916;
const U_MAX: f64 = 2.4084;
/// The yaw reference of quad.toml.
const X_REF: [f64; NX] = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
const STEPS: usize = 100;

fn main() {
    let mut x: [f64; NX] = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut solver = Solver::new();
    solver.settings_mut().warm_start = true;
    let (mut total_iterations, mut unsolved) = (0u64, 0usize);
    // Steps answered by the finish on its first guess, after repairs, after ADMM, by ADMM.
    let mut answered = [0usize; 4];
    let mut most_repairs = 0;
    // A bound can be missed by at most the primal residual ||C U - z|| (z lies in the box),
    // so each step's violations are measured against that step's residual.
    let (mut worst_input, mut worst_state, mut excess) = (0.0f64, 0.0f64, 0.0f64);
    println!(" step   u1        u2        u3        u4        z        answered by");
    for k in 0..STEPS {
        let info = match solver.solve(&x) {
            Ok(info) => info,
            Err(e) => {
                eprintln!("step {k}: solve refused: {e}");
                std::process::exit(1);
            }
        };
        if info.status != quad::Status::Solved {
            unsolved += 1;
        }
        total_iterations += u64::from(info.iterations);
        let u = solver.first_input();
        let mut step_worst = 0.0f64;
        for &ui in &u {
            step_worst = step_worst.max(U_MIN - ui).max(ui - U_MAX);
        }
        let (kind, by) = if !info.polished {
            (
                3,
                format!("ADMM, {} iterations ({:?})", info.iterations, info.status),
            )
        } else if info.iterations > 0 {
            (
                2,
                format!("ADMM, {} iterations, then the finish", info.iterations),
            )
        } else if info.repairs > 0 {
            (1, format!("the finish, after {} repairs", info.repairs))
        } else {
            (0, "the finish, on the shifted set".to_owned())
        };
        answered[kind] += 1;
        most_repairs = most_repairs.max(info.repairs);
        println!(
            "{k:5} {} {:7.4}  {by}",
            u.iter().map(|v| format!("{v:9.5}")).collect::<String>(),
            x[5]
        );
        worst_input = worst_input.max(step_worst);
        x = quad::predict(&x, &u);
        let state_worst = (x[0].abs() - ANGLE_MAX)
            .max(x[1].abs() - ANGLE_MAX)
            .max(Z_MIN - x[5]);
        worst_state = worst_state.max(state_worst);
        excess = excess.max(step_worst.max(state_worst) - info.primal_residual);
    }
    let distance = x
        .iter()
        .zip(&X_REF)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    println!();
    println!("steps                     {STEPS} ({unsolved} not solved to tolerance)");
    println!(
        "answered by the finish    {} on the shifted set, {} after repairs (at most {most_repairs})",
        answered[0], answered[1]
    );
    println!(
        "answered after ADMM       {} with the finish, {} by ADMM alone",
        answered[2], answered[3]
    );
    println!("ADMM iterations, in all   {total_iterations}");
    println!("final distance to x_ref   {distance:.3e}");
    println!(
        "worst input bound excess  {:.1e} (positive = violated)",
        worst_input
    );
    println!(
        "worst state bound excess  {:.1e} (positive = violated)",
        worst_state
    );
    println!(
        "every bound held          {} (to within each step's primal residual)",
        if excess <= 1e-12 { "yes" } else { "NO" }
    );
    if excess > 1e-12 {
        std::process::exit(1);
    }
}
