//! The generated code's promises (`docs/generated-solver.md`) that are about behaviour rather
//! than numbers.

use mpcgen_tests::{Lcg, quadcopter_state};

use crate::solvers::quad_n10 as quad;

fn bits(s: &quad::Solver) -> Vec<u64> {
    s.inputs()
        .as_flattened()
        .iter()
        .map(|u| u.to_bits())
        .collect()
}

#[test]
fn non_finite_state_is_refused_and_changes_nothing() {
    let mut rng = Lcg(77);
    let states: Vec<[f64; 12]> = (0..5).map(|_| quadcopter_state(&mut rng)).collect();
    for warm in [false, true] {
        let mut disturbed = quad::Solver::new();
        let mut clean = quad::Solver::new();
        disturbed.settings_mut().warm_start = warm;
        clean.settings_mut().warm_start = warm;
        for (k, x0) in states.iter().enumerate() {
            let a = disturbed.solve(x0).unwrap();
            let b = clean.solve(x0).unwrap();
            assert_eq!(a, b);
            assert_eq!(bits(&disturbed), bits(&clean));
            // Between good solves, bad states of every kind; they must leave no trace.
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut x = *x0;
                x[k % 12] = bad;
                assert_eq!(disturbed.solve(&x), Err(quad::SolveError::NonFiniteState));
                assert_eq!(
                    bits(&disturbed),
                    bits(&clean),
                    "a refused solve changed the inputs"
                );
            }
        }
    }
}

#[test]
fn non_finite_reference_is_refused() {
    let mut s = quad::Solver::new();
    let mut r = [0.0; 12];
    r[2] = f64::NAN;
    s.set_state_reference(&r);
    assert_eq!(
        s.solve(&[0.0; 12]),
        Err(quad::SolveError::NonFiniteReference)
    );
    s.set_state_reference(&[0.0; 12]);
    assert_eq!(s.solve(&[0.0; 12]).unwrap().status, quad::Status::Solved);
}

#[test]
fn references_move_the_solution() {
    // At the reference with zero input reference the optimal inputs are zero; a yaw
    // reference makes the solver act, and u_ref = hover offset is what it holds at rest.
    let mut s = quad::Solver::new();
    s.set_state_reference(&[0.0; 12]);
    s.solve(&[0.0; 12]).unwrap();
    assert!(
        s.first_input().iter().all(|u| u.abs() < 1e-6),
        "{:?}",
        s.first_input()
    );
    let mut yaw = [0.0; 12];
    yaw[2] = 1.0;
    s.set_state_reference(&yaw);
    s.solve(&[0.0; 12]).unwrap();
    assert!(
        s.first_input().iter().any(|u| u.abs() > 1e-2),
        "{:?}",
        s.first_input()
    );
    // With u_ref = c on every rotor and no state cost pulling elsewhere at x = x_ref, the
    // inputs move towards c.
    s.set_state_reference(&[0.0; 12]);
    s.set_input_reference(&[0.5; 4]);
    s.solve(&[0.0; 12]).unwrap();
    assert!(
        s.first_input().iter().all(|&u| u > 0.0),
        "{:?}",
        s.first_input()
    );
}

#[test]
fn inputs_respect_their_bounds_exactly() {
    let mut rng = Lcg(5);
    let mut s = quad::Solver::new();
    for _ in 0..20 {
        let mut x0 = quadcopter_state(&mut rng);
        x0[3] *= 10.0; // far away: the thrust limits are active
        s.solve(&x0).unwrap();
        for &u in s.inputs().as_flattened() {
            assert!((-0.9916..=2.4084).contains(&u), "{u}");
        }
    }
}

#[test]
fn solver_size_is_what_the_docs_say() {
    assert_eq!(core::mem::size_of::<quad::Solver>(), quad::SOLVER_BYTES);
}
