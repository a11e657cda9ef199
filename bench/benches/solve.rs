//! One `solve` of the generated a-ADMM quadcopter solver at N = 10 and N = 40 (`cargo bench
//! -p mpcgen-bench --features solvers`) at eps 1e-4, on a state six steps into a closed loop
//! from a random start of the benchmark's box: cold, and warm from the solution one step
//! before, shifted. And the hard ones: the first QP of each of the benchmark's 21 closed loops,
//! solved cold, where the exact finish walks from no active row to sets of up to a dozen.

use mpcgen_bench::generated::{aadmm_n10, aadmm_n40};
use mpcgen_bench::{Generated, quad_starts};

fn main() {
    divan::main();
}

/// The states five and six steps into a closed loop from a random start of the benchmark's
/// box (typical QPs, not the hard first one).
fn states<G: Generated>() -> (Vec<f64>, Vec<f64>) {
    let mut x = quad_starts(1).pop().expect("one random start");
    let mut solver = G::configured(Some((1e-4, 1e-4)), true, true);
    let mut previous = x.clone();
    for _ in 0..6 {
        solver.solve(&x);
        let next = G::predict(&x, &solver.first_input());
        previous = std::mem::replace(&mut x, next);
    }
    (previous, x)
}

fn cold<G: Generated>(bencher: divan::Bencher) {
    let (_, x) = states::<G>();
    let mut solver = G::configured(Some((1e-4, 1e-4)), false, true);
    bencher.bench_local(|| solver.solve(divan::black_box(&x)));
}

fn warm<G: Generated + Clone>(bencher: divan::Bencher) {
    let (x0, x1) = states::<G>();
    let mut solver = G::configured(Some((1e-4, 1e-4)), true, true);
    solver.solve(&x0);
    // Each measured solve starts from the same warm start: the solution at x0, shifted.
    bencher
        .with_inputs(|| solver.clone())
        .bench_local_values(|mut s| s.solve(divan::black_box(&x1)));
}

#[divan::bench]
fn cold_n10(bencher: divan::Bencher) {
    cold::<aadmm_n10::Solver>(bencher);
}

#[divan::bench]
fn cold_n40(bencher: divan::Bencher) {
    cold::<aadmm_n40::Solver>(bencher);
}

#[divan::bench]
fn warm_n10(bencher: divan::Bencher) {
    warm::<aadmm_n10::Solver>(bencher);
}

#[divan::bench]
fn warm_n40(bencher: divan::Bencher) {
    warm::<aadmm_n40::Solver>(bencher);
}

/// The 21 first QPs of the closed loops (from hover and 20 random starts), each solved cold.
fn first_qps<G: Generated>(bencher: divan::Bencher) {
    let starts = quad_starts(20);
    let mut solver = G::configured(Some((1e-4, 1e-4)), false, true);
    bencher.bench_local(|| {
        for x in &starts {
            solver.solve(divan::black_box(x));
        }
    });
}

#[divan::bench]
fn first_qps_n10(bencher: divan::Bencher) {
    first_qps::<aadmm_n10::Solver>(bencher);
}

#[divan::bench]
fn first_qps_n40(bencher: divan::Bencher) {
    first_qps::<aadmm_n40::Solver>(bencher);
}
