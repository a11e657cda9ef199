//! The paper's Figures 4 and 5: a cumulative quantity against the closed-loop time step, one
//! panel per horizon, one line per solver, as SVG.

use std::path::Path;

use plotters::prelude::*;

/// One panel: its horizon and, per solver, the per-step values to accumulate.
pub struct Panel<'a> {
    /// The horizon N.
    pub horizon: usize,
    /// (solver label, value at each step).
    pub lines: Vec<(&'a str, Vec<f64>)>,
}

/// One panel per horizon of the benchmark (N = 10, 20, 30, 40), with the lines `lines(N)`.
pub fn per_horizon<'a>(lines: impl Fn(usize) -> Vec<(&'a str, Vec<f64>)>) -> Vec<Panel<'a>> {
    [10, 20, 30, 40]
        .into_iter()
        .map(|horizon| Panel {
            horizon,
            lines: lines(horizon),
        })
        .collect()
}

/// Distinguishable colours, one per solver row.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draws `panels` side by side (2 x 2 for four horizons) into the SVG file `path`, with the
/// cumulative sum of each line on a log axis labelled `y_label`.
pub fn cumulative(
    path: &Path,
    title: &str,
    y_label: &str,
    panels: &[Panel],
) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (1400, 1000)).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 26))?;
    let cols = panels.len().min(2);
    let rows = panels.len().div_ceil(2);
    for (area, panel) in root.split_evenly((rows, cols)).iter().zip(panels) {
        let sums: Vec<(&str, Vec<f64>)> = panel
            .lines
            .iter()
            .map(|(label, values)| {
                let mut total = 0.0;
                let sums = values
                    .iter()
                    .map(|v| {
                        total += v;
                        total
                    })
                    .collect();
                (*label, sums)
            })
            .collect();
        let steps = sums.iter().map(|(_, s)| s.len()).max().unwrap_or(1);
        let positive = || {
            sums.iter()
                .flat_map(|(_, s)| s.iter().copied())
                .filter(|v| *v > 0.0)
        };
        let hi = positive().fold(1.0, f64::max);
        let lo = positive().fold(hi, f64::min);
        let mut chart = ChartBuilder::on(area)
            .caption(format!("N = {}", panel.horizon), ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0..steps, (lo * 0.8..hi * 1.25).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("time step")
            .y_desc(y_label)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .draw()?;
        for (i, (label, s)) in sums.iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    s.iter().enumerate().map(|(k, v)| (k + 1, v.max(lo))),
                    colour.stroke_width(2),
                ))?
                .label(*label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()?;
    }
    root.present()?;
    Ok(())
}
