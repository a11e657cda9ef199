//! What each problem-file feature costs on the quadcopter at N = 10 and 40 (a-ADMM, ladder):
//! `cargo run --release -p mpcgen-bench --features solvers --bin features` writes `bench/results/features.md` (or
//! `DIR/features.md` for an argument `DIR`): per feature the bytes of tables and of a
//! `Solver`, the multiply-adds per iteration the emitter counts, and the measured time per
//! iteration over the benchmark's closed loops (cold starts, no exact finish, the best of three
//! rounds, and of three turns over all the solvers, so that the machine's drift touches each
//! alike), against the plain quadcopter.

use std::fmt::Write as _;
use std::path::PathBuf;

use mpcgen_bench::generated::*;
use mpcgen_bench::{Generated, per_iteration, quad_starts};

const STEPS: usize = 30;
const EPS: f64 = 1e-4;
/// Turns over the whole table; each solver's time is its best.
const TURNS: usize = 3;

/// `(bytes of tables, bytes per Solver, multiply-adds, µs per iteration)` of one solver.
type Cost = (usize, usize, usize, f64);

/// The [`Cost`] of `G`, given its byte counts.
fn measure<G: Generated>(tables: usize, solver: usize) -> Cost {
    let starts = quad_starts(10);
    let (micros, _) = per_iteration::<G>(&starts, STEPS, EPS);
    (tables, solver, G::MACS_PER_ITERATION, micros)
}

macro_rules! row {
    ($m:ident) => {
        measure::<$m::Solver>($m::TABLE_BYTES, $m::SOLVER_BYTES)
    };
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = std::env::args().nth(1).map_or_else(
        || PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/results")),
        PathBuf::from,
    );
    let table = || -> [(&str, [Cost; 2]); 7] {
        [
            (
                "none (the plain quadcopter)",
                [row!(feature_plain_n10), row!(feature_plain_n40)],
            ),
            (
                "soft altitude bound (`x_soft_l1`, `x_soft_l2`)",
                [row!(feature_soft_n10), row!(feature_soft_n40)],
            ),
            (
                "affine term (`model.c`)",
                [row!(feature_affine_n10), row!(feature_affine_n40)],
            ),
            (
                "rate limits (`du_min`, `du_max`)",
                [row!(feature_rates_n10), row!(feature_rates_n40)],
            ),
            (
                "rate weight (`R_delta`)",
                [row!(feature_rate_cost_n10), row!(feature_rate_cost_n40)],
            ),
            (
                "one output row (`E`)",
                [row!(feature_outputs_n10), row!(feature_outputs_n40)],
            ),
            (
                "every `[runtime]` datum",
                [row!(feature_runtime_n10), row!(feature_runtime_n40)],
            ),
        ]
    };
    let mut rows = table();
    for _ in 1..TURNS {
        for (row, turn) in rows.iter_mut().zip(table()) {
            for (cell, other) in row.1.iter_mut().zip(turn.1) {
                cell.3 = cell.3.min(other.3);
            }
        }
    }
    let plain = rows[0].1;
    let mut md = String::from(
        "# What each problem-file feature costs\n\n\
         The quadcopter (a-ADMM, `kkt = \"ladder\"`, f64) with one feature added, at N = 10 and \
         40: bytes of tables and of a `Solver` as the emitter counts them, multiply-adds per \
         iteration, and the measured time per iteration on this machine (cold starts over the \
         benchmark's closed loops, no exact finish, best of three rounds and of three turns over \
         all the solvers; the ratio is to the plain solver's). Written by `cargo run --release -p mpcgen-bench --features solvers --bin features`.\n\n\
         | feature | N | tables (B) | Solver (B) | MACs/iter | µs/iter | time / plain |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (name, cells) in &rows {
        for (i, n) in [10, 40].into_iter().enumerate() {
            let (t, s, m, us) = cells[i];
            writeln!(
                md,
                "| {name} | {n} | {t} | {s} | {m} | {us:.3} | {:.2} |",
                us / plain[i].3
            )?;
        }
    }
    print!("{md}");
    std::fs::create_dir_all(&dir)?;
    std::fs::write(dir.join("features.md"), md)?;
    Ok(())
}
