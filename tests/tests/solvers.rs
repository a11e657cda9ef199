//! Every generated solver that more than one test module drives, or that the trace and the
//! API tests go through one by one, expanded once for the whole binary: a quadcopter at
//! N = 40 is some 6 MB of tables, and compiling each such expansion once per user was most of
//! the suite's build time. Each module is named for its file.

/// `pub mod name { mpc_solver!(file); }` for each pair.
macro_rules! solvers {
    ($($(#[$attr:meta])* $name:ident => $file:literal,)*) => {
        $(
            $(#[$attr])*
            pub mod $name {
                mpcgen_macros::mpc_solver!($file);
            }
        )*
    };
}

solvers! {
    dare_terminal => "fixtures/dare_terminal.toml",
    double_integrator => "fixtures/double_integrator.toml",
    double_integrator_affine => "fixtures/double_integrator_affine.toml",
    double_integrator_eigen => "fixtures/double_integrator_eigen.toml",
    double_integrator_f32 => "fixtures/double_integrator_f32.toml",
    double_integrator_lqr => "fixtures/double_integrator_lqr.toml",
    double_integrator_outputs => "fixtures/double_integrator_outputs.toml",
    double_integrator_rates => "fixtures/double_integrator_rates.toml",
    double_integrator_runtime => "fixtures/double_integrator_runtime.toml",
    double_integrator_soft => "fixtures/double_integrator_soft.toml",
    oscillator => "fixtures/oscillator.toml",
    references => "fixtures/references.toml",
    relaxed_fixed_rho => "fixtures/relaxed_fixed_rho.toml",
    quad_n10 => "../generated-example/quad.toml",
    #[allow(
        deprecated,
        reason = "f32 resolves this QP more coarsely than its tolerances ask; traced as it is"
    )]
    quad_n10_f32 => "../generated-example/quad_f32.toml",
    quad_n10_lqr => "../generated-example/feedback/quad_lqr.toml",
    quad_n10_f32_lqr => "../generated-example/feedback/quad_f32_lqr.toml",
    quad_n10_eigen => "../generated-example/eigen/quad.toml",
    quad_n40 => "../generated-example/quad_n40.toml",
    #[allow(
        deprecated,
        reason = "cond(H) is beyond f32: generated without the finish, as the file allows, and \
                  traced for what f32 cannot do"
    )]
    quad_n40_f32 => "../generated-example/quad_n40_f32.toml",
    quad_n40_lqr => "../generated-example/feedback/quad_n40_lqr.toml",
    quad_n40_f32_lqr => "../generated-example/feedback/quad_n40_f32_lqr.toml",
    quad_n40_eigen => "../generated-example/eigen/quad_n40.toml",
    quad_n40_f32_lqr_eigen => "../generated-example/eigen/quad_n40_f32_lqr.toml",
}

/// Every fixture of `fixtures/` has its module here, named for its file.
#[test]
fn every_fixture_has_a_module() {
    let listed = include_str!("solvers.rs");
    for name in mpcgen_tests::fixture_names() {
        let stem = mpcgen_tests::fixture_stem(&name);
        assert!(
            listed.contains(&format!("    {stem} => \"{name}\",")),
            "{name} has no module in solvers.rs"
        );
    }
}
