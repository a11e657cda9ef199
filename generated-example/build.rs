//! The build-script route: the same quadcopter solver as `mpc_solver!("quad.toml")`, written
//! into `OUT_DIR` by `mpcgen::Builder` (used by `examples/build_script.rs` and its test).

fn main() -> Result<(), mpcgen::builder::BuildError> {
    mpcgen::Builder::new("quad.toml")
        .file_name("quad_built.rs")
        .generate()?;
    Ok(())
}
