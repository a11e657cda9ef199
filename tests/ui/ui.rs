//! Compile-time behaviour of `mpc_solver!`: what must build (`pass/`) and the exact errors
//! for what must not (`fail/*.stderr`, blessed with `TRYBUILD=overwrite` and reviewed with
//! `git diff`). The expected stderr is rustc's own rendering, so it is pinned to the one
//! toolchain this project builds with.

#[test]
fn ui() {
    let t = trybuild::TestCases::new();
    t.pass("pass/*.rs");
    t.compile_fail("fail/*.rs");
}
