//! `solve` allocates nothing: a counting global allocator sees no allocation during it.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use mpcgen_tests::{Lcg, quadcopter_state};

mod quad {
    mpcgen_macros::mpc_solver!("../generated-example/quad.toml");
}

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations count: only the test's own, while it solves (the
    /// test harness's other threads may allocate at any time, which once failed CI).
    static COUNTING: core::cell::Cell<bool> = const { core::cell::Cell::new(false) };
}

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(
    unsafe_code,
    reason = "a global allocator is unsafe to implement by definition"
)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(core::cell::Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        }
        // SAFETY: same contract as ours.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as ours.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn solve_does_not_allocate() {
    let mut rng = Lcg(3);
    let states: Vec<[f64; 12]> = (0..20).map(|_| quadcopter_state(&mut rng)).collect();
    // Cold and warm starts at the defaults are mostly the exact finish alone (a cold one
    // walks from the unconstrained minimum); with the finish off, ADMM runs.
    let mut solvers = [(false, true), (true, true), (false, false)].map(|(warm, polish)| {
        let mut s = Box::new(quad::Solver::new());
        s.settings_mut().warm_start = warm;
        s.settings_mut().polish = polish;
        s
    });
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(true));
    let (mut iterations, mut polished) = (0, 0);
    for solver in &mut solvers {
        for x0 in &states {
            let info = solver.solve(x0).unwrap();
            iterations += info.iterations;
            polished += u32::from(info.polished);
            let _ = solver.first_input();
        }
    }
    COUNTING.with(|c| c.set(false));
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert!(iterations > 20 && polished > 20, "the solves did real work");
    assert_eq!(after - before, 0, "solve allocated");
}
