//! Mutated problem files through `check` (`mpcgen::prepare`) and `emit`
//! (`mpcgen::emit_source`): no panic, every failure a located error, every success code that
//! parses as Rust. Seeded, and a count, never a time budget (a loaded machine once ran too few
//! cases in 30 s and failed): 600 cases in the suite, and behind `--ignored` a long run of
//! `MPCGEN_FUZZ_CASES` (default 100,000) cases.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Instant;

use mpcgen_tests::Lcg;

const SEEDS: &[&str] = &[
    include_str!("../fixtures/double_integrator.toml"),
    include_str!("../fixtures/oscillator.toml"),
    include_str!("../fixtures/references.toml"),
    include_str!("../fixtures/dare_terminal.toml"),
    include_str!("../fixtures/relaxed_fixed_rho.toml"),
    include_str!("../fixtures/double_integrator_f32.toml"),
    include_str!("../fixtures/double_integrator_lqr.toml"),
    include_str!("../../generated-example/quad.toml"),
];

/// Values that stress parsing and validation: huge, tiny, non-finite, wrong types.
const VALUES: &[&str] = &[
    "0",
    "-1",
    "1",
    "2",
    "0.0",
    "-0.0",
    "1e300",
    "-1e300",
    "1e-300",
    "5e-324",
    "1e16",
    "nan",
    "inf",
    "-inf",
    "\"Q\"",
    "\"dare\"",
    "\"fixed\"",
    "\"f32\"",
    "\"lqr\"",
    "\"none\"",
    "\"x\"",
    "true",
    "[]",
    "[1.0]",
    "[[1.0]]",
    "[1.0, 2.0]",
    "[[1.0, 0.0], [0.0, 1.0]]",
    "[nan, inf]",
    "{ a = 1 }",
    "4294967296",
    "-9223372036854775808",
    "200",
    "201",
    "0.5",
    "1.999999",
];

const KEYS: &[&str] = &[
    "horizon",
    "A",
    "B",
    "Q",
    "R",
    "P",
    "x_ref",
    "u_ref",
    "x_min",
    "x_max",
    "u_min",
    "u_max",
    "method",
    "rho",
    "alpha",
    "sigma",
    "eps_abs",
    "eps_rel",
    "max_iter",
    "warm_start",
    "mu",
    "tau_incr",
    "tau_decr",
    "scalar",
    "feedback",
    "rho_min",
    "rho_max",
    "steps_per_decade",
    "name",
    "typo",
];

fn mutate(rng: &mut Lcg, text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for _ in 0..1 + rng.int(0, 2) {
        if lines.is_empty() {
            break;
        }
        let i = rng.int(0, lines.len() - 1);
        let pick = |rng: &mut Lcg, xs: &[&str]| xs[rng.int(0, xs.len() - 1)].to_owned();
        match rng.int(0, 7) {
            // Delete a line (a key, a table header, a row of a matrix).
            0 => {
                lines.remove(i);
            }
            // Replace a value.
            1 | 2 => {
                if let Some((key, _)) = lines[i].split_once('=') {
                    lines[i] = format!("{key}= {}", pick(rng, VALUES));
                }
            }
            // Replace one number inside a value.
            3 => {
                let line = lines[i].clone();
                let starts: Vec<usize> = line
                    .char_indices()
                    .filter(|&(j, c)| {
                        c.is_ascii_digit()
                            && (j == 0 || !line.as_bytes()[j - 1].is_ascii_alphanumeric())
                    })
                    .map(|(j, _)| j)
                    .collect();
                if !starts.is_empty() {
                    let s = starts[rng.int(0, starts.len() - 1)];
                    let e = line[s..]
                        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '.' || c == '-'))
                        .map_or(line.len(), |k| s + k);
                    lines[i] = format!("{}{}{}", &line[..s], pick(rng, VALUES), &line[e..]);
                }
            }
            // Rename a key.
            4 => {
                if let Some((_, value)) = lines[i].split_once('=') {
                    lines[i] = format!("{} ={value}", pick(rng, KEYS));
                }
            }
            // Duplicate a line.
            5 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            // Add a key with a random value (at the end: into the last table).
            6 => lines.push(format!("{} = {}", pick(rng, KEYS), pick(rng, VALUES))),
            // Cut the line short.
            _ => {
                let l = &lines[i];
                let cut = rng.int(0, l.len());
                let cut = (0..=cut)
                    .rev()
                    .find(|&c| l.is_char_boundary(c))
                    .unwrap_or(0);
                lines[i] = l[..cut].to_owned();
            }
        }
    }
    lines.join("\n")
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn mutated_files_never_panic_and_always_explain_themselves() {
    fuzz(600);
}

/// The long run: `cargo test --release -p mpcgen-tests --test main fuzz:: -- --ignored`.
#[test]
#[ignore = "a long run; the suite runs 600 cases"]
fn a_long_run_of_mutated_files() {
    fuzz(env_or("MPCGEN_FUZZ_CASES", 100_000));
}

/// `cases` seeded mutations, each checked and, where it passes, emitted.
fn fuzz(cases: u64) {
    let mut rng = Lcg(0xF022);
    let start = Instant::now();
    let (mut ran, mut rejected, mut emitted) = (0u64, 0u64, 0u64);
    while ran < cases {
        let seed = SEEDS[rng.int(0, SEEDS.len() - 1)];
        let text = mutate(&mut rng, seed);
        ran += 1;
        let checked = catch_unwind(AssertUnwindSafe(|| mpcgen::prepare(&text, "fuzz.toml")))
            .unwrap_or_else(|_| panic!("check panicked on:\n{text}"));
        match checked {
            Err(e) => {
                rejected += 1;
                assert!(
                    !e.diagnostics().is_empty(),
                    "an error without diagnostics on:\n{text}"
                );
                for d in e.diagnostics() {
                    assert!(
                        d.location.line > 0,
                        "unlocated error {:?} on:\n{text}",
                        d.message
                    );
                    assert!(
                        !d.message.contains("internal error"),
                        "{} on:\n{text}",
                        d.message
                    );
                }
            }
            Ok(_) => {
                // The macro's tokens every time; the CLI's formatted text (prettyplease, the
                // slow part) for every tenth.
                let tokens =
                    catch_unwind(AssertUnwindSafe(|| mpcgen::generate(&text, "fuzz.toml")))
                        .unwrap_or_else(|_| panic!("emit panicked on:\n{text}"))
                        .unwrap_or_else(|e| panic!("check passed but emit failed: {e}\n{text}"))
                        .items;
                syn::parse2::<syn::File>(tokens)
                    .unwrap_or_else(|e| panic!("emitted code does not parse: {e}\n{text}"));
                if emitted % 10 == 0 {
                    let code = mpcgen::emit_source(&text, "fuzz.toml").unwrap();
                    syn::parse_file(&code)
                        .unwrap_or_else(|e| panic!("formatted code does not parse: {e}\n{text}"));
                }
                emitted += 1;
            }
        }
    }
    eprintln!(
        "fuzz: {ran} mutated files in {:.1} s: {rejected} rejected with located errors, {emitted} emitted and parsed",
        start.elapsed().as_secs_f64()
    );
    assert!(
        rejected > 0 && emitted > 0,
        "the mutations should produce both outcomes"
    );
}
