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
        // 40 variables: the finish keeps (2H)^-1 (12,800 bytes) beside its factor (6,560), the
        // 70 rows' scales (560), the 30 state rows' columns and directions (9,600 each) and
        // the 40 input rows' columns (6,560, packed as the factor).
        "exact finish      on: the rows' scales, columns and directions and the factor and inverse of 2H 45680 bytes",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    // 80 variables: the inverse would leave the L1 cache, and the sweeps are faster.
    let n20 = stdout(&mpcgen(&["check", "generated-example/quad_n20.toml"]));
    assert!(
        n20.contains(
            "exact finish      on: the rows' scales and columns and the factor of 2H 91360 bytes"
        ),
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
        "kkt = \"ladder\"    2118416 bytes of tables, 440128 bytes per Solver, ~35040 multiply-adds per iteration\n",
        "kkt = \"eigen\"     212848 bytes of tables, 441408 bytes per Solver, ~60800 multiply-adds per iteration (this solver)",
        "exact finish      on, through the eigenbasis: the rows' scales 2240 bytes",
    ] {
        assert!(text.contains(line), "missing {line:?} in\n{text}");
    }
    // The ladder's own check names the same two rows, the other one chosen.
    let ladder = stdout(&mpcgen(&["check", "generated-example/quad_n40.toml"]));
    assert!(ladder.contains("kkt = \"ladder\"    2118416 bytes of tables, 440128 bytes per Solver, ~35040 multiply-adds per iteration (this solver)"), "{ladder}");
    assert!(ladder.contains("kkt = \"eigen\"     212848 bytes of tables, 441408 bytes per Solver, ~60800 multiply-adds per iteration\n"), "{ladder}");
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
    // f64 resolves cond(H) = 8e9 to the default tolerances (no warning of lost digits), but not
    // to what the exact finish promises.
    assert!(!text.contains("costs digits"), "{text}");
    assert!(
        text.contains("warning           the exact finish is left out: with cond(H) = 8.025e9"),
        "{text}"
    );
}

#[test]
fn check_warns_when_f32_cannot_resolve_the_qp() {
    let long = stdout(&mpcgen(&["check", "generated-example/quad_n40_f32.toml"]));
    for line in [
        "exact finish      off: its answers would not be exact in this scalar type",
        "warning           the exact finish is left out: with cond(H) = 1.686e8 its answers would \
         be exact only to about 2e1 in f32",
        "warning           cond(H) = 1.686e8 costs digits the tolerances ask for",
        "solver.feedback = \"lqr\" (prestabilised condensing)",
    ] {
        assert!(long.contains(line), "missing {line:?} in\n{long}");
    }
    // At N = 10 (cond(H) 2.3e4) f32 resolves the QP to about 3e-3: coarser than the file's eps.
    let short = stdout(&mpcgen(&["check", "generated-example/quad_f32.toml"]));
    assert!(
        short.contains("warning           cond(H) = 2.301e4 costs digits the tolerances ask for")
            && !short.contains("left out"),
        "{short}"
    );
    // The same horizon in f64, and f32 at N = 40 condensed in v of u = -Kx + v, are fine.
    for file in [
        "generated-example/quad_n40.toml",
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

/// `--c-header` writes the header `mpcgen::c_header` gives, naming the problem file relative to
/// it; `--check` holds both files to the problem file; a file without `[c_api]` gets the
/// interface under the header's name, unless that is no C identifier.
#[test]
fn emit_writes_and_checks_the_c_header() {
    let dir = std::env::temp_dir().join(format!("mpcgen-cli-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (rs, h) = (dir.join("di.rs"), dir.join("di.h"));
    let (rs_s, h_s) = (rs.to_str().unwrap(), h.to_str().unwrap());
    let file = "generated-example/c/di.toml";
    let written = mpcgen(&["emit", file, "-o", rs_s, "--c-header", h_s]);
    assert!(written.status.success(), "{}", stderr(&written));
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let source = std::fs::read_to_string(root.join(file)).unwrap();
    let shown = format!("{}/{file}", relative_root(&dir, &root));
    let header = std::fs::read_to_string(&h).unwrap();
    assert_eq!(header, mpcgen::c_header(&source, &shown).unwrap());
    assert!(
        header.contains(
            "int32_t di_solve(di_solver *solver, const di_real x0[DI_NX], di_info *info);"
        )
    );
    let fresh = mpcgen(&["emit", "--check", rs_s, file, "--c-header", h_s]);
    assert!(fresh.status.success(), "{}", stderr(&fresh));
    assert_eq!(stdout(&fresh).lines().count(), 2, "{}", stdout(&fresh));
    std::fs::write(&h, header.replacen("DI_NX 2", "DI_NX 3", 1)).unwrap();
    let stale = mpcgen(&["emit", "--check", rs_s, file, "--c-header", h_s]);
    assert_eq!(stale.status.code(), Some(1));
    assert!(
        stderr(&stale).contains("di.h is out of date"),
        "{}",
        stderr(&stale)
    );
    // Without `[c_api]`, the header's name is the prefix, for the header and the solver alike.
    let (plain_rs, plain_h) = (dir.join("plain.rs"), dir.join("dint.h"));
    let plain = "tests/fixtures/double_integrator.toml";
    let named = mpcgen(&[
        "emit",
        plain,
        "-o",
        plain_rs.to_str().unwrap(),
        "--c-header",
        plain_h.to_str().unwrap(),
    ]);
    assert!(named.status.success(), "{}", stderr(&named));
    let code = std::fs::read_to_string(&plain_rs).unwrap();
    assert!(code.contains("pub unsafe extern \"C\" fn dint_solve("));
    assert!(
        std::fs::read_to_string(&plain_h)
            .unwrap()
            .contains("int32_t dint_solve(")
    );
    let bad = dir.join("2-dint.h");
    let refused = mpcgen(&["emit", plain, "--c-header", bad.to_str().unwrap()]);
    assert_eq!(refused.status.code(), Some(1));
    assert!(
        stderr(&refused).contains("the file name cannot be the C prefix"),
        "{}",
        stderr(&refused)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The path from `dir` up to the root of the checkout, as `mpcgen emit` writes it.
fn relative_root(dir: &Path, root: &Path) -> String {
    let (dir, root) = (
        std::fs::canonicalize(dir).unwrap(),
        std::fs::canonicalize(root).unwrap(),
    );
    let common = dir
        .components()
        .zip(root.components())
        .take_while(|(a, b)| a == b)
        .count();
    let up = vec![".."; dir.components().count() - common];
    let down: Vec<String> = root
        .components()
        .skip(common)
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    up.into_iter()
        .map(str::to_owned)
        .chain(down)
        .collect::<Vec<_>>()
        .join("/")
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

/// `-o` wrote a temporary file and renamed it over the output, so a character device, a FIFO
/// and a symbolic link each became a regular file of generated source, with exit 0 (and as
/// root, `-o /dev/full` replaced the device). Devices and FIFOs are written through, a link's
/// target is replaced and the link kept, and a directory is refused.
#[cfg(unix)]
#[test]
fn emit_writes_through_special_files_and_keeps_links() {
    use std::os::unix::fs::{FileTypeExt, symlink};
    let dir = scratch("special");
    let input = dir.join("p.toml");
    let input = input.to_str().unwrap();
    let emit = |out: &Path| mpcgen(&["emit", input, "-o", out.to_str().unwrap()]);
    let kind = |p: &Path| std::fs::symlink_metadata(p).unwrap().file_type();

    // A FIFO: its reader gets the whole file, and it is still a FIFO.
    let fifo = dir.join("pipe");
    let made = Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        let out = emit(&fifo);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(reader.join().unwrap().starts_with("// @generated"));
        assert!(kind(&fifo).is_fifo());
    } else {
        eprintln!("no mkfifo here: the FIFO case is not run");
    }

    // A character device: /dev/null takes the file and stays a device; a copy of it where this
    // test may make one (as root), the same.
    let out = emit(Path::new("/dev/null"));
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(kind(Path::new("/dev/null")).is_char_device());
    let null = dir.join("nul");
    let made = Command::new("mknod")
        .arg(&null)
        .args(["c", "1", "3"])
        .status();
    if made.is_ok_and(|s| s.success()) {
        let out = emit(&null);
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(kind(&null).is_char_device());
    } else {
        eprintln!("mknod not permitted here: only /dev/null is written through");
    }
    // A device that refuses the bytes is an error, and it is left alone.
    if Path::new("/dev/full").exists() {
        let out = emit(Path::new("/dev/full"));
        assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
        assert!(kind(Path::new("/dev/full")).is_char_device());
    }

    // A link to a file: the target gets the solver, the link stays a link.
    let target = dir.join("real.rs");
    std::fs::write(&target, "old").unwrap();
    let link = dir.join("link.rs");
    symlink(&target, &link).unwrap();
    let out = emit(&link);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(kind(&link).is_symlink());
    assert!(
        std::fs::read_to_string(&target)
            .unwrap()
            .starts_with("// @generated")
    );
    // A link to the problem file is the problem file; a dangling link and a directory are
    // refused.
    let to_input = dir.join("input.rs");
    symlink(input, &to_input).unwrap();
    assert!(stderr(&emit(&to_input)).contains("the output is the problem file itself"));
    let dangling = dir.join("dangling.rs");
    symlink(dir.join("missing/none.rs"), &dangling).unwrap();
    let out = emit(&dangling);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).contains("symbolic link"), "{}", stderr(&out));
    let out = emit(&dir);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        stderr(&out).contains("not a regular file"),
        "{}",
        stderr(&out)
    );
    assert!(kind(&dir).is_dir());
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

/// `mpcgen emit $'nl\nfn x() {}.toml' -o out.rs` exited 0 with the rest of the path outside
/// the `// @generated` comment, where it was code: the header escapes control characters.
#[test]
fn a_line_break_in_the_path_stays_inside_the_header_comment() {
    let dir = scratch("newline");
    let input = dir.join("nl\nfn x() {}.toml");
    std::fs::copy(dir.join("p.toml"), &input).unwrap();
    let output = dir.join("out.rs");
    let out = mpcgen(&[
        "emit",
        input.to_str().unwrap(),
        "-o",
        output.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = std::fs::read_to_string(&output).unwrap();
    let header = text.lines().next().unwrap();
    assert_eq!(
        header,
        "// @generated by mpcgen from nl\\nfn x() {}.toml. Do not edit: regenerate with `mpcgen emit`."
    );
    assert!(syn::parse_file(&text).is_ok() && !text.contains("\nfn x()"));
    let check = mpcgen(&[
        "emit",
        "--check",
        output.to_str().unwrap(),
        input.to_str().unwrap(),
    ]);
    assert!(check.status.success(), "{}", stderr(&check));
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

/// The emitted files failed `cargo clippy -- -D warnings` in a user's crate (4 times
/// `clippy::neg_cmp_op_on_partial_ord` in each): the workspace's own lint settings had hidden it
/// from the macro route. Every valid fixture, emitted by the CLI (the build script writes the
/// same bytes), is linted in a crate of its own outside the workspace, with the C interface of
/// `generated-example/c/di.toml`.
#[test]
fn emitted_files_pass_clippy_in_a_crate_of_their_own() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let krate = std::env::temp_dir().join(format!("mpcgen-clippy-{}", std::process::id()));
    let src = krate.join("src");
    std::fs::create_dir_all(&src).unwrap();
    std::fs::write(
        krate.join("Cargo.toml"),
        "[package]\nname = \"user\"\nversion = \"0.1.0\"\nedition = \"2021\"\n\n[workspace]\n",
    )
    .unwrap();
    let mut lib = String::from("#![no_std]\n");
    let mut fixtures = Vec::new();
    for dir in ["tests/fixtures", "tests/fixtures/extensions"] {
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                fixtures.push(path);
            }
        }
    }
    fixtures.sort();
    // And the C interface, which only a file with `[c_api]` has.
    fixtures.push(root.join("generated-example/c/di.toml"));
    for (i, path) in fixtures.iter().enumerate() {
        let out = src.join(format!("m{i}.rs"));
        let emitted = mpcgen(&["emit", path.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        assert!(emitted.status.success(), "{}", stderr(&emitted));
        lib += &format!("pub mod m{i} {{\n    include!(\"m{i}.rs\");\n}}\n");
    }
    std::fs::write(src.join("lib.rs"), lib).unwrap();
    // A target directory of its own: the one running this test is locked by cargo.
    let target = root.join("target").join("clippy-check");
    let out = Command::new(env!("CARGO"))
        .args(["clippy", "--quiet", "--target-dir"])
        .arg(&target)
        .args(["--", "-D", "warnings"])
        .current_dir(&krate)
        .env_remove("RUSTFLAGS")
        .output()
        .expect("cargo runs");
    let _ = std::fs::remove_dir_all(&krate);
    assert!(
        out.status.success(),
        "{} fixtures: {}",
        fixtures.len(),
        String::from_utf8_lossy(&out.stderr)
    );
}
