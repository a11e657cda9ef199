//! Every valid fixture compiles through `mpc_solver!` (its module in `solvers.rs`), and every
//! item of the API contract (the README's API list) is used on it, so a fixture whose expansion
//! does not build, or an API item that goes missing, fails here.

/// The items of the penalty: the ladder's rungs, or the continuous rho's range.
macro_rules! penalty {
    (ladder, $rho:expr) => {{
        let _: usize = RUNGS;
        assert_eq!(RHO_LADDER.len(), RUNGS);
        assert!(RHO_LADDER.windows(2).all(|w| w[0] < w[1]));
        assert!(RHO_LADDER.contains(&$rho));
    }};
    (eigen, $rho:expr) => {{
        let (lo, hi): (Real, Real) = (RHO_MIN, RHO_MAX);
        assert!(lo <= $rho && $rho <= hi, "{} in [{lo}, {hi}]", $rho);
    }};
}

/// Uses every public item of one generated module and checks the basics of a solve.
macro_rules! exercise {
    ($m:ident) => {
        exercise!($m, ladder);
    };
    ($m:ident, $kkt:ident) => {
        #[test]
        fn $m() {
            use crate::solvers::$m::*;
            let _: usize = NX + NU + HORIZON + NV + NC + NS;
            let _: usize = TABLE_BYTES + SOLVER_BYTES + MACS_PER_ITERATION;
            assert_eq!(core::mem::size_of::<Solver>(), SOLVER_BYTES);
            let defaults: Settings = Settings::default();
            assert_eq!(defaults, Settings::DEFAULT);
            let mut solver: Solver = Solver::default();
            let settings: &mut Settings = solver.settings_mut();
            settings.max_iter = 5000;
            solver.set_state_reference(&[0.0 as Real; NX]);
            solver.set_input_reference(&[0.0 as Real; NU]);
            let x0 = [0.1 as Real; NX];
            let info: Info = solver.solve(&x0).unwrap();
            let _: (Status, u32, Real, Real, Real) = (
                info.status,
                info.iterations,
                info.rho,
                info.primal_residual,
                info.dual_residual,
            );
            assert_eq!(info.status, Status::Solved, "{info:?}");
            penalty!($kkt, info.rho);
            let first: [Real; NU] = solver.first_input();
            let all: &[[Real; NU]; HORIZON] = solver.inputs();
            assert_eq!(first, all[0]);
            let _next: [Real; NX] = predict(&x0, &first);
            let mut bad = x0;
            bad[0] = Real::NAN;
            let err: SolveError = solver.solve(&bad).unwrap_err();
            assert_eq!(err, SolveError::NonFiniteState);
            assert!(!format!("{err}").is_empty());
            let boxed: Box<dyn core::error::Error> = err.into();
            assert!(!boxed.to_string().is_empty());
        }
    };
}

exercise!(double_integrator);
exercise!(double_integrator_f32, eigen);
exercise!(oscillator);
exercise!(relaxed_fixed_rho);
exercise!(dare_terminal);
exercise!(references);
exercise!(double_integrator_lqr);
exercise!(double_integrator_soft);
exercise!(double_integrator_affine);
exercise!(double_integrator_runtime);
exercise!(double_integrator_rates);
exercise!(double_integrator_outputs);
exercise!(quad_n10);
exercise!(quad_n10_eigen, eigen);
exercise!(double_integrator_eigen, eigen);

/// The fixture list above is complete.
#[test]
fn every_fixture_is_exercised() {
    let listed = include_str!("compile.rs");
    for name in mpcgen_tests::fixture_names() {
        let stem = mpcgen_tests::fixture_stem(&name);
        assert!(
            listed.contains(&format!("exercise!({stem});"))
                || listed.contains(&format!("exercise!({stem}, ")),
            "{name} is not exercised in compile.rs"
        );
    }
}
