//! `mpc_solver!` and `mpcgen emit` produce the same items, and emitting is deterministic.
//!
//! `solvers/build.rs` writes what `mpcgen emit fixtures/double_integrator.toml` prints (the same
//! `emit_source`), and the snapshot of that fixture pins its text; here it is compiled next to
//! the macro's expansion of the same file, and the two must behave identically, bit for bit.

use mpcgen_tests::Lcg;

use crate::solvers::double_integrator as via_macro;
use mpcgen_test_solvers::via_cli;

const FIXTURE: &str = "fixtures/double_integrator.toml";

fn fixture() -> String {
    std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/double_integrator.toml"
    ))
    .unwrap()
}

#[test]
fn emitting_twice_is_byte_identical() {
    let source = fixture();
    let first = mpcgen::emit_source(&source, FIXTURE).unwrap();
    let second = mpcgen::emit_source(&source, FIXTURE).unwrap();
    assert_eq!(first, second);
    // The token streams behind the macro agree too, not only after formatting.
    let a = mpcgen::generate(&source, FIXTURE)
        .unwrap()
        .items
        .to_string();
    let b = mpcgen::generate(&source, FIXTURE)
        .unwrap()
        .items
        .to_string();
    assert_eq!(a, b);
}

#[test]
fn macro_and_cli_items_are_the_same() {
    assert_eq!(via_macro::NX, via_cli::NX);
    assert_eq!(via_macro::NU, via_cli::NU);
    assert_eq!(via_macro::HORIZON, via_cli::HORIZON);
    assert_eq!(via_macro::NC, via_cli::NC);
    assert_eq!(via_macro::TABLE_BYTES, via_cli::TABLE_BYTES);
    assert_eq!(via_macro::SOLVER_BYTES, via_cli::SOLVER_BYTES);
    let bits = |l: &[f64]| l.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&via_macro::RHO_LADDER), bits(&via_cli::RHO_LADDER));
    assert_eq!(
        via_macro::Settings::DEFAULT.max_iter,
        via_cli::Settings::DEFAULT.max_iter
    );

    let mut a = via_macro::Solver::new();
    let mut b = via_cli::Solver::new();
    a.settings_mut().warm_start = true;
    b.settings_mut().warm_start = true;
    let mut rng = Lcg(1);
    for _ in 0..50 {
        let x0 = [rng.uniform(-2.0, 2.0), rng.uniform(-1.0, 1.0)];
        let (ia, ib) = (a.solve(&x0).unwrap(), b.solve(&x0).unwrap());
        assert_eq!(ia.iterations, ib.iterations);
        assert_eq!(ia.rho.to_bits(), ib.rho.to_bits());
        assert_eq!(ia.primal_residual.to_bits(), ib.primal_residual.to_bits());
        let flat = |s: &[[f64; 1]; 3]| s.iter().map(|u| u[0].to_bits()).collect::<Vec<_>>();
        assert_eq!(flat(a.inputs()), flat(b.inputs()));
    }
}
