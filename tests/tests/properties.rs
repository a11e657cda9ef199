//! Property tests over seeded random problems (see `src/random.rs` for what is drawn): the
//! generated solvers of 40 of them, every other one with `kkt = "eigen"` (`backends.rs` holds
//! the two back ends to the same answers), are compiled by `solvers/build.rs`. For each, from
//! x0 = 0 with eps = 1e-7, with the exact finish and with ADMM alone (a cold start's finish
//! walks from the unconstrained minimum and usually needs no ADMM iteration), the solution must
//! match Clarabel's objective and satisfy the KKT conditions of the condensed QP.

use mpcgen_tests::{objective, reference_solution};
use nalgebra::DVector;

use mpcgen_test_solvers::properties::{CASES, EXTENDED_CASES, PRECISION_CASES, UNSTABLE_CASES};

const EPS: f64 = 1e-7;
/// Objective: relative error against Clarabel (absolute below an objective of 1).
const OBJECTIVE_TOL: f64 = 1e-4;
/// KKT: stationarity relative to the size of the gradient terms, feasibility and
/// complementarity in the units of the constraint rows.
const KKT_TOL: f64 = 1e-5;

#[test]
fn random_problems_match_clarabel_and_satisfy_kkt() {
    assert!(CASES.len() >= 40);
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
/// drawn on top, either back end, against the problem as written in Clarabel: where it has a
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

/// Random open-loop unstable plants (spectral radius 1.05-1.3, N = 20-60, output rows, states
/// near their bounds; `src/random.rs`), at the defaults, every QP classified by Clarabel: no
/// `Solved` on an infeasible QP (one not even within the tolerances), no `PrimalInfeasible` on
/// a feasible one, and no `Solved` plan further from the optimum than stated (polished: first
/// input within 1e-6 relative; ADMM's: `||U - U*||_2 <= sqrt(eps_abs) (1 + max |u|)`), with the
/// exact finish and with ADMM alone.
/// 200 states per problem, each solved with and without the finish: 4,000 QPs (about 15 s).
#[test]
fn unstable_plants_keep_what_solved_promises() {
    unstable_plants(200, 2);
}

fn unstable_plants(per_case: usize, seed: u64) {
    use mpcgen_tests::sparse::{self, Verdict};
    use std::collections::BTreeMap;
    let mut statuses: BTreeMap<String, usize> = BTreeMap::new();
    let mut classes: BTreeMap<&str, usize> = BTreeMap::new();
    let (mut worst_polished, mut worst_admm) = (0.0f64, 0.0f64);
    let mut rng = mpcgen_tests::Lcg(0x5ab1e ^ seed);
    for (k, case) in UNSTABLE_CASES.iter().enumerate() {
        let p = mpcgen::prepare(case.toml, "unstable.toml").unwrap().problem;
        let (eps_abs, eps_rel) = (p.settings.eps_abs, p.settings.eps_rel);
        let data = sparse::Data::of(&p);
        // States up to 1.5 times their bounds (or 1 where unbounded): some plans cannot meet
        // them.
        let states: Vec<Vec<f64>> = (0..per_case)
            .map(|_| {
                (0..p.nx())
                    .map(|i| {
                        let scale = if p.x_max[i].is_finite() {
                            p.x_max[i]
                        } else {
                            1.0
                        };
                        rng.uniform(-1.5, 1.5) * scale
                    })
                    .collect()
            })
            .collect();
        let verdicts: Vec<Verdict> = states
            .iter()
            .map(|x0| mpcgen_tests::exact_plan(&p, &data, x0))
            .collect();
        let runs = [true, false].map(|polish| (case.solve)(&states, polish));
        let solves = runs
            .into_iter()
            .flatten()
            .zip(states.iter().zip(&verdicts).cycle());
        for (outcome, (x0, verdict)) in solves {
            let out = outcome.expect("finite states");
            let ctx = format!("case {k} from {x0:?}:\n{}", case.toml);
            *statuses
                .entry(format!("{} ({})", out.status, out.finish))
                .or_default() += 1;
            *classes
                .entry(match verdict {
                    Verdict::Feasible(_) => "feasible",
                    Verdict::Infeasible => "infeasible",
                    Verdict::Unknown => "unknown to Clarabel",
                })
                .or_default() += 1;
            // A proof of infeasibility, ADMM's or the finish's, stands only where there is none.
            assert!(
                out.status != "PrimalInfeasible" || !matches!(verdict, Verdict::Feasible(_)),
                "{ctx}\nPrimalInfeasible ({}) on a QP Clarabel solves",
                out.finish
            );
            if out.status != "Solved" {
                continue;
            }
            let largest_bound = p
                .x_min
                .iter()
                .chain(&p.x_max)
                .chain(p.outputs.iter().flat_map(|(_, lo, hi)| lo.iter().chain(hi)))
                .filter(|b| b.is_finite())
                .fold(0.0f64, |a, b| a.max(b.abs()));
            let violation = sparse::hard_violation(&p, &data, x0, &out.inputs);
            assert!(
                violation <= eps_abs + eps_rel * largest_bound,
                "{ctx}\nSolved with a bound violated by {violation:e}"
            );
            match verdict {
                Verdict::Feasible(exact) => {
                    let polished = out.finish == "Polished";
                    let share = mpcgen_tests::share_of_promise(
                        &out.inputs,
                        exact,
                        p.nu(),
                        polished,
                        1e-6,
                        eps_abs,
                    );
                    let worst = if polished {
                        &mut worst_polished
                    } else {
                        &mut worst_admm
                    };
                    *worst = worst.max(share);
                    assert!(share <= 1.0, "{ctx}\n{share:.3} of what Solved promises");
                }
                Verdict::Infeasible => {
                    // Solved may stand only where the QP is feasible within the tolerances.
                    let mut relaxed = p.clone();
                    let widen = |b: &mut f64, by: f64| *b += by * (eps_abs + eps_rel * b.abs());
                    for i in 0..relaxed.nx() {
                        widen(&mut relaxed.x_min[i], -1.0);
                        widen(&mut relaxed.x_max[i], 1.0);
                    }
                    if let Some((_, lo, hi)) = relaxed.outputs.as_mut() {
                        lo.iter_mut().for_each(|b| widen(b, -1.0));
                        hi.iter_mut().for_each(|b| widen(b, 1.0));
                    }
                    assert_ne!(
                        sparse::classify(&relaxed, &data, x0),
                        Verdict::Infeasible,
                        "{ctx}\nSolved on an infeasible QP"
                    );
                    *classes
                        .entry("infeasible, Solved within the tolerances")
                        .or_default() += 1;
                }
                Verdict::Unknown => {}
            }
        }
    }
    let total: usize = statuses.values().sum();
    eprintln!(
        "{total} QPs of {} unstable plants: statuses {statuses:?}; Clarabel: {classes:?}; worst \
         polished first input {:e}, worst ADMM distance {worst_admm:.3} of the stated",
        UNSTABLE_CASES.len(),
        worst_polished * 1e-6
    );
    assert!(total >= 2 * per_case * UNSTABLE_CASES.len());
    assert!(
        classes.get("infeasible").is_some_and(|&n| n > 0),
        "{classes:?}"
    );
}

/// The exact finish's answers are as exact as stated, across the problems on which it once was
/// not (`random::precision_problem`: two integrators weighted 1 to 1e8, and a scalar unstable
/// plant at horizons up to past the refusal; f64 and f32, both back ends, eps 1e-5 to 1e-2,
/// the feedback unset or `"none"`). Each is solved warm along a sequence of states that makes
/// the optimum leave a bound the previous plan held (`[1, 6]` then `[1, s]` for the
/// integrators). Every polished first input must be within the stated accuracy of the exact
/// plan (`mpcgen_tests::polished_accuracy`); every answer of ADMM alone within the distance
/// `Solved` promises, where the reference resolves that.
#[test]
fn polished_answers_are_as_exact_as_stated_over_weights_and_horizons() {
    use mpcgen_tests::sparse::{self, Verdict};
    let mut rng = mpcgen_tests::Lcg(0x9ec1);
    let (mut polished, mut admm, mut worst) = (0, 0, 0.0f64);
    for case in PRECISION_CASES {
        let prepared = mpcgen::prepare(case.toml, "precision.toml").unwrap();
        let p = &prepared.problem;
        let accuracy = mpcgen_tests::polished_accuracy(&prepared);
        let data = sparse::Data::of(p);
        let states: Vec<Vec<f64>> = (0..16)
            .map(|k| match (p.nx(), k % 2) {
                (2, 0) => vec![1.0, 6.0],
                (2, _) => vec![1.0, rng.uniform(1.0, 2.0)],
                _ => vec![rng.uniform(-2.2, 2.2)],
            })
            .collect();
        let outcomes = (case.solve)(&states, true);
        for (out, x0) in outcomes.into_iter().zip(&states) {
            let out = out.expect("finite states");
            let ctx = format!("from {x0:?} (accuracy {accuracy:e}):\n{}", case.toml);
            let exact = match mpcgen_tests::exact_plan(p, &data, x0) {
                Verdict::Feasible(exact) => exact,
                Verdict::Infeasible => {
                    assert_ne!(out.finish, "Polished", "{ctx}\npolished an infeasible QP");
                    continue;
                }
                Verdict::Unknown => continue,
            };
            if out.status != "Solved" {
                continue;
            }
            let was_polished = out.finish == "Polished";
            // ADMM's distance is checked where the reference resolves it.
            if !was_polished && prepared.condensed.h_condition * f64::EPSILON > 1e-8 {
                continue;
            }
            let share = mpcgen_tests::share_of_promise(
                &out.inputs,
                &exact,
                p.nu(),
                was_polished,
                accuracy,
                p.settings.eps_abs,
            );
            assert!(share <= 1.0, "{ctx}\n{share:.3} of what Solved promises");
            if was_polished {
                polished += 1;
                worst = worst.max(share);
            } else {
                admm += 1;
            }
        }
    }
    eprintln!(
        "{} problems: {polished} polished answers, worst error {worst:.3} of the stated \
         accuracy; {admm} answers of ADMM alone within the stated distance",
        PRECISION_CASES.len()
    );
    assert!(polished >= 4 * PRECISION_CASES.len(), "{polished}");
}
