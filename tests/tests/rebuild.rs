//! Editing a problem file rebuilds the crate that uses it. `mpc_solver!` expands to an
//! `include_bytes!` of the file, so rustc lists the file in the dep-info it writes beside the
//! crate it compiles, and cargo rebuilds a crate when a file listed there is newer than the
//! build. The check reads the dep-info of the crate that expands the tests' solvers
//! (`mpcgen-test-solvers`), for two files that nothing but `mpc_solver!` reads at compile time; `--ignored`, the same end to end, with cargo
//! building `generated-example` twice in a target directory of its own (minutes, because it
//! builds mpcgen and its dependencies once more).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The files the dep-info of `mpcgen-test-solvers` lists, canonical: the newest of its name
/// beside this binary in `deps/`, the one of this build.
fn listed_in_solvers_dep_info() -> Vec<PathBuf> {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let dep_info = std::fs::read_dir(deps)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("mpcgen_test_solvers-") && name.ends_with(".d")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())
        .map(|e| e.path())
        .unwrap_or_else(|| panic!("no mpcgen_test_solvers-*.d in {}", deps.display()));
    let text = std::fs::read_to_string(&dep_info)
        .unwrap_or_else(|e| panic!("{}: {e}", dep_info.display()));
    // Relative paths are relative to where cargo ran rustc: the workspace's root.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    // Make syntax: `target: dep dep ...`, one rule per line, spaces in paths escaped.
    let mut files = Vec::new();
    for line in text.lines() {
        // `# env-dep:NAME=value` lines name environment variables, not files.
        if line.starts_with('#') {
            continue;
        }
        let Some((_, deps)) = line.split_once(": ") else {
            continue;
        };
        let deps = deps.replace("\\ ", "\u{0}");
        for dep in deps.split(' ').filter(|d| !d.is_empty()) {
            let path = root.join(dep.replace('\u{0}', " "));
            let real = path.canonicalize().unwrap_or_else(|e| {
                panic!(
                    "{} is listed but {e}: every build would be dirty",
                    path.display()
                )
            });
            files.push(real);
        }
    }
    files
}

#[test]
fn cargo_tracks_the_problem_files_of_mpc_solver() {
    let listed = listed_in_solvers_dep_info();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for file in [
        "fixtures/trust/double_integrator.toml",
        "fixtures/trust/afti16/n30_open.toml",
    ] {
        let file = root.join(file).canonicalize().unwrap();
        assert!(
            listed.contains(&file),
            "{} is not in the dep-info, so editing it would not rebuild the tests",
            file.display()
        );
    }
}

#[test]
#[ignore = "builds mpcgen and generated-example in a target directory of its own: minutes"]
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
