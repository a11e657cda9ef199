//! The quadcopter flying a figure eight with a moving reference trajectory and slew-rate
//! limits on its rotors (`tracking/quad_figure_eight.toml`): two laps, then the tracking error
//! of the second lap and the largest thrust change between two steps.
//!
//! `cargo run --release -p generated-example --example figure_eight`
//! (`cargo run --release -p mpcgen-bench --bin figure_eight` draws the same flight).

#[path = "common/figure_eight.rs"]
mod figure_eight;

fn main() {
    let f = figure_eight::fly();
    println!("steps                          {}", figure_eight::STEPS);
    println!("not solved                     {}", f.unsolved);
    println!("iterations in all              {}", f.iterations);
    println!("second lap, rms position error {:.2e} m", f.rms_error);
    println!("second lap, max position error {:.2e} m", f.max_error);
    println!(
        "largest thrust change per step {:.6} (limit 0.3)",
        f.worst_rate
    );
}
