//! Writes the generated solvers of seeded random problems for the property tests
//! (`tests/tests/properties.rs`), every other one with `kkt = "eigen"`, and every fixture with
//! both back ends for `tests/tests/backends.rs`: each TOML goes through `mpcgen::emit_source`,
//! the function behind `mpcgen emit` and `mpc_solver!`, and the emitted module is included as
//! is (`src/lib.rs`), so the tests drive the real generated code, not a second copy of the
//! algorithm.

#[path = "../src/random.rs"]
#[allow(
    dead_code,
    reason = "shared with the test helpers, which use more of it"
)]
mod random;

use std::fmt::Write as _;

/// Problems compiled in; each adds a few hundred milliseconds of build time.
const PROBLEMS: usize = 40;
const SEED: u64 = 0x5eed_2026;

/// The module text of the solver emitted from `toml`, as `mod name`.
fn module(name: &str, toml: &str, doc: &str) -> Option<String> {
    let code = mpcgen::emit_source(toml, "random.toml").ok()?;
    let body = code
        .split_once("\n\n")
        .map_or(code.as_str(), |(_, rest)| rest);
    // Private: only the glue below it is used, and a private module's unused items are not
    // compiled (a public one's are, in a library).
    Some(format!("/// {doc}\nmod {name} {{\n{body}\n}}\n"))
}

/// `toml` with `solver.kkt` set to `kkt`.
fn with_kkt(toml: &str, kkt: &str) -> String {
    let mut t: toml::Table = toml.parse().expect("a fixture parses");
    let solver = t
        .entry("solver")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(s) = solver {
        s.insert("kkt".into(), toml::Value::String(kkt.into()));
    }
    toml::to_string(&t).expect("a table prints")
}

/// Problem `k` of a family with the ladder for even `k`, with the eigenbasis for odd `k`, named
/// in the file whatever the scalar type's default: each back end meets half of the draws, and
/// `backends.rs` holds the two to the same answers on every fixture.
fn alternate_kkt(toml: String, k: usize) -> String {
    with_kkt(
        &toml,
        if k.is_multiple_of(2) {
            "ladder"
        } else {
            "eigen"
        },
    )
}

fn main() {
    println!("cargo::rerun-if-changed=../src/random.rs");
    println!("cargo::rerun-if-changed=build.rs");
    println!("cargo::rerun-if-changed=../fixtures");
    let out_dir = std::env::var("OUT_DIR").unwrap();
    let mut rng = random::Lcg(SEED);
    let mut out = String::new();
    let mut cases = String::new();
    let mut made = 0;
    while made < PROBLEMS {
        let toml = alternate_kkt(random::problem(&mut rng), made);
        let m = format!("p{made}");
        // A draw whose pair (A, B) is not stabilisable cannot have P = "dare"; draw again.
        let Some(module) = module(&m, &toml, &format!("Random problem {made}.")) else {
            continue;
        };
        out.push_str(&module);
        writeln!(
            cases,
            "    Case {{ toml: {toml:?}, solve: |eps, max_iter, polish| {{ \
                 let mut s = {m}::Solver::new(); \
                 let st = s.settings_mut(); st.eps_abs = eps; st.eps_rel = eps; st.max_iter = max_iter; st.polish = polish; \
                 let info = s.solve(&[0.0; {m}::NX]).ok()?; \
                 Some(Outcome {{ solved: info.status == {m}::Status::Solved, iterations: info.iterations, \
                 inputs: s.inputs().as_flattened().to_vec(), duals: s.constraint_duals().to_vec() }}) }} }},"
        )
        .unwrap();
        made += 1;
    }
    writeln!(
        out,
        "/// Every compiled problem.\npub static CASES: &[Case] = &[\n{cases}];"
    )
    .unwrap();
    let path = std::path::Path::new(&out_dir).join("random_problems.rs");
    std::fs::write(path, out).unwrap();
    extended(&out_dir);
    sequence_cases(
        &out_dir,
        ("unstable_problems.rs", "UNSTABLE_CASES", "v"),
        UNSTABLE,
        SEED ^ 0x0b5e,
        |rng, _| random::unstable_problem(rng),
    );
    sequence_cases(
        &out_dir,
        ("precision_problems.rs", "PRECISION_CASES", "w"),
        PRECISION,
        SEED ^ 0x9ec1,
        |rng, k| random::precision_problem(rng, k % 2 == 0),
    );
    backends(&out_dir);
    // What `mpcgen emit fixtures/double_integrator.toml` prints, for `tests/emit.rs`.
    let fixture = std::fs::read_to_string("../fixtures/double_integrator.toml").unwrap();
    let cli = mpcgen::emit_source(&fixture, "fixtures/double_integrator.toml").unwrap();
    std::fs::write(
        std::path::Path::new(&out_dir).join("double_integrator_cli.rs"),
        cli,
    )
    .unwrap();
}

/// Open-loop unstable problems compiled in (`random::unstable_problem`); each adds a second or
/// so of build time at these horizons.
const UNSTABLE: usize = 10;

/// Problems of the two families on which the finish once answered wrongly
/// (`random::precision_problem`); small, so each adds well under a second.
const PRECISION: usize = 24;

/// `count` problems drawn by `draw` (given the generator and the index of the draw), each
/// compiled as module `{prefix}k` into `file`, with `SequenceCase`s in the static `name`: per
/// case the TOML and a function that solves a sequence of states with one solver (warm
/// started, at the file's settings but for the finish, on or off) and returns per state the
/// status's name, the finish's, and the stacked inputs. A draw mpcgen refuses is drawn again:
/// these tests are about what it generates.
fn sequence_cases(
    out_dir: &str,
    (file, name, prefix): (&str, &str, &str),
    count: usize,
    seed: u64,
    mut draw: impl FnMut(&mut random::Lcg, usize) -> String,
) {
    let mut rng = random::Lcg(seed);
    let (mut out, mut cases, mut made, mut drawn) = (String::new(), String::new(), 0, 0);
    while made < count {
        let toml = draw(&mut rng, drawn);
        drawn += 1;
        let Some(module) = module(
            &format!("{prefix}{made}"),
            &toml,
            &format!("Problem {made} of `{name}`."),
        ) else {
            continue;
        };
        out.push_str(&module);
        let m = format!("{prefix}{made}");
        // `Settings::polish` exists only where the solver has the finish.
        let prepared = mpcgen::prepare(&toml, "random.toml").expect("emitted, so prepared");
        let polish = if prepared.conditioning.finish && prepared.problem.settings.polish {
            "s.settings_mut().polish = polish;"
        } else {
            "let _ = polish;"
        };
        writeln!(
            cases,
            "    SequenceCase {{ toml: {toml:?}, solve: |states, polish| {{ \
                 let mut s = {m}::Solver::new(); \
                 {polish} \
                 states.iter().map(|x0| {{ \
                 let x: [f64; {m}::NX] = core::array::from_fn(|i| x0[i]); \
                 let info = s.solve(&x.map(|v| v as {m}::Real)).ok()?; \
                 Some(SequenceOutcome {{ status: format!(\"{{:?}}\", info.status), finish: format!(\"{{:?}}\", info.finish), \
                 inputs: s.inputs().as_flattened().iter().map(|&u| f64::from(u)).collect() }}) }}).collect() }} }},"
        )
        .unwrap();
        made += 1;
    }
    // `as Real` and `f64::from` are no-ops where the solver is in f64.
    writeln!(
        out,
        "/// Every case.\n#[allow(clippy::unnecessary_cast, clippy::useless_conversion)]\n\
         pub static {name}: &[SequenceCase] = &[\n{cases}];"
    )
    .unwrap();
    std::fs::write(std::path::Path::new(out_dir).join(file), out).unwrap();
}

/// Problems compiled in with the problem file's other features (soft bounds, rates, outputs,
/// an affine term, run-time data), every other one with `kkt = "eigen"`.
const EXTENDED: usize = 16;

/// `EXTENDED` cases of `random::extended_problem` into `extended_problems.rs`: per case the
/// TOML and a function that solves from x0 = 0 at tolerance `eps` and returns the status's
/// name and the stacked inputs.
fn extended(out_dir: &str) {
    let mut rng = random::Lcg(SEED ^ 0xe7e0);
    let (mut out, mut cases, mut made) = (String::new(), String::new(), 0);
    while made < EXTENDED {
        let toml = alternate_kkt(random::extended_problem(&mut rng), made);
        let m = format!("x{made}");
        let Some(module) = module(&m, &toml, &format!("Extended problem {made}.")) else {
            continue;
        };
        out.push_str(&module);
        writeln!(
            cases,
            "    ExtendedCase {{ toml: {toml:?}, solve: |eps| {{ \
                 let mut s = {m}::Solver::new(); \
                 let st = s.settings_mut(); st.eps_abs = eps; st.eps_rel = eps; st.max_iter = 200_000; \
                 let info = s.solve(&[0.0; {m}::NX]).ok()?; \
                 Some((format!(\"{{:?}}\", info.status), s.inputs().as_flattened().to_vec())) }} }},"
        )
        .unwrap();
        made += 1;
    }
    writeln!(
        out,
        "/// Every extended problem.\npub static EXTENDED_CASES: &[ExtendedCase] = &[\n{cases}];"
    )
    .unwrap();
    std::fs::write(
        std::path::Path::new(out_dir).join("extended_problems.rs"),
        out,
    )
    .unwrap();
}

/// `PAIRS`: per valid fixture a function that solves it with `kkt = "ladder"` and with
/// `kkt = "eigen"` from a state at tight tolerances and returns both statuses and first inputs.
/// The back end the file names is its module of `solvers` (`src/lib.rs`); only the other one
/// is emitted here.
fn backends(out_dir: &str) {
    let mut names: Vec<_> = std::fs::read_dir("../fixtures")
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    let (mut out, mut pairs) = (String::new(), String::new());
    for (i, path) in names.iter().enumerate() {
        let toml = std::fs::read_to_string(path).unwrap();
        // As the tests name it, from `tests/`.
        let name = path.display().to_string().replacen("../", "", 1);
        let stem = path.file_stem().unwrap().to_str().unwrap();
        // The back end the file gets, named or by default.
        let spec = mpcgen::spec::parse(&toml, &name).expect("a fixture parses");
        let own = match mpcgen::validate::validate(&spec, &toml, &name)
            .expect("a fixture is valid")
            .settings
            .kkt
        {
            mpcgen::validate::Kkt::Ladder => "ladder",
            mpcgen::validate::Kkt::Eigen => "eigen",
        };
        for (m, kkt) in [(format!("l{i}"), "ladder"), (format!("e{i}"), "eigen")] {
            if kkt == own {
                writeln!(out, "use crate::solvers::{stem} as {m};").unwrap();
                continue;
            }
            out.push_str(
                &module(
                    &m,
                    &with_kkt(&toml, kkt),
                    &format!("`{name}` with kkt = \"{kkt}\"."),
                )
                .unwrap_or_else(|| panic!("{name} with kkt = {kkt} does not generate")),
            );
        }
        writeln!(
            pairs,
            "    Pair {{ name: {name:?}, nx: l{i}::NX, f32: core::mem::size_of::<l{i}::Real>() == 4, \
                 solve: |x0, eps| {{ \
                 let mut l = l{i}::Solver::new(); let mut e = e{i}::Solver::new(); \
                 {{ let s = l.settings_mut(); s.eps_abs = eps as l{i}::Real; s.eps_rel = eps as l{i}::Real; s.max_iter = 100_000; }} \
                 {{ let s = e.settings_mut(); s.eps_abs = eps as e{i}::Real; s.eps_rel = eps as e{i}::Real; s.max_iter = 100_000; }} \
                 let x: [l{i}::Real; l{i}::NX] = core::array::from_fn(|j| x0[j] as l{i}::Real); \
                 let (a, b) = (l.solve(&x).ok()?, e.solve(&x).ok()?); \
                 let statuses = (format!(\"{{:?}}\", a.status), format!(\"{{:?}}\", b.status)); \
                 Some((statuses, l.first_input().iter().map(|&v| f64::from(v)).collect(), \
                 e.first_input().iter().map(|&v| f64::from(v)).collect())) }} }},"
        )
        .unwrap();
    }
    writeln!(
        out,
        "/// Every fixture's pair.\npub static PAIRS: &[Pair] = &[\n{pairs}];"
    )
    .unwrap();
    std::fs::write(std::path::Path::new(out_dir).join("backend_pairs.rs"), out).unwrap();
}
