//! Soft state bounds, affine dynamics, input rates and output constraints against the problem as written (states
//! and inputs as variables, a slack per soft row, the rate rows explicit) solved by Clarabel:
//! the plan's cost within 1e-6 relative and its first input within 1e-5, from seeded states,
//! at tight tolerances.

use mpcgen_tests::Lcg;
use mpcgen_tests::sparse::{self, Data};
use nalgebra::DVector;

use crate::solvers::double_integrator as hard;
use crate::solvers::double_integrator_affine as affine_lqr;
use crate::solvers::double_integrator_outputs as outputs;
use crate::solvers::double_integrator_rates as rates;
use crate::solvers::double_integrator_soft as soft;
use mpcgen_test_solvers::extensions::affine_soft;
use mpcgen_test_solvers::extensions::everything_f32;
use mpcgen_test_solvers::extensions::outputs_all;
use mpcgen_test_solvers::extensions::rates_cost;
use mpcgen_test_solvers::extensions::rates_lqr;
use mpcgen_test_solvers::extensions::soft_exact;
use mpcgen_test_solvers::extensions::soft_f32;
use mpcgen_test_solvers::extensions::soft_outputs;

/// The validated problem of a fixture.
fn problem(file: &str) -> mpcgen::validate::Problem {
    let path = format!("{}/{file}", env!("CARGO_MANIFEST_DIR"));
    mpcgen::prepare(&std::fs::read_to_string(path).unwrap(), file)
        .unwrap()
        .problem
}

/// Seeded double-integrator states; speeds up to 1.6 leave the speed limit of 1 out of reach
/// in the first steps, so that the hard problem is infeasible from some of them.
fn states(seed: u64, count: usize) -> Vec<[f64; 2]> {
    let mut rng = Lcg(seed);
    (0..count)
        .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(-1.6, 1.6)])
        .collect()
}

/// A solve from `x0`: the status's name and the stacked inputs, in f64.
type Solve<'a> = dyn FnMut(&[f64; 2]) -> (String, Vec<f64>) + 'a;

macro_rules! tight {
    ($m:ident, $eps:expr) => {{
        let mut s = $m::Solver::new();
        let st = s.settings_mut();
        st.eps_abs = $eps;
        st.eps_rel = $eps;
        st.max_iter = 100_000;
        s
    }};
}

macro_rules! solve_fn {
    ($m:ident, $s:expr) => {
        |x0: &[f64; 2]| {
            let x = x0.map(|v| v as $m::Real);
            let info = $s.solve(&x).unwrap();
            let inputs = $s
                .inputs()
                .as_flattened()
                .iter()
                .map(|&v| f64::from(v))
                .collect();
            (format!("{:?}", info.status), inputs)
        }
    };
}

/// Solves from every state and compares with the sparse reference under `data`; every solve
/// must end `Solved`. Returns the worst relative cost error and first-input error.
fn against_reference(
    p: &mpcgen::validate::Problem,
    data: &Data,
    xs: &[[f64; 2]],
    solve: &mut Solve,
) -> (f64, f64) {
    let (mut worst_cost, mut worst_input) = (0.0f64, 0.0f64);
    for x0 in xs {
        let (status, ours) = solve(x0);
        assert_eq!(status, "Solved", "from {x0:?}");
        let exact = sparse::solve(p, data, x0).expect("clarabel solves the soft problem");
        let (a, b) = (
            sparse::cost(p, data, x0, &ours),
            sparse::cost(p, data, x0, &exact),
        );
        let rel = (a - b).abs() / b.abs().max(1e-9);
        let du = (0..p.nu())
            .map(|j| (ours[j] - exact[j]).abs())
            .fold(0.0, f64::max);
        let hard = sparse::hard_violation(p, data, x0, &ours);
        assert!(
            hard <= 1e-6,
            "from {x0:?}: a hard bound is violated by {hard:e}"
        );
        worst_cost = worst_cost.max(rel);
        worst_input = worst_input.max(du);
    }
    (worst_cost, worst_input)
}

#[test]
fn soft_bounds_match_the_problem_with_slacks() {
    let p = problem("fixtures/double_integrator_soft.toml");
    let xs = states(11, 30);
    let mut s = tight!(soft, 1e-9);
    let (cost, input) = against_reference(&p, &Data::of(&p), &xs, &mut solve_fn!(soft, s));
    eprintln!(
        "soft, f64: worst cost error {cost:e}, first input {input:e} over {} states",
        xs.len()
    );
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");

    let p = problem("fixtures/extensions/soft_f32.toml");
    let mut s = tight!(soft_f32, 1e-6);
    let (cost, input) = against_reference(&p, &Data::of(&p), &xs, &mut solve_fn!(soft_f32, s));
    eprintln!("soft, f32: worst cost error {cost:e}, first input {input:e}");
    // Where a penalty's linear part is active the cost is first order in the plan's error, so
    // f32 holds it no tighter than the plan, which it resolves to a few 1e-6 here (worst cost
    // error 8.0e-7 with the small system's Cholesky factor, 2.1e-6 with its L D L', the first
    // inputs' worst 3.8e-6 with both).
    assert!(cost <= 1e-5 && input <= 1e-5, "{cost:e}, {input:e}");
}

/// Output rows could not be soft (an `e_soft_l1` key was refused). The soft speed limit as an
/// output row is the same problem as the soft state bound, and gives the same plans; against
/// the problem with slacks it matches too, from states where the hard limit is out of reach.
#[test]
fn soft_output_rows_match_the_problem_with_slacks_and_the_soft_state_bound() {
    let p = problem("fixtures/extensions/soft_outputs.toml");
    let xs = states(11, 30);
    let mut s = tight!(soft_outputs, 1e-9);
    let (cost, input) = against_reference(&p, &Data::of(&p), &xs, &mut solve_fn!(soft_outputs, s));
    eprintln!("soft output rows: worst cost error {cost:e}, first input {input:e}");
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");
    // At the defaults, warm, beside the soft state bound: every solve Solved, the same plans.
    let (mut a, mut b) = (soft_outputs::Solver::new(), soft::Solver::new());
    let (mut worst, mut polished, mut beyond) = (0.0f64, 0, 0);
    for x0 in states(12, 40) {
        let (ia, ib) = (a.solve(&x0).unwrap(), b.solve(&x0).unwrap());
        assert_eq!(ia.status, soft_outputs::Status::Solved, "from {x0:?}");
        assert_eq!(ib.status, soft::Status::Solved, "from {x0:?}");
        polished += usize::from(ia.polished);
        worst = worst.max((a.first_input()[0] - b.first_input()[0]).abs());
        let xs = sparse::simulate(&p, &Data::of(&p), &x0, a.inputs().as_flattened());
        beyond += usize::from(xs.iter().any(|x| x[1].abs() > 1.0 + 1e-9));
    }
    eprintln!(
        "soft output rows beside the soft state bound: 40 solved, {polished} polished, {beyond} \
         beyond the limit, worst first-input difference {worst:e}"
    );
    assert!(polished >= 30 && beyond >= 5, "{polished}, {beyond}");
    assert!(worst <= 1e-6, "{worst:e}");
}

#[test]
fn a_soft_bound_never_makes_the_qp_infeasible() {
    let (mut infeasible, mut violated, mut polished) = (0, 0.0f64, 0);
    let p = problem("fixtures/double_integrator_soft.toml");
    let mut s = soft::Solver::new();
    let mut h = hard::Solver::new();
    for x0 in states(12, 40) {
        let info = s.solve(&x0).unwrap();
        assert_eq!(info.status, soft::Status::Solved, "from {x0:?}");
        let hard_status = h.solve(&x0).unwrap().status;
        if hard_status == hard::Status::PrimalInfeasible {
            infeasible += 1;
            polished += usize::from(info.polished);
            let xs = sparse::simulate(&p, &Data::of(&p), &x0, s.inputs().as_flattened());
            violated = violated.max(xs.iter().map(|x| x[1].abs() - 1.0).fold(0.0, f64::max));
        }
    }
    eprintln!(
        "{infeasible} of 40 states infeasible with the hard limit, all solved soft (worst speed \
         excess {violated:.3}), {polished} of those by the exact finish"
    );
    // The finish takes soft rows beyond their bounds as well.
    assert!(polished > 0);
    assert!(
        infeasible >= 5,
        "the states should test the certificate: {infeasible}"
    );
    assert!(violated > 0.0);
}

#[test]
fn an_exact_penalty_gives_the_hard_answer_where_that_is_feasible() {
    let (mut s, mut h) = (tight!(soft_exact, 1e-10), tight!(hard, 1e-10));
    let (mut compared, mut worst) = (0, 0.0f64);
    for x0 in states(13, 40) {
        let hi = h.solve(&x0).unwrap();
        if hi.status != hard::Status::Solved {
            continue;
        }
        assert_eq!(s.solve(&x0).unwrap().status, soft_exact::Status::Solved);
        worst = worst.max((s.first_input()[0] - h.first_input()[0]).abs());
        compared += 1;
    }
    eprintln!("exact penalty: {compared} feasible states, worst first-input difference {worst:e}");
    assert!(compared >= 20);
    assert!(worst <= 1e-6, "{worst:e}");
}

#[test]
fn affine_dynamics_match_the_problem_as_written() {
    // With feedback (the closed-loop prediction carries c) and in the open-loop form with soft
    // bounds; then with c changed at run time.
    let p = problem("fixtures/double_integrator_affine.toml");
    let xs: Vec<[f64; 2]> = states(14, 25)
        .into_iter()
        .map(|[x, v]| [x, 0.6 * v])
        .collect();
    let mut s = tight!(affine_lqr, 1e-9);
    let (cost, input) = against_reference(&p, &Data::of(&p), &xs, &mut solve_fn!(affine_lqr, s));
    eprintln!("affine, lqr: worst cost error {cost:e}, first input {input:e}");
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");

    let mut data = Data::of(&p);
    data.c = DVector::from_column_slice(&[0.02, 0.04]);
    s.set_affine_term(&[0.02, 0.04]);
    let (cost, input) = against_reference(&p, &data, &xs, &mut solve_fn!(affine_lqr, s));
    eprintln!("affine, lqr, c set at run time: worst cost error {cost:e}, first input {input:e}");
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");

    let p = problem("fixtures/extensions/affine_soft_open_loop.toml");
    let mut s = tight!(affine_soft, 1e-9);
    let (cost, input) = against_reference(&p, &Data::of(&p), &xs, &mut solve_fn!(affine_soft, s));
    eprintln!("affine and soft, open loop: worst cost error {cost:e}, first input {input:e}");
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");
}

#[test]
fn an_affine_push_beyond_the_inputs_is_certified_infeasible() {
    // c adds 0.5 to the speed each step, the force at most 0.2: the speed limit must break
    // within a few steps from rest. The box certificate has to count c to see it.
    let p = problem("fixtures/double_integrator_affine.toml");
    let mut data = Data::of(&p);
    data.c = DVector::from_column_slice(&[0.0, 0.5]);
    let mut s = affine_lqr::Solver::new();
    s.set_affine_term(&[0.0, 0.5]);
    for x0 in [[0.0, 0.0], [0.5, -0.5], [-0.3, 0.2]] {
        assert!(
            sparse::solve(&p, &data, &x0).is_none(),
            "clarabel solved {x0:?}"
        );
        let info = s.solve(&x0).unwrap();
        assert_eq!(
            info.status,
            affine_lqr::Status::PrimalInfeasible,
            "from {x0:?}: {info:?}"
        );
        // The box certificate sees it at the first check (every 10 iterations) only if it
        // counts c; without c it is left to Banjac's test, which needed the second.
        assert!(info.iterations <= 10, "from {x0:?}: {info:?}");
    }
}

#[test]
fn a_push_that_makes_a_state_feasible_is_counted_by_the_certificate() {
    // From a speed of 1.2 to 1.32 the limit of 1 is out of reach without c, but c = -0.15 per
    // step brings it back within the force: feasible, and no certificate may say otherwise.
    let p = problem("fixtures/double_integrator_affine.toml");
    let mut data = Data::of(&p);
    data.c = DVector::from_column_slice(&[0.0, -0.15]);
    let mut s = tight!(affine_lqr, 1e-9);
    // Without the finish ADMM itself must get there, certificate checks on the way included.
    s.settings_mut().polish = false;
    s.set_affine_term(&[0.0, -0.15]);
    let xs: Vec<[f64; 2]> = (0..9)
        .map(|i| [0.1 * i as f64 - 0.4, 1.2 + 0.015 * i as f64])
        .collect();
    let (cost, input) = against_reference(&p, &data, &xs, &mut solve_fn!(affine_lqr, s));
    assert!(cost <= 1e-6 && input <= 1e-5, "{cost:e}, {input:e}");
}

#[test]
fn a_non_finite_affine_term_is_refused() {
    let mut s = affine_lqr::Solver::new();
    s.set_affine_term(&[f64::NAN, 0.0]);
    assert_eq!(
        s.solve(&[0.0, 0.0]),
        Err(affine_lqr::SolveError::NonFiniteAffineTerm)
    );
    s.set_affine_term(&[0.0, 0.0]);
    assert!(s.solve(&[0.0, 0.0]).is_ok());
}

/// Solves from seeded states, each with a seeded previous input set by `set_previous_input`,
/// and compares with the sparse reference given the same `u_(-1)`. A previous input far from
/// where the state needs it can make the rate limit unmeetable: then the solve must not say
/// `Solved`.
macro_rules! rates_against_reference {
    ($m:ident, $file:literal, $seed:expr) => {
        rates_against_reference!($m, $file, $seed, 1.0, 1e-9)
    };
    ($m:ident, $file:literal, $seed:expr, $position:expr, $eps:expr) => {{
        let p = problem($file);
        let mut s = tight!($m, $eps);
        let mut rng = Lcg($seed);
        let (mut worst_cost, mut worst_input, mut compared) = (0.0f64, 0.0f64, 0);
        for x0 in states($seed, 30).into_iter().map(|[x, v]| [$position * x, 0.7 * v]) {
            let u_prev = [rng.uniform(-2.0, 2.0)];
            s.set_previous_input(&u_prev.map(|v| v as $m::Real));
            let info = s.solve(&x0.map(|v| v as $m::Real)).unwrap();
            let mut data = Data::of(&p);
            data.u_prev = DVector::from_column_slice(&u_prev);
            let Some(exact) = sparse::solve(&p, &data, &x0) else {
                assert_ne!(info.status, $m::Status::Solved, "from {x0:?}, u_prev {u_prev:?}: clarabel finds no plan");
                continue;
            };
            assert_eq!(info.status, $m::Status::Solved, "from {x0:?}");
            compared += 1;
            let ours: Vec<f64> = s.inputs().as_flattened().iter().map(|&v| f64::from(v)).collect();
            let (a, b) = (sparse::cost(&p, &data, &x0, &ours), sparse::cost(&p, &data, &x0, &exact));
            worst_cost = worst_cost.max((a - b).abs() / b.abs().max(1e-9));
            worst_input = worst_input.max((ours[0] - exact[0]).abs());
            let hard = sparse::hard_violation(&p, &data, &x0, &ours);
            let tol = if core::mem::size_of::<$m::Real>() == 4 { 1e-5 } else { 1e-6 };
            assert!(hard <= tol, "from {x0:?}: a hard bound or rate is violated by {hard:e}");
        }
        eprintln!("{}: {compared} of 30 states feasible, worst cost error {worst_cost:e}, first input {worst_input:e}", $file);
        assert!(compared >= 20, "{compared}");
        assert!(worst_cost <= 1e-6 && worst_input <= 1e-5, "{worst_cost:e}, {worst_input:e}");
    }};
}

#[test]
fn rate_limits_and_weights_match_the_problem_as_written() {
    rates_against_reference!(rates, "fixtures/double_integrator_rates.toml", 31);
    rates_against_reference!(rates_lqr, "fixtures/extensions/rates_lqr_soft.toml", 32);
    rates_against_reference!(rates_cost, "fixtures/extensions/rates_cost_only.toml", 33);
}

#[test]
fn the_previous_input_defaults_to_the_last_first_input() {
    let p = problem("fixtures/double_integrator_rates.toml");
    let mut s = tight!(rates, 1e-9);
    s.solve(&[0.9, -0.5]).unwrap();
    let applied = s.first_input();
    assert!(
        applied[0].abs() > 0.1,
        "the first plan should move: {applied:?}"
    );
    let x1 = rates::predict(&[0.9, -0.5], &applied);
    assert_eq!(s.solve(&x1).unwrap().status, rates::Status::Solved);
    let mut data = Data::of(&p);
    data.u_prev = DVector::from_column_slice(&applied);
    let exact = sparse::solve(&p, &data, &x1).unwrap();
    assert!((s.first_input()[0] - exact[0]).abs() <= 1e-5);
    // Along a closed loop the applied inputs keep the rate limit.
    let (mut x, mut before, mut worst) = ([0.9, 0.8], [0.0], 0.0f64);
    let mut s = rates::Solver::new();
    for _ in 0..40 {
        let info = s.solve(&x).unwrap();
        assert_eq!(info.status, rates::Status::Solved);
        let u = s.first_input();
        worst = worst.max((u[0] - before[0]).abs());
        before = u;
        x = rates::predict(&x, &u);
    }
    // The published plan is projected on the rate bounds too, from u_(-1) on.
    assert!(worst <= 0.5 + 1e-12, "largest applied rate {worst}");
    s.set_previous_input(&[f64::NAN]);
    assert_eq!(s.solve(&x), Err(rates::SolveError::NonFinitePreviousInput));
}

#[test]
fn output_constraints_match_the_problem_as_written() {
    // Positions within the output bound's reach, so that most states are feasible.
    rates_against_reference!(
        outputs_all,
        "fixtures/extensions/outputs_everything.toml",
        41,
        0.4,
        1e-9
    );
    // The same in f32, which resolves this small QP to the same tolerances.
    rates_against_reference!(
        everything_f32,
        "fixtures/extensions/everything_f32.toml",
        41,
        0.4,
        1e-6
    );
    // Without rates the previous input plays no part. A reference beyond the output bound
    // makes the plans lean on it.
    let p = problem("fixtures/double_integrator_outputs.toml");
    let mut s = tight!(outputs, 1e-9);
    s.set_state_reference(&[1.2, 0.0]);
    let (mut compared, mut active) = (0, 0);
    let (mut worst_cost, mut worst_input) = (0.0f64, 0.0f64);
    for x0 in states(42, 30).into_iter().map(|[x, v]| [0.6 * x, 0.6 * v]) {
        let info = s.solve(&x0).unwrap();
        let mut data = Data::of(&p);
        data.x_ref = vec![DVector::from_column_slice(&[1.2, 0.0]); p.horizon];
        let Some(exact) = sparse::solve(&p, &data, &x0) else {
            assert_ne!(info.status, outputs::Status::Solved, "from {x0:?}");
            continue;
        };
        assert_eq!(info.status, outputs::Status::Solved, "from {x0:?}");
        compared += 1;
        let ours = s.inputs().as_flattened().to_vec();
        let (a, b) = (
            sparse::cost(&p, &data, &x0, &ours),
            sparse::cost(&p, &data, &x0, &exact),
        );
        worst_cost = worst_cost.max((a - b).abs() / b.abs().max(1e-9));
        worst_input = worst_input.max((ours[0] - exact[0]).abs());
        assert!(sparse::hard_violation(&p, &data, &x0, &ours) <= 1e-6);
        // Some plans must lean on the output bound for the test to mean anything.
        let duals = s.constraint_duals();
        active += usize::from(
            duals[outputs::NC - outputs::HORIZON * outputs::NE..]
                .iter()
                .any(|y| y.abs() > 1e-6),
        );
    }
    eprintln!(
        "outputs: {compared} feasible, {active} at the output bound, worst cost error {worst_cost:e}, first input {worst_input:e}"
    );
    assert!(compared >= 20 && active >= 5, "{compared}, {active}");
    assert!(
        worst_cost <= 1e-6 && worst_input <= 1e-5,
        "{worst_cost:e}, {worst_input:e}"
    );
}
