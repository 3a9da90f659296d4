//! The ground calibration's plot: the grains' force on the foot over depth for
//! each intrusion speed and for the extraction (drawn as −F), each with its
//! line through the origin over the fit range; PNG and SVG.

use super::error::ReportError;
use super::plot::{draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the calibration plot in pixels (width, height).
pub const CALIBRATION_PLOT_SIZE: (u32, u32) = (1000, 750);

/// One drive of the foot.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationSeries {
    /// Legend text.
    pub label: String,
    /// `(depth cm, force N)` per sample.
    pub points: Vec<(f64, f64)>,
    /// Slope of its fitted line through the origin, N/m.
    pub slope_n_per_m: f64,
}

/// What the calibration plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationPlot {
    /// Title line.
    pub title: String,
    /// The drives.
    pub series: Vec<CalibrationSeries>,
    /// The fit range, cm.
    pub fit_range_cm: [f64; 2],
}

impl Figure for CalibrationPlot {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self).map_err(|e| e.to_string())
    }
}

/// Draws `plot` to `png` and to an SVG beside it.
pub fn plot_calibration(plot: &CalibrationPlot, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(plot, png, CALIBRATION_PLOT_SIZE)
}

/// Colours of the series, in order (repeating).
const COLOURS: [RGBColor; 5] = [
    RGBColor(0, 90, 200),
    RGBColor(0, 150, 70),
    RGBColor(220, 80, 0),
    RGBColor(150, 40, 160),
    RGBColor(90, 90, 90),
];

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &CalibrationPlot,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&plot.title, (FAMILY, 20))?;
    let all = || plot.series.iter().flat_map(|s| s.points.iter());
    let depth = padded_range(all().map(|p| p.0));
    let force = padded_range(all().map(|p| p.1));
    let mut chart = xy_chart(
        &body,
        (depth, "depth of the foot's bottom below the surface (cm)"),
        (force, "grain force on the foot (N)"),
    )?;
    let [from, to] = plot.fit_range_cm;
    for (i, series) in plot.series.iter().enumerate() {
        let color = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(
                series
                    .points
                    .iter()
                    .map(|&p| Circle::new(p, 2, color.mix(0.45).filled())),
            )?
            .label(series.label.clone())
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        // N/m with depth in cm: F = k d / 100.
        let line = |d: f64| series.slope_n_per_m * d / 100.0;
        if series.slope_n_per_m.is_finite() {
            chart.draw_series(LineSeries::new(
                [(from, line(from)), (to, line(to))],
                color.stroke_width(3),
            ))?;
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
