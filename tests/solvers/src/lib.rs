//! The generated solvers the integration tests (`tests/tests/`) drive, compiled once, in a crate
//! of their own: about 160 solvers, some 50 MB of generated source. Apart from the tests, the
//! lints that the tests' own code gets can be left out of the generated code (below), and the
//! crate, which needs only the macro, does not wait for the numerical crates the tests link.
//!
//! - [`solvers`]: each problem file that more than one test module drives, through
//!   `mpc_solver!`, named for its file.
//! - [`properties`]: the seeded random problems of the property tests, and [`pairs`]: every
//!   fixture with both KKT back ends, both written by `build.rs` through `mpcgen::emit_source`,
//!   the function behind `mpcgen emit` and `mpc_solver!`, with the glue that runs them.
//! - [`via_cli`]: what `mpcgen emit fixtures/double_integrator.toml` prints, compiled as is.

// Generated code and the glue its build script writes: clippy's lints over its 50 MB were half
// of clippy's work on it (on the property tests' modules alone 50 s, against 25 s for rustc's
// own check), and rustc skips a lint pass only where it is allowed for the whole crate. The
// generated code is held to every default lint where it is emitted (`mpcgen/tests/cli.rs`, in
// a crate of its own); what is left is the few hand-written lines below.
#![allow(clippy::all, reason = "cost, not findings: see above")]
// `clippy --all-targets` checks a library's unit tests even with `test = false`: a second
// check of the 50 MB. There are none.
#![cfg(not(test))]

/// Every generated solver that more than one test module drives, or that the trace and the
/// API tests go through one by one: a quadcopter at N = 40 is some 6 MB of tables, compiled
/// once here. Each module is named for its file.
pub mod solvers {
    /// `pub mod name { mpc_solver!(file); }` for each pair.
    macro_rules! solvers {
        ($($(#[$attr:meta])* $name:ident => $file:literal,)*) => {
            $(
                #[doc = concat!("The solver of `", $file, "`.")]
                $(#[$attr])*
                pub mod $name {
                    mpcgen_macros::mpc_solver!($file);
                }
            )*
        };
    }

    solvers! {
        dare_terminal => "../fixtures/dare_terminal.toml",
        double_integrator => "../fixtures/double_integrator.toml",
        double_integrator_affine => "../fixtures/double_integrator_affine.toml",
        double_integrator_eigen => "../fixtures/double_integrator_eigen.toml",
        double_integrator_f32 => "../fixtures/double_integrator_f32.toml",
        double_integrator_lqr => "../fixtures/double_integrator_lqr.toml",
        double_integrator_outputs => "../fixtures/double_integrator_outputs.toml",
        double_integrator_rates => "../fixtures/double_integrator_rates.toml",
        double_integrator_runtime => "../fixtures/double_integrator_runtime.toml",
        double_integrator_soft => "../fixtures/double_integrator_soft.toml",
        oscillator => "../fixtures/oscillator.toml",
        references => "../fixtures/references.toml",
        relaxed_fixed_rho => "../fixtures/relaxed_fixed_rho.toml",
        quad_n10 => "../../generated-example/quad.toml",
        #[allow(
            deprecated,
            reason = "f32 resolves this QP more coarsely than its tolerances ask; traced as it is"
        )]
        quad_n10_f32 => "../../generated-example/quad_f32.toml",
        quad_n10_lqr => "../../generated-example/feedback/quad_lqr.toml",
        quad_n10_f32_lqr => "../../generated-example/feedback/quad_f32_lqr.toml",
        quad_n10_eigen => "../../generated-example/eigen/quad.toml",
        quad_n40 => "../../generated-example/quad_n40.toml",
        #[allow(
            deprecated,
            reason = "cond(H) is beyond f32: generated without the finish, as the file allows, \
                      and traced for what f32 cannot do"
        )]
        quad_n40_f32 => "../../generated-example/quad_n40_f32.toml",
        quad_n40_lqr => "../../generated-example/feedback/quad_n40_lqr.toml",
        quad_n40_f32_lqr => "../../generated-example/feedback/quad_n40_f32_lqr.toml",
        quad_n40_eigen => "../../generated-example/eigen/quad_n40.toml",
        quad_n40_f32_lqr_eigen => "../../generated-example/eigen/quad_n40_f32_lqr.toml",
    }
}

/// The seeded random problems of the property tests (`tests/properties.rs`, which says what
/// is drawn and checked), each with the closure that solves it.
pub mod properties {
    /// What one generated solver returned.
    pub struct Outcome {
        /// Whether it ended `Solved`.
        pub solved: bool,
        /// Its iterations.
        pub iterations: u32,
        /// The inputs, stage by stage.
        pub inputs: Vec<f64>,
        /// The multipliers of the constraint rows.
        pub duals: Vec<f64>,
    }

    /// One compiled random problem.
    pub struct Case {
        /// Its problem file.
        pub toml: &'static str,
        /// A solve from x0 = 0 at `(eps, max_iter, polish)`; `None` where it is refused.
        pub solve: fn(f64, u32, bool) -> Option<Outcome>,
    }

    include!(concat!(env!("OUT_DIR"), "/random_problems.rs"));

    /// One compiled random problem with the problem file's other features.
    pub struct ExtendedCase {
        /// Its problem file.
        pub toml: &'static str,
        /// A solve at `eps`: the status (its `Debug` name) and the inputs.
        pub solve: fn(f64) -> Option<(String, Vec<f64>)>,
    }

    include!(concat!(env!("OUT_DIR"), "/extended_problems.rs"));

    /// What one solve along a sequence of states returned.
    pub struct SequenceOutcome {
        /// The status, its `Debug` name.
        pub status: String,
        /// What became of the finish, its `Debug` name.
        pub finish: String,
        /// The inputs, stage by stage.
        pub inputs: Vec<f64>,
    }

    /// A warm-started solve of a sequence of states with the finish on or off (`None` for a
    /// state the solver refuses).
    pub type SolveAll = fn(&[Vec<f64>], bool) -> Vec<Option<SequenceOutcome>>;

    /// One compiled problem solved along a sequence of states: its TOML and its [`SolveAll`].
    pub struct SequenceCase {
        /// Its problem file.
        pub toml: &'static str,
        /// The solves.
        pub solve: SolveAll,
    }

    include!(concat!(env!("OUT_DIR"), "/unstable_problems.rs"));
    include!(concat!(env!("OUT_DIR"), "/precision_problems.rs"));
}

/// Each back end's status (its `Debug` name), and both first inputs.
pub type Answers = ((String, String), Vec<f64>, Vec<f64>);

/// Both back ends of one fixture.
pub struct Pair {
    /// The fixture's file.
    pub name: &'static str,
    /// Its states.
    pub nx: usize,
    /// Whether its scalar is f32.
    pub f32: bool,
    /// From `x0` at tolerance `eps`.
    pub solve: fn(&[f64], f64) -> Option<Answers>,
}

/// Every fixture with `kkt = "ladder"` and `kkt = "eigen"`, in [`PAIRS`](pairs::PAIRS).
// The glue widens f32 and f64 inputs alike.
#[allow(clippy::useless_conversion)]
pub mod pairs {
    use super::Pair;
    include!(concat!(env!("OUT_DIR"), "/backend_pairs.rs"));
}

/// What `mpcgen emit fixtures/double_integrator.toml` prints, compiled as is.
pub mod via_cli {
    include!(concat!(env!("OUT_DIR"), "/double_integrator_cli.rs"));
}

/// The solvers of `tests/trust.rs`: the plants and files of the trust cases.
pub mod trust {
    /// A double integrator (`fixtures/trust/double_integrator.toml`), N = 10, warm started.
    pub mod di {
        mpcgen_macros::mpc_solver!("../fixtures/trust/double_integrator.toml");
    }

    /// The same in f32.
    pub mod di32 {
        mpcgen_macros::mpc_solver!("../fixtures/trust/double_integrator_f32.toml");
    }

    /// The cart-pendulum of the fixture, N = 20, at the defaults (exact finish on; prestabilised by
    /// mpcgen, which the test above checks it says).
    #[allow(deprecated, reason = "the warning that the cure was applied")]
    pub mod cart {
        mpcgen_macros::mpc_solver!("../fixtures/trust/cart_pendulum.toml");
    }

    /// The AFTI-16 aircraft (`fixtures/trust/afti16/`): as a user writes it (prestabilised by
    /// mpcgen, which warns so), prestabilised as written, and at N = 30 condensed in the inputs.
    #[allow(deprecated, reason = "the warning that mpcgen prestabilised the file")]
    pub mod afti {
        /// The solver of `fixtures/trust/afti16/n30.toml`.
        pub mod n30 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n30.toml");
        }
        /// The solver of `fixtures/trust/afti16/n40.toml`.
        pub mod n40 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n40.toml");
        }
        /// The solver of `fixtures/trust/afti16/n30_open.toml`.
        pub mod n30_open {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n30_open.toml");
        }
        /// The solver of `fixtures/trust/afti16/n40_lqr.toml`.
        pub mod n40_lqr {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n40_lqr.toml");
        }
        /// The solver of `fixtures/trust/afti16/n60_lqr.toml`.
        pub mod n60_lqr {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n60_lqr.toml");
        }
        /// The solver of `fixtures/trust/afti16/n10.toml`.
        pub mod n10 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n10.toml");
        }
        /// The solver of `fixtures/trust/afti16/n20.toml`.
        pub mod n20 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/afti16/n20.toml");
        }
    }

    /// `precision` of `tests/trust.rs`.
    #[allow(
        deprecated,
        reason = "mpcgen says where it prestabilised a file or left the finish out; that is the point"
    )]
    pub mod precision {
        /// The solver of `fixtures/trust/precision/weight_1e4.toml`.
        pub mod weight_1e4 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/weight_1e4.toml");
        }
        /// The solver of `fixtures/trust/precision/weight_1e6.toml`.
        pub mod weight_1e6 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/weight_1e6.toml");
        }
        /// The solver of `fixtures/trust/precision/weight_1e8.toml`.
        pub mod weight_1e8 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/weight_1e8.toml");
        }
        /// The solver of `fixtures/trust/precision/weight_1e4_f32.toml`.
        pub mod weight_1e4_f32 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/weight_1e4_f32.toml");
        }
        /// The solver of `fixtures/trust/precision/scalar_n32.toml`.
        pub mod scalar_n32 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/scalar_n32.toml");
        }
        /// The solver of `fixtures/trust/precision/scalar_n32_open.toml`.
        pub mod scalar_n32_open {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/scalar_n32_open.toml");
        }
        /// The solver of `fixtures/trust/precision/scalar_n17_f32.toml`.
        pub mod scalar_n17_f32 {
            mpcgen_macros::mpc_solver!("../fixtures/trust/precision/scalar_n17_f32.toml");
        }
    }

    /// The AFTI-16 aircraft at N = 15 with soft output rows and rate bounds, with the default room
    /// for active rows (61, every set its QPs can have) and with `max_active = 24`
    /// (`tests/fixtures/trust/room`).
    pub mod room {
        /// The solver of `fixtures/trust/room/afti16_n15.toml`.
        pub mod default {
            mpcgen_macros::mpc_solver!("../fixtures/trust/room/afti16_n15.toml");
        }
        /// The solver of `fixtures/trust/room/afti16_n15_room24.toml`.
        pub mod narrow {
            mpcgen_macros::mpc_solver!("../fixtures/trust/room/afti16_n15_room24.toml");
        }
    }
}

/// The public benchmark plants of `tests/plants.rs` (`fixtures/plants/`).
pub mod plants {
    /// `chain` of `tests/plants.rs`.
    pub mod chain {
        mpcgen_macros::mpc_solver!("../fixtures/plants/chain_of_masses.toml");
    }

    /// `spring` of `tests/plants.rs`.
    pub mod spring {
        mpcgen_macros::mpc_solver!("../fixtures/plants/mass_spring.toml");
    }

    /// `hover` of `tests/plants.rs`.
    pub mod hover {
        mpcgen_macros::mpc_solver!("../fixtures/plants/hover_dare.toml");
    }

    /// The three plants in f32 (`fixtures/plants/*_f32.toml`; `check` warns about none of them,
    /// and applies `feedback = "lqr"` to the hover, whose open-loop cond(H) f32 does not resolve).
    #[allow(
        deprecated,
        reason = "mpcgen says where it prestabilised a file; that is the point"
    )]
    pub mod single {
        /// The solver of `fixtures/plants/chain_of_masses_f32.toml`.
        pub mod chain {
            mpcgen_macros::mpc_solver!("../fixtures/plants/chain_of_masses_f32.toml");
        }
        /// The solver of `fixtures/plants/mass_spring_f32.toml`.
        pub mod spring {
            mpcgen_macros::mpc_solver!("../fixtures/plants/mass_spring_f32.toml");
        }
        /// The solver of `fixtures/plants/hover_dare_f32.toml`.
        pub mod hover {
            mpcgen_macros::mpc_solver!("../fixtures/plants/hover_dare_f32.toml");
        }
    }
}

/// The run-time data solvers of `tests/runtime.rs` beyond those of [`solvers`](crate::solvers).
pub mod runtime {
    /// `data_lqr` of `tests/runtime.rs`.
    pub mod data_lqr {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/runtime_lqr.toml");
    }

    /// `tight` of `tests/runtime.rs`.
    pub mod tight {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/tight_bounds.toml");
    }

    /// `tracking` of `tests/runtime.rs`.
    pub mod tracking {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/tracking_long.toml");
    }
}

/// The problem-file extensions of `tests/extensions.rs` (`fixtures/extensions/`).
pub mod extensions {
    /// `soft_f32` of `tests/extensions.rs`.
    pub mod soft_f32 {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/soft_f32.toml");
    }

    /// `soft_outputs` of `tests/extensions.rs`.
    pub mod soft_outputs {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/soft_outputs.toml");
    }

    /// `soft_exact` of `tests/extensions.rs`.
    pub mod soft_exact {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/soft_exact_penalty.toml");
    }

    /// `rates_lqr` of `tests/extensions.rs`.
    pub mod rates_lqr {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/rates_lqr_soft.toml");
    }

    /// `rates_cost` of `tests/extensions.rs`.
    pub mod rates_cost {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/rates_cost_only.toml");
    }

    /// `outputs_all` of `tests/extensions.rs`.
    pub mod outputs_all {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/outputs_everything.toml");
    }

    /// `everything_f32` of `tests/extensions.rs`.
    pub mod everything_f32 {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/everything_f32.toml");
    }

    /// `affine_soft` of `tests/extensions.rs`.
    pub mod affine_soft {
        mpcgen_macros::mpc_solver!("../fixtures/extensions/affine_soft_open_loop.toml");
    }
}
