//! Every public method of the generated solver provably cannot panic: each is wrapped in a
//! function checked by dtolnay's `no-panic`, which fails the link if the optimiser leaves any
//! panic path (a failing index, an unwrap, an overflow check). That proof needs optimised
//! code without overflow checks, so the workspace's `Cargo.toml` compiles this package so in
//! every profile, `cargo test`'s too.

#[cfg(debug_assertions)]
compile_error!(
    "the no-panic proof needs this package optimised without debug assertions: see \
     [profile.dev.package.mpcgen-no-panic-tests] in the workspace's Cargo.toml"
);

mod f64_solver {
    mpcgen_macros::mpc_solver!("../../generated-example/quad.toml");
}
#[allow(
    deprecated,
    reason = "its precision warning is about accuracy; this proof is about panics"
)]
mod f32_solver {
    mpcgen_macros::mpc_solver!("../../generated-example/quad_f32.toml");
}
mod f32_lqr_solver {
    // The closed-loop recursions of feedback = "lqr".
    mpcgen_macros::mpc_solver!("../../generated-example/feedback/quad_f32_lqr.toml");
}
mod eigen_solver {
    // The eigenbasis KKT back end (continuous rho, the finish through the basis).
    mpcgen_macros::mpc_solver!("../../generated-example/eigen/quad.toml");
}
mod soft_solver {
    // Soft bounds: their z step, and the finish with rows beyond their bounds.
    mpcgen_macros::mpc_solver!("../../generated-example/soft/quad_soft_altitude.toml");
}
mod rates_solver {
    // Rate rows and weights, run-time data (trajectories, bounds, predicted states).
    mpcgen_macros::mpc_solver!("../fixtures/double_integrator_rates.toml");
}
mod runtime_solver {
    mpcgen_macros::mpc_solver!("../fixtures/extensions/runtime_lqr.toml");
}
mod small {
    // Straight-line triangular solves (few variables) instead of table loops.
    mpcgen_macros::mpc_solver!("../fixtures/oscillator.toml");
}

macro_rules! proven {
    ($name:ident, $m:ident) => {
        mod $name {
            use super::$m::*;
            use no_panic::no_panic;

            #[no_panic]
            pub fn new() -> Solver {
                Solver::new()
            }
            #[no_panic]
            pub fn solve(s: &mut Solver, x0: &[Real; NX]) -> Result<Info, SolveError> {
                s.solve(x0)
            }
            #[no_panic]
            pub fn first_input(s: &Solver) -> [Real; NU] {
                s.first_input()
            }
            #[no_panic]
            pub fn inputs(s: &Solver) -> [[Real; NU]; HORIZON] {
                *s.inputs()
            }
            #[no_panic]
            pub fn duals(s: &Solver) -> [Real; NC] {
                *s.constraint_duals()
            }
            #[no_panic]
            pub fn references(s: &mut Solver, x: &[Real; NX], u: &[Real; NU]) {
                s.set_state_reference(x);
                s.set_input_reference(u);
            }
            #[no_panic]
            pub fn settings(s: &mut Solver, warm: bool, max_iter: u32) {
                let st = s.settings_mut();
                st.warm_start = warm;
                st.max_iter = max_iter;
            }
            #[no_panic]
            pub fn polish(s: &mut Solver, on: bool) {
                s.settings_mut().polish = on;
            }
            #[no_panic]
            pub fn step(x: &[Real; NX], u: &[Real; NU]) -> [Real; NX] {
                predict(x, u)
            }
        }
    };
}

proven!(f64_checked, f64_solver);
proven!(f32_checked, f32_solver);
proven!(f32_lqr_checked, f32_lqr_solver);
proven!(eigen_checked, eigen_solver);
proven!(soft_checked, soft_solver);
proven!(rates_checked, rates_solver);
proven!(runtime_checked, runtime_solver);
proven!(small_checked, small);

/// The setters and getters that only some solvers have: run-time data, the previous input and
/// the affine term.
mod extensions_checked {
    use no_panic::no_panic;

    use super::rates_solver as r;
    use super::runtime_solver as d;

    #[no_panic]
    pub fn bounds(
        s: &mut d::Solver,
        lo: &[f64; 1],
        hi: &[f64; 1],
        xl: &[f64; 2],
        xh: &[f64; 2],
    ) -> bool {
        s.set_input_bounds(lo, hi).is_ok() && s.set_state_bounds(xl, xh).is_ok()
    }
    #[no_panic]
    pub fn trajectories(s: &mut d::Solver, x: &[[f64; 2]; d::HORIZON], u: &[[f64; 1]; d::HORIZON]) {
        s.set_state_reference_trajectory(x);
        s.set_input_reference_trajectory(u);
    }
    #[no_panic]
    pub fn predicted(s: &d::Solver) -> [[f64; 2]; d::HORIZON] {
        s.predicted_states()
    }
    #[no_panic]
    pub fn previous(s: &mut r::Solver, u: &[f64; 1]) {
        s.set_previous_input(u);
    }
}

/// Every function of the C interface, on a solver that has each kind (`[c_api]` with soft
/// bounds, rates, an affine term and every run-time datum): nothing may unwind into C.
mod c_solver {
    mpcgen_macros::mpc_solver!("../../generated-example/c/di.toml");
}

#[allow(
    unsafe_code,
    reason = "calls of the C functions, with the pointers they check"
)]
mod c_checked {
    use no_panic::no_panic;

    use super::c_solver::Solver;
    use super::c_solver::c_api::*;

    /// `extern "C"` functions under `no_panic`, each with its own parameters.
    macro_rules! checked {
        ($($name:ident => $c:ident($($arg:ident: $ty:ty),*);)*) => {
            $(
                #[no_panic]
                pub fn $name($($arg: $ty),*) -> i32 {
                    // SAFETY: the callers below pass valid pointers, NULL, or misaligned ones,
                    // all of which the functions take.
                    unsafe { $c($($arg),*) }
                }
            )*
        };
    }

    checked! {
        init => di_init(s: *mut Solver);
        solve => di_solve(s: *mut Solver, x0: *const f64, info: *mut CInfo);
        first_input => di_first_input(s: *const Solver, u: *mut f64);
        inputs => di_inputs(s: *const Solver, u: *mut f64);
        duals => di_constraint_duals(s: *const Solver, y: *mut f64);
        state_reference => di_set_state_reference(s: *mut Solver, x: *const f64);
        input_reference => di_set_input_reference(s: *mut Solver, u: *const f64);
        state_trajectory => di_set_state_reference_trajectory(s: *mut Solver, x: *const f64);
        input_trajectory => di_set_input_reference_trajectory(s: *mut Solver, u: *const f64);
        input_bounds => di_set_input_bounds(s: *mut Solver, lo: *const f64, hi: *const f64);
        state_bounds => di_set_state_bounds(s: *mut Solver, lo: *const f64, hi: *const f64);
        predicted => di_predicted_states(s: *const Solver, x: *mut f64);
        previous => di_set_previous_input(s: *mut Solver, u: *const f64);
        affine => di_set_affine_term(s: *mut Solver, c: *const f64);
        get_settings => di_get_settings(s: *const Solver, out: *mut CSettings);
        set_settings => di_set_settings(s: *mut Solver, new: *const CSettings);
        predict => di_predict(x: *const f64, u: *const f64, next: *mut f64);
    }
}

/// Calls every wrapper of a `proven!` module once (a wrapper that is never called might not
/// be linked, and then not proven), from the state `x`.
macro_rules! run_all {
    ($checked:ident, $m:ident, $x:expr) => {{
        let mut s = $checked::new();
        $checked::settings(&mut s, true, 1000);
        $checked::references(&mut s, &[0.0; $m::NX], &[0.0; $m::NU]);
        $checked::polish(&mut s, true);
        assert_eq!(
            $checked::solve(&mut s, &$x).unwrap().status,
            $m::Status::Solved
        );
        assert_eq!($checked::first_input(&s), $checked::inputs(&s)[0]);
        let _ = ($checked::duals(&s), $checked::step(&$x, &[0.0; $m::NU]));
    }};
}

#[test]
fn checked_c_functions_run() {
    use c_checked as c;
    use c_solver::{HORIZON, NC, NX};
    let mut s = core::mem::MaybeUninit::<c_solver::Solver>::uninit();
    let s = s.as_mut_ptr();
    let (x, mut u) = ([0.2, 0.1], [0.0]);
    let (mut plan, mut states, mut duals) = ([0.0; HORIZON], [0.0; HORIZON * NX], [0.0; NC]);
    let mut info = core::mem::MaybeUninit::<c_solver::c_api::CInfo>::uninit();
    let mut settings = core::mem::MaybeUninit::<c_solver::c_api::CSettings>::uninit();
    assert_eq!(c::init(s), 0);
    assert_eq!(c::get_settings(s, settings.as_mut_ptr()), 0);
    assert_eq!(c::set_settings(s, settings.as_ptr()), 0);
    assert_eq!(c::state_reference(s, x.as_ptr()), 0);
    assert_eq!(c::input_reference(s, u.as_ptr()), 0);
    assert_eq!(c::state_trajectory(s, states.as_ptr()), 0);
    assert_eq!(c::input_trajectory(s, plan.as_ptr()), 0);
    assert_eq!(c::input_bounds(s, [-1.0].as_ptr(), [1.0].as_ptr()), 0);
    assert_eq!(
        c::state_bounds(s, [1.0, 0.0].as_ptr(), [0.0, 0.0].as_ptr()),
        -5
    );
    assert_eq!(c::previous(s, u.as_ptr()), 0);
    assert_eq!(c::affine(s, [0.0, 0.0].as_ptr()), 0);
    assert_eq!(c::solve(s, x.as_ptr(), info.as_mut_ptr()), 0);
    assert_eq!(
        c::solve(s, [f64::NAN, 0.0].as_ptr(), core::ptr::null_mut()),
        -2
    );
    assert_eq!(c::first_input(s, u.as_mut_ptr()), 0);
    assert_eq!(c::inputs(s, plan.as_mut_ptr()), 0);
    assert_eq!(c::duals(s, duals.as_mut_ptr()), 0);
    assert_eq!(c::predicted(s, states.as_mut_ptr()), 0);
    assert_eq!(c::predict(x.as_ptr(), u.as_ptr(), states.as_mut_ptr()), 0);
    assert_eq!(c::first_input(core::ptr::null(), u.as_mut_ptr()), -1);
}

#[test]
fn checked_wrappers_run() {
    // The proofs are at link time; running them shows the wrappers are the real thing.
    let mut s = f64_checked::new();
    f64_checked::settings(&mut s, true, 1000);
    f64_checked::references(&mut s, &[0.0; 12], &[0.0; 4]);
    let x = [0.1, -0.1, 0.0, 0.5, 0.5, 0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let info = f64_checked::solve(&mut s, &x).unwrap();
    assert!(info.status == f64_solver::Status::Solved && info.polished);
    // The same solve without the exact finish: ADMM alone.
    let mut plain = f64_checked::new();
    f64_checked::polish(&mut plain, false);
    assert!(!f64_checked::solve(&mut plain, &x).unwrap().polished);
    assert_eq!(f64_checked::first_input(&s), f64_checked::inputs(&s)[0]);
    let _ = (f64_checked::duals(&s), f64_checked::step(&x, &[0.0; 4]));
    run_all!(soft_checked, soft_solver, x);
    run_all!(rates_checked, rates_solver, [0.2, 0.1]);
    run_all!(runtime_checked, runtime_solver, [0.2, 0.1]);
    let mut d = runtime_checked::new();
    assert!(extensions_checked::bounds(
        &mut d,
        &[-1.0],
        &[1.0],
        &[f64::NEG_INFINITY, -0.5],
        &[f64::INFINITY, 0.5]
    ));
    extensions_checked::trajectories(&mut d, &[[0.1, 0.0]; 3], &[[0.0]; 3]);
    assert!(runtime_checked::solve(&mut d, &[0.2, 0.1]).is_ok());
    let _ = extensions_checked::predicted(&d);
    let mut r = rates_checked::new();
    extensions_checked::previous(&mut r, &[0.5]);
    assert!(rates_checked::solve(&mut r, &[0.2, 0.1]).is_ok());
    assert!(f64_checked::solve(&mut s, &[f64::NAN; 12]).is_err());

    let mut s = eigen_checked::new();
    eigen_checked::settings(&mut s, true, 1000);
    eigen_checked::references(&mut s, &[0.0; 12], &[0.0; 4]);
    let info = eigen_checked::solve(&mut s, &x).unwrap();
    assert!(info.status == eigen_solver::Status::Solved && info.polished);
    eigen_checked::polish(&mut s, false);
    assert!(!eigen_checked::solve(&mut s, &x).unwrap().polished);
    let _ = (
        eigen_checked::first_input(&s),
        eigen_checked::inputs(&s),
        eigen_checked::duals(&s),
        eigen_checked::step(&x, &[0.0; 4]),
    );

    let mut s = f32_checked::new();
    f32_checked::polish(&mut s, true);
    f32_checked::settings(&mut s, false, 1000);
    let x32 = x.map(|v| v as f32);
    assert_eq!(
        f32_checked::solve(&mut s, &x32).unwrap().status,
        f32_solver::Status::Solved
    );
    let _ = (
        f32_checked::first_input(&s),
        f32_checked::inputs(&s),
        f32_checked::duals(&s),
    );
    f32_checked::references(&mut s, &[0.0; 12], &[0.0; 4]);
    let _ = f32_checked::step(&x32, &[0.0; 4]);

    let mut s = f32_lqr_checked::new();
    f32_lqr_checked::polish(&mut s, true);
    f32_lqr_checked::settings(&mut s, true, 1000);
    f32_lqr_checked::references(&mut s, &[0.0; 12], &[0.0; 4]);
    assert_eq!(
        f32_lqr_checked::solve(&mut s, &x32).unwrap().status,
        f32_lqr_solver::Status::Solved
    );
    assert_eq!(
        f32_lqr_checked::first_input(&s),
        f32_lqr_checked::inputs(&s)[0]
    );
    let _ = (
        f32_lqr_checked::duals(&s),
        f32_lqr_checked::step(&x32, &[0.0; 4]),
    );

    let mut s = small_checked::new();
    small_checked::polish(&mut s, true);
    small_checked::settings(&mut s, true, 1000);
    small_checked::references(&mut s, &[0.0; 2], &[0.0]);
    assert_eq!(
        small_checked::solve(&mut s, &[0.2, -0.3]).unwrap().status,
        small::Status::Solved
    );
    let _ = (
        small_checked::first_input(&s),
        small_checked::inputs(&s),
        small_checked::duals(&s),
    );
    let _ = small_checked::step(&[0.2, -0.3], &[0.0]);
}
