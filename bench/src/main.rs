//! The paper's experiment, one run: `cargo run --release -p mpcgen-bench --features solvers`
//! (or `--features osqp`, which adds OSQP and needs cmake). Writes `bench/results/`: `comparison.csv`,
//! `comparison.md`, `steps.csv` (the x0 = 0 loop step by step), `scaling.csv`, `scaling.md`
//! and the SVG Figures 4 and 5.
//!
//! Protocol: the quadcopter at N = 10, 20, 30, 40, closed loop on the model for 50 steps from
//! x0 = 0 and from 20 seeded random states (`mpcgen_bench::quad_starts`), 1050 QPs per
//! horizon. The loop is driven by the certified exact answer, so every solver gets the
//! same state, hence the same QP, at every step, and its first input is compared with that
//! answer. Each solver flies the first loop once untimed before it is timed on all 1050 QPs,
//! so no solver pays for first-touch page faults on its tables. Only the solver call is timed; for
//! Clarabel and OSQP it includes forming q and the bounds from the state (which mpcgen's
//! `solve` does inside), never their setup.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use mpcgen_bench::generated::{
    aadmm_n10, aadmm_n20, aadmm_n30, aadmm_n40, aadmm_n80, admm_n10, admm_n20, admm_n30, admm_n40,
    lqr_n10, lqr_n20, lqr_n30, lqr_n40, random_30x10_n10, relaxed_n10, relaxed_n20, relaxed_n30,
    relaxed_n40,
};
use mpcgen_bench::plot;
use mpcgen_bench::tiny::{Tiny, TinySettings};
use mpcgen_bench::{
    Clarabel, Generated, QpSolver, Record, Summary, Trajectory, per_iteration, prepared,
    quad_starts, run,
};

const STEPS: usize = 50;
const RANDOM_STARTS: usize = 20;
/// mpcgen's default tolerances (eps_abs = eps_rel), also given to OSQP and tuned tinympc-rs.
const EPS: f64 = 1e-4;
/// The penalties tried when tuning tinympc-rs's rho.
const TINY_RHOS: [f64; 7] = [0.1, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0];

/// One solver's results at one horizon.
struct Row {
    horizon: usize,
    solver: String,
    /// Drawn in Figures 4 and 5.
    in_figures: bool,
    record: Record,
}

/// Runs a solver over the first loop untimed, so its tables and code are in memory, then
/// over every QP (see the module docs).
fn measure(t: &Trajectory, mut make: impl FnMut() -> Box<dyn QpSolver>) -> Record {
    run(&t.first(), &mut make);
    run(t, make)
}

fn horizon<A, R, G, L, const HX: usize, const HU: usize>(rows: &mut Vec<Row>)
where
    A: Generated + 'static,
    R: Generated + 'static,
    G: Generated + 'static,
    L: Generated + 'static,
{
    let n = G::HORIZON;
    let started = Instant::now();
    let p = prepared::<G>();
    let t = Trajectory::fly(&p, &quad_starts(RANDOM_STARTS), STEPS, G::predict);
    let mut push = |solver: String, in_figures: bool, record: Record| {
        rows.push(Row {
            horizon: n,
            solver,
            in_figures,
            record,
        })
    };
    push(
        "ADMM (rho 0.7)".into(),
        true,
        measure(&t, || Box::new(A::configured(None, false, false))),
    );
    push(
        "relaxed ADMM (rho 0.7, alpha 1.5)".into(),
        true,
        measure(&t, || Box::new(R::configured(None, false, false))),
    );
    // Table 1's tolerances (the paper's figures) and mpcgen's, without the exact finish (the
    // paper's a-ADMM), 1e-5 for the accuracy the peers are held to, and mpcgen's defaults:
    // eps 1e-4, warm, polish.
    for (tolerance, warm, polish) in [
        (None, false, false),
        (None, true, false),
        (Some(EPS), false, false),
        (Some(EPS), true, false),
        (Some(1e-5), true, false),
        (Some(EPS), false, true),
        (Some(EPS), true, true),
    ] {
        let eps = tolerance.map_or(String::new(), |e: f64| format!(", eps {e:e}"));
        let label = format!(
            "a-ADMM{eps}{}{}",
            if warm { ", warm" } else { "" },
            if polish { ", polish" } else { "" }
        );
        let tolerances = tolerance.map(|e| (e, e));
        push(
            label,
            tolerance.is_none() || polish && warm,
            measure(&t, || Box::new(G::configured(tolerances, warm, polish))),
        );
    }
    // The same a-ADMM condensed in v of u = u_ref - K (x - x_ref) + v.
    for (eps, polish) in [(EPS, false), (1e-5, false), (EPS, true)] {
        push(
            format!(
                "a-ADMM, feedback lqr, eps {eps:e}, warm{}",
                if polish { ", polish" } else { "" }
            ),
            false,
            measure(&t, || {
                Box::new(L::configured(Some((eps, eps)), true, polish))
            }),
        );
    }
    push(
        "Clarabel".into(),
        true,
        measure(&t, || Box::new(Clarabel::new(&p))),
    );
    // OSQP at mpcgen's tolerances without and with its adaptive rho and warm start, and at
    // 1e-6, to see what its answers need.
    #[cfg(feature = "osqp")]
    for (eps, adaptive_rho, warm_start) in [
        (EPS, false, false),
        (EPS, true, false),
        (EPS, true, true),
        (1e-6, true, true),
    ] {
        use mpcgen_bench::osqp::{Osqp, OsqpSettings};
        let how = OsqpSettings {
            adaptive_rho,
            warm_start,
        };
        let label = format!(
            "OSQP, eps {eps:e}, {}{}",
            if adaptive_rho {
                "adaptive rho"
            } else {
                "fixed rho 0.1"
            },
            if warm_start { ", warm" } else { "" }
        );
        push(
            label,
            eps == EPS && adaptive_rho && warm_start,
            measure(&t, || Box::new(Osqp::new(&p, eps, eps, how))),
        );
    }
    let tiny = |settings: TinySettings| -> Option<Record> {
        Tiny::<12, 4, HX, HU>::new(&p.problem, settings).ok()?;
        Some(measure(&t, || {
            Box::new(Tiny::<12, 4, HX, HU>::new(&p.problem, settings).expect("set up before"))
        }))
    };
    if let Some(record) = tiny(TinySettings::DEFAULT) {
        push("tinympc-rs, defaults (rho 1)".into(), false, record);
    }
    // Tuned: at eps 1e-4 and 1000 iterations, the rho with the fewest failed solves, then the
    // fewest iterations in all.
    let tuned = TINY_RHOS
        .iter()
        .filter_map(|&rho| {
            let record = tiny(TinySettings {
                rho,
                tolerance: Some(EPS),
            })?;
            let total: u64 = record
                .iterations
                .iter()
                .flatten()
                .map(|&i| u64::from(i))
                .sum();
            Some(((record.failed, total), rho, record))
        })
        .min_by_key(|(key, _, _)| *key);
    if let Some((_, rho, record)) = tuned {
        push(
            format!("tinympc-rs, rho {rho} (tuned), eps {EPS:e}"),
            true,
            record,
        );
    }
    eprintln!("N = {n}: {:.1} s", started.elapsed().as_secs_f64());
}

/// Time per iteration of a generated solver in its own closed loop (cold starts, eps 1e-4).
struct Scaling {
    problem: String,
    variables: usize,
    micros_per_iteration: f64,
    macs_per_iteration: usize,
    iterations: u64,
}

fn scaling<G: Generated>(problem: &str, starts: &[Vec<f64>]) -> Scaling {
    let p = prepared::<G>();
    let (micros_per_iteration, iterations) = per_iteration::<G>(starts, STEPS, EPS);
    Scaling {
        problem: problem.into(),
        variables: p.condensed.n_vars,
        micros_per_iteration,
        macs_per_iteration: G::MACS_PER_ITERATION,
        iterations,
    }
}

fn machine() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    format!("{cpu}, {cores} cores available, {}", std::env::consts::ARCH)
}

fn summaries(r: &Record) -> (Summary, Summary) {
    (
        Summary::of(r.micros.iter().flatten().copied()),
        Summary::of(r.iterations.iter().flatten().map(|&i| f64::from(i))),
    )
}

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
}

fn main() {
    let out: PathBuf = std::env::args_os().nth(1).map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("results"),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out).expect("create the results folder");
    let started = Instant::now();

    let mut rows = Vec::new();
    horizon::<admm_n10::Solver, relaxed_n10::Solver, aadmm_n10::Solver, lqr_n10::Solver, 11, 10>(
        &mut rows,
    );
    horizon::<admm_n20::Solver, relaxed_n20::Solver, aadmm_n20::Solver, lqr_n20::Solver, 21, 20>(
        &mut rows,
    );
    horizon::<admm_n30::Solver, relaxed_n30::Solver, aadmm_n30::Solver, lqr_n30::Solver, 31, 30>(
        &mut rows,
    );
    horizon::<admm_n40::Solver, relaxed_n40::Solver, aadmm_n40::Solver, lqr_n40::Solver, 41, 40>(
        &mut rows,
    );

    let quad = quad_starts(RANDOM_STARTS);
    let mut rng = mpcgen_tests::Lcg(30);
    let random: Vec<Vec<f64>> = (0..=RANDOM_STARTS)
        .map(|_| (0..30).map(|_| rng.uniform(-0.5, 0.5)).collect())
        .collect();
    let scaled = [
        scaling::<aadmm_n10::Solver>("quadcopter N = 10", &quad),
        scaling::<aadmm_n20::Solver>("quadcopter N = 20", &quad),
        scaling::<aadmm_n40::Solver>("quadcopter N = 40", &quad),
        scaling::<aadmm_n80::Solver>("quadcopter N = 80 (7 rungs)", &quad),
        scaling::<random_30x10_n10::Solver>("random nx = 30, nu = 10, N = 10", &random),
    ];

    let mut csv = String::from(
        "horizon,solver,qps,failed,median_us,p95_us,max_us,total_us,median_iterations,\
         p95_iterations,max_iterations,total_iterations,x0_cumulative_us,x0_cumulative_iterations,\
         max_first_input_error\n",
    );
    let mut md = format!(
        "# mpcgen benchmark: the quadcopter closed loop\n\n\
         Machine: {}. Written by `cargo run --release -p mpcgen-bench{}` in {{elapsed}}.\n\n\
         1050 QPs per horizon (50 steps from x0 = 0 and from 20 seeded random states), the same \
         QP for every solver at every step. Times are of the solver call only, in µs; \
         *failed* counts solves that did not meet their tolerances (for tinympc-rs: stopped at its \
         iteration limit); the error is the largest |u0 - u0\\*| against the exact \
         answer (Clarabel at tolerance 1e-10, polished on its active set and certified by the KKT \
         conditions); *x0 = 0* columns are the cumulative time and iterations of the loop \
         from x0 = 0 over 50 steps (the paper's Figures 4 and 5). mpcgen's rows without an eps \
         use the paper's Table 1 (eps_abs 1e-2, eps_rel 1e-4).\n",
        machine(),
        if cfg!(feature = "osqp") {
            " --features osqp"
        } else {
            " --features solvers"
        },
    );
    let mut steps = String::from("horizon,solver,step,micros,iterations\n");
    let mut last = 0;
    for r in &rows {
        let (time, its) = summaries(&r.record);
        let x0_time: f64 = r.record.micros[0].iter().sum();
        let x0_its: u32 = r.record.iterations[0].iter().sum();
        writeln!(
            csv,
            "{},\"{}\",{},{},{:.3},{:.3},{:.3},{:.1},{},{},{},{},{:.1},{},{:.3e}",
            r.horizon,
            r.solver,
            r.record.micros.iter().map(Vec::len).sum::<usize>(),
            r.record.failed,
            time.median,
            time.p95,
            time.max,
            time.total,
            its.median,
            its.p95,
            its.max,
            its.total,
            x0_time,
            x0_its,
            r.record.max_input_error,
        )
        .unwrap();
        for (k, (t, i)) in r.record.micros[0]
            .iter()
            .zip(&r.record.iterations[0])
            .enumerate()
        {
            writeln!(steps, "{},\"{}\",{k},{t:.3},{i}", r.horizon, r.solver).unwrap();
        }
        if r.horizon != last {
            last = r.horizon;
            write!(
                md,
                "\n## N = {last}\n\n| solver | median µs | p95 µs | max µs | median it | p95 it | \
                 max it | failed | x0 = 0: cumulative µs | x0 = 0: cumulative it | max first-input error |\n\
                 |---|---|---|---|---|---|---|---|---|---|---|\n"
            )
            .unwrap();
        }
        writeln!(
            md,
            "| {} | {:.2} | {:.2} | {:.1} | {} | {} | {} | {} | {x0_time:.0} | {x0_its} | {:.1e} |",
            r.solver,
            time.median,
            time.p95,
            time.max,
            its.median,
            its.p95,
            its.max,
            r.record.failed,
            r.record.max_input_error,
        )
        .unwrap();
    }
    md.push_str(
        "\n## Median time per QP: mpcgen's a-ADMM against the peers\n\n\
         Ratio of a-ADMM's median to the peer's (below 1: a-ADMM is faster).\n\n\
         | N | a-ADMM / Clarabel | a-ADMM / OSQP (adaptive, warm) | a-ADMM, eps 1e-4, warm / Clarabel | a-ADMM, eps 1e-4, warm / OSQP (adaptive, warm) |\n|---|---|---|---|---|\n",
    );
    for n in [10, 20, 30, 40] {
        let median = |name: &str| {
            rows.iter()
                .find(|r| r.horizon == n && r.solver == name)
                .map(|r| summaries(&r.record).0.median)
        };
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => format!("{:.4}", a / b),
            _ => "not run".into(),
        };
        let osqp = median(&format!("OSQP, eps {EPS:e}, adaptive rho, warm"));
        let clarabel = median("Clarabel");
        let (ours, ours_tight) = (
            median("a-ADMM"),
            median(&format!("a-ADMM, eps {EPS:e}, warm")),
        );
        writeln!(
            md,
            "| {n} | {} | {} | {} | {} |",
            ratio(ours, clarabel),
            ratio(ours, osqp),
            ratio(ours_tight, clarabel),
            ratio(ours_tight, osqp)
        )
        .unwrap();
    }

    let mut scaling_csv = String::from(
        "problem,variables,micros_per_iteration,macs_per_iteration,gmacs_per_second,iterations\n",
    );
    let mut scaling_md = String::from(
        "# Time per iteration of the generated a-ADMM solver\n\n\
         Own closed loop (50 steps from each of 21 starts, cold, eps 1e-4); time per iteration = \
         solve time / iterations (so it includes each solve's setup), fastest of three passes; \
         multiply-adds per iteration as the emitter counts them (`MACS_PER_ITERATION`; a \
         multiply-add is two flops).\n\n\
         | problem | variables | µs / iteration | multiply-adds / iteration | G multiply-adds / s | iterations |\n\
         |---|---|---|---|---|---|\n",
    );
    for s in &scaled {
        let rate = s.macs_per_iteration as f64 / (s.micros_per_iteration * 1e3);
        writeln!(
            scaling_csv,
            "\"{}\",{},{:.4},{},{rate:.3},{}",
            s.problem, s.variables, s.micros_per_iteration, s.macs_per_iteration, s.iterations
        )
        .unwrap();
        writeln!(
            scaling_md,
            "| {} | {} | {:.3} | {} | {rate:.2} | {} |",
            s.problem, s.variables, s.micros_per_iteration, s.macs_per_iteration, s.iterations
        )
        .unwrap();
    }

    for (file, title, label, pick) in [
        (
            "figure4_cumulative_time.svg",
            "Cumulative solve time, closed loop from x0 = 0 (Figure 4)",
            "cumulative time [µs]",
            (|r: &Record| r.micros[0].clone()) as fn(&Record) -> Vec<f64>,
        ),
        (
            "figure5_cumulative_iterations.svg",
            "Cumulative iterations, closed loop from x0 = 0 (Figure 5)",
            "cumulative iterations",
            |r: &Record| r.iterations[0].iter().map(|&i| f64::from(i)).collect(),
        ),
    ] {
        let panels = plot::per_horizon(|n| {
            rows.iter()
                .filter(|r| r.horizon == n && r.in_figures)
                .map(|r| (r.solver.as_str(), pick(&r.record)))
                .collect()
        });
        plot::cumulative(&out.join(file), title, label, &panels)
            .unwrap_or_else(|e| panic!("cannot draw {file}: {e}"));
    }

    let elapsed = format!("{:.0} s", started.elapsed().as_secs_f64());
    write(&out.join("comparison.csv"), &csv);
    write(
        &out.join("comparison.md"),
        &md.replace("{elapsed}", &elapsed),
    );
    write(&out.join("steps.csv"), &steps);
    write(&out.join("scaling.csv"), &scaling_csv);
    write(&out.join("scaling.md"), &scaling_md);
    print!("{}\n{scaling_md}", md.replace("{elapsed}", &elapsed));
    eprintln!("wrote {} in {elapsed}", out.display());
}
