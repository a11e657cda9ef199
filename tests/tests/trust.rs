//! `Solved` is a promise to an actuator: these are the inputs that broke it (found by testing
//! that set out to break it), each with the numbers it reported, and what the solver must do
//! instead.

use mpcgen_test_solvers::trust::di;
use mpcgen_test_solvers::trust::di32;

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

/// Huge states: `solve([1e200, 0.2])` was `Solved` after one iteration with an infinite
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
        // The same answers by the same steps; the finish's columns kept from the solves
        // before only make them cheaper.
        let mut expected = fresh([0.5, 0.2], 3);
        for ((e, _), (a, _)) in expected.iter_mut().zip(&after) {
            e.finish_work = a.finish_work;
        }
        assert_eq!(after, expected, "after x0 = {big}");
        assert!(after.iter().all(|(i, _)| i.status == di::Status::Solved));
    }
}

/// A huge reference: `set_input_reference(&[1e200])` did what a huge state did.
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

/// A huge state in f32: x0 = [0, 1e19] overflows f32 inside the iteration. The QP has no
/// solution (the velocity, bounded by 1, starts at 1e19), so the solve ends `NonFinite`, or
/// `PrimalInfeasible` where the finish's walk proves it before anything overflows.
#[test]
fn f32_overflow_ends_non_finite() {
    let mut s = di32::Solver::new();
    let info = s.solve(&[0.0, 1e19]).unwrap();
    assert!(
        matches!(
            info.status,
            di32::Status::NonFinite | di32::Status::PrimalInfeasible
        ),
        "{info:?}"
    );
    check_inputs!(di32, s);
    let info = s.solve(&[0.5, 0.2]).unwrap();
    assert_eq!(info.status, di32::Status::Solved, "{info:?}");
}

/// Settings out of range: `eps_abs = -1` gave `Solved` after one iteration with u0 off by 1.74, and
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

/// A cycle of rho: from x0 = [-0.95, -1.0] towards the reference [-1.56, 0], residual balancing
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

/// The closed loop in which residual balancing was seen to cycle: 10^6 warm solves of the
/// double integrator with a random position reference (changed every 50 steps) and noise on
/// the state, at the defaults and then with ADMM alone (the finish off), which is where the
/// cycles were. Under the paper's residual balancing 18,203 of them ended at `MaxIterations`,
/// cycling. Now every solve that ends there must be a slow one, not a cycle: from the same
/// start, ten times the iteration budget solves it. At the defaults every tenth solve is also
/// held to Clarabel's exact plan: `Solved` only where the QP is feasible, its first input
/// within 1e-6 of the optimum's (relative to max(1, |u|)), and none wrong. Long: run with
/// `cargo test --release -p mpcgen-tests --test main trust:: -- --ignored --nocapture`.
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
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/trust/double_integrator.toml"
    );
    let mut problem = mpcgen::prepare(&std::fs::read_to_string(path).unwrap(), path)
        .unwrap()
        .problem;
    let (mut checked, mut wrong) = (0, 0);
    for step in 0..steps {
        if step % 50 == 0 {
            x_ref[0] = rng.uniform(-2.0, 2.0);
            s.set_state_reference(&x_ref);
        }
        let before = s.clone();
        let info = s.solve(&x).unwrap();
        iterations += u64::from(info.iterations);
        if polish && step % 10 == 0 {
            problem.x_ref = nalgebra::DVector::from_column_slice(&x_ref);
            let data = mpcgen_tests::sparse::Data::of(&problem);
            let solved = info.status == di::Status::Solved;
            let right = match mpcgen_tests::exact_plan(&problem, &data, &x) {
                mpcgen_tests::sparse::Verdict::Feasible(plan) => {
                    let (u, exact) = (s.first_input()[0], plan[0]);
                    !solved || (u - exact).abs() <= 1e-6 * exact.abs().max(1.0)
                }
                mpcgen_tests::sparse::Verdict::Infeasible => !solved,
                mpcgen_tests::sparse::Verdict::Unknown => true,
            };
            if !right {
                eprintln!("step {step}: x0 = {x:?}, x_ref = {x_ref:?}: {info:?} is wrong");
            }
            checked += 1;
            wrong += usize::from(!right);
        }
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
         solved within {longest} iterations; {wrong} wrong of {checked} held to Clarabel's"
    );
    assert_eq!(wrong, 0, "{wrong} of {checked} solves wrong");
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

/// An open-loop unstable plant at long horizons (the cart-pendulum, spectral radius 1.40). Left
/// to mpcgen, the QP is prestabilised (`feedback = "lqr"`) at every horizon, and `check`, the
/// generated docs and every other route say so. Condensed in the inputs as written
/// (`feedback = "none"`): what the exact finish cannot resolve leaves it out with a warning; what
/// f64 cannot resolve at all (N = 45, cond(H) eps 5e-2) is refused at `horizon` with the cures,
/// unless `allow_ill_conditioned`; and where H is not even positive definite (N = 60, 100) the
/// refusal blames the powers of A at `horizon`, not R. Before, N = 60 was generated without a
/// word and 47 of 50 closed-loop solves were `Solved` with a wrong first input.
#[test]
fn unstable_plants_at_long_horizons_are_cured_or_refused_with_the_cure() {
    for horizon in [20, 40, 60, 100] {
        let p = cart_pendulum(horizon, "").unwrap();
        assert_eq!(p.problem.settings.feedback, mpcgen::validate::Feedback::Lqr);
        assert!(
            p.conditioning.finish && p.condensed.h_condition < 1e3,
            "N = {horizon}: {:?}",
            p.conditioning
        );
        let warnings = mpcgen::emit::warnings(&p);
        assert!(
            warnings.len() == 1
                && warnings[0].starts_with("solver.feedback = \"lqr\" was applied")
                && (warnings[0].contains("open-loop unstable (spectral radius 1.4026)")
                    || warnings[0].contains("beyond what the exact finish resolves in f64")),
            "N = {horizon}: {warnings:?}"
        );
    }
    let docs = mpcgen::emit_source(&cart_pendulum_source(40, ""), "cart_pendulum.toml").unwrap();
    assert!(
        docs.contains("/// Precision: solver.feedback = \"lqr\" was applied"),
        "the generated docs say so too"
    );

    let open = |horizon: usize, extra: &str| {
        cart_pendulum(horizon, &format!("feedback = \"none\"\n{extra}"))
    };
    let short = open(20, "").unwrap();
    assert!(mpcgen::emit::warnings(&short).is_empty() && short.conditioning.finish);
    let long = open(40, "").unwrap();
    let warning = mpcgen::emit::warnings(&long).join("; ");
    assert!(
        !long.conditioning.finish && long.ladder.exact.is_none(),
        "{:?}",
        long.conditioning
    );
    assert!(
        warning.contains("the exact finish is left out")
            && warning.contains("costs digits")
            && warning.contains("solver.feedback = \"lqr\""),
        "{warning}"
    );
    let err = open(45, "").unwrap_err().to_string();
    assert!(
        err.starts_with("cart_pendulum.toml:5:11: cond(H) = 2.053e14: in f64 this QP's answer is resolved only to about 5e-2")
            && err.contains("solver.feedback = \"lqr\"")
            && err.contains("allow_ill_conditioned"),
        "{err}"
    );
    let allowed = open(45, "allow_ill_conditioned = true").unwrap();
    assert!(
        mpcgen::emit::warnings(&allowed)
            .iter()
            .any(|w| w.starts_with("generated only because solver.allow_ill_conditioned")),
        "{:?}",
        mpcgen::emit::warnings(&allowed)
    );
    for horizon in [60, 100] {
        let err = open(horizon, "").unwrap_err().to_string();
        assert!(
            err.starts_with("cart_pendulum.toml:5:11: the condensed Hessian"),
            "{err}"
        );
        assert!(
            err.contains("open-loop unstable") && err.contains("feedback = \"lqr\""),
            "{err}"
        );
        assert!(!err.contains("cost.R"), "{err}");
    }
}

use mpcgen_test_solvers::trust::cart;

/// The cart-pendulum at N = 20, the cart bound active: of 50 seeded states, 18 of the feasible QPs ended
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

use mpcgen_test_solvers::trust::afti;

/// The validated AFTI-16 problem of `file` (in `fixtures/trust/afti16/`).
fn afti_problem(file: &str) -> mpcgen::validate::Problem {
    let path = format!(
        "{}/fixtures/trust/afti16/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    mpcgen::prepare(&std::fs::read_to_string(path).unwrap(), file)
        .unwrap()
        .problem
}

/// One AFTI-16 solve from `x0` after the input `u_prev`: the status, iterations, the plan and
/// its first input.
struct Flight {
    status: String,
    finish: String,
    iterations: u32,
    plan: Vec<f64>,
}

macro_rules! afti_solve {
    ($m:path, $x0:expr, $u_prev:expr) => {{
        use $m as m;
        let mut s = m::Solver::new();
        s.set_previous_input(&$u_prev);
        let info = s.solve(&$x0).unwrap();
        Flight {
            status: format!("{:?}", info.status),
            finish: format!("{:?}", info.finish),
            iterations: info.iterations,
            plan: s.inputs().as_flattened().to_vec(),
        }
    }};
}

/// The exact plan from `x0` after `u_prev` ([`mpcgen_tests::exact_plan`]), or `None` where
/// Clarabel finds none.
fn afti_reference(p: &mpcgen::validate::Problem, x0: &[f64], u_prev: &[f64]) -> Option<Vec<f64>> {
    let mut data = mpcgen_tests::sparse::Data::of(p);
    data.u_prev = nalgebra::DVector::from_column_slice(u_prev);
    match mpcgen_tests::exact_plan(p, &data, x0) {
        mpcgen_tests::sparse::Verdict::Feasible(plan) => Some(plan),
        _ => None,
    }
}

/// The first AFTI-16 case: at N = 40 this state was `Solved` with a primal residual of 17.2 and
/// first input [-21.84, 25], the optimum being [3.81, 25]; in that closed loop the attack angle
/// reached 2.8 degrees against its 0.5. Now every solver ends `Solved` only with the optimum's
/// first input (within 1e-6 of the sparse reference, relative to max(1, |u|)), or not `Solved`.
#[test]
fn afti16_is_solved_only_at_its_optimum() {
    let x0 = [-14.2304486, 0.2360521, 15.3694316, 0.3848794];
    let u_prev = [-20.3513087, 25.0];
    let flights = [
        ("n30.toml", afti_solve!(afti::n30, x0, u_prev)),
        ("n40.toml", afti_solve!(afti::n40, x0, u_prev)),
        ("n30_open.toml", afti_solve!(afti::n30_open, x0, u_prev)),
        ("n40_lqr.toml", afti_solve!(afti::n40_lqr, x0, u_prev)),
        ("n60_lqr.toml", afti_solve!(afti::n60_lqr, x0, u_prev)),
        ("n30_open.toml", afti_solve!(afti::n30_open, x0, u_prev)),
    ];
    for (file, flight) in flights {
        let p = afti_problem(file);
        let exact = afti_reference(&p, &x0, &u_prev).expect("this QP is feasible");
        eprintln!(
            "{file}: {} after {} iterations",
            flight.status, flight.iterations
        );
        if flight.status == "Solved" {
            for j in 0..2 {
                let error = (flight.plan[j] - exact[j]).abs() / exact[j].abs().max(1.0);
                assert!(error <= 1e-6, "{file}: first input {j} off by {error:e}");
            }
        }
    }
}

/// The second AFTI-16 case: infeasible (an LP needs the attack bound relaxed by 1.2 degrees),
/// yet `Solved` at N = 30 and 40 with an attack angle of 125.8 degrees predicted. Now proved
/// `PrimalInfeasible` within 1000 iterations at every horizon, prestabilised or condensed in
/// the inputs as written (`n30_open.toml`, where ADMM alone ran its 1000 iterations without a
/// proof): by the exact finish, whose walk ends in a direction of unbounded multipliers, checked
/// as ADMM's certificate is, or by ADMM's own certificate.
#[test]
fn afti16_infeasible_qps_are_proved_so() {
    let x0 = [
        -31.397026211999133,
        1.247387168610437,
        32.66246399359501,
        1.5796940029398647,
    ];
    let u_prev = [-21.843256482471226, 25.0];
    assert!(afti_reference(&afti_problem("n30.toml"), &x0, &u_prev).is_none());
    let flights = [
        ("n30.toml", afti_solve!(afti::n30, x0, u_prev)),
        ("n40.toml", afti_solve!(afti::n40, x0, u_prev)),
        ("n40_lqr.toml", afti_solve!(afti::n40_lqr, x0, u_prev)),
        ("n60_lqr.toml", afti_solve!(afti::n60_lqr, x0, u_prev)),
        ("n30_open.toml", afti_solve!(afti::n30_open, x0, u_prev)),
    ];
    for (file, flight) in flights {
        eprintln!(
            "{file}: {} after {} iterations (finish: {})",
            flight.status, flight.iterations, flight.finish
        );
        assert!(
            flight.status == "PrimalInfeasible" && flight.iterations <= 1000,
            "{file}: {} after {}",
            flight.status,
            flight.iterations
        );
    }
}

/// AFTI-16 in closed loop, 150 steps of 0.05 s to the 10-degree pitch reference from level
/// flight, the solver's own first input applied whatever its status (as the loop that met these
/// cases did), at N = 40 as a user writes it and at N = 60 prestabilised: every QP classified by
/// the sparse reference, none `Solved` while infeasible, and every `Solved` plan's first input
/// within 1e-6 of the optimum. (At N = 60 with feedback 4 of 150 QPs were `Solved` while
/// infeasible, one plan 16.7 degrees off.) Every QP the reference solves, moreover, is `Solved`
/// by the exact finish, whose default room holds every active set (with room for 24 rows the
/// first QP from level flight at N = 20 was not: `NoRoom`, then ADMM's 1000 iterations; at
/// N = 40 and 60, 13 of 150 were left to ADMM).
#[test]
fn afti16_in_closed_loop_says_solved_only_of_the_optimum() {
    macro_rules! fly {
        ($m:path, $file:literal) => {{
            use $m as m;
            let p = afti_problem($file);
            let mut s = m::Solver::new();
            let (mut x, mut u_prev) = ([0.0; 4], [0.0; 2]);
            let (mut solved, mut polished, mut infeasible, mut worst) = (0, 0, 0, 0.0f64);
            for step in 0..150 {
                s.set_previous_input(&u_prev);
                let info = s.solve(&x).unwrap();
                let reference = afti_reference(&p, &x, &u_prev);
                if reference.is_some() {
                    assert!(
                        info.status == m::Status::Solved && info.polished,
                        "{} step {step}: {info:?}",
                        $file
                    );
                }
                match reference {
                    Some(exact) if info.status == m::Status::Solved => {
                        solved += 1;
                        polished += usize::from(info.polished);
                        for j in 0..2 {
                            let error = (s.first_input()[j] - exact[j]).abs() / exact[j].abs().max(1.0);
                            worst = worst.max(error);
                            assert!(error <= 1e-6, "{} step {step}: {error:e} {info:?}", $file);
                        }
                    }
                    None => {
                        infeasible += 1;
                        assert_ne!(info.status, m::Status::Solved, "{} step {step}", $file);
                    }
                    Some(_) => {}
                }
                u_prev = s.first_input();
                x = m::predict(&x, &u_prev);
            }
            eprintln!(
                "{}: 150 steps, {solved} solved ({polished} polished), {infeasible} infeasible, worst first input {worst:e}, final pitch {:.3}",
                $file, x[3]
            );
            assert!(solved >= 100, "{}: {solved} solved", $file);
        }};
    }
    fly!(afti::n10, "n10.toml");
    fly!(afti::n20, "n20.toml");
    fly!(afti::n40, "n40.toml");
    fly!(afti::n60_lqr, "n60_lqr.toml");
}

/// AFTI-16's cold walks from states off trim (the peers' benchmark draws them: level flight,
/// then forward speed, attack angle, pitch rate and pitch uniform within 10, 0.4, 5 and 10
/// degrees), each from a new solver after a zero input, as the first QP of a closed loop: every
/// one that the reference solves is `Solved` by the exact finish, its first input within 1e-6
/// of the optimum's. At N = 20 the longest walks keep 39 rows at their bounds, more than a
/// primal-dual pass has room for once it would take in every violated row; one row per dual
/// step, they took 39 repairs, and with block joins (`Blocks` in the finish) at most 30.
#[test]
fn afti16_cold_walks_are_exact_and_join_rows_in_blocks() {
    macro_rules! cold {
        ($m:path, $file:literal, $seed:expr) => {{
            use $m as m;
            let p = afti_problem($file);
            let mut rng = mpcgen_tests::Lcg($seed);
            let (mut solved, mut most_repairs) = (0, 0);
            for draw in 0..8 {
                let r = [10.0, 0.4, 5.0, 10.0];
                let x: [f64; 4] = r.map(|r| if draw == 0 { 0.0 } else { rng.uniform(-r, r) });
                let Some(exact) = afti_reference(&p, &x, &[0.0; 2]) else {
                    continue;
                };
                let mut s = m::Solver::new();
                s.set_previous_input(&[0.0; 2]);
                let info = s.solve(&x).unwrap();
                assert!(
                    info.status == m::Status::Solved && info.polished,
                    "{} draw {draw}: {info:?}",
                    $file
                );
                let what = format!("{} draw {draw}", $file);
                for (u, e) in s.first_input().iter().zip(&exact) {
                    let error = (u - e).abs() / e.abs().max(1.0);
                    assert!(error <= 1e-6, "{what}: first input {error:e} off, {info:?}");
                }
                solved += 1;
                most_repairs = most_repairs.max(info.repairs);
            }
            eprintln!(
                "{}: {solved} cold walks exact, most repairs {most_repairs}",
                $file
            );
            (solved, most_repairs)
        }};
    }
    let (solved, _) = cold!(afti::n10, "n10.toml", 0xaf10);
    assert!(solved >= 6, "{solved} solved at N = 10");
    let (solved, most_repairs) = cold!(afti::n20, "n20.toml", 0xaf20);
    assert!(solved >= 6, "{solved} solved at N = 20");
    assert!(
        (20..=30).contains(&most_repairs),
        "the longest walk at N = 20 took {most_repairs} repairs"
    );
}

use mpcgen_test_solvers::trust::precision;

/// Solves the states in turn with one solver (warm started): per state whether it ended
/// `Solved`, whether polished, and the plan, in f64.
macro_rules! solve_in_turn {
    ($m:path, $states:expr) => {{
        use $m as m;
        let mut s = m::Solver::new();
        $states
            .iter()
            .map(|x0: &Vec<f64>| {
                let x: [m::Real; m::NX] = core::array::from_fn(|i| x0[i] as m::Real);
                let info = s.solve(&x).unwrap();
                let plan: Vec<f64> = s
                    .inputs()
                    .as_flattened()
                    .iter()
                    .map(|&u| f64::from(u))
                    .collect();
                (info.status == m::Status::Solved, info.polished, plan)
            })
            .collect::<Vec<_>>()
    }};
}

/// The two defects of the finish, as found. A sign test scaled by the largest multiplier let
/// one large multiplier (the weighted state's bound, ~2e4) hide a wrong-signed one elsewhere:
/// with `Q = [1e4, 1]`, `solve([1, 6])` then `solve([1, 1.61803001])` was polished with
/// `u2_0 = -1.0`, the second input held at its lower bound with a multiplier of +1.3e-5, where
/// the optimum is -0.999997535; 1.8e-4 off at `Q1 = 1e6` from `[1, 1.61774]`, 3.3e-2 at 1e8
/// from `[1, 1.5639]`, and 0.37 in f32 at 1e4 from `[1, 1.0125]`. And the finish was kept
/// where it could not be exact: `x+ = 1.5 x + u` at N = 32 (cond(H) 2.3e11) polished answers
/// up to 1.9e-5 off, in f32 at N = 17 (1.2e6) 7e-3 off. Now every solve of the files with the
/// finish ends `Solved` (each QP is feasible) and every polished first input is within the accuracy the
/// generated docs state (`max(cond(H) eps, check)`, plus the reference's own `cond(H) eps` in
/// f64); the open-loop N = 32 file has no finish, and its answers that end `Solved` are within
/// the distance `Solved` promises.
#[test]
fn the_finish_is_as_exact_as_it_says_where_it_was_not() {
    let integrators = |s: f64| {
        vec![
            vec![1.0, 6.0],
            vec![1.0, s],
            vec![1.0, 6.0],
            vec![1.0, s + 0.01],
        ]
    };
    let scalar: Vec<Vec<f64>> = [0.5, -1.2, 1.9, 0.1, -0.7]
        .iter()
        .map(|&x| vec![x])
        .collect();
    let runs = [
        (
            "weight_1e4.toml",
            integrators(1.61803001),
            solve_in_turn!(precision::weight_1e4, integrators(1.61803001)),
        ),
        (
            "weight_1e6.toml",
            integrators(1.61774),
            solve_in_turn!(precision::weight_1e6, integrators(1.61774)),
        ),
        (
            "weight_1e8.toml",
            integrators(1.5639),
            solve_in_turn!(precision::weight_1e8, integrators(1.5639)),
        ),
        (
            "weight_1e4_f32.toml",
            integrators(1.0125),
            solve_in_turn!(precision::weight_1e4_f32, integrators(1.0125)),
        ),
        (
            "scalar_n32.toml",
            scalar.clone(),
            solve_in_turn!(precision::scalar_n32, scalar),
        ),
        (
            "scalar_n32_open.toml",
            scalar.clone(),
            solve_in_turn!(precision::scalar_n32_open, scalar),
        ),
        (
            "scalar_n17_f32.toml",
            scalar.clone(),
            solve_in_turn!(precision::scalar_n17_f32, scalar),
        ),
    ];
    let mut polished = 0;
    for (file, states, outcomes) in runs {
        let path = format!(
            "{}/fixtures/trust/precision/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let prepared = mpcgen::prepare(&std::fs::read_to_string(path).unwrap(), file).unwrap();
        let p = &prepared.problem;
        let stated = mpcgen_tests::polished_accuracy(&prepared);
        let data = mpcgen_tests::sparse::Data::of(p);
        for (x0, (solved, was_polished, plan)) in states.iter().zip(outcomes) {
            let mpcgen_tests::sparse::Verdict::Feasible(exact) =
                mpcgen_tests::exact_plan(p, &data, x0)
            else {
                panic!("{file} from {x0:?}: the reference has no plan");
            };
            // ADMM alone may run out of iterations there; then it must not say `Solved`.
            let has_finish = prepared.conditioning.finish;
            assert!(solved || !has_finish, "{file} from {x0:?}: not Solved");
            if !solved {
                eprintln!("{file} from {x0:?}: not Solved");
            } else {
                polished += usize::from(was_polished);
                let share = mpcgen_tests::share_of_promise(
                    &plan,
                    &exact,
                    p.nu(),
                    was_polished,
                    stated,
                    p.settings.eps_abs,
                );
                let whose = if was_polished { "polished" } else { "ADMM's" };
                eprintln!(
                    "{file} from {x0:?}: {whose}, {share:.1e} of what Solved promises (polished: \
                     {stated:.1e} per input)"
                );
                assert!(share <= 1.0, "{file} from {x0:?}: {share:e} of the promise");
            }
        }
    }
    assert!(polished >= 20, "{polished}");
}

use mpcgen_test_solvers::trust::room;

/// More room for the finish does not make its attempts costlier: with the default room of 61
/// rows as with `max_active = 24`, an attempt spends at most `FINISH_WORK_LIMIT`, the same
/// number for both, where a walk of up to 4 x 61 + 1 repairs on up to 61 rows once could spend
/// 19 times as much (a failing cold solve took 90 ms against 2.75 with room for 24). With one
/// iteration a solve makes at most two attempts, so its `finish_work` shows one attempt's
/// cost nearly alone. Every polished answer, with either room, is the optimum's: its first
/// input within 1e-5 of Clarabel's on the problem as written (soft rows and all), and the
/// default room polishes at least as many.
#[test]
fn more_room_does_not_make_the_finish_slower() {
    use room::{default, narrow};
    assert_eq!(default::FINISH_WORK_LIMIT, narrow::FINISH_WORK_LIMIT);
    let limit = default::FINISH_WORK_LIMIT;
    let file = "fixtures/trust/room/afti16_n15.toml";
    let source = std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let prepared = mpcgen::prepare(&source, file).unwrap();
    let mut rng = mpcgen_tests::Lcg(0x600d);
    let (mut most, mut polished) = ([0u64; 2], [0; 2]);
    let mut outcomes = std::collections::BTreeMap::new();
    for _ in 0..200 {
        // Far from the reference: the attack angle up to 20 times its bound.
        let x0 = [
            rng.uniform(-20.0, 20.0),
            rng.uniform(-10.0, 10.0),
            rng.uniform(-10.0, 10.0),
            rng.uniform(-20.0, 20.0),
        ];
        let u_prev = [rng.uniform(-25.0, 25.0), rng.uniform(-25.0, 25.0)];
        let max_iter = if rng.uniform(0.0, 1.0) < 0.5 { 1 } else { 1000 };
        let mut exact = None;
        macro_rules! solve {
            ($m:ident, $k:expr) => {{
                let mut s = $m::Solver::new();
                s.settings_mut().max_iter = max_iter;
                s.set_previous_input(&u_prev);
                let info = s.solve(&x0).unwrap();
                assert!(
                    info.finish_work <= (1 + u64::from(info.iterations)) * limit,
                    "{} from {x0:?}: {info:?}, more than {limit} per attempt",
                    stringify!($m)
                );
                if info.iterations <= 1 {
                    most[$k] = most[$k].max(info.finish_work);
                }
                *outcomes
                    .entry(format!(
                        "{} {:?} ({:?})",
                        stringify!($m),
                        info.status,
                        info.finish
                    ))
                    .or_insert(0) += 1;
                if info.polished {
                    polished[$k] += 1;
                    let exact = exact
                        .get_or_insert_with(|| {
                            let mut data = mpcgen_tests::sparse::Data::of(&prepared.problem);
                            data.u_prev = nalgebra::DVector::from_column_slice(&u_prev);
                            mpcgen_tests::sparse::solve(&prepared.problem, &data, &x0)
                        })
                        .as_ref()
                        .expect("soft outputs: every QP is feasible");
                    let plan = s.inputs().as_flattened();
                    let share = mpcgen_tests::share_of_promise(plan, exact, 2, true, 1e-5, 0.0);
                    assert!(share <= 1.0, "{} from {x0:?}: {share:e}", stringify!($m));
                }
            }};
        }
        solve!(default, 0);
        solve!(narrow, 1);
    }
    eprintln!(
        "FINISH_WORK_LIMIT {limit}; most spent by a solve of at most one iteration: {} with \
         the default room, {} with 24 rows; polished {} and {}; {outcomes:?}",
        most[0], most[1], polished[0], polished[1]
    );
    assert!(
        polished[0] >= 20 && polished[0] >= polished[1],
        "{polished:?}"
    );
}
