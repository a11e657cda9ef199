//! Property tests over seeded random problems (see `src/random.rs` for what is drawn): the
//! generated solvers of 40 of them, each with `kkt = "ladder"` and `kkt = "eigen"`, are
//! compiled in by `build.rs`. For each, from x0 = 0 with eps = 1e-7, with the exact finish and
//! with ADMM alone (a cold start's finish walks from the unconstrained minimum and usually
//! needs no ADMM iteration), the solution must match Clarabel's objective and satisfy the KKT
//! conditions of the condensed QP.

use mpcgen_tests::{objective, reference_solution};
use nalgebra::DVector;

/// What one generated solver returned.
pub struct Outcome {
    solved: bool,
    iterations: u32,
    inputs: Vec<f64>,
    duals: Vec<f64>,
}

/// One compiled random problem.
pub struct Case {
    toml: &'static str,
    solve: fn(f64, u32, bool) -> Option<Outcome>,
}

include!(concat!(env!("OUT_DIR"), "/random_problems.rs"));

/// One compiled random problem with the problem file's other features.
pub struct ExtendedCase {
    toml: &'static str,
    solve: fn(f64) -> Option<(String, Vec<f64>)>,
}

include!(concat!(env!("OUT_DIR"), "/extended_problems.rs"));

const EPS: f64 = 1e-7;
/// Objective: relative error against Clarabel (absolute below an objective of 1).
const OBJECTIVE_TOL: f64 = 1e-4;
/// KKT: stationarity relative to the size of the gradient terms, feasibility and
/// complementarity in the units of the constraint rows.
const KKT_TOL: f64 = 1e-5;

#[test]
fn random_problems_match_clarabel_and_satisfy_kkt() {
    assert!(CASES.len() >= 80);
    assert_eq!(
        CASES
            .iter()
            .filter(|c| c.toml.contains("kkt = \"eigen\""))
            .count(),
        CASES.len() / 2
    );
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut total_iterations = [0u64; 2];
    for (k, case) in CASES.iter().enumerate() {
        let p = mpcgen::prepare(case.toml, "random.toml").unwrap();
        // The KKT conditions are checked in the form in the inputs (`mpcgen::algorithm`, section 2) whatever the
        // solver's decision variable: with feedback, U = S x0 + T V (T invertible) is a change
        // of variables that leaves the constraint rows and their multipliers as they are.
        let mut open = p.problem.clone();
        open.gain = None;
        let c = &mpcgen::condense::DenseQp::new(&open);
        let x_ref: Vec<f64> = p.problem.x_ref.iter().copied().collect();
        let u_ref: Vec<f64> = p.problem.u_ref.iter().copied().collect();
        let x0 = vec![0.0; p.problem.nx()];
        let reference = reference_solution(&p, &x0, &x_ref, &u_ref).expect("clarabel failed");
        for polish in [true, false] {
            let ctx = format!("case {k}, polish {polish}:\n{}", case.toml);
            let out = (case.solve)(EPS, 200_000, polish).expect("finite state");
            assert!(
                out.solved,
                "{ctx}\nnot solved in {} iterations",
                out.iterations
            );
            total_iterations[usize::from(!polish)] += u64::from(out.iterations);

            let u = DVector::from_vec(out.inputs);
            let y = DVector::from_vec(out.duals);
            let ours = objective(&p, &x0, &u, &x_ref, &u_ref);
            let theirs = objective(&p, &x0, &reference, &x_ref, &u_ref);
            let obj_err = (ours - theirs).abs() / theirs.abs().max(1.0);
            assert!(
                obj_err <= OBJECTIVE_TOL,
                "{ctx}\nobjective {ours} vs clarabel {theirs}"
            );

            // Stationarity: 2HU + q + C'y = 0.
            let q = c.linear_term(
                &DVector::from_vec(x0.clone()),
                &p.problem.x_ref,
                &p.problem.u_ref,
            );
            let hu = &c.h * &u * 2.0;
            let cty = c.c.transpose() * &y;
            let scale = 1.0 + hu.amax().max(q.amax()).max(cty.amax());
            let stationarity = (&hu + &q + &cty).amax() / scale;
            assert!(
                stationarity <= KKT_TOL,
                "{ctx}\nstationarity {stationarity:e}"
            );

            // Feasibility and complementarity, row by row.
            let (lo, hi) = c.bounds(&DVector::from_vec(x0.clone()));
            let cu = &c.c * &u;
            let mut comp = 0.0f64;
            for i in 0..c.n_rows() {
                let (l, h, v, yi) = (lo[i], hi[i], cu[i], y[i]);
                let row_scale = 1.0 + v.abs();
                assert!(
                    v >= l - KKT_TOL * row_scale && v <= h + KKT_TOL * row_scale,
                    "{ctx}\nrow {i}: {l} <= {v} <= {h}"
                );
                // y > 0 only at the upper bound, y < 0 only at the lower bound.
                let slack = if yi > 0.0 { h - v } else { v - l };
                let violation = if slack.is_finite() {
                    yi.abs() * slack
                } else {
                    yi.abs()
                };
                comp = comp.max(violation / (1.0 + y.amax()));
            }
            assert!(comp <= KKT_TOL, "{ctx}\ncomplementarity {comp:e}");
            worst = (
                worst.0.max(obj_err),
                worst.1.max(stationarity),
                worst.2.max(comp),
            );
        }
    }
    // ADMM alone must have run: otherwise its half of this test checked nothing.
    assert!(
        total_iterations[1] > CASES.len() as u64,
        "{total_iterations:?}"
    );
    eprintln!(
        "{} random solvers: worst objective error {:e}, stationarity {:e}, complementarity {:e}; \
         iterations in all {} with the finish, {} with ADMM alone",
        CASES.len(),
        worst.0,
        worst.1,
        worst.2,
        total_iterations[0],
        total_iterations[1]
    );
}

/// The random problems with soft bounds, rates, outputs, an affine term and run-time data
/// drawn on top, both back ends, against the problem as written in Clarabel: where it has a
/// solution, the plan's cost within 1e-6 relative and the first input within 1e-5; where it
/// has none, no `Solved`.
#[test]
fn random_problems_with_every_feature_match_the_problem_as_written() {
    for key in [
        "\nc = ",
        "R_delta",
        "du_min",
        "x_soft_l1",
        "\nE = ",
        "[runtime]",
        "\"lqr\"",
    ] {
        let drawn = EXTENDED_CASES
            .iter()
            .filter(|c| c.toml.contains(key))
            .count();
        assert!(drawn >= 2, "{key} drawn {drawn} times");
    }
    let (mut compared, mut infeasible) = (0, 0);
    let (mut worst_cost, mut worst_input) = (0.0f64, 0.0f64);
    for (k, case) in EXTENDED_CASES.iter().enumerate() {
        let ctx = format!("extended case {k}:\n{}", case.toml);
        let p = mpcgen::prepare(case.toml, "random.toml").unwrap().problem;
        let data = mpcgen_tests::sparse::Data::of(&p);
        let x0 = vec![0.0; p.nx()];
        let (status, ours) = (case.solve)(1e-9).expect("finite state");
        let Some(exact) = mpcgen_tests::sparse::solve(&p, &data, &x0) else {
            assert_ne!(status, "Solved", "{ctx}\nclarabel finds no plan");
            infeasible += 1;
            continue;
        };
        assert_eq!(status, "Solved", "{ctx}");
        let (a, b) = (
            mpcgen_tests::sparse::cost(&p, &data, &x0, &ours),
            mpcgen_tests::sparse::cost(&p, &data, &x0, &exact),
        );
        let cost = (a - b).abs() / b.abs().max(1.0);
        let input = (0..p.nu())
            .map(|j| (ours[j] - exact[j]).abs())
            .fold(0.0, f64::max);
        assert!(
            cost <= 1e-6 && input <= 1e-5,
            "{ctx}\ncost {cost:e}, first input {input:e}"
        );
        assert!(
            mpcgen_tests::sparse::hard_violation(&p, &data, &x0, &ours) <= 1e-6,
            "{ctx}"
        );
        worst_cost = worst_cost.max(cost);
        worst_input = worst_input.max(input);
        compared += 1;
    }
    eprintln!(
        "{} extended random solvers: {compared} compared, {infeasible} infeasible; worst cost \
         error {worst_cost:e}, first input {worst_input:e}",
        EXTENDED_CASES.len()
    );
    assert!(compared >= EXTENDED_CASES.len() / 2, "{compared}");
}
