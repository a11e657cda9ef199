//! The generated solvers that several test modules drive, or that the trace and the API tests
//! go through one by one, are compiled apart, in `mpcgen-test-solvers` (`tests/solvers/`):
//! they are re-exported here so that a test names them `crate::solvers::NAME`.

pub use mpcgen_test_solvers::solvers::*;

/// Every fixture of `fixtures/` has its module there, named for its file.
#[test]
fn every_fixture_has_a_module() {
    let listed = include_str!("../solvers/src/lib.rs");
    for name in mpcgen_tests::fixture_names() {
        let stem = mpcgen_tests::fixture_stem(&name);
        assert!(
            listed.contains(&format!("        {stem} => \"../{name}\",")),
            "{name} has no module in solvers/src/lib.rs"
        );
    }
}
