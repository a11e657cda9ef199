//! The two KKT back ends side by side: `cargo run --release -p mpcgen-bench --features solvers --bin backends`
//! writes `bench/results/backends.md` (or `DIR/backends.md` for an argument `DIR`).
//!
//! - Memory: tables and `Solver` bytes of the quadcopter at N = 10, 20, 40 and 80 with
//!   `kkt = "ladder"` and `"eigen"`, in f64 at the defaults and in f32 with `feedback = "lqr"`,
//!   as the emitter counts them (`TABLE_BYTES`, `SOLVER_BYTES`).
//! - Time per iteration of both at N = 10, 20, 40 and 80 (cold, no exact finish).
//! - The closed loop: the benchmark's 1050 QPs per horizon at mpcgen's defaults (eps 1e-4, warm
//!   start, exact finish), both back ends in alternating rounds, each QP's time the fastest of
//!   the rounds; iterations, unsolved QPs and the largest first-input error against the exact
//!   answer.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use mpcgen_bench::generated::{
    aadmm_n10, aadmm_n20, aadmm_n30, aadmm_n40, aadmm_n80, eigen_lqr_n40, eigen_n10, eigen_n20,
    eigen_n30, eigen_n40, eigen_n80, lqr_n40,
};
use mpcgen_bench::{
    Generated, Summary, Trajectory, first_input_error, per_iteration, prepared, quad_starts,
};

const STEPS: usize = 50;
const RANDOM_STARTS: usize = 20;
const ROUNDS: usize = 3;
const EPS: f64 = 1e-4;

/// One back end over every loop of a trajectory: per QP the fastest time of the rounds
/// flown so far, and the counts of one round (the same in every round: the code is
/// deterministic).
#[derive(Default)]
struct Loop {
    micros: Vec<f64>,
    iterations: u64,
    max_iterations: u32,
    unsolved: usize,
    polished: usize,
    max_error: f64,
}

/// One round of `G` along every loop of `t`, into `best`.
fn fly<G: Generated>(t: &Trajectory, best: &mut Loop) {
    let mut round = Loop::default();
    for (states, exact) in t.states.iter().zip(&t.exact) {
        let mut solver = G::configured(Some((EPS, EPS)), true, true);
        for (x, u_exact) in states.iter().zip(exact) {
            let start = Instant::now();
            let outcome = solver.solve(x);
            round.micros.push(start.elapsed().as_secs_f64() * 1e6);
            round.iterations += u64::from(outcome.iterations);
            round.max_iterations = round.max_iterations.max(outcome.iterations);
            round.unsolved += usize::from(!outcome.solved);
            round.polished += usize::from(outcome.polished);
            round.max_error = round
                .max_error
                .max(first_input_error(&solver.first_input(), u_exact));
        }
    }
    if !best.micros.is_empty() {
        for (r, b) in round.micros.iter_mut().zip(&best.micros) {
            *r = r.min(*b);
        }
    }
    *best = round;
}

/// The ladder solver `L` and the eigenbasis one `E` of the same problem on its closed loops.
fn compare<L: Generated, E: Generated>(label: &str, md: &mut String) {
    let started = Instant::now();
    let p = prepared::<L>();
    let t = Trajectory::fly(&p, &quad_starts(RANDOM_STARTS), STEPS, L::predict);
    let (mut ladder, mut eigen) = (Loop::default(), Loop::default());
    // One untimed pass each, so tables and code are in memory.
    fly::<L>(&t.first(), &mut Loop::default());
    fly::<E>(&t.first(), &mut Loop::default());
    for _ in 0..ROUNDS {
        fly::<L>(&t, &mut ladder);
        fly::<E>(&t, &mut eigen);
    }
    let (l, e) = (
        Summary::of(ladder.micros.iter().copied()),
        Summary::of(eigen.micros.iter().copied()),
    );
    for (name, s, r) in [("ladder", l, &ladder), ("eigen", e, &eigen)] {
        writeln!(
            md,
            "| {label} | {name} | {:.2} | {:.2} | {:.1} | {} | {} | {} | {} | {:.1e} |",
            s.median,
            s.p95,
            s.max,
            r.iterations,
            r.max_iterations,
            r.polished,
            r.unsolved,
            r.max_error
        )
        .unwrap();
    }
    writeln!(
        md,
        "| {label} | eigen / ladder | {:.2} | {:.2} | {:.2} | | | | | |",
        e.median / l.median,
        e.p95 / l.p95,
        e.max / l.max
    )
    .unwrap();
    eprintln!("{label}: {:.1} s", started.elapsed().as_secs_f64());
}

/// One row of the scaling table for each back end of the same problem.
fn scaling<L: Generated, E: Generated>(label: &str, md: &mut String) {
    let starts = quad_starts(RANDOM_STARTS);
    let n = prepared::<L>().condensed.n_vars;
    let (lt, li) = per_iteration::<L>(&starts, STEPS, EPS);
    let (et, ei) = per_iteration::<E>(&starts, STEPS, EPS);
    for (name, t, its, macs) in [
        ("ladder", lt, li, L::MACS_PER_ITERATION),
        ("eigen", et, ei, E::MACS_PER_ITERATION),
    ] {
        writeln!(
            md,
            "| {label} | {n} | {name} | {t:.3} | {macs} | {:.2} | {its} |",
            macs as f64 / t / 1e3
        )
        .unwrap();
    }
    writeln!(
        md,
        "| {label} | {n} | eigen / ladder | {:.2} | | | |",
        et / lt
    )
    .unwrap();
}

/// The quadcopter's file with this horizon and extra `[solver]` keys.
fn variant(horizon: usize, keys: &str) -> String {
    let base = include_str!("../../../generated-example/quad.toml");
    let mut t: toml::Table = base.parse().expect("the quadcopter's file parses");
    t.insert("horizon".into(), toml::Value::Integer(horizon as i64));
    let solver = t
        .entry("solver")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let extra: toml::Table = keys.parse().expect("valid keys");
    if let toml::Value::Table(s) = solver {
        s.extend(extra);
    }
    toml::to_string(&t).expect("a table prints")
}

fn memory(md: &mut String) {
    md.push_str(
        "| N | variables | scalar, feedback | ladder: tables | ladder: Solver | ladder: total | \
         eigen: tables | eigen: Solver | eigen: total | eigen tables / ladder tables |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for n in [10, 20, 40, 80] {
        for (what, keys) in [
            ("f64, none", ""),
            (
                "f32, lqr",
                "scalar = \"f32\"\nfeedback = \"lqr\"\neps_abs = 1e-3\neps_rel = 1e-3\n",
            ),
        ] {
            let costs = |kkt: &str| {
                let text = variant(n, &format!("{keys}kkt = \"{kkt}\"\n"));
                let p = mpcgen::prepare(&text, "variant.toml").unwrap_or_else(|e| panic!("{e}"));
                (p.condensed.n_vars, mpcgen::emit::costs(&p))
            };
            let ((vars, l), (_, e)) = (costs("ladder"), costs("eigen"));
            writeln!(
                md,
                "| {n} | {vars} | {what} | {} | {} | {} | {} | {} | {} | {:.3} |",
                l.table_bytes,
                l.solver_bytes,
                l.table_bytes + l.solver_bytes,
                e.table_bytes,
                e.solver_bytes,
                e.table_bytes + e.solver_bytes,
                e.table_bytes as f64 / l.table_bytes as f64
            )
            .unwrap();
        }
    }
}

fn main() {
    let out: PathBuf = std::env::args_os().nth(1).map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("results"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out).expect("create the results folder");
    let mut md = String::from(
        "# The two KKT back ends\n\nWritten by `cargo run --release -p mpcgen-bench --features solvers --bin backends`.\n\n\
         ## Memory (bytes, as the emitter counts them)\n\n\
         The quadcopter at the defaults (18 rungs through rho = 0.7 for the ladder, exact finish \
         on), f64 without feedback and f32 with `feedback = \"lqr\"`.\n\n",
    );
    memory(&mut md);
    md.push_str(
        "\n## Time per iteration\n\n\
         Each solver's own closed loop (50 steps from each of 21 starts, cold, eps 1e-4, no exact \
         finish); time per iteration = solve time / iterations, fastest of three passes; \
         multiply-adds as the emitter counts them (`MACS_PER_ITERATION`).\n\n\
         | problem | variables | kkt | µs / iteration | multiply-adds / iteration | G multiply-adds / s | iterations |\n\
         |---|---|---|---|---|---|---|\n",
    );
    scaling::<aadmm_n10::Solver, eigen_n10::Solver>("quadcopter N = 10", &mut md);
    scaling::<aadmm_n20::Solver, eigen_n20::Solver>("quadcopter N = 20", &mut md);
    scaling::<aadmm_n40::Solver, eigen_n40::Solver>("quadcopter N = 40", &mut md);
    scaling::<aadmm_n80::Solver, eigen_n80::Solver>("quadcopter N = 80", &mut md);
    md.push_str(
        "\n## The closed loop\n\n\
         1050 QPs per horizon (the benchmark's loops), mpcgen's defaults: eps 1e-4, warm start, \
         exact finish. Times in µs, each QP the fastest of 3 rounds alternating between the back \
         ends; iterations in all and the most in one QP; the error is the largest |u0 - u0*| \
         against the exact answer.\n\n\
         | problem | kkt | median µs | p95 µs | max µs | iterations | max it | polished | \
         unsolved | max first-input error |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    compare::<aadmm_n10::Solver, eigen_n10::Solver>("quadcopter N = 10", &mut md);
    compare::<aadmm_n20::Solver, eigen_n20::Solver>("quadcopter N = 20", &mut md);
    compare::<aadmm_n30::Solver, eigen_n30::Solver>("quadcopter N = 30", &mut md);
    compare::<aadmm_n40::Solver, eigen_n40::Solver>("quadcopter N = 40", &mut md);
    compare::<lqr_n40::Solver, eigen_lqr_n40::Solver>("quadcopter N = 40, lqr", &mut md);
    std::fs::write(out.join("backends.md"), &md).expect("write backends.md");
    print!("{md}");
}
