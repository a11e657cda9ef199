//! Touching a problem file rebuilds the crate that uses it: `mpc_solver!` makes cargo track
//! the file (an `include_bytes!` of it in the expansion).

use std::path::Path;
use std::process::Command;

#[test]
fn touching_the_toml_rebuilds_the_user_crate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    // A target directory of its own: the one running this test is locked by cargo.
    let target = root.join("target").join("rebuild-check");
    let build = || {
        let out = Command::new(env!("CARGO"))
            .args([
                "build",
                "-v",
                "-p",
                "generated-example",
                "--lib",
                "--target-dir",
            ])
            .arg(&target)
            .current_dir(&root)
            .env_remove("RUSTFLAGS")
            .output()
            .expect("cargo runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    build();
    let quiet = build();
    assert!(
        quiet.contains("Fresh generated-example"),
        "nothing changed, yet:\n{quiet}"
    );
    let toml = root.join("generated-example/quad.toml");
    let file = std::fs::File::options().append(true).open(&toml).unwrap();
    file.set_modified(std::time::SystemTime::now()).unwrap();
    drop(file);
    let rebuilt = build();
    assert!(
        rebuilt.contains("Dirty generated-example")
            || rebuilt.contains("Compiling generated-example"),
        "{rebuilt}"
    );
    assert!(
        rebuilt.contains("quad.toml"),
        "the rebuild does not name quad.toml as its cause:\n{rebuilt}"
    );
}
