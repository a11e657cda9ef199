//! The `mpcgen` binary itself: exit codes, output, and `emit --check`.

use std::path::Path;
use std::process::{Command, Output};

fn mpcgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(args)
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .output()
        .unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).unwrap()
}

#[test]
fn check_summarises_the_quadcopter() {
    let out = mpcgen(&["check", "generated-example/quad.toml"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = stdout(&out);
    for line in [
        "states (nx)       12",
        "inputs (nu)       4",
        "horizon (N)       10",
        "variables         40",
        "constraint rows   70 (40 input rows + 30 state rows)",
        "ladder            18 rungs, rho 1.508e-3 .. 7e2, starts at rho = 0.7",
        // 40 variables: the finish keeps (2H)^-1 (12,800 bytes) beside its factor (6,560).
        "exact finish      on: factor and inverse of 2H 19360 bytes",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    // 80 variables: the inverse would leave the L1 cache, and the sweeps are faster.
    let n20 = stdout(&mpcgen(&["check", "generated-example/quad_n20.toml"]));
    assert!(
        n20.contains("exact finish      on: factor of 2H 25920 bytes"),
        "{n20}"
    );
}

#[test]
fn check_compares_the_two_kkt_back_ends() {
    let text = stdout(&mpcgen(&["check", "generated-example/eigen/quad_n40.toml"]));
    for line in [
        "eigenbasis        one table for every rho, rho continuous in 1e-6 .. 1e6, starts at rho = 0.7",
        "effective tau     incr 2.0000, decr 10.0000",
        "basis tables      206080 bytes as f64, 103040 bytes as f32",
        "kkt = \"ladder\"    1962576 bytes of tables, 56848 bytes per Solver, ~35040 multiply-adds per iteration\n",
        "kkt = \"eigen\"     210608 bytes of tables, 58128 bytes per Solver, ~60800 multiply-adds per iteration (this solver)",
        "exact finish      on, through the eigenbasis",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    // The ladder's own check names the same two rows, the other one chosen.
    let ladder = stdout(&mpcgen(&["check", "generated-example/quad_n40.toml"]));
    assert!(ladder.contains("kkt = \"ladder\"    1962576 bytes of tables, 56848 bytes per Solver, ~35040 multiply-adds per iteration (this solver)"), "{ladder}");
    assert!(ladder.contains("kkt = \"eigen\"     210608 bytes of tables, 58128 bytes per Solver, ~60800 multiply-adds per iteration\n"), "{ladder}");
}

#[test]
fn check_warns_where_the_eigenbasis_loses_digits() {
    let text = stdout(&mpcgen(&[
        "check",
        "tests/fixtures/trust/cart_pendulum_n30_eigen.toml",
    ]));
    assert!(
        text.contains(
            "warning           the eigenbasis reproduces V'(2H)V = I and V'C'CV = D only to \
             4.8e-8 (cond(H) = 8.025e9)"
        ),
        "{text}"
    );
    // f64 itself resolves cond(H) = 8e9 at the default tolerances: the warning is the basis's.
    assert!(!text.contains("beyond what f64 resolves"), "{text}");
}

#[test]
fn check_warns_when_f32_cannot_resolve_the_qp() {
    let long = stdout(&mpcgen(&["check", "generated-example/quad_n40_f32.toml"]));
    assert!(
        long.contains("warning           cond(H) = 1.686e8 is beyond what f32 resolves"),
        "{long}"
    );
    assert!(long.contains("set solver.feedback = \"lqr\""), "{long}");
    // The same horizon in f64, f32 at N = 10 (cond(H) 2.3e4), and f32 at N = 40 condensed in v
    // of u = -Kx + v, are fine.
    for file in [
        "generated-example/quad_n40.toml",
        "generated-example/quad_f32.toml",
        "generated-example/feedback/quad_n40_f32_lqr.toml",
    ] {
        let text = stdout(&mpcgen(&["check", file]));
        assert!(
            text.contains("cond(H)") && !text.contains("warning"),
            "{text}"
        );
    }
}

#[test]
fn errors_are_located_and_exit_non_zero() {
    let out = mpcgen(&["check", "tests/fixtures/invalid/b_rows.toml"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    let err = stderr(&out);
    assert!(
        err.starts_with(
            "tests/fixtures/invalid/b_rows.toml:6:5: model.B has 3 rows but model.A is 2x2\n"
        ),
        "{err}"
    );
    assert!(err.contains("6 | B = [[0.005], [0.1], [0.0]]"), "{err}");

    let missing = mpcgen(&["check", "no/such/file.toml"]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(stderr(&missing).starts_with("no/such/file.toml: cannot read the file"));
}

#[test]
fn emit_is_deterministic_and_matches_the_library() {
    let file = "tests/fixtures/double_integrator.toml";
    let first = mpcgen(&["emit", file]);
    let second = mpcgen(&["emit", file]);
    assert!(first.status.success(), "{}", stderr(&first));
    assert_eq!(first.stdout, second.stdout);
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let source = std::fs::read_to_string(root.join(file)).unwrap();
    assert_eq!(stdout(&first), mpcgen::emit_source(&source, file).unwrap());
}

#[test]
fn emit_check_detects_drift() {
    let dir = std::env::temp_dir().join(format!("mpcgen-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("di.rs");
    let out_s = out.to_str().unwrap();
    let file = "tests/fixtures/double_integrator.toml";
    assert!(mpcgen(&["emit", file, "-o", out_s]).status.success());
    let fresh = mpcgen(&["emit", "--check", out_s, file]);
    assert!(fresh.status.success(), "{}", stderr(&fresh));
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::write(&out, text.replacen("0.1", "0.2", 1)).unwrap();
    let stale = mpcgen(&["emit", "--check", out_s, file]);
    assert_eq!(stale.status.code(), Some(1));
    assert!(
        stderr(&stale).contains("is out of date"),
        "{}",
        stderr(&stale)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_texts() {
    for (name, args) in [
        ("help", &["--help"][..]),
        ("emit_help", &["emit", "--help"][..]),
        ("check_help", &["check", "--help"][..]),
    ] {
        let out = mpcgen(args);
        assert!(out.status.success());
        insta::assert_snapshot!(name, stdout(&out));
    }
}

/// A scratch directory of this test process, with a copy of the double integrator.
fn scratch(test: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("mpcgen-cli-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/double_integrator.toml");
    std::fs::copy(fixture, dir.join("p.toml")).unwrap();
    dir
}

/// `mpcgen emit p.toml -o p.toml` replaced the problem file and exited 0.
#[test]
fn emit_refuses_to_overwrite_its_input() {
    let dir = scratch("same");
    let before = std::fs::read_to_string(dir.join("p.toml")).unwrap();
    let path = dir.join("p.toml");
    let path = path.to_str().unwrap();
    let out = mpcgen(&["emit", path, "-o", path]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("the output is the problem file itself"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read_to_string(dir.join("p.toml")).unwrap(), before);
    // A different output is written whole, through a temporary file that does not remain.
    let target = dir.join("p.rs");
    let out = mpcgen(&["emit", path, "-o", target.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("// @generated")
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "{left:?}");
    std::fs::remove_dir_all(dir).unwrap();
}

/// The header of an emitted file carried the input path as typed, absolute if given so, into a
/// file meant to be committed; it names the input relative to the output now.
#[test]
fn the_header_names_the_input_relative_to_the_output() {
    let dir = scratch("header");
    std::fs::create_dir_all(dir.join("src")).unwrap();
    let input = dir.join("p.toml");
    let input = input.to_str().unwrap();
    let target = dir.join("src/p.rs");
    let target = target.to_str().unwrap();
    let header = |text: &str| text.lines().next().unwrap().to_owned();
    let expected =
        "// @generated by mpcgen from ../p.toml. Do not edit: regenerate with `mpcgen emit`.";
    let out = mpcgen(&["emit", input, "-o", target]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(header(&std::fs::read_to_string(target).unwrap()), expected);
    // `--check` expects the same header, so the file just written is current.
    let check = mpcgen(&["emit", "--check", target, input]);
    assert!(check.status.success(), "{}", stderr(&check));
    // On standard output an absolute input is named by its file name alone.
    let printed = stdout(&mpcgen(&["emit", input]));
    assert!(header(&printed).starts_with("// @generated by mpcgen from p.toml. "));
    assert!(!printed.contains(dir.to_str().unwrap()));
    std::fs::remove_dir_all(dir).unwrap();
}

/// `mpcgen emit big.toml | head -1` panicked with exit 101 once the pipe closed.
#[test]
fn a_closed_pipe_ends_emit_quietly() {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(["emit", "generated-example/quad.toml"])
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("// @generated"));
    // The reader is dropped here, with most of the 200 KB unread.
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{:?}: {}", out.status, stderr(&out));
    assert!(!stderr(&out).contains("panicked"), "{}", stderr(&out));
}

/// `mpcgen emit quad.toml > /dev/full` panicked; a write error is a message and exit 1.
#[cfg(target_os = "linux")]
#[test]
fn a_failed_write_to_standard_output_is_an_error() {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(["emit", "generated-example/quad.toml"])
        .current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("cannot write to standard output"),
        "{}",
        stderr(&out)
    );
}
