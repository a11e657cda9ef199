//! Closed-loop traces of every fixture and of the quadcopter at N = 10 and 40 (f64, f32,
//! `feedback = "lqr"`), pinned as snapshots: the iterations, the status and a digest of the
//! bits of every planned input at every step, cold and warm started, and where the solver has
//! the exact finish, cold with it off: a cold start tries the finish on the empty set first,
//! which usually solves the QP without an ADMM iteration, so ADMM's own arithmetic is pinned
//! by that third pass.
//!
//! A change to the emitter that is meant to keep the generated solvers' arithmetic (a
//! refactor, new docs, a new layout) must leave these snapshots untouched; one that changes
//! the arithmetic shows here which solvers and steps it changed.

use mpcgen_tests::{Lcg, quadcopter_starts};

/// Closed-loop steps per start.
const STEPS: usize = 50;

/// FNV-1a, over 64-bit words: enough to tell any two input sequences apart in a snapshot.
fn fnv(hash: &mut u64, word: u64) {
    for byte in word.to_le_bytes() {
        *hash ^= u64::from(byte);
        *hash = hash.wrapping_mul(0x100_0000_01b3);
    }
}

/// The trace of module `$m` flown from each of `$starts` (f64 states), cold then warm, then
/// (given `admm`, for a solver with the exact finish) cold with the finish off: the plant is
/// the module's own `predict`, in its own scalar type.
macro_rules! trace {
    ($m:ident, $starts:expr $(, $admm:ident)?) => {{
        use $m::{Real, Solver, Status};
        let mut out = String::new();
        #[allow(unused_mut, reason = "the third pass is for solvers with the finish")]
        let mut passes = vec![("cold", false, false), ("warm", true, false)];
        $(
            let _ = stringify!($admm);
            passes.push(("ADMM alone, cold", false, true));
        )?
        for (pass, warm, alone) in passes {
            let _ = alone;
            for (s, x0) in $starts.iter().enumerate() {
                let mut solver = Solver::new();
                solver.settings_mut().warm_start = warm;
                $(
                    let _ = stringify!($admm);
                    solver.settings_mut().polish = !alone;
                )?
                let mut x: [Real; $m::NX] = core::array::from_fn(|i| x0[i] as Real);
                let mut hash = 0xcbf2_9ce4_8422_2325_u64;
                let mut iterations = Vec::new();
                let mut unsolved = 0;
                for _ in 0..STEPS {
                    let info = solver.solve(&x).unwrap();
                    iterations.push(info.iterations.to_string());
                    if info.status != Status::Solved {
                        unsolved += 1;
                    }
                    fnv(&mut hash, u64::from(info.iterations));
                    for v in solver.inputs().as_flattened() {
                        fnv(&mut hash, f64::from(*v).to_bits());
                    }
                    x = $m::predict(&x, &solver.first_input());
                }
                out += &format!(
                    "{pass} start {s}: {unsolved} unsolved, inputs {hash:016x}, iterations {}\n",
                    iterations.join(" ")
                );
            }
        }
        out
    }};
}

/// Seeded states in [-0.8, 0.8) for the small fixtures.
fn small_starts<const NX: usize>(seed: u64) -> Vec<[f64; NX]> {
    let mut rng = Lcg(seed);
    (0..3)
        .map(|_| core::array::from_fn(|_| rng.uniform(-0.8, 0.8)))
        .collect()
}

/// A test named for its module of `crate::solvers`, tracing it from `$starts` (which may
/// name the module `m`); `admm` for a solver with the exact finish.
macro_rules! traced {
    ($m:ident, $starts:expr $(, $admm:ident)?) => {
        #[test]
        fn $m() {
            use crate::solvers::$m as m;
            insta::assert_snapshot!(trace!(m, $starts $(, $admm)?));
        }
    };
}

macro_rules! fixture {
    ($m:ident) => {
        traced!($m, small_starts::<{ m::NX }>(7), admm);
    };
}

macro_rules! quadcopter {
    ($m:ident) => {
        traced!($m, quadcopter_starts(3), admm);
    };
}

fixture!(dare_terminal);
fixture!(double_integrator);
fixture!(double_integrator_f32);
fixture!(double_integrator_eigen);
fixture!(double_integrator_lqr);
fixture!(double_integrator_soft);
fixture!(double_integrator_affine);
fixture!(double_integrator_runtime);
fixture!(double_integrator_rates);
fixture!(double_integrator_outputs);
fixture!(oscillator);
fixture!(references);
fixture!(relaxed_fixed_rho);

quadcopter!(quad_n10);
quadcopter!(quad_n10_f32);
quadcopter!(quad_n10_lqr);
quadcopter!(quad_n10_f32_lqr);
quadcopter!(quad_n40);
// Without the finish: cond(H) is beyond f32, and generated only because the file says
// allow_ill_conditioned = true.
traced!(quad_n40_f32, quadcopter_starts(3));
quadcopter!(quad_n40_lqr);
quadcopter!(quad_n40_f32_lqr);
quadcopter!(quad_n10_eigen);
quadcopter!(quad_n40_eigen);
quadcopter!(quad_n40_f32_lqr_eigen);

/// The fixture list above is complete.
#[test]
fn every_fixture_is_traced() {
    let listed = include_str!("trace.rs");
    for name in mpcgen_tests::fixture_names() {
        let stem = mpcgen_tests::fixture_stem(&name);
        assert!(
            listed.contains(&format!("fixture!({stem});")),
            "{name} is not traced in trace.rs"
        );
    }
}
