//! The QPs of the closed-loop benchmark for the active-set peers, and mpcgen's times on them:
//! `cargo run --release -p mpcgen-bench --features solvers --bin peers -- DIR` (run by `bench/peers/run.sh`).
//!
//! It flies closed loops under the exact MPC (Clarabel's first inputs applied) for each case:
//! the quadcopter at N = 10, 20, 30, 40 (`n10` .. `n40`, the same 1050 QPs per horizon as
//! `compare`), and the tests' public plants at their files' defaults, 6 loops of 30 steps each
//! from states far from rest: Wang and Boyd's chain of masses (`chain`), HPIPM's mass-spring
//! chain (`spring`) and TinyMPC's quadrotor hover with a DARE terminal cost (`hover`) of
//! `tests/fixtures/plants`, and the MPC toolbox's AFTI-16 aircraft at N = 10 and 20 (`afti10`,
//! `afti20`, of `tests/fixtures/trust/afti16`: a rate cost on the previous input, and at N = 20
//! prestabilised as mpcgen condenses it). For each it writes `DIR/qp_CASE.txt`: the condensed
//! QP `min V'HV + q'V, l <= CV <= u` once (`H`, `C`) and per QP `q`, `l`, `u`, the first
//! input's offset (`u_0 = (C V)_(0..nu) + offset`: zero without feedback) and the exact first
//! input. It times mpcgen's a-ADMM at its defaults (eps 1e-4, warm start, exact finish) over
//! every loop, best of three rounds per QP (each variant's rounds back to back), and writes
//! `DIR/mpcgen_CASE.txt`: per QP the time in µs and the first input;
//! `DIR/mpcgen_nopolish_CASE.txt` likewise with the exact finish switched off. `DIR/cases.txt`
//! lists the cases, one per line with its label after a tab. DAQP and qpOASES
//! (`bench/peers/`) read the first file and write theirs in the third's format.
//!
//! `peers plot DIR RESULTS` then draws `RESULTS/figure4_active_set.svg`: Figure 4 (cumulative
//! solve time on the loop from x0 = 0) for mpcgen, DAQP and qpOASES from those files.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use mpcgen_bench::generated::{
    aadmm_n10, aadmm_n20, aadmm_n30, aadmm_n40, plant_afti10, plant_afti20, plant_chain,
    plant_hover, plant_spring,
};
use mpcgen_bench::plot;
use mpcgen_bench::{Generated, Trajectory, prepared, quad_starts};
use mpcgen_tests::StateQp;

const STEPS: usize = 50;
const RANDOM_STARTS: usize = 20;
const ROUNDS: usize = 3;
/// Loops and steps per loop on the public plants.
const PLANT_LOOPS: usize = 6;
const PLANT_STEPS: usize = 30;

fn line(out: &mut String, values: impl IntoIterator<Item = f64>) {
    let values: Vec<String> = values.into_iter().map(|v| format!("{v:e}")).collect();
    out.push_str(&values.join(" "));
    out.push('\n');
}

/// [`PLANT_LOOPS`] closed loops of [`PLANT_STEPS`] steps under the exact MPC of the plant `G`,
/// by the tests' sparse reference (Clarabel on the uncondensed QP, which certifies
/// infeasibility), from starts `draw` gives: a start whose loop meets a QP the reference does
/// not solve is left out, so that every loop has all its steps.
fn fly_plant<G: Generated>(p: &mpcgen::Prepared, mut draw: impl FnMut() -> Vec<f64>) -> Trajectory {
    let nu = p.problem.nu();
    let (mut states, mut exact, mut left_out) = (Vec::new(), Vec::new(), 0);
    while states.len() < PLANT_LOOPS {
        assert!(left_out < 4 * PLANT_LOOPS, "{left_out} starts left out");
        let (mut xs, mut us) = (Vec::new(), Vec::new());
        let mut x = draw();
        // Each loop starts after a zero input, as `Trajectory::previous_inputs` says.
        let mut data = mpcgen_tests::sparse::Data::of(&p.problem);
        for _ in 0..PLANT_STEPS {
            let mpcgen_tests::sparse::Verdict::Feasible(plan) =
                mpcgen_tests::exact_plan(&p.problem, &data, &x)
            else {
                break;
            };
            let u = plan[..nu].to_vec();
            let next = G::predict(&x, &u);
            data.u_prev.copy_from_slice(&u);
            xs.push(std::mem::replace(&mut x, next));
            us.push(u);
        }
        if xs.len() < PLANT_STEPS {
            left_out += 1;
            continue;
        }
        states.push(xs);
        exact.push(us);
    }
    if left_out > 0 {
        eprintln!("{left_out} starts left out: their loops met a QP the reference does not solve");
    }
    Trajectory { states, exact }
}

/// AFTI-16's starts: the toolbox demo's step to a 10-degree pitch from rest, then states off
/// trim (degrees: forward speed, attack angle within its bound of 0.5, pitch rate, pitch).
fn afti_starts(seed: u64) -> impl FnMut() -> Vec<f64> {
    let (mut rng, mut at_rest) = (mpcgen_tests::Lcg(seed), true);
    move || {
        let r = [10.0, 0.4, 5.0, 10.0];
        let x = r.map(|r| if at_rest { 0.0 } else { rng.uniform(-r, r) });
        at_rest = false;
        x.to_vec()
    }
}

/// Writes case `name`'s QPs and mpcgen's results on the loops `t` of `steps` steps of the
/// problem `p`, and adds the case with its `label` to `cases`, the lines of `cases.txt`.
fn case<G: Generated + 'static>(
    dir: &std::path::Path,
    (name, label): (&str, &str),
    p: &mpcgen::Prepared,
    t: &Trajectory,
    steps: usize,
    cases: &mut String,
) {
    writeln!(cases, "{name}\t{label}").unwrap();
    let qp = StateQp::new(p, p.problem.x_ref.as_slice(), p.problem.u_ref.as_slice());
    let (dense, nu) = (&qp.dense, p.problem.nu());
    let qps = t.states.iter().map(Vec::len).sum::<usize>();
    let mut text = String::new();
    // Header: variables, rows, QPs, inputs, whether the first n rows of C are the identity
    // (the inputs themselves, so a solver may take them as simple bounds), steps per loop.
    let identity = p.problem.gain.is_none();
    writeln!(
        text,
        "{} {} {qps} {nu} {} {steps}",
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
    let no_v = vec![0.0; dense.n_vars];
    for (run, (states, exact)) in t.states.iter().zip(&t.exact).enumerate() {
        for ((x, u0), u_prev) in states.iter().zip(exact).zip(t.previous_inputs(run)) {
            let (q, lo, hi) = qp.after(x, &u_prev);
            line(&mut text, q.iter().copied());
            line(&mut text, lo.iter().copied());
            line(&mut text, hi.iter().copied());
            // u_0 = (C V)_(0..nu) + offset: the feedback's -K x0 where the QP is prestabilised.
            line(&mut text, qp.inputs(&no_v, x).iter().take(nu).copied());
            line(&mut text, u0.iter().copied());
        }
    }
    std::fs::write(dir.join(format!("qp_{name}.txt")), text).unwrap();

    // mpcgen at its defaults (eps 1e-4, warm, polish), and without the exact finish, each
    // variant's rounds back to back, as DAQP's and qpOASES's are: in rounds alternating
    // between the two, a round's first QP found the caches full of the other variant's data
    // (the AFTI-16's, a cold walk, took 33 µs so, 13 back to back, as its other loops' first).
    let variants = [(true, "mpcgen"), (false, "mpcgen_nopolish")];
    let mut times = variants.map(|_| Timed::new(qps));
    for (timed, &(polish, _)) in times.iter_mut().zip(&variants) {
        for _ in 0..ROUNDS {
            timed.round::<G>(t, polish);
        }
    }
    for (timed, &(polish, file)) in times.iter().zip(&variants) {
        let mut text = String::new();
        for (micros, u0) in timed.best.iter().zip(&timed.inputs) {
            line(
                &mut text,
                std::iter::once(*micros).chain(u0.iter().copied()),
            );
        }
        std::fs::write(dir.join(format!("{file}_{name}.txt")), text).unwrap();
        if polish {
            eprintln!("{name}: {} of {qps} answers polished", timed.polished);
        }
    }
    eprintln!("{name}: {qps} QPs written");
}

/// One variant's results: per QP the best time in µs over the rounds and the first input, and
/// how many answers the last round polished.
struct Timed {
    best: Vec<f64>,
    inputs: Vec<Vec<f64>>,
    polished: usize,
}

impl Timed {
    fn new(qps: usize) -> Self {
        Self {
            best: vec![f64::INFINITY; qps],
            inputs: vec![Vec::new(); qps],
            polished: 0,
        }
    }

    /// One round: every loop flown with a fresh, warm-started solver.
    fn round<G: Generated>(&mut self, t: &Trajectory, polish: bool) {
        let mut k = 0;
        self.polished = 0;
        for (run, states) in t.states.iter().enumerate() {
            let mut solver = G::configured(Some((1e-4, 1e-4)), true, polish);
            for (x, u_prev) in states.iter().zip(t.previous_inputs(run)) {
                solver.set_previous_input(&u_prev);
                let start = Instant::now();
                let outcome = solver.solve(x);
                self.best[k] = self.best[k].min(start.elapsed().as_secs_f64() * 1e6);
                self.inputs[k] = solver.first_input();
                self.polished += usize::from(outcome.polished);
                k += 1;
            }
        }
    }
}

/// The per-QP times of the first loop (x0 = 0) in a solver's results file.
fn first_loop(path: &std::path::Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: cannot read the file: {e}", path.display()));
    text.lines()
        .take(STEPS)
        .map(|line| {
            let micros = line.split_whitespace().next().unwrap_or("nan");
            micros.parse().unwrap_or(f64::NAN)
        })
        .collect()
}

/// Figure 4 for the active-set peers, from the results files in `dir`.
fn draw(dir: &std::path::Path, results: &std::path::Path) {
    let solvers = [
        ("mpcgen", "mpcgen a-ADMM, eps 1e-4, warm, polish"),
        ("daqp_internal", "DAQP (its solve_time)"),
        ("qpoases", "qpOASES (hotstart)"),
    ];
    let panels = plot::per_horizon(|n| {
        solvers
            .iter()
            .map(|&(file, label)| (label, first_loop(&dir.join(format!("{file}_n{n}.txt")))))
            .collect()
    });
    let title = "Cumulative solve time, closed loop from x0 = 0, against the active-set peers";
    let path = results.join("figure4_active_set.svg");
    plot::cumulative(&path, title, "cumulative time [µs]", &panels)
        .unwrap_or_else(|e| panic!("cannot draw {}: {e}", path.display()));
}

fn main() {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    if args.first().is_some_and(|a| a.as_os_str() == "plot") {
        let dir = args
            .get(1)
            .cloned()
            .unwrap_or_else(|| "bench/peers/out".into());
        let results = args
            .get(2)
            .cloned()
            .unwrap_or_else(|| "bench/results".into());
        draw(&dir, &results);
        return;
    }
    let dir = args
        .first()
        .cloned()
        .unwrap_or_else(|| "bench/peers/out".into());
    std::fs::create_dir_all(&dir).unwrap();
    fn quad<G: Generated + 'static>(
        dir: &std::path::Path,
        named: (&str, &str),
        cases: &mut String,
    ) {
        let p = prepared::<G>();
        let t = Trajectory::fly(&p, &quad_starts(RANDOM_STARTS), STEPS, G::predict);
        case::<G>(dir, named, &p, &t, STEPS, cases);
    }
    fn plant<G: Generated + 'static>(
        dir: &std::path::Path,
        named: (&str, &str),
        draw: impl FnMut() -> Vec<f64>,
        cases: &mut String,
    ) {
        let p = prepared::<G>();
        let t = fly_plant::<G>(&p, draw);
        case::<G>(dir, named, &p, &t, PLANT_STEPS, cases);
    }
    let mut list = String::new();
    quad::<aadmm_n10::Solver>(&dir, ("n10", "quadcopter, N = 10"), &mut list);
    quad::<aadmm_n20::Solver>(&dir, ("n20", "quadcopter, N = 20"), &mut list);
    quad::<aadmm_n30::Solver>(&dir, ("n30", "quadcopter, N = 30"), &mut list);
    quad::<aadmm_n40::Solver>(&dir, ("n40", "quadcopter, N = 40"), &mut list);
    let mut rng = mpcgen_tests::Lcg(0xc4a1);
    let chain = ("chain", "chain of masses (Wang and Boyd), N = 30");
    let masses = || mpcgen_tests::chain_state(&mut rng, 12, 3.5);
    plant::<plant_chain::Solver>(&dir, chain, masses, &mut list);
    let spring = ("spring", "mass-spring chain (HPIPM), N = 30");
    let springs = || mpcgen_tests::chain_state(&mut rng, 8, 4.0);
    plant::<plant_spring::Solver>(&dir, spring, springs, &mut list);
    let mut rng = mpcgen_tests::Lcg(0x40fe);
    let hover = (
        "hover",
        "quadrotor hover, DARE terminal cost (TinyMPC), N = 9",
    );
    let off_hover = || mpcgen_tests::hover_state(&mut rng).to_vec();
    plant::<plant_hover::Solver>(&dir, hover, off_hover, &mut list);
    let afti10 = ("afti10", "AFTI-16 (MPC toolbox demo), N = 10");
    plant::<plant_afti10::Solver>(&dir, afti10, afti_starts(0xaf10), &mut list);
    let afti20 = ("afti20", "AFTI-16 (MPC toolbox demo), N = 20");
    plant::<plant_afti20::Solver>(&dir, afti20, afti_starts(0xaf20), &mut list);
    std::fs::write(dir.join("cases.txt"), list).unwrap();
}
