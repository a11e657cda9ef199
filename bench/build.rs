//! Generates, with mpcgen, every solver the benchmark runs: the paper's three ADMM variants on
//! the quadcopter at each horizon (and a-ADMM with `feedback = "lqr"`), the larger problems of
//! the scaling table, and the tests' public plants as their files are. Each variant is
//! `generated-example/quad.toml` with its horizon and `[solver]` table replaced, so the model is
//! written once; the variant TOML files are written next to the code in `OUT_DIR` and their text
//! is compiled in (`TOML`), so the benchmark condenses the same problem for Clarabel and OSQP.

use std::path::Path;

#[path = "../tests/src/random.rs"]
#[allow(dead_code, reason = "only the generator is used here")]
mod random;

const QUAD: &str = "../generated-example/quad.toml";

/// (module, file): the public plants of the tests, at their files' defaults, for the peers'
/// comparison (`peers`).
const PLANTS: [(&str, &str); 5] = [
    (
        "plant_chain",
        "../tests/fixtures/plants/chain_of_masses.toml",
    ),
    ("plant_spring", "../tests/fixtures/plants/mass_spring.toml"),
    ("plant_hover", "../tests/fixtures/plants/hover_dare.toml"),
    ("plant_afti10", "../tests/fixtures/trust/afti16/n10.toml"),
    ("plant_afti20", "../tests/fixtures/trust/afti16/n20.toml"),
];

/// The paper's Table 1, shared by the three methods: eps_abs 1e-2, eps_rel 1e-4, 1000
/// iterations, zero start (warm start is switched on at run time where a row asks for it).
const TABLE_1: &str = "eps_abs = 1e-2\neps_rel = 1e-4\nmax_iter = 1000\n";

/// (module prefix, `[solver]` keys beyond Table 1).
const METHODS: [(&str, &str); 6] = [
    ("admm", "method = \"fixed\"\nrho = 0.7\n"),
    ("relaxed", "method = \"fixed\"\nrho = 0.7\nalpha = 1.5\n"),
    (
        "aadmm",
        "method = \"adaptive\"\nrho = 0.7\nmu = 10.0\ntau_incr = 2.0\ntau_decr = 10.0\n",
    ),
    // a-ADMM condensed in v of u = u_ref - K (x - x_ref) + v (not in the paper).
    (
        "lqr",
        "method = \"adaptive\"\nrho = 0.7\nmu = 10.0\ntau_incr = 2.0\ntau_decr = 10.0\n\
         feedback = \"lqr\"\n",
    ),
    // a-ADMM with the eigenbasis KKT back end instead of the ladder (not in the paper).
    (
        "eigen",
        "method = \"adaptive\"\nrho = 0.7\nmu = 10.0\ntau_incr = 2.0\ntau_decr = 10.0\n\
         kkt = \"eigen\"\n",
    ),
    (
        "eigen_lqr",
        "method = \"adaptive\"\nrho = 0.7\nmu = 10.0\ntau_incr = 2.0\ntau_decr = 10.0\n\
         kkt = \"eigen\"\nfeedback = \"lqr\"\n",
    ),
];

const HORIZONS: [usize; 4] = [10, 20, 30, 40];

/// (name, the keys added to the quadcopter): each problem-file feature alone.
const FEATURES: [(&str, &str); 7] = [
    ("plain", ""),
    (
        "soft",
        "[constraints]\nx_soft_l1 = [0.0, 0.0, 0.0, 0.0, 0.0, 2e3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n\
         x_soft_l2 = [0.0, 0.0, 0.0, 0.0, 0.0, 1e2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n",
    ),
    (
        "affine",
        "[model]\nc = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -0.01]\n",
    ),
    (
        "rates",
        "[constraints]\ndu_min = [-0.3, -0.3, -0.3, -0.3]\ndu_max = [0.3, 0.3, 0.3, 0.3]\n",
    ),
    ("rate_cost", "[cost]\nR_delta = [0.1, 0.1, 0.1, 0.1]\n"),
    (
        "outputs",
        "[constraints]\nE = [[0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]\n\
         e_min = [-2.0]\ne_max = [2.0]\n",
    ),
    (
        "runtime",
        "[runtime]\ntrajectories = true\nbounds = true\npredicted_states = true\n",
    ),
];

/// The quadcopter text with this horizon and these `[solver]` (and ladder) keys.
fn quad_variant(base: &toml::Table, horizon: usize, solver: &str) -> String {
    let mut t = base.clone();
    t.insert("horizon".into(), toml::Value::Integer(horizon as i64));
    t.insert("solver".into(), toml::Value::Table(solver.parse().unwrap()));
    toml::to_string(&t).unwrap()
}

/// A seeded random system with `nx` states and `nu` inputs: A = I + small coupling (some modes
/// slightly unstable), dense B, every state and input bounded, Q = I, R = 0.1 I.
fn random_system(nx: usize, nu: usize, horizon: usize) -> String {
    let mut rng = random::Lcg(0x5ca1_ab1e);
    let mut uniform = |lo: f64, hi: f64| rng.uniform(lo, hi);
    let rows = |n: usize, m: usize, f: &mut dyn FnMut(usize, usize) -> f64| {
        let rows: Vec<String> = (0..n)
            .map(|i| {
                let row: Vec<String> = (0..m).map(|j| format!("{:?}", f(i, j))).collect();
                format!("  [{}],", row.join(", "))
            })
            .collect();
        format!("[\n{}\n]", rows.join("\n"))
    };
    let a = rows(nx, nx, &mut |i, j| {
        (if i == j { 1.0 } else { 0.0 }) + uniform(-0.03, 0.03)
    });
    let b = rows(nx, nu, &mut |_, _| uniform(-0.1, 0.1));
    let list = |n: usize, v: f64| format!("[{}]", vec![format!("{v:?}"); n].join(", "));
    format!(
        "name = \"random {nx}x{nu}\"\nhorizon = {horizon}\n\n[model]\nA = {a}\nB = {b}\n\n\
         [cost]\nQ = {q}\nR = {r}\nP = \"Q\"\n\n[constraints]\nx_min = {xmin}\nx_max = {xmax}\n\
         u_min = {umin}\nu_max = {umax}\n\n[solver]\nmethod = \"adaptive\"\nrho = 0.7\n",
        q = list(nx, 1.0),
        r = list(nu, 0.1),
        xmin = list(nx, -2.0),
        xmax = list(nx, 2.0),
        umin = list(nu, -1.0),
        umax = list(nu, 1.0),
    )
}

/// Whether the problem has a rate cost or rate bounds, so that its solver has
/// `set_previous_input`.
fn depends_on_previous_input(toml: &str) -> bool {
    let t: toml::Table = toml.parse().unwrap();
    let has = |table: &str, key: &str| t.get(table).and_then(|v| v.get(key)).is_some();
    has("cost", "R_delta") || has("constraints", "du_min") || has("constraints", "du_max")
}

/// The one solver the library's unit tests drive: they are compiled with it alone, not with
/// the 90 MB of every variant's tables.
const TESTED: &str = "aadmm_n10";

fn main() {
    println!("cargo::rerun-if-changed={QUAD}");
    println!("cargo::rerun-if-changed=../tests/src/random.rs");
    println!("cargo::rerun-if-changed=build.rs");
    let out_dir = std::env::var("OUT_DIR").unwrap();
    let base: toml::Table = std::fs::read_to_string(QUAD).unwrap().parse().unwrap();

    let mut variants = Vec::new();
    for n in HORIZONS {
        for (name, keys) in METHODS {
            variants.push((
                format!("{name}_n{n}"),
                quad_variant(&base, n, &format!("{keys}{TABLE_1}")),
            ));
        }
    }
    // Scaling only: one rung per decade keeps the N = 80 tables at 7 rungs (2.9 MB as f64);
    // time per iteration does not depend on the number of rungs.
    let aadmm = METHODS[2].1;
    variants.push((
        "aadmm_n80".into(),
        quad_variant(
            &base,
            80,
            &format!("{aadmm}[ladder]\nsteps_per_decade = 1\n"),
        ),
    ));
    let eigen = METHODS[4].1;
    variants.push((
        "eigen_n80".into(),
        quad_variant(&base, 80, &format!("{eigen}{TABLE_1}")),
    ));
    variants.push(("random_30x10_n10".into(), random_system(30, 10, 10)));
    // The problem-file features, one at a time on a-ADMM at N = 10 and 40, for their cost in
    // bytes and time per iteration (the `features` program).
    for n in [10, 40] {
        for (feature, extra) in FEATURES {
            let mut t: toml::Table = quad_variant(&base, n, aadmm).parse().unwrap();
            let more: toml::Table = extra.parse().unwrap();
            for (table, keys) in more {
                let toml::Value::Table(keys) = keys else {
                    unreachable!("FEATURES holds tables")
                };
                let entry = t
                    .entry(table)
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if let toml::Value::Table(entry) = entry {
                    entry.extend(keys);
                }
            }
            variants.push((
                format!("feature_{feature}_n{n}"),
                toml::to_string(&t).unwrap(),
            ));
        }
    }

    for (module, file) in PLANTS {
        println!("cargo::rerun-if-changed={file}");
        variants.push((module.into(), std::fs::read_to_string(file).unwrap()));
    }

    let mut code = String::new();
    let mut for_tests = String::new();
    // Without the `solvers` feature only the tested solver is compiled, so only it is generated.
    let every_variant = std::env::var_os("CARGO_FEATURE_SOLVERS").is_some();
    for (module, toml) in variants
        .iter()
        .filter(|(module, _)| every_variant || module == TESTED)
    {
        let file = format!("{module}.toml");
        let previous = if depends_on_previous_input(toml) {
            ", previous_input"
        } else {
            ""
        };
        std::fs::write(Path::new(&out_dir).join(&file), toml).unwrap();
        let source = mpcgen::emit_source(toml, &file).unwrap_or_else(|e| panic!("{e}"));
        let body = source
            .split_once("\n\n")
            .map_or(source.as_str(), |(_, rest)| rest);
        let item = format!(
            "/// Generated from `{file}` (in this build's `OUT_DIR`).\npub mod {module} {{\n\
             /// The TOML this solver was generated from.\npub const TOML: &str = {toml:?};\n{body}\n}}\n\
             crate::generated_solver!({module}{previous});\n"
        );
        if *module == TESTED {
            for_tests.push_str(&item);
        }
        code.push_str(&item);
    }
    std::fs::write(Path::new(&out_dir).join("solvers.rs"), code).unwrap();
    std::fs::write(Path::new(&out_dir).join("solvers_for_tests.rs"), for_tests).unwrap();
}
