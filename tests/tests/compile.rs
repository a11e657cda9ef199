//! Every valid fixture compiles through `mpc_solver!`, and every item of the API contract
//! (the README's API list) is used on it, so a fixture whose expansion does not build, or an API item
//! that goes missing, fails here.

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
    ($test:ident, $file:literal) => {
        exercise!($test, $file, ladder);
    };
    ($test:ident, $file:literal, $kkt:ident) => {
        #[test]
        fn $test() {
            mod m {
                mpcgen_macros::mpc_solver!($file);
            }
            use m::*;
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

exercise!(double_integrator, "fixtures/double_integrator.toml");
exercise!(double_integrator_f32, "fixtures/double_integrator_f32.toml");
exercise!(oscillator, "fixtures/oscillator.toml");
exercise!(relaxed_fixed_rho, "fixtures/relaxed_fixed_rho.toml");
exercise!(dare_terminal, "fixtures/dare_terminal.toml");
exercise!(references, "fixtures/references.toml");
exercise!(double_integrator_lqr, "fixtures/double_integrator_lqr.toml");
exercise!(
    double_integrator_soft,
    "fixtures/double_integrator_soft.toml"
);
exercise!(
    double_integrator_affine,
    "fixtures/double_integrator_affine.toml"
);
exercise!(
    double_integrator_runtime,
    "fixtures/double_integrator_runtime.toml"
);
exercise!(
    double_integrator_rates,
    "fixtures/double_integrator_rates.toml"
);
exercise!(
    double_integrator_outputs,
    "fixtures/double_integrator_outputs.toml"
);
exercise!(quadcopter, "../generated-example/quad.toml");
exercise!(
    quadcopter_eigen,
    "../generated-example/eigen/quad.toml",
    eigen
);
exercise!(
    double_integrator_eigen,
    "fixtures/double_integrator_eigen.toml",
    eigen
);

/// The fixture list above is complete.
#[test]
fn every_fixture_is_exercised() {
    let listed = include_str!("compile.rs");
    for name in mpcgen_tests::fixture_names() {
        let quoted = format!("\"{name}\"");
        assert!(
            listed.contains(&quoted),
            "{name} is not exercised in compile.rs"
        );
    }
}
