//! Compile-time behaviour of `mpc_solver!`: what must build (`pass/`) and the exact errors
//! for what must not (`fail/*.stderr`, blessed with `TRYBUILD=overwrite` and reviewed with
//! `git diff`). The expected stderr is rustc's own rendering, so it is pinned to the one
//! toolchain this project builds with.

use std::path::Path;

#[test]
fn ui() {
    build_the_macro_unoptimised();
    let t = trybuild::TestCases::new();
    t.pass("pass/*.rs");
    t.compile_fail("fail/*.rs");
}

/// trybuild builds the cases in a workspace of its own under `target/tests/trybuild`, with this
/// workspace's profiles, so the macro and mpcgen would be built once more at the opt-level 2
/// the workspace asks for its own solvers. A cargo config there makes it the opt-level a
/// user's crate builds a proc macro at by default, 0: the cases are small, and the compile
/// tests took about 50 s instead of 101 s. (A config overrides a manifest's profile; cargo
/// reads it from every directory above the one it runs in.)
fn build_the_macro_unoptimised() {
    let target = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("the temporary directory is inside the target directory");
    let config = target.join("tests/trybuild/.cargo");
    std::fs::create_dir_all(&config).unwrap();
    std::fs::write(
        config.join("config.toml"),
        "# Written by tests/ui/ui.rs: the compile tests build the macro unoptimised.\n\
         [profile.dev.build-override]\nopt-level = 0\n",
    )
    .unwrap();
}
