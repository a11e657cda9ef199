//! The C programs against the Rust API: `main.c` (the landing of the main example) and `di.c`
//! (every function of a solver with soft bounds, rates, an affine term and run-time data) are
//! compiled with the system's C compiler against this package's static library, run, and held
//! line by line, bit for bit, to the same sequence run through the Rust API of the same
//! solvers. The headers must compile warning-free as C99 and C++17 and be what the problem
//! files give. Without a C compiler (`cc`, or `$CC`) the C tests say so and pass.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use mpcgen_c_example::{di, quad};

const DIR: &str = env!("CARGO_MANIFEST_DIR");

/// The C compiler, or `None` (with a message) where there is none.
fn c_compiler() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    match Command::new(&cc).arg("--version").output() {
        Ok(out) if out.status.success() => Some(cc),
        _ => {
            eprintln!("skipped: no C compiler ({cc}) on this machine; set CC to one");
            None
        }
    }
}

/// This package's static library, which cargo built into `deps/` beside the test's own binary
/// with the rlib the test links (the newest of its name there: the one of this build).
fn library() -> PathBuf {
    let exe = std::env::current_exe().expect("the test binary has a path");
    let deps = exe.parent().expect("the test binary is in deps/");
    std::fs::read_dir(deps)
        .expect("deps/ can be read")
        .filter_map(Result::ok)
        .filter(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("libmpcgen_c_example-") && name.ends_with(".a")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())
        .map(|e| e.path())
        .unwrap_or_else(|| panic!("no libmpcgen_c_example-*.a beside {}", exe.display()))
}

/// Compiles `source` (a file of this package) with the strict flags, and links it against
/// the library into a program in a temporary directory.
fn build(cc: &str, source: &str) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(source.replace('.', "_"));
    let status = Command::new(cc)
        .args([
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-O1",
            "-I",
            DIR,
        ])
        .arg(Path::new(DIR).join(source))
        .arg(library())
        // What a Rust static library for a hosted target needs from the system.
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&out)
        .status()
        .expect("the C compiler runs");
    assert!(status.success(), "{source} did not compile and link");
    out
}

/// What a program printed on standard output; it must succeed.
fn run(program: &Path) -> String {
    let out = Command::new(program).output().expect("the program runs");
    assert!(
        out.status.success(),
        "{} failed: {}",
        program.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("the output is text")
}

/// Both outputs, compared line by line so that a failure names the first line that differs.
fn assert_same(c: &str, rust: &str, what: &str) {
    for (k, (a, b)) in c.lines().zip(rust.lines()).enumerate() {
        assert_eq!(a, b, "{what}: line {} differs (C, then Rust)", k + 1);
    }
    assert_eq!(
        c.lines().count(),
        rust.lines().count(),
        "{what}: line counts differ"
    );
}

fn hex(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!(" {:016x}", v.to_bits()))
        .collect()
}

/// The C codes of a module's statuses and finishes, as the header numbers them.
macro_rules! c_codes {
    ($status:ident, $finish:ident, $m:ident) => {
        fn $status(s: $m::Status) -> i32 {
            match s {
                $m::Status::Solved => 0,
                $m::Status::MaxIterations => 1,
                $m::Status::PrimalInfeasible => 2,
                $m::Status::NonFinite => 3,
                _ => unreachable!("a status the header has no code for"),
            }
        }

        fn $finish(f: $m::Finish) -> i32 {
            match f {
                $m::Finish::Polished => 0,
                $m::Finish::LeftOut => 1,
                $m::Finish::Off => 2,
                $m::Finish::NotTried => 3,
                $m::Finish::NoRoom => 4,
                $m::Finish::Budget => 5,
                $m::Finish::Refused => 6,
                $m::Finish::Infeasible => 7,
                _ => unreachable!("a finish the header has no code for"),
            }
        }
    };
}

c_codes!(status_code, finish_code, quad);
c_codes!(status_code_di, finish_code_di, di);

/// `main.c`'s landing through the Rust API.
fn landing() -> String {
    let mut solver = quad::Solver::new();
    solver.settings_mut().warm_start = true;
    let mut x = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let mut out = String::new();
    for k in 0..100 {
        let info = solver.solve(&x).expect("the landing's states are finite");
        let u = solver.first_input();
        let _ = writeln!(
            out,
            "{k} {} {} {} {}{}",
            status_code(info.status),
            finish_code(info.finish),
            info.iterations,
            i32::from(info.polished),
            hex(&u)
        );
        x = quad::predict(&x, &u);
    }
    out
}

#[test]
fn the_c_landing_flies_the_rust_landing_bit_for_bit() {
    let Some(cc) = c_compiler() else { return };
    let c = run(&build(&cc, "main.c"));
    let rust = landing();
    assert_eq!(rust.lines().count(), 100);
    assert_same(&c, &rust, "main.c");
}

/// The C code of a refusal, as the header numbers it.
fn refusal(e: di::SolveError) -> i32 {
    match e {
        di::SolveError::NonFiniteState => -2,
        di::SolveError::NonFiniteReference => -3,
        di::SolveError::InvalidSettings => -4,
        di::SolveError::InvalidBounds => -5,
        di::SolveError::NoStateRow => -6,
        di::SolveError::NonFinitePreviousInput => -7,
        di::SolveError::NonFiniteAffineTerm => -8,
        _ => unreachable!("a refusal the header has no code for"),
    }
}

/// `di.c`'s sequence through the Rust API, printed as `di.c` prints it.
struct Transcript {
    solver: di::Solver,
    out: String,
}

impl Transcript {
    fn line(&mut self, label: &str, code: i32, values: &[f64]) {
        let _ = writeln!(self.out, "{label} {code}{}", hex(values));
    }

    fn done(&mut self, label: &str, result: Result<(), di::SolveError>) {
        self.line(label, result.map_or_else(refusal, |()| 0), &[]);
    }

    fn settings(&mut self, label: &str) {
        let s = *self.solver.settings_mut();
        let _ = write!(
            self.out,
            "{label} 0 {} {} {}",
            s.max_iter,
            i32::from(s.warm_start),
            i32::from(s.polish)
        );
        self.line("", 0, &[s.eps_abs, s.eps_rel, s.eps_prim_inf]);
    }

    fn set_settings(&mut self, s: di::Settings) {
        let code = if s.is_valid() {
            *self.solver.settings_mut() = s;
            0
        } else {
            -4
        };
        self.line("set_settings", code, &[]);
    }

    fn solve(&mut self, x: &[f64; di::NX]) {
        match self.solver.solve(x) {
            Err(e) => self.line("refused", refusal(e), &[]),
            Ok(info) => {
                let _ = write!(
                    self.out,
                    "solve {} {} {} {} {} {}",
                    status_code_di(info.status),
                    finish_code_di(info.finish),
                    info.iterations,
                    info.repairs,
                    info.finish_work,
                    i32::from(info.polished)
                );
                self.line("", 0, &[info.rho, info.primal_residual, info.dual_residual]);
                let (u, plan) = (self.solver.first_input(), *self.solver.inputs());
                let (duals, states) = (
                    *self.solver.constraint_duals(),
                    self.solver.predicted_states(),
                );
                self.line("first_input", 0, &u);
                self.line("inputs", 0, plan.as_flattened());
                self.line("constraint_duals", 0, &duals);
                self.line("predicted_states", 0, states.as_flattened());
            }
        }
    }
}

fn every_function() -> String {
    let mut t = Transcript {
        solver: di::Solver::new(),
        out: String::new(),
    };
    let mut x = [0.8, 0.4];
    let x_ref = [0.2, 0.0];
    t.line("init", 0, &[]);
    t.settings("get_settings");
    let defaults = *t.solver.settings_mut();
    t.set_settings(di::Settings {
        eps_abs: 0.0,
        ..defaults
    });
    t.set_settings(di::Settings {
        max_iter: 0,
        ..defaults
    });
    t.settings("get_settings");
    t.set_settings(di::Settings {
        max_iter: 400,
        warm_start: true,
        ..defaults
    });
    t.settings("get_settings");
    t.solver.set_state_reference(&x_ref);
    t.line("set_state_reference", 0, &[]);
    t.solver.set_input_reference(&[0.0]);
    t.line("set_input_reference", 0, &[]);
    t.solve(&x);
    let x_traj: [[f64; 2]; di::HORIZON] = std::array::from_fn(|k| [0.05 * k as f64, 0.0]);
    let u_traj: [[f64; 1]; di::HORIZON] = std::array::from_fn(|k| [0.01 * k as f64]);
    t.solver.set_state_reference_trajectory(&x_traj);
    t.line("set_state_reference_trajectory", 0, &[]);
    t.solver.set_input_reference_trajectory(&u_traj);
    t.line("set_input_reference_trajectory", 0, &[]);
    let refused = t.solver.set_input_bounds(&[1.0], &[-1.0]);
    t.done("set_input_bounds", refused);
    let refused = t.solver.set_state_bounds(&[-5.0, -1.0], &[5.0, 1.0]);
    t.done("set_state_bounds", refused);
    t.solve(&x);
    let set = t.solver.set_input_bounds(&[-1.5], &[1.5]);
    t.done("set_input_bounds", set);
    let set = t
        .solver
        .set_state_bounds(&[f64::NEG_INFINITY, -0.8], &[f64::INFINITY, 0.8]);
    t.done("set_state_bounds", set);
    t.solver.set_previous_input(&[0.3]);
    t.line("set_previous_input", 0, &[]);
    t.solver.set_affine_term(&[0.0, -0.001]);
    t.line("set_affine_term", 0, &[]);
    let mut u = [0.0];
    for _ in 0..100 {
        t.solve(&x);
        u = t.solver.first_input();
        x = di::predict(&x, &u);
        t.line("predict", 0, &x);
        t.solver.set_previous_input(&u);
    }
    t.solve(&[f64::NAN, 0.0]);
    t.line("first_input", 0, &t.solver.first_input());
    t.solver.set_state_reference(&[x_ref[0], f64::NAN]);
    t.solve(&x);
    t.solver.set_state_reference(&x_ref);
    t.solver.set_previous_input(&[f64::NAN]);
    t.solve(&x);
    t.solver.set_previous_input(&u);
    t.solver.set_affine_term(&[0.0, f64::INFINITY]);
    t.solve(&x);
    t.solver.set_affine_term(&[0.0, -0.001]);
    t.solve(&x);
    t.out.push_str("null");
    t.out.push_str(&" -1".repeat(17));
    t.out.push('\n');
    let ran = t.solver.solve(&x).map(|_| ());
    t.done("solve_without_info", ran);
    t.line("first_input", 0, &t.solver.first_input());
    t.out
}

#[test]
fn every_c_function_answers_as_the_rust_api() {
    let Some(cc) = c_compiler() else { return };
    let c = run(&build(&cc, "di.c"));
    let rust = every_function();
    assert!(rust.lines().filter(|l| l.starts_with("solve ")).count() >= 100);
    assert_same(&c, &rust, "di.c");
}

#[test]
fn the_headers_compile_warning_free_as_c99_and_cpp17() {
    let Some(cc) = c_compiler() else { return };
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let both = "#include \"quad.h\"\n#include \"di.h\"\n#include \"quad.h\"\n\
                int main(void) { return QUAD_NX + DI_NX > 0 ? 0 : 1; }\n";
    for (file, compiler, standard) in [
        ("headers.c", cc.as_str(), "-std=c99"),
        ("headers.cpp", "c++", "-std=c++17"),
    ] {
        let source = tmp.join(file);
        std::fs::write(&source, both).unwrap();
        let status = Command::new(compiler)
            .args([
                standard,
                "-Wall",
                "-Wextra",
                "-pedantic",
                "-Werror",
                "-fsyntax-only",
                "-I",
                DIR,
            ])
            .arg(&source)
            .status();
        match status {
            Ok(status) => assert!(status.success(), "the headers do not compile as {standard}"),
            Err(_) if compiler == "c++" => eprintln!("skipped: no C++ compiler (c++)"),
            Err(e) => panic!("{compiler} did not run: {e}"),
        }
    }
}

#[test]
fn the_headers_are_what_the_problem_files_give() {
    for stem in ["quad", "di"] {
        let source = std::fs::read_to_string(Path::new(DIR).join(format!("{stem}.toml"))).unwrap();
        let header =
            mpcgen::c_header(&source, &format!("{stem}.toml")).expect("the file generates");
        let written = std::fs::read_to_string(Path::new(DIR).join(format!("{stem}.h"))).unwrap();
        assert!(
            header == written,
            "{stem}.h is out of date: in generated-example/c run `mpcgen emit {stem}.toml --c-header {stem}.h`"
        );
    }
}

#[test]
fn the_c_quadcopter_is_the_main_examples() {
    let read = |path: &str| -> toml::Table {
        std::fs::read_to_string(Path::new(DIR).join(path))
            .unwrap()
            .parse()
            .unwrap()
    };
    let mut c = read("quad.toml");
    assert!(c.remove("c_api").is_some());
    assert_eq!(c, read("../quad.toml"));
}

/// C cannot make a misaligned pointer without undefined behaviour; Rust can, and the functions
/// refuse it as they refuse NULL.
#[test]
#[allow(unsafe_code, reason = "the C functions, called as C calls them")]
fn misaligned_pointers_are_refused() {
    use di::c_api::{di_predict, di_solve};
    let mut solver = di::Solver::new();
    let x = [0.5f64, 0.0, 0.0];
    let mut out = [0.0f64; 3];
    let misaligned = |p: *const f64| p.cast::<u8>().wrapping_add(1).cast::<f64>();
    let solver_ptr = (&raw mut solver)
        .cast::<u8>()
        .wrapping_add(1)
        .cast::<di::Solver>();
    // SAFETY: the functions check alignment before they read or write anything.
    unsafe {
        assert_eq!(di_solve(solver_ptr, x.as_ptr(), std::ptr::null_mut()), -1);
        assert_eq!(
            di_predict(misaligned(x.as_ptr()), x.as_ptr(), out.as_mut_ptr()),
            -1
        );
        assert_eq!(
            di_predict(x.as_ptr(), x.as_ptr(), misaligned(out.as_ptr()).cast_mut()),
            -1
        );
    }
    assert_eq!(out, [0.0; 3]);
}
