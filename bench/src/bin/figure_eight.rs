//! Draws the figure-eight flight of `generated-example --example figure_eight` (the same code,
//! shared): the reference and the flown path in the x-y plane, into
//! `bench/results/figure_eight.svg`, and prints the example's figures.
//!
//! `cargo run --release -p mpcgen-bench --bin figure_eight`

use plotters::prelude::*;

#[path = "../../../generated-example/examples/common/figure_eight.rs"]
mod figure_eight;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let f = figure_eight::fly();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/results/figure_eight.svg");
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Quadcopter, figure eight: moving reference, thrust rate limit 0.3 per step (N = 20)",
            ("sans-serif", 20),
        )
        .margin(16)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-1.8f64..1.8, -1.0f64..1.0)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .draw()?;
    let points = |v: &[[f64; 2]]| v.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>();
    chart
        .draw_series(LineSeries::new(points(&f.reference), BLACK.stroke_width(1)))?
        .label("reference")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    let flown = RGBColor(214, 39, 40);
    chart
        .draw_series(LineSeries::new(points(&f.position), flown.stroke_width(2)))?
        .label("flown (from hover at the origin)")
        .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], flown));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    println!(
        "{} steps, {} not solved, {} iterations; second lap rms error {:.2e} m, max {:.2e} m; largest thrust \
         change {:.6} (limit 0.3); wrote {path}",
        figure_eight::STEPS,
        f.unsolved,
        f.iterations,
        f.rms_error,
        f.max_error,
        f.worst_rate
    );
    Ok(())
}
