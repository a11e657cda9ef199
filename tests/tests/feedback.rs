//! Prestabilised condensing (`feedback = "lqr"`) is what makes f32 usable at long horizons:
//! on the quadcopter at N = 40 the f32 solver solves every closed-loop QP and lands where the
//! f64 solver does, the f64 solver in V matches the open-loop QP's exact answer, and references
//! set at run time move both forms to the same inputs.

use mpcgen_tests::{Accuracy, ClarabelQp, Lcg, quadcopter_state};

use crate::solvers::quad_n40_f32_lqr as lqr40_f32;
use crate::solvers::quad_n40_lqr as lqr40;

const X_REF: [f64; 12] = mpcgen_tests::QUADCOPTER_X_REF;
/// f32 against f64 at the same tolerance: rounding, not the tolerance, must set the gap.
const F32_GAP: f64 = 1e-3;

/// Closed loops from x0 = 0 and seeded random states, driven by the f64 solver's input.
fn closed_loop_states() -> Vec<[f64; 12]> {
    let mut rng = Lcg(4242);
    let mut states = Vec::new();
    let mut f64_solver = lqr40::Solver::new();
    for start in 0..4 {
        let mut x = if start == 0 {
            [0.0; 12]
        } else {
            quadcopter_state(&mut rng)
        };
        for _ in 0..15 {
            states.push(x);
            f64_solver.solve(&x).unwrap();
            x = lqr40::predict(&x, &f64_solver.first_input());
        }
    }
    states
}

#[test]
fn f32_solves_what_f64_solves_at_n40() {
    let (mut s64, mut s32) = (lqr40::Solver::new(), lqr40_f32::Solver::new());
    // The f64 solver at the f32 file's tolerance.
    let eps = f64::from(lqr40_f32::Settings::DEFAULT.eps_abs);
    s64.settings_mut().eps_abs = eps;
    s64.settings_mut().eps_rel = eps;
    let mut worst = 0.0f64;
    for (k, x) in closed_loop_states().iter().enumerate() {
        let a = s64.solve(x).unwrap();
        let b = s32.solve(&x.map(|v| v as f32)).unwrap();
        assert_eq!(a.status, lqr40::Status::Solved, "state {k}: {a:?}");
        assert_eq!(b.status, lqr40_f32::Status::Solved, "state {k}: {b:?}");
        let (u64_, u32_) = (s64.first_input(), s32.first_input());
        let gap = (0..4)
            .map(|j| (f64::from(u32_[j]) - u64_[j]).abs())
            .fold(0.0, f64::max);
        assert!(gap <= F32_GAP, "state {k}: f32 {u32_:?} vs f64 {u64_:?}");
        worst = worst.max(gap);
    }
    eprintln!("N = 40, feedback = lqr: worst f32-f64 first-input gap {worst:e}");
}

#[test]
fn prestabilised_solution_is_the_open_loop_qps() {
    let file = "../generated-example/feedback/quad_n40_lqr.toml";
    let source = std::fs::read_to_string(format!("{}/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    // The exact answer of the QP in the inputs: the same file without feedback.
    let open = source.replace("feedback = \"lqr\"", "feedback = \"none\"");
    assert_ne!(open, source);
    let open = mpcgen::prepare(&open, file).unwrap();
    assert!(open.problem.gain.is_none());
    let mut reference = ClarabelQp::new(&open, &X_REF, &[0.0; 4], Accuracy::Exact).unwrap();
    let mut solver = lqr40::Solver::new();
    let s = solver.settings_mut();
    s.eps_abs = 1e-6;
    s.eps_rel = 1e-6;
    s.max_iter = 20_000;
    for (k, x) in closed_loop_states().iter().enumerate().step_by(3) {
        let info = solver.solve(x).unwrap();
        assert_eq!(info.status, lqr40::Status::Solved, "state {k}: {info:?}");
        let exact = reference.solve(x).unwrap();
        let err = solver
            .inputs()
            .as_flattened()
            .iter()
            .zip(exact.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-3, "state {k}: inputs {err:e} from the exact ones");
    }
}

use crate::solvers::quad_n10 as plain10;
use crate::solvers::quad_n10_lqr as lqr10;

#[test]
fn references_set_at_run_time_move_both_forms_alike() {
    let (mut plain, mut lqr) = (plain10::Solver::new(), lqr10::Solver::new());
    let tight = |eps: &mut f64, rel: &mut f64, max_iter: &mut u32| {
        (*eps, *rel, *max_iter) = (1e-8, 1e-8, 100_000);
    };
    let s = plain.settings_mut();
    tight(&mut s.eps_abs, &mut s.eps_rel, &mut s.max_iter);
    let s = lqr.settings_mut();
    tight(&mut s.eps_abs, &mut s.eps_rel, &mut s.max_iter);
    let mut rng = Lcg(31);
    for trial in 0..5 {
        let x0 = quadcopter_state(&mut rng);
        let mut x_ref = [0.0; 12];
        x_ref[3] = rng.uniform(-1.0, 1.0);
        x_ref[5] = rng.uniform(0.0, 1.0);
        let u_ref = [rng.uniform(-0.1, 0.1); 4];
        plain.set_state_reference(&x_ref);
        plain.set_input_reference(&u_ref);
        lqr.set_state_reference(&x_ref);
        lqr.set_input_reference(&u_ref);
        assert_eq!(plain.solve(&x0).unwrap().status, plain10::Status::Solved);
        assert_eq!(lqr.solve(&x0).unwrap().status, lqr10::Status::Solved);
        let gap = plain
            .inputs()
            .as_flattened()
            .iter()
            .zip(lqr.inputs().as_flattened())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            gap <= 1e-5,
            "trial {trial}: the two forms differ by {gap:e}"
        );
    }
}
