//! Compiles the generated solvers of seeded random problems into the property tests
//! (`tests/properties.rs`): each problem's TOML goes through `mpcgen::emit_source`, the
//! function behind `mpcgen emit` and `mpc_solver!`, and the emitted module is included as is,
//! so the tests drive the real generated code, not a second copy of the algorithm.

#[path = "src/random.rs"]
#[allow(
    dead_code,
    reason = "shared with the test helpers, which use more of it"
)]
mod random;

use std::fmt::Write as _;

/// Problems compiled in; each adds a few hundred milliseconds of build time.
const PROBLEMS: usize = 40;
const SEED: u64 = 0x5eed_2026;

fn main() {
    println!("cargo::rerun-if-changed=src/random.rs");
    println!("cargo::rerun-if-changed=build.rs");
    let mut rng = random::Lcg(SEED);
    let mut out = String::new();
    let mut cases = String::new();
    let mut made = 0;
    while made < PROBLEMS {
        let toml = random::problem(&mut rng);
        // A draw whose pair (A, B) is not stabilisable cannot have P = "dare"; draw again.
        let Ok(code) = mpcgen::emit_source(&toml, "random.toml") else {
            continue;
        };
        let body = code
            .split_once("\n\n")
            .map_or(code.as_str(), |(_, rest)| rest);
        writeln!(
            out,
            "/// Random problem {made}.\npub mod p{made} {{\n{body}\n}}"
        )
        .unwrap();
        writeln!(
            cases,
            "    Case {{ toml: {toml:?}, solve: |eps, max_iter| {{ \
                 let mut s = p{made}::Solver::new(); \
                 let st = s.settings_mut(); st.eps_abs = eps; st.eps_rel = eps; st.max_iter = max_iter; \
                 let info = s.solve(&[0.0; p{made}::NX]).ok()?; \
                 Some(Outcome {{ solved: info.status == p{made}::Status::Solved, iterations: info.iterations, \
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
    let path = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("random_problems.rs");
    std::fs::write(path, out).unwrap();
}
