//! Two reports for embedded users, on the closed loops of `examples/timing.rs` (x0 = 0 and
//! 20 seeded random states, 50 steps each, driven by an f64 solver at eps 1e-7 so every
//! solver sees the same states):
//!
//! 1. the f32 solver (eps 1e-3) against the f64 solver (eps 1e-3) at N = 10 and 40, condensed
//!    in the inputs and with `feedback = "lqr"`: iterations, and the first-input error of each
//!    against the tight f64 answer;
//! 2. iterations of the f64 solver at N = 10 with ladders of 6, 12 and 18 rungs, and the bytes
//!    each costs;
//! 3. the f32 solver at N = 10 with each KKT back end (the eigenbasis, f32's default, and the
//!    ladder): bytes, answers polished, time per QP (each QP's best of five rounds, the two
//!    back ends alternating), and how far apart their first inputs are.
//!
//! `cargo run --release -p generated-example --example f32_and_ladders`

mod common;

use std::time::Instant;

use common::starts;

mod n10 {
    mpcgen_macros::mpc_solver!("quad.toml");
}
mod n40 {
    mpcgen_macros::mpc_solver!("quad_n40.toml");
}
// f32 resolves the N = 10 QP only to about 3e-3 (cond(H) eps), coarser than the file's eps
// 1e-3, and the open-loop N = 40 one not at all: mpcgen warns about both, and this example
// measures what that costs.
#[allow(
    deprecated,
    reason = "the precision warnings are what this example measures"
)]
mod n10_f32 {
    mpcgen_macros::mpc_solver!("quad_f32.toml");
}
#[allow(
    deprecated,
    reason = "the precision warnings are what this example measures"
)]
mod n40_f32 {
    mpcgen_macros::mpc_solver!("quad_n40_f32.toml");
}
#[allow(
    deprecated,
    reason = "the precision warnings are what this example measures"
)]
mod n10_f32_ladder {
    mpcgen_macros::mpc_solver!("ladder/quad_f32.toml");
}
mod n10_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_lqr.toml");
}
mod n40_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_n40_lqr.toml");
}
mod n10_f32_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_f32_lqr.toml");
}
mod n40_f32_lqr {
    mpcgen_macros::mpc_solver!("feedback/quad_n40_f32_lqr.toml");
}
mod rungs7 {
    mpcgen_macros::mpc_solver!("ladder/quad_rungs7.toml");
}
mod rungs13 {
    mpcgen_macros::mpc_solver!("ladder/quad_rungs13.toml");
}

/// Median, p95, max and sum of a list of iteration counts.
fn stats(mut v: Vec<u32>) -> String {
    v.sort_unstable();
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    format!(
        "{:4} {:4} {:5} {:7}",
        at(0.5),
        at(0.95),
        v[v.len() - 1],
        v.iter().map(|&i| u64::from(i)).sum::<u64>()
    )
}

/// The closed loops (x0 = 0 and the seeded starts, 50 steps each) flown by `$reference` at
/// tight tolerances: each state with the first input it applied.
macro_rules! flown {
    ($reference:ident) => {
        starts()
            .into_iter()
            .map(|x0| {
                let mut exact = $reference::Solver::new();
                let s = exact.settings_mut();
                (s.eps_abs, s.eps_rel, s.max_iter) = (1e-7, 1e-7, 100_000);
                let mut x = x0;
                (0..50)
                    .map(|_| {
                        let here = x;
                        exact.solve(&x).unwrap();
                        let u = exact.first_input();
                        x = $reference::predict(&x, &u);
                        (here, u)
                    })
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
    };
}

/// `$m` (f64 or f32 at its file's or the given tolerance) solving the states of `$loops`
/// ([`flown`]), each loop with a fresh solver; returns iterations, worst first-input error
/// against the loop's own input, and unsolved count.
macro_rules! compare {
    ($loops:expr, $m:ident, $eps:expr) => {{
        let mut iterations = Vec::new();
        let (mut worst, mut unsolved) = (0.0f64, 0);
        for steps in $loops {
            let mut solver = $m::Solver::new();
            if let Some(eps) = $eps {
                solver.settings_mut().eps_abs = eps;
                solver.settings_mut().eps_rel = eps;
            }
            for (x, ue) in steps {
                let xm: [$m::Real; 12] = x.map(|v| v as $m::Real);
                let info = solver.solve(&xm).unwrap();
                iterations.push(info.iterations);
                if info.status != $m::Status::Solved {
                    unsolved += 1;
                }
                let u = solver.first_input();
                for j in 0..4 {
                    worst = worst.max((u[j] as f64 - ue[j]).abs());
                }
            }
        }
        (stats(iterations), worst, unsolved)
    }};
}

/// Solves each loop's states in order with a fresh `$m` solver, keeping each QP's best time in
/// `$best`; returns the answers polished and the first inputs.
macro_rules! fly_f32 {
    ($m:ident, $loops:expr, $best:expr) => {{
        let (mut polished, mut inputs, mut k) = (0, Vec::new(), 0);
        for steps in $loops {
            let mut solver = $m::Solver::new();
            for (x, _) in steps {
                let x: [f32; 12] = x.map(|v| v as f32);
                let t = Instant::now();
                let info = solver.solve(&x).unwrap();
                $best[k] = $best[k].min(t.elapsed().as_secs_f64() * 1e6);
                polished += usize::from(info.polished);
                inputs.push(solver.first_input());
                k += 1;
            }
        }
        (polished, inputs)
    }};
}

/// Median, p95 and max of per-QP times.
fn times(mut v: Vec<f64>) -> String {
    v.sort_by(f64::total_cmp);
    let at = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize];
    format!("{:.2} | {:.2} | {:.2}", at(0.5), at(0.95), v[v.len() - 1])
}

/// Report 3: the two back ends in f32 at N = 10.
fn back_ends_in_f32(loops: &[Vec<([f64; 12], [f64; 4])>]) {
    let n = loops.iter().map(Vec::len).sum();
    let (mut eigen, mut ladder) = (vec![f64::INFINITY; n], vec![f64::INFINITY; n]);
    let (mut pe, mut pl, mut gap) = (0, 0, 0.0f32);
    for _ in 0..5 {
        let (p, a) = fly_f32!(n10_f32, loops, eigen);
        let (q, b) = fly_f32!(n10_f32_ladder, loops, ladder);
        (pe, pl) = (p, q);
        for (a, b) in a.iter().zip(&b) {
            for j in 0..4 {
                gap = gap.max((a[j] - b[j]).abs());
            }
        }
    }
    println!("f32 at N = 10, each back end ({n} warm QPs; the eps of quad_f32.toml)");
    println!(
        "| kkt | TABLE_BYTES | SOLVER_BYTES | together | polished | median µs | p95 µs | max µs |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (te, se) = (n10_f32::TABLE_BYTES, n10_f32::SOLVER_BYTES);
    let (tl, sl) = (n10_f32_ladder::TABLE_BYTES, n10_f32_ladder::SOLVER_BYTES);
    println!(
        "| eigen (f32's default) | {te} | {se} | {} | {pe} | {} |",
        te + se,
        times(eigen)
    );
    println!(
        "| ladder | {tl} | {sl} | {} | {pl} | {} |",
        tl + sl,
        times(ladder)
    );
    println!("largest gap between the two back ends' first inputs: {gap:.2e}");
}

fn main() {
    let (n10_loops, n40_loops) = (flown!(n10), flown!(n40));
    println!("f32 against f64 (1050 QPs each; iterations median, p95, max, total)");
    println!(
        "| N | solver | feedback | eps | iterations (med p95 max total) | worst first-input error | unsolved |"
    );
    println!("|---|---|---|---|---|---|---|");
    let rows = [
        (10, "f64", "none", compare!(&n10_loops, n10, Some(1e-3))),
        (
            10,
            "f32",
            "none",
            compare!(&n10_loops, n10_f32, None::<f32>),
        ),
        (40, "f64", "none", compare!(&n40_loops, n40, Some(1e-3))),
        (
            40,
            "f32",
            "none",
            compare!(&n40_loops, n40_f32, None::<f32>),
        ),
        (10, "f64", "lqr", compare!(&n10_loops, n10_lqr, Some(1e-3))),
        (
            10,
            "f32",
            "lqr",
            compare!(&n10_loops, n10_f32_lqr, None::<f32>),
        ),
        (40, "f64", "lqr", compare!(&n40_loops, n40_lqr, Some(1e-3))),
        (
            40,
            "f32",
            "lqr",
            compare!(&n40_loops, n40_f32_lqr, None::<f32>),
        ),
    ];
    for (n, name, feedback, (it, err, unsolved)) in rows {
        println!("| {n} | {name} | {feedback} | 1e-3 | {it} | {err:.2e} | {unsolved} |");
    }
    println!();
    println!("Ladder size at N = 10, f64, default eps 1e-4");
    println!(
        "| rungs | iterations (med p95 max total) | worst first-input error | unsolved | TABLE_BYTES | SOLVER_BYTES |"
    );
    println!("|---|---|---|---|---|---|");
    let rows = [
        (
            rungs7::RUNGS,
            compare!(&n10_loops, rungs7, None::<f64>),
            rungs7::TABLE_BYTES,
            rungs7::SOLVER_BYTES,
        ),
        (
            rungs13::RUNGS,
            compare!(&n10_loops, rungs13, None::<f64>),
            rungs13::TABLE_BYTES,
            rungs13::SOLVER_BYTES,
        ),
        (
            n10::RUNGS,
            compare!(&n10_loops, n10, None::<f64>),
            n10::TABLE_BYTES,
            n10::SOLVER_BYTES,
        ),
    ];
    for (rungs, (it, err, unsolved), tb, sb) in rows {
        println!("| {rungs} | {it} | {err:.2e} | {unsolved} | {tb} | {sb} |");
    }
    println!();
    back_ends_in_f32(&n10_loops);
}
