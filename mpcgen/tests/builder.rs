//! `mpcgen::Builder`, the build-script route: it writes what `mpcgen emit` writes, and reports
//! a bad problem file with the same located diagnostics.

use std::path::{Path, PathBuf};

fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("mpcgen-builder-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/double_integrator.toml")
}

#[test]
fn writes_what_emit_writes_and_only_when_it_changed() {
    let dir = scratch("writes");
    let path = mpcgen::Builder::new(fixture())
        .out_dir(&dir)
        .generate()
        .unwrap();
    assert_eq!(path, dir.join("double_integrator.rs"));
    let source = std::fs::read_to_string(fixture()).unwrap();
    let expected = mpcgen::emit_source(&source, &fixture().display().to_string()).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), expected);
    // An unchanged solver is not rewritten, so nothing that includes it rebuilds.
    let written = std::fs::metadata(&path).unwrap().modified().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    let again = mpcgen::Builder::new(fixture())
        .out_dir(&dir)
        .generate()
        .unwrap();
    assert_eq!(
        std::fs::metadata(&again).unwrap().modified().unwrap(),
        written
    );
    let named = mpcgen::Builder::new(fixture())
        .out_dir(&dir)
        .file_name("solver.rs")
        .generate()
        .unwrap();
    assert_eq!(named, dir.join("solver.rs"));
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn a_bad_file_is_reported_with_its_location() {
    let dir = scratch("bad");
    let problem = dir.join("bad.toml");
    let source = std::fs::read_to_string(fixture()).unwrap();
    std::fs::write(&problem, source.replace("R = [0.01]", "R = [-0.01]")).unwrap();
    let err = mpcgen::Builder::new(&problem)
        .out_dir(&dir)
        .generate()
        .unwrap_err();
    let report = format!("{err:?}");
    assert_eq!(report, err.to_string());
    let first = report.lines().next().unwrap();
    assert!(
        first.starts_with(&format!("{}:", problem.display())) && first.contains("cost.R"),
        "{report}"
    );
    assert!(!dir.join("bad.rs").exists());
    let missing = mpcgen::Builder::new(dir.join("none.toml"))
        .out_dir(&dir)
        .generate();
    assert!(
        missing
            .unwrap_err()
            .to_string()
            .contains("cannot read the file")
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// `Builder::new("odd\nname.toml")` printed the rest of the name after
/// `cargo:rerun-if-changed=` as a line of its own, which cargo reads as an instruction.
#[test]
fn a_path_with_a_line_break_is_refused() {
    let dir = scratch("newline");
    let problem = dir.join("odd\ncargo:rustc-cfg=injected.toml");
    std::fs::copy(fixture(), &problem).unwrap();
    let err = mpcgen::Builder::new(&problem)
        .out_dir(&dir)
        .generate()
        .unwrap_err()
        .to_string();
    assert!(err.contains("line break") && !err.contains('\n'), "{err}");
    assert!(
        std::fs::read_dir(&dir).unwrap().count() == 1,
        "nothing written"
    );
    std::fs::remove_dir_all(dir).unwrap();
}
