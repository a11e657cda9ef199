//! Public benchmark plants nobody here tuned for, in closed loop against Clarabel, at the
//! defaults. Two have 90 variables, and from states far from rest their QPs keep 30 and more
//! input rows at a bound:
//!
//! - the chain of masses of Wang and Boyd ("Fast model predictive control using online
//!   optimization", 2010; `fixtures/plants/chain_of_masses.toml`), 12 states, 3 inputs, with
//!   position bounds;
//! - the mass-spring chain of HPIPM's example (Frison and Diehl, 2020;
//!   `fixtures/plants/mass_spring.toml`), 8 states, 3 inputs, input bounds only;
//!
//! and TinyMPC's quadrotor hover with a Riccati terminal cost (36 variables).

use mpcgen_test_solvers::plants::chain;

use mpcgen_test_solvers::plants::spring;

/// Loops from random starts, and steps per loop.
const LOOPS: usize = 4;
const STEPS: usize = 12;

/// Input rows of `plan` at a bound of `[-bound, bound]`.
fn saturated(plan: &[f64], bound: f64) -> usize {
    plan.iter().filter(|u| u.abs() >= bound - 1e-7).count()
}

/// The largest error of `first` against the optimum's first input `exact`, relative to
/// max(1, |u|), after asserting that it is within 1e-6 (`what` says where).
fn first_input_error(first: &[f64], exact: &[f64], what: &str) -> f64 {
    let mut worst = 0.0f64;
    for (u, e) in first.iter().zip(exact) {
        let error = (u - e).abs() / e.abs().max(1.0);
        assert!(error <= 1e-6, "{what}: first input {error:e} off");
        worst = worst.max(error);
    }
    worst
}

/// The plant of module `$plant` (its solver from `$file`) in closed loop from states far from
/// rest, the optimum's first input applied, every QP classified by Clarabel: every one is
/// `Solved` by the exact finish, whose default room holds every active set the QP can have,
/// its first input within 1e-6 of the optimum's, relative to max(1, |u|); and a cold solve
/// that the walk from no row answers counts a repair for every row it brought to a bound.
macro_rules! closed_loop {
    ($plant:ident, $file:literal, $positions:expr) => {{
        use $plant::{NU, NX, Solver, Status};
        let file = concat!("fixtures/plants/", $file);
        let source =
            std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let prepared = mpcgen::prepare(&source, file).unwrap();
        let p = &prepared.problem;
        let data = mpcgen_tests::sparse::Data::of(p);
        let mut rng = mpcgen_tests::Lcg(0xc4a1);
        let (mut most_saturated, mut most_repairs, mut worst) = (0, 0, 0.0f64);
        for run in 0..LOOPS {
            let mut x = mpcgen_tests::chain_state(&mut rng, NX, $positions);
            let mut solver = Solver::new();
            for step in 0..STEPS {
                let mpcgen_tests::sparse::Verdict::Feasible(exact) =
                    mpcgen_tests::exact_plan(p, &data, &x)
                else {
                    panic!("{file} loop {run} step {step}: no reference plan from {x:?}");
                };
                most_saturated = most_saturated.max(saturated(&exact, 0.5));
                let state: [f64; NX] = x.as_slice().try_into().unwrap();
                let info = solver.solve(&state).unwrap();
                assert!(
                    info.status == Status::Solved && info.polished,
                    "{file} loop {run} step {step}: {info:?}"
                );
                if step == 0 && info.iterations == 0 {
                    // From no row (a cold start), the primal-dual passes took many rows in at
                    // once: fewer repairs than rows at a bound (dual steps alone need one each).
                    let joined = saturated(&exact, 0.5);
                    assert!(
                        (info.repairs as usize) < joined,
                        "{file} loop {run}: {info:?}, {joined} rows"
                    );
                }
                most_repairs = most_repairs.max(info.repairs);
                let what = format!("{file} loop {run} step {step}");
                worst = worst.max(first_input_error(&solver.first_input(), &exact, &what));
                let u = nalgebra::DVector::from_column_slice(&exact[..NU]);
                let next = &p.a * nalgebra::DVector::from_column_slice(&x) + &p.b * u;
                x = next.as_slice().to_vec();
            }
        }
        eprintln!(
            "{file}: {} QPs polished, most input rows at a bound {most_saturated}, most repairs \
             {most_repairs}, worst first input {worst:.1e}",
            LOOPS * STEPS
        );
        // The draw meets what it is for: active sets of many rows.
        assert!(most_saturated >= 30, "{file}: {most_saturated}");
    }};
}

#[test]
fn the_chain_of_masses_is_exact_at_the_defaults() {
    closed_loop!(chain, "chain_of_masses.toml", 3.5);
}

#[test]
fn the_mass_spring_chain_is_exact_at_the_defaults() {
    closed_loop!(spring, "mass_spring.toml", 4.0);
}

use mpcgen_test_solvers::plants::hover;

/// TinyMPC's quadrotor hover (`fixtures/plants/hover_dare.toml`: a DARE terminal cost, thrusts
/// within 0.4 of hover, states within 5) at the defaults, in closed loop from states far from
/// hover with its own first inputs applied: every QP that Clarabel solves is `Solved` by the
/// exact finish, its first input within 1e-6 of the optimum's; none that Clarabel finds
/// infeasible is `Solved`.
#[test]
fn the_hover_with_a_riccati_terminal_cost_is_exact_at_the_defaults() {
    let file = "fixtures/plants/hover_dare.toml";
    let source = std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let prepared = mpcgen::prepare(&source, file).unwrap();
    let p = &prepared.problem;
    let data = mpcgen_tests::sparse::Data::of(p);
    let mut rng = mpcgen_tests::Lcg(0x40fe);
    let (mut feasible, mut infeasible, mut unknown, mut worst) = (0, 0, 0, 0.0f64);
    let mut most_saturated = 0;
    let mut outcomes = std::collections::BTreeMap::new();
    for run in 0..6 {
        let mut x = mpcgen_tests::hover_state(&mut rng);
        let mut s = hover::Solver::new();
        for step in 0..30 {
            let info = s.solve(&x).unwrap();
            *outcomes
                .entry(format!("{:?} ({:?})", info.status, info.finish))
                .or_insert(0) += 1;
            match mpcgen_tests::exact_plan(p, &data, &x) {
                mpcgen_tests::sparse::Verdict::Feasible(exact) => {
                    feasible += 1;
                    most_saturated = most_saturated.max(saturated(&exact, 0.4));
                    assert!(
                        info.status == hover::Status::Solved && info.polished,
                        "loop {run} step {step} from {x:?}: {info:?}"
                    );
                    let what = format!("loop {run} step {step}");
                    worst = worst.max(first_input_error(&s.first_input(), &exact, &what));
                }
                mpcgen_tests::sparse::Verdict::Infeasible => {
                    infeasible += 1;
                    assert_ne!(info.status, hover::Status::Solved, "loop {run} step {step}");
                }
                mpcgen_tests::sparse::Verdict::Unknown => unknown += 1,
            }
            x = hover::predict(&x, &s.first_input());
        }
    }
    eprintln!(
        "{file}: {feasible} feasible, {infeasible} infeasible, {unknown} unknown; most input \
         rows at a bound {most_saturated}; worst first input {worst:.1e}; {outcomes:?}"
    );
    assert!(feasible >= 150, "{feasible}");
    // The draw drives the thrusts to their bounds: many input rows active at once.
    assert!(most_saturated >= 12, "{most_saturated}");
}

use mpcgen_test_solvers::plants::single;

/// In f32 the exact finish answers as it does in f64: from the same far-off states as above,
/// the plant driven by the f64 solver's first input, the f32 solver polishes every QP, its
/// first input within 1e-4 of the f64 one, relative to max(1, |u|).
#[test]
fn in_f32_the_plants_polished_inputs_are_the_f64_ones() {
    macro_rules! compare {
        ($double:path, $single:path, $seed:expr, $draw:expr) => {{
            use $double as d;
            use $single as s;
            let mut rng = mpcgen_tests::Lcg($seed);
            let (mut polished, mut total, mut worst) = (0, 0, 0.0f64);
            let mut outcomes = std::collections::BTreeMap::new();
            for run in 0..LOOPS {
                let mut x: [f64; d::NX] = $draw(&mut rng).as_slice().try_into().unwrap();
                let (mut double, mut single) = (d::Solver::new(), s::Solver::new());
                for step in 0..STEPS {
                    let info = double.solve(&x).unwrap();
                    assert!(
                        info.polished,
                        "{} loop {run} step {step}: {info:?}",
                        stringify!($double)
                    );
                    let info = single.solve(&x.map(|v| v as f32)).unwrap();
                    *outcomes
                        .entry(format!("{:?} ({:?})", info.status, info.finish))
                        .or_insert(0) += 1;
                    total += 1;
                    if info.polished {
                        polished += 1;
                        for (a, b) in single.first_input().iter().zip(double.first_input()) {
                            let error = (f64::from(*a) - b).abs() / b.abs().max(1.0);
                            assert!(
                                error <= 1e-4,
                                "{} loop {run} step {step}: {error:e} off",
                                stringify!($single)
                            );
                            worst = worst.max(error);
                        }
                    }
                    x = d::predict(&x, &double.first_input());
                }
            }
            eprintln!(
                "{}: {polished} of {total} polished in f32, worst first input against f64 \
                 {worst:.1e}; {outcomes:?}",
                stringify!($single)
            );
            assert_eq!(polished, total, "{}: {outcomes:?}", stringify!($single));
        }};
    }
    let masses = |rng: &mut mpcgen_tests::Lcg| mpcgen_tests::chain_state(rng, 12, 3.5);
    let springs = |rng: &mut mpcgen_tests::Lcg| mpcgen_tests::chain_state(rng, 8, 4.0);
    let off_hover = |rng: &mut mpcgen_tests::Lcg| mpcgen_tests::hover_state(rng).to_vec();
    compare!(chain, single::chain, 0xc4a1, masses);
    compare!(spring, single::spring, 0xc4a1, springs);
    compare!(hover, single::hover, 0x40fe, off_hover);
}
