//! Run-time data (`[runtime]`): references per stage, bounds set at run time, the predicted
//! states. Each setter must give the solver it stands for: a trajectory equal at every stage
//! the solves of a constant reference; bounds set at run time those of a solver generated with
//! them; a moving reference the exact plan of the problem as written. "The same solves" is to
//! the bit where both solvers form `q` and the bounds alike, and to rounding (the same status
//! and iterations, inputs within 1e-12) where one forms them from tables and the other by its
//! passes over the horizon, as a solver with references per stage does.

use mpcgen_tests::Lcg;
use mpcgen_tests::sparse::{self, Data};
use nalgebra::DVector;

use crate::solvers::double_integrator as plain;
use crate::solvers::double_integrator_lqr as plain_lqr;
use crate::solvers::double_integrator_runtime as data;
use mpcgen_test_solvers::runtime::data_lqr;
use mpcgen_test_solvers::runtime::tight;
use mpcgen_test_solvers::runtime::tracking;

/// A closed loop of `steps` warm-started solves from `x0` on the model, with the state
/// reference `x_ref(k)` at step `k`: each step's status, iterations and input bits.
macro_rules! closed_loop {
    ($solver:expr, $m:ident, $x0:expr, $steps:expr, $set:expr) => {{
        let mut solver = $solver;
        let mut x: [f64; 2] = $x0;
        let mut out = Vec::new();
        for k in 0..$steps {
            $set(&mut solver, k);
            let info = solver.solve(&x).unwrap();
            let bits: Vec<u64> = solver
                .inputs()
                .as_flattened()
                .iter()
                .map(|v| v.to_bits())
                .collect();
            assert!(
                bits.iter().any(|&b| b != 0),
                "step {k}: a plan of zeros tests nothing"
            );
            out.push((format!("{:?}", info.status), info.iterations, bits));
            x = $m::predict(&x, &solver.first_input());
        }
        out
    }};
}

/// Two closed loops of [`closed_loop`] are the same solves to rounding: the same status and
/// iterations at every step, and inputs within 1e-12 of each other.
fn assert_same_to_rounding(a: &[(String, u32, Vec<u64>)], b: &[(String, u32, Vec<u64>)], at: &str) {
    assert_eq!(a.len(), b.len(), "{at}");
    for (k, (a, b)) in a.iter().zip(b).enumerate() {
        assert_eq!((&a.0, a.1), (&b.0, b.1), "{at}, step {k}");
        for (x, y) in a.2.iter().zip(&b.2) {
            let (x, y) = (f64::from_bits(*x), f64::from_bits(*y));
            assert!(
                (x - y).abs() <= 1e-12 * x.abs().max(1.0),
                "{at}, step {k}: {x} and {y}"
            );
        }
    }
}

fn reference(k: usize) -> [f64; 2] {
    [0.4 * (0.3 * k as f64).sin(), 0.0]
}

#[test]
fn a_trajectory_equal_at_every_stage_is_the_constant_reference_to_the_bit() {
    for x0 in [[0.5, 0.2], [-0.8, 0.9], [0.1, -0.95]] {
        let constant = closed_loop!(
            plain::Solver::new(),
            plain,
            x0,
            30,
            |s: &mut plain::Solver, k| { s.set_state_reference(&reference(k)) }
        );
        let same = closed_loop!(
            data::Solver::new(),
            data,
            x0,
            30,
            |s: &mut data::Solver, k| { s.set_state_reference(&reference(k)) }
        );
        let trajectory = closed_loop!(
            data::Solver::new(),
            data,
            x0,
            30,
            |s: &mut data::Solver, k| {
                s.set_state_reference_trajectory(&[reference(k); data::HORIZON])
            }
        );
        // `plain` forms `q` from tables, `data` (references per stage) by its passes.
        assert_same_to_rounding(&constant, &same, &format!("from {x0:?}"));
        assert_same_to_rounding(&constant, &trajectory, &format!("from {x0:?}"));
        assert_eq!(same, trajectory, "from {x0:?}");
        // The same with feedback = "lqr", whose feedforward follows the reference per stage
        // (`plain_lqr` from tables too).
        let constant = closed_loop!(
            plain_lqr::Solver::new(),
            plain_lqr,
            x0,
            30,
            |s: &mut plain_lqr::Solver, k| {
                s.set_state_reference(&reference(k));
                s.set_input_reference(&[0.1]);
            }
        );
        let trajectory = closed_loop!(
            data_lqr::Solver::new(),
            data_lqr,
            x0,
            30,
            |s: &mut data_lqr::Solver, k| {
                s.set_state_reference_trajectory(&[reference(k); data_lqr::HORIZON]);
                s.set_input_reference_trajectory(&[[0.1]; data_lqr::HORIZON]);
            }
        );
        assert_same_to_rounding(&constant, &trajectory, &format!("lqr, from {x0:?}"));
    }
}

#[test]
fn bounds_set_at_run_time_are_those_of_a_solver_generated_with_them() {
    let (lo_u, hi_u) = ([-1.0], [1.5]);
    let (lo_x, hi_x) = ([f64::NEG_INFINITY, -0.5], [f64::INFINITY, 0.6]);
    for x0 in [[0.5, 0.2], [-0.8, 0.55], [0.1, -0.45]] {
        let generated = closed_loop!(
            tight::Solver::new(),
            tight,
            x0,
            30,
            |_: &mut tight::Solver, _| ()
        );
        let set = closed_loop!(
            data::Solver::new(),
            data,
            x0,
            30,
            |s: &mut data::Solver, k| {
                if k == 0 {
                    s.set_input_bounds(&lo_u, &hi_u).unwrap();
                    s.set_state_bounds(&lo_x, &hi_x).unwrap();
                }
            }
        );
        // `tight` forms `q` from tables, `data` (references per stage) by its passes.
        assert_same_to_rounding(&generated, &set, &format!("from {x0:?}"));
    }
}

#[test]
fn bad_bounds_are_refused_and_change_nothing() {
    use data::SolveError::{InvalidBounds, NoStateRow};
    let inf = f64::INFINITY;
    let mut s = data::Solver::new();
    let before = s.solve(&[0.3, 0.4]).unwrap();
    let first = s.first_input();
    assert_eq!(s.set_input_bounds(&[f64::NAN], &[1.0]), Err(InvalidBounds));
    assert_eq!(s.set_input_bounds(&[1.0], &[0.5]), Err(InvalidBounds));
    assert_eq!(s.set_input_bounds(&[inf], &[inf]), Err(InvalidBounds));
    assert_eq!(s.set_input_bounds(&[-inf], &[-inf]), Err(InvalidBounds));
    assert_eq!(
        s.set_state_bounds(&[-inf, 0.2], &[inf, 0.1]),
        Err(InvalidBounds)
    );
    // State 0 is unbounded in the file, so the QP has no row for it.
    assert_eq!(
        s.set_state_bounds(&[-1.0, -1.0], &[inf, 1.0]),
        Err(NoStateRow)
    );
    assert_eq!(
        s.set_state_bounds(&[-inf, -1.0], &[2.0, 1.0]),
        Err(NoStateRow)
    );
    // Infinite bounds on a kept state, and on the inputs, are fine.
    let mut t = data::Solver::new();
    t.set_input_bounds(&[-inf], &[inf]).unwrap();
    t.set_state_bounds(&[-inf, -inf], &[inf, inf]).unwrap();
    assert_eq!(t.solve(&[0.3, 0.4]).unwrap().status, data::Status::Solved);
    // The refused calls left the first solver as it was.
    let mut fresh = data::Solver::new();
    assert_eq!(fresh.solve(&[0.3, 0.4]).unwrap(), before);
    assert_eq!(s.solve(&[0.3, 0.4]).unwrap().status, data::Status::Solved);
    assert_eq!(fresh.first_input(), first);
}

#[test]
fn a_moving_reference_gives_the_exact_plan_and_its_predicted_states() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/extensions/tracking_long.toml"
    );
    let p = mpcgen::prepare(&std::fs::read_to_string(path).unwrap(), path)
        .unwrap()
        .problem;
    let mut rng = Lcg(21);
    let mut s = tracking::Solver::new();
    let st = s.settings_mut();
    st.eps_abs = 1e-9;
    st.eps_rel = 1e-9;
    st.max_iter = 100_000;
    let (mut worst_cost, mut worst_input, mut worst_state) = (0.0f64, 0.0f64, 0.0f64);
    for trial in 0..20 {
        let x0 = [rng.uniform(-0.8, 0.8), rng.uniform(-0.8, 0.8)];
        let phase = rng.uniform(0.0, 6.0);
        let x_ref: [[f64; 2]; tracking::HORIZON] = core::array::from_fn(|k| {
            [
                0.6 * (phase + 0.4 * k as f64).sin(),
                0.24 * (phase + 0.4 * k as f64).cos(),
            ]
        });
        let u_ref: [[f64; 1]; tracking::HORIZON] =
            core::array::from_fn(|k| [0.1 * (k as f64 - 7.0)]);
        s.set_state_reference_trajectory(&x_ref);
        s.set_input_reference_trajectory(&u_ref);
        let info = s.solve(&x0).unwrap();
        assert_eq!(
            info.status,
            tracking::Status::Solved,
            "trial {trial}: {info:?}"
        );
        let ours = s.inputs().as_flattened().to_vec();
        let data = Data {
            x_ref: x_ref
                .iter()
                .map(|r| DVector::from_column_slice(r))
                .collect(),
            u_ref: u_ref
                .iter()
                .map(|r| DVector::from_column_slice(r))
                .collect(),
            c: p.c.clone().unwrap(),
            u_prev: DVector::zeros(1),
        };
        let exact = sparse::solve(&p, &data, &x0).expect("clarabel solves the tracking problem");
        let (a, b) = (
            sparse::cost(&p, &data, &x0, &ours),
            sparse::cost(&p, &data, &x0, &exact),
        );
        worst_cost = worst_cost.max((a - b).abs() / b.abs().max(1e-9));
        worst_input = worst_input.max((ours[0] - exact[0]).abs());
        let simulated = sparse::simulate(&p, &data, &x0, &ours);
        for (k, x) in s.predicted_states().iter().enumerate() {
            for i in 0..2 {
                worst_state = worst_state.max((x[i] - simulated[k][i]).abs());
            }
        }
    }
    eprintln!(
        "moving reference: worst cost error {worst_cost:e}, first input {worst_input:e}, \
         predicted states {worst_state:e}"
    );
    assert!(
        worst_cost <= 1e-6 && worst_input <= 1e-5,
        "{worst_cost:e}, {worst_input:e}"
    );
    assert!(worst_state <= 1e-12, "{worst_state:e}");
}
