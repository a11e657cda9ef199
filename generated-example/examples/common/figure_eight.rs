//! The figure-eight flight, shared by the `figure_eight` example (which prints it) and the
//! benchmark crate's `figure_eight` program (which draws it): the quadcopter of
//! `tracking/quad_figure_eight.toml` follows `x = 1.5 sin(w t)`, `y = 0.75 sin(2 w t)` at
//! altitude 0 with a period of 12 s, the reference moving along the whole horizon, the rotor
//! thrusts limited to changes of 0.3 per step.

mod solver {
    mpcgen_macros::mpc_solver!("../generated-example/tracking/quad_figure_eight.toml");
}

/// Steps of 0.1 s: two laps.
pub const STEPS: usize = 240;
const DT: f64 = 0.1;
const OMEGA: f64 = 2.0 * core::f64::consts::PI / 12.0;

/// The reference state at time `t`: position and velocity on the eight, level, yaw 0.
fn reference(t: f64) -> [f64; 12] {
    let (s1, c1) = (OMEGA * t).sin_cos();
    let (s2, c2) = (2.0 * OMEGA * t).sin_cos();
    let mut x = [0.0; 12];
    x[3] = 1.5 * s1;
    x[4] = 0.75 * s2;
    x[9] = 1.5 * OMEGA * c1;
    x[10] = 1.5 * OMEGA * c2;
    x
}

/// What the flight did.
pub struct Flight {
    /// The (x, y) position at each step, from the start.
    #[allow(
        dead_code,
        reason = "the drawing reads them, the printing example does not"
    )]
    pub position: Vec<[f64; 2]>,
    /// The reference (x, y) at each step.
    #[allow(
        dead_code,
        reason = "the drawing reads them, the printing example does not"
    )]
    pub reference: Vec<[f64; 2]>,
    /// The largest change of a rotor thrust between two steps (the limit is 0.3).
    pub worst_rate: f64,
    /// Root mean square and largest distance to the reference position over the second lap.
    pub rms_error: f64,
    /// See `rms_error`.
    pub max_error: f64,
    /// Solves that did not end `Solved`.
    pub unsolved: usize,
    /// Iterations in all.
    pub iterations: u64,
}

/// Flies two laps from hover at the start of the eight.
pub fn fly() -> Flight {
    let mut s = solver::Solver::new();
    let mut x = [0.0; 12];
    let (mut position, mut target) = (Vec::new(), Vec::new());
    let (mut worst_rate, mut before) = (0.0f64, [0.0; 4]);
    let (mut sum, mut max_error, mut unsolved, mut iterations) = (0.0, 0.0f64, 0, 0u64);
    for k in 0..STEPS {
        let t = k as f64 * DT;
        // Stage j of the horizon is x_(j+1), one step further along the eight.
        let trajectory: [[f64; 12]; solver::HORIZON] =
            core::array::from_fn(|j| reference(t + (j + 1) as f64 * DT));
        s.set_state_reference_trajectory(&trajectory);
        let info = s.solve(&x).expect("finite state");
        unsolved += usize::from(info.status != solver::Status::Solved);
        iterations += u64::from(info.iterations);
        let u = s.first_input();
        for j in 0..4 {
            worst_rate = worst_rate.max((u[j] - before[j]).abs());
        }
        before = u;
        x = solver::predict(&x, &u);
        let r = reference(t + DT);
        let error = ((x[3] - r[3]).powi(2) + (x[4] - r[4]).powi(2)).sqrt();
        if k >= STEPS / 2 {
            sum += error * error;
            max_error = max_error.max(error);
        }
        position.push([x[3], x[4]]);
        target.push([r[3], r[4]]);
    }
    Flight {
        position,
        reference: target,
        worst_rate,
        rms_error: (sum / (STEPS / 2) as f64).sqrt(),
        max_error,
        unsolved,
        iterations,
    }
}
