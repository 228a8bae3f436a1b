//! The PNG line charts of the report (plotters, the embedded font).

use super::register_font;
use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::Path;

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Frame {
        path: path.to_path_buf(),
        reason: format!("cannot draw the plot: {e}"),
    }
}

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// Curves `(x, y)` per tracker into a PNG line chart.
pub(super) fn line_chart(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    x_max: f64,
    y_max: f64,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<()> {
    register_font()?;
    let root = BitMapBackend::new(path, (800, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
    // headroom above y_max (no curve goes there) for the legend, so it never covers a curve
    let y_top = y_max * (1.0 + 0.075 * (curves.len() + 1) as f64);
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..x_max, 0.0..y_top)
        .map_err(|e| plot_err(path, e))?;
    // frames and pixels are whole numbers: "20", not "20.0"
    let whole = x_max > 2.0;
    let x_fmt = |v: &f64| {
        if whole {
            format!("{v:.0}")
        } else {
            format!("{v:.1}")
        }
    };
    let y_fmt = |v: &f64| {
        if *v > y_max + 1e-9 {
            String::new()
        } else if y_max > 2.0 {
            format!("{v:.0}")
        } else {
            format!("{v:.1}")
        }
    };
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    for (k, (name, pts)) in curves.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(|e| plot_err(path, e))?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| plot_err(path, e))?;
    root.present().map_err(|e| plot_err(path, e))?;
    Ok(())
}
