//! Error-bar figures (thesis Fig. 4.7, 4.8, 4.10): panels of mean ± sd
//! against an x value, one series per controller, side by side.

use super::error::ReportError;
use super::plot::{draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of an error-bar figure in pixels.
pub const ERROR_BARS_SIZE: (u32, u32) = (1200, 900);

/// One series: `(x, mean, sd)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorBarSeries {
    /// Legend label.
    pub label: String,
    /// `(x, mean, sd)`.
    pub points: Vec<(f64, f64, f64)>,
}

/// One panel.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorBarPanel {
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// The series.
    pub series: Vec<ErrorBarSeries>,
}

/// A figure of panels stacked vertically.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorBarFigure {
    /// Title.
    pub title: String,
    /// Panels, top to bottom.
    pub panels: Vec<ErrorBarPanel>,
}

/// Draws `figure` to `png` and an SVG beside it.
pub fn plot_error_bars(figure: &ErrorBarFigure, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(figure, png, ERROR_BARS_SIZE)
}

impl Figure for ErrorBarFigure {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let body = root
            .titled(&self.title, (FAMILY, 24))
            .map_err(|e| e.to_string())?;
        let areas = body.split_evenly((self.panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, panel).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Series colours, in order (FF orange, FF+FB blue as the thesis's figures).
const COLOURS: [RGBColor; 4] = [
    RGBColor(220, 110, 0),
    RGBColor(0, 90, 200),
    RGBColor(0, 150, 60),
    RGBColor(150, 0, 150),
];

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &ErrorBarPanel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let points = || panel.series.iter().flat_map(|s| &s.points);
    let x = padded_range(points().map(|p| p.0));
    let span = x.end - x.start;
    let x = (x.start - 0.05 * span)..(x.end + 0.05 * span);
    let y = padded_range(points().flat_map(|p| [p.1 - p.2, p.1 + p.2, 0.0]));
    let mut chart = xy_chart(area, (x, &panel.x_label), (y, &panel.y_label))?;
    let n = panel.series.len() as f64;
    for (k, series) in panel.series.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let shift = (k as f64 - (n - 1.0) / 2.0) * 0.012 * span;
        chart
            .draw_series(series.points.iter().map(|&(px, mean, sd)| {
                ErrorBar::new_vertical(
                    px + shift,
                    mean - sd,
                    mean,
                    mean + sd,
                    colour.stroke_width(2),
                    10,
                )
            }))?
            .label(format!("{}: mean ± sd", series.label))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        chart.draw_series(
            series
                .points
                .iter()
                .map(|&(px, mean, _)| Circle::new((px + shift, mean), 4, colour.filled())),
        )?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}
