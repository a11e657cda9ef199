//! `Solved` is a promise to an actuator: these are the inputs that broke it (found by a red
//! team), each with the numbers it reported, and what the solver must do instead.

/// The double integrator of the report, N = 10, warm started.
mod di {
    mpcgen_macros::mpc_solver!("fixtures/trust/double_integrator.toml");
}
/// The same in f32.
mod di32 {
    mpcgen_macros::mpc_solver!("fixtures/trust/double_integrator_f32.toml");
}

/// What a solver must never hand an actuator.
macro_rules! check_inputs {
    ($m:ident, $solver:expr) => {
        for u in $solver.inputs().as_flattened() {
            assert!(u.is_finite() && (-2.0..=2.0).contains(u), "input {u}");
        }
    };
}

/// What a fresh solver answers to `steps` solves from `x0`, the later ones warm started.
fn fresh(x0: [f64; 2], steps: usize) -> Vec<(di::Info, [[f64; 1]; 10])> {
    let mut s = di::Solver::new();
    (0..steps)
        .map(|_| (s.solve(&x0).unwrap(), *s.inputs()))
        .collect()
}

/// Case 1 and 2: `solve([1e200, 0.2])` was `Solved` after one iteration with an infinite
/// residual, and `solve([f64::MAX, 0.2])` left NaN in `first_input()` with residuals reported
/// as 0; either poisoned every later warm solve (`Solved`, r = inf, u0 = +2 forever).
#[test]
fn huge_states_end_non_finite_and_the_next_solve_is_a_fresh_one() {
    for big in [1e200, 1e300, f64::MAX] {
        let mut s = di::Solver::new();
        s.solve(&[0.5, 0.2]).unwrap();
        let info = s.solve(&[big, 0.2]).unwrap();
        assert_eq!(info.status, di::Status::NonFinite, "x0 = {big}: {info:?}");
        assert!(
            !(info.primal_residual == 0.0 && info.dual_residual == 0.0),
            "{info:?}"
        );
        check_inputs!(di, s);
        let after: Vec<_> = (0..3)
            .map(|_| (s.solve(&[0.5, 0.2]).unwrap(), *s.inputs()))
            .collect();
        assert_eq!(after, fresh([0.5, 0.2], 3), "after x0 = {big}");
        assert!(after.iter().all(|(i, _)| i.status == di::Status::Solved));
    }
}

/// Case 1 through a reference: `set_input_reference(&[1e200])` did the same.
#[test]
fn a_huge_reference_ends_non_finite() {
    let mut s = di::Solver::new();
    s.set_input_reference(&[1e200]);
    let info = s.solve(&[0.5, 0.2]).unwrap();
    assert_ne!(info.status, di::Status::Solved, "{info:?}");
    check_inputs!(di, s);
    s.set_input_reference(&[0.0]);
    let info = s.solve(&[0.5, 0.2]).unwrap();
    assert_eq!(vec![(info, *s.inputs())], fresh([0.5, 0.2], 1));
}

/// Case 1 in f32: x0 = [0, 1e19] overflows f32 inside the iteration.
#[test]
fn f32_overflow_ends_non_finite() {
    let mut s = di32::Solver::new();
    let info = s.solve(&[0.0, 1e19]).unwrap();
    assert_eq!(info.status, di32::Status::NonFinite, "{info:?}");
    check_inputs!(di32, s);
    let info = s.solve(&[0.5, 0.2]).unwrap();
    assert_eq!(info.status, di32::Status::Solved, "{info:?}");
}

/// Case 4: `eps_abs = -1` gave `Solved` after one iteration with u0 off by 1.74, and
/// `eps_prim_inf = -1` a false `PrimalInfeasible`. Settings out of range are refused, and the
/// refusal changes nothing.
#[test]
fn settings_out_of_range_are_refused() {
    type Edit = fn(&mut di::Settings);
    let edits: [(&str, Edit); 7] = [
        ("eps_abs = -1", |s| s.eps_abs = -1.0),
        ("eps_abs = NaN", |s| s.eps_abs = f64::NAN),
        ("eps_rel = -1", |s| s.eps_rel = -1.0),
        ("eps_rel = inf", |s| s.eps_rel = f64::INFINITY),
        ("eps_prim_inf = -1", |s| s.eps_prim_inf = -1.0),
        ("eps_prim_inf = 0", |s| s.eps_prim_inf = 0.0),
        ("max_iter = 0", |s| s.max_iter = 0),
    ];
    for (what, edit) in edits {
        let mut s = di::Solver::new();
        s.solve(&[0.5, 0.2]).unwrap();
        let before = *s.inputs();
        edit(s.settings_mut());
        assert!(!s.settings_mut().is_valid(), "{what}");
        assert_eq!(
            s.solve(&[0.4, 0.1]),
            Err(di::SolveError::InvalidSettings),
            "{what}"
        );
        assert_eq!(*s.inputs(), before, "{what}");
        *s.settings_mut() = di::Settings::DEFAULT;
        let warm = s.solve(&[0.4, 0.1]).unwrap();
        assert_eq!(warm.status, di::Status::Solved, "{what}");
    }
    assert!(di::Settings::DEFAULT.is_valid());
    assert!(!format!("{}", di::SolveError::InvalidSettings).is_empty());
}

/// Case 3: from x0 = [-0.95, -1.0] towards the reference [-1.56, 0], residual balancing
/// alternated between two rungs forever (`MaxIterations` even at max_iter = 100000), where a
/// fixed rho of 0.1 solves the QP in 88 iterations. ADMM alone: with the finish on, the cold
/// start's walk from the unconstrained minimum solves this QP before any iteration.
#[test]
fn residual_balancing_does_not_cycle() {
    for max_iter in [1000, 100_000] {
        let mut s = di::Solver::new();
        s.settings_mut().max_iter = max_iter;
        s.settings_mut().polish = false;
        s.set_state_reference(&[-1.56, 0.0]);
        let info = s.solve(&[-0.95, -1.0]).unwrap();
        assert_eq!(info.status, di::Status::Solved, "{info:?}");
        assert!(info.iterations < 1000, "{info:?}");
    }
}

/// The closed loop that found case 3: 10^6 warm solves of the double integrator with a random
/// position reference (changed every 50 steps) and noise on the state, at the defaults and
/// then with ADMM alone (the finish off), which is where the cycles were. Under the paper's
/// residual balancing 18,203 of them ended at `MaxIterations`, cycling. Now every solve that
/// ends there must be a slow one, not a cycle: from the same start, ten times the iteration
/// budget solves it. Long: run with
/// `cargo test --release -p mpcgen-tests --test trust -- --ignored --nocapture`.
#[test]
#[ignore = "10^6 solves; run in release with --ignored"]
fn soak_no_rho_cycles() {
    soak(true);
    soak(false);
}

/// The soak of [`soak_no_rho_cycles`], with the exact finish on or off.
fn soak(polish: bool) {
    let steps: usize = std::env::var("MPCGEN_SOAK_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let mut rng = mpcgen_tests::Lcg(0x50a4);
    let mut s = di::Solver::new();
    s.settings_mut().polish = polish;
    let mut x = [0.0, 0.0];
    let mut x_ref = [0.0, 0.0];
    let (mut unfinished, mut longest, mut iterations) = (0, 0, 0u64);
    for step in 0..steps {
        if step % 50 == 0 {
            x_ref[0] = rng.uniform(-2.0, 2.0);
            s.set_state_reference(&x_ref);
        }
        let before = s.clone();
        let info = s.solve(&x).unwrap();
        iterations += u64::from(info.iterations);
        if info.status == di::Status::MaxIterations {
            unfinished += 1;
            let mut patient = before;
            patient.settings_mut().max_iter *= 10;
            let again = patient.solve(&x).unwrap();
            eprintln!("step {step}: x0 = {x:?}, x_ref = {x_ref:?}: {info:?}, then {again:?}");
            assert_eq!(again.status, di::Status::Solved, "step {step} cycles");
            longest = longest.max(again.iterations);
        }
        x = di::predict(&x, &s.first_input());
        x[0] += rng.uniform(-0.02, 0.02);
        x[1] = (x[1] + rng.uniform(-0.05, 0.05)).clamp(-1.0, 1.0);
    }
    eprintln!(
        "polish {polish}: {steps} solves, {iterations} iterations, {unfinished} at max_iter, each \
         solved within {longest} iterations"
    );
}

/// The cart-pendulum of `fixtures/trust/cart_pendulum.toml` at `horizon`, with `extra` keys.
fn cart_pendulum_source(horizon: usize, extra: &str) -> String {
    let source = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/trust/cart_pendulum.toml"
    ))
    .unwrap()
    .replace("horizon = 20", &format!("horizon = {horizon}"));
    format!("{source}\n[solver]\n{extra}\n")
}

/// [`cart_pendulum_source`], prepared.
fn cart_pendulum(horizon: usize, extra: &str) -> Result<mpcgen::Prepared, mpcgen::Error> {
    mpcgen::prepare(&cart_pendulum_source(horizon, extra), "cart_pendulum.toml")
}

/// Case 5: an open-loop unstable plant at long horizons. Where f64 cannot resolve the condensed
/// QP, `check` and the generated docs say so and name the cure; where H is not even positive
/// definite, the message blames the powers of A (not R) at `horizon`, and names the cure; and
/// the cure works.
#[test]
fn unstable_plants_at_long_horizons_are_warned_about_or_refused_with_the_cure() {
    let short = cart_pendulum(20, "").unwrap();
    assert!(mpcgen::emit::precision_warning(&short).is_none());

    let long = cart_pendulum(40, "").unwrap();
    let warning = mpcgen::emit::precision_warning(&long).expect("a warning at N = 40");
    assert!(
        long.condensed.h_condition > 1e12,
        "{}",
        long.condensed.h_condition
    );
    assert!(
        warning.contains("f64") && warning.contains("solver.feedback = \"lqr\""),
        "{warning}"
    );
    let docs = mpcgen::emit_source(&cart_pendulum_source(40, ""), "cart_pendulum.toml").unwrap();
    assert!(
        docs.contains("/// Precision: cond(H)"),
        "the generated docs warn too"
    );

    for horizon in [60, 100] {
        let err = cart_pendulum(horizon, "").unwrap_err().to_string();
        assert!(
            err.starts_with("cart_pendulum.toml:5:11: the condensed Hessian"),
            "{err}"
        );
        assert!(
            err.contains("open-loop unstable") && err.contains("feedback = \"lqr\""),
            "{err}"
        );
        assert!(!err.contains("cost.R"), "{err}");
        let cured = cart_pendulum(horizon, "feedback = \"lqr\"").unwrap();
        assert!(
            cured.condensed.h_condition < 1e3,
            "{}",
            cured.condensed.h_condition
        );
        assert!(mpcgen::emit::precision_warning(&cured).is_none());
    }
}

/// The cart-pendulum of the fixture, N = 20, at the defaults (exact finish on).
mod cart {
    mpcgen_macros::mpc_solver!("fixtures/trust/cart_pendulum.toml");
}

/// Case 5 at N = 20, the cart bound active: of 50 seeded states, 18 of the feasible QPs ended
/// at `MaxIterations` (about 0.8 ms each against a 20 µs median), and with max_iter = 20000 one
/// was `Solved` 0.13 N off the exact first input. What must hold: every feasible QP `Solved`
/// with every input within 1e-6 of the exact answer, none `Solved` when infeasible, and every
/// one polished: ADMM alone crawls here (some QPs not solved in 100,000 iterations), and it is
/// the finish's dual active-set steps that reach the answer from ADMM's guess.
#[test]
fn the_cart_pendulum_is_solved_exactly() {
    use mpcgen_tests::{Accuracy, ClarabelQp};
    let p = cart_pendulum(20, "").unwrap();
    let (x_ref, u_ref) = (p.problem.x_ref.as_slice(), p.problem.u_ref.as_slice());
    let mut reference = ClarabelQp::new(&p, x_ref, u_ref, Accuracy::Exact).unwrap();
    let mut rng = mpcgen_tests::Lcg(42);
    let (mut feasible, mut solved, mut at_bound, mut worst) = (0, 0, 0, 0.0f64);
    for trial in 0..50 {
        let x0 = [
            rng.uniform(0.3, 0.5),
            rng.uniform(0.0, 1.0),
            rng.uniform(-0.2, 0.2),
            rng.uniform(-0.5, 0.5),
        ];
        let mut s = cart::Solver::new();
        let info = s.solve(&x0).unwrap();
        for u in s.inputs().as_flattened() {
            assert!(u.is_finite() && u.abs() <= 10.0, "trial {trial}: input {u}");
        }
        match reference.feasible(&x0) {
            Some(true) => feasible += 1,
            Some(false) => {
                assert_ne!(info.status, cart::Status::Solved, "trial {trial}");
                continue;
            }
            None => continue,
        }
        if info.status != cart::Status::Solved {
            continue;
        }
        solved += 1;
        assert!(info.polished, "trial {trial}: {info:?}");
        let error = s
            .inputs()
            .as_flattened()
            .iter()
            .zip(reference.solution())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        worst = worst.max(error);
        assert!(error <= 1e-6, "trial {trial}: {error:e}, {info:?}");
        let cart_rows = &s.constraint_duals()[cart::NV..];
        at_bound += usize::from(cart_rows.iter().any(|y| *y != 0.0));
    }
    eprintln!(
        "{feasible} feasible, {solved} solved ({at_bound} at the cart bound), worst {worst:e}"
    );
    assert!(feasible >= 30, "{feasible} feasible");
    assert!(
        solved == feasible && at_bound >= 10,
        "{solved} of {feasible} solved, {at_bound} at the bound"
    );
}
