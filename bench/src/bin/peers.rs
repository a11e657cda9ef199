//! The QPs of the closed-loop benchmark for the active-set peers, and mpcgen's times on them:
//! `cargo run --release -p mpcgen-bench --bin peers -- DIR` (run by `bench/peers/run.sh`).
//!
//! For each horizon N = 10, 20, 30, 40 it flies the benchmark's closed loops (the same 1050
//! QPs as `compare`), then writes `DIR/qp_nN.txt`: the condensed QP `min V'HV + q'V,
//! l <= CV <= u` once (`H`, `C`) and per QP `q`, `l`, `u` and the exact first input. It times
//! mpcgen's a-ADMM at its defaults (eps 1e-4, warm start) over every loop, best of three rounds
//! per QP, and writes `DIR/mpcgen_nN.txt`: per QP the time in µs and the first input. DAQP and
//! qpOASES (`bench/peers/`) read the first file and write theirs in the second's format.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use mpcgen_bench::generated::{aadmm_n10, aadmm_n20, aadmm_n30, aadmm_n40};
use mpcgen_bench::{Generated, Trajectory, prepared, quad_starts};
use mpcgen_tests::StateQp;

const STEPS: usize = 50;
const RANDOM_STARTS: usize = 20;
const ROUNDS: usize = 3;

fn line(out: &mut String, values: impl IntoIterator<Item = f64>) {
    let values: Vec<String> = values.into_iter().map(|v| format!("{v:e}")).collect();
    out.push_str(&values.join(" "));
    out.push('\n');
}

fn horizon<G: Generated + 'static>(dir: &std::path::Path) {
    let n = G::HORIZON;
    let p = prepared::<G>();
    let t = Trajectory::fly(&p, &quad_starts(RANDOM_STARTS), STEPS, G::predict);
    let qp = StateQp::new(&p, p.problem.x_ref.as_slice(), p.problem.u_ref.as_slice());
    let (dense, nu) = (&qp.dense, p.problem.nu());
    let qps = t.states.iter().map(Vec::len).sum::<usize>();
    let mut text = String::new();
    // Header: variables, rows, QPs, inputs, whether the first n rows of C are the identity
    // (the inputs themselves, so a solver may take them as simple bounds), steps per loop.
    let identity = p.problem.gain.is_none();
    writeln!(
        text,
        "{} {} {qps} {nu} {} {STEPS}",
        dense.n_vars,
        dense.n_rows(),
        u8::from(identity)
    )
    .unwrap();
    for r in 0..dense.n_vars {
        line(&mut text, dense.h.row(r).iter().copied());
    }
    for r in 0..dense.n_rows() {
        line(&mut text, dense.c.row(r).iter().copied());
    }
    for (states, exact) in t.states.iter().zip(&t.exact) {
        for (x, u0) in states.iter().zip(exact) {
            let (q, lo, hi) = qp.at(x);
            line(&mut text, q.iter().copied());
            line(&mut text, lo.iter().copied());
            line(&mut text, hi.iter().copied());
            line(&mut text, u0.iter().copied());
        }
    }
    std::fs::write(dir.join(format!("qp_n{n}.txt")), text).unwrap();

    // Best of ROUNDS per QP; each round flies every loop with a fresh, warm-started solver.
    let mut best = vec![f64::INFINITY; qps];
    let mut inputs = vec![Vec::new(); qps];
    for _ in 0..ROUNDS {
        let mut k = 0;
        for states in &t.states {
            let mut solver = G::configured(Some((1e-4, 1e-4)), true);
            for x in states {
                let start = Instant::now();
                solver.solve(x);
                best[k] = best[k].min(start.elapsed().as_secs_f64() * 1e6);
                inputs[k] = solver.first_input();
                k += 1;
            }
        }
    }
    let mut text = String::new();
    for (micros, u0) in best.iter().zip(&inputs) {
        line(
            &mut text,
            std::iter::once(*micros).chain(u0.iter().copied()),
        );
    }
    std::fs::write(dir.join(format!("mpcgen_n{n}.txt")), text).unwrap();
    eprintln!("N = {n}: {qps} QPs written");
}

fn main() {
    let dir: PathBuf = std::env::args_os()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| "bench/peers/out".into());
    std::fs::create_dir_all(&dir).unwrap();
    horizon::<aadmm_n10::Solver>(&dir);
    horizon::<aadmm_n20::Solver>(&dir);
    horizon::<aadmm_n30::Solver>(&dir);
    horizon::<aadmm_n40::Solver>(&dir);
}
