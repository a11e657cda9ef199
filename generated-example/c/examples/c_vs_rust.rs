//! The cost of the C interface: the landing of `main.c` (100 warm-started solves of the
//! quadcopter), flown through the Rust API and through the `extern "C"` functions a C caller
//! gets, in alternating rounds in one process; prints the median time per solve of each over
//! the rounds, and checks that both flew the same inputs. Run it optimised:
//! `cargo run --release -p mpcgen-c-example --example c_vs_rust`.

use std::time::Instant;

use mpcgen_c_example::quad::{self, NU, NX, Solver};

const STEPS: usize = 100;
const ROUNDS: usize = 200;
const X0: [f64; NX] = [0.0, 0.0, 0.0, 0.5, -0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// The landing through the Rust API: the first inputs, and the seconds spent in `solve`.
fn rust(solver: &mut Solver) -> ([[f64; NU]; STEPS], f64) {
    *solver = Solver::new();
    solver.settings_mut().warm_start = true;
    let (mut x, mut inputs, mut spent) = (X0, [[0.0; NU]; STEPS], 0.0);
    for u in &mut inputs {
        let start = Instant::now();
        let solved = solver.solve(&x).is_ok();
        spent += start.elapsed().as_secs_f64();
        assert!(solved);
        *u = solver.first_input();
        x = quad::predict(&x, u);
    }
    (inputs, spent)
}

/// The same through the C functions.
#[allow(unsafe_code, reason = "the C interface, called as C calls it")]
fn c(solver: &mut Solver) -> ([[f64; NU]; STEPS], f64) {
    use quad::c_api::{CInfo, CSettings, quad_first_input, quad_get_settings, quad_init};
    use quad::c_api::{quad_predict, quad_set_settings, quad_solve};
    let s: *mut Solver = solver;
    let (mut x, mut inputs, mut spent) = (X0, [[0.0; NU]; STEPS], 0.0);
    let mut info = std::mem::MaybeUninit::<CInfo>::uninit();
    let mut settings = std::mem::MaybeUninit::<CSettings>::uninit();
    // SAFETY: every pointer is valid and aligned, and none overlaps the solver.
    unsafe {
        assert_eq!(quad_init(s), 0);
        assert_eq!(quad_get_settings(s, settings.as_mut_ptr()), 0);
        (*settings.as_mut_ptr()).warm_start = true;
        assert_eq!(quad_set_settings(s, settings.as_ptr()), 0);
        for u in &mut inputs {
            let start = Instant::now();
            let code = quad_solve(s, x.as_ptr(), info.as_mut_ptr());
            spent += start.elapsed().as_secs_f64();
            assert_eq!(code, 0);
            assert_eq!(quad_first_input(s, u.as_mut_ptr()), 0);
            // In place, as C writes it: both from one pointer.
            let p = x.as_mut_ptr();
            assert_eq!(quad_predict(p, u.as_ptr(), p), 0);
        }
    }
    (inputs, spent)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let mut solver = Box::new(Solver::new());
    let (mut through_rust, mut through_c) = (Vec::new(), Vec::new());
    for _ in 0..ROUNDS {
        let (a, ta) = rust(&mut solver);
        let (b, tb) = c(&mut solver);
        assert_eq!(a, b, "the two routes flew different inputs");
        through_rust.push(ta / STEPS as f64);
        through_c.push(tb / STEPS as f64);
    }
    let (r, c) = (median(through_rust), median(through_c));
    println!(
        "quadcopter, N = {}, {} landings of {STEPS} warm solves each: median time per solve \
         {:.3} us through Rust, {:.3} us through C ({:+.1}%)",
        quad::HORIZON,
        ROUNDS,
        r * 1e6,
        c * 1e6,
        (c / r - 1.0) * 100.0
    );
}
