//! The stress-against-depth plot of thesis Fig. 2.2: the plate's vertical and
//! horizontal stress over intrusion depth, with the lines fitted over the fit
//! range (their slopes are α_z and α_x); written as PNG and as SVG.

use super::error::ReportError;
use super::plot::{draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the stress plot in pixels (width, height).
pub const STRESS_PLOT_SIZE: (u32, u32) = (1000, 750);

/// A fitted line in plot units: stress (N/cm²) = slope · depth (cm) + intercept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StressLine {
    /// α, N/cm³.
    pub slope_n_per_cm3: f64,
    /// Stress at zero depth, N/cm².
    pub intercept_n_per_cm2: f64,
    /// Coefficient of determination of the fit.
    pub r_squared: f64,
}

/// What the stress plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct StressPlot {
    /// Title line.
    pub title: String,
    /// `(depth cm, σ_x N/cm², σ_z N/cm²)` per sample.
    pub samples: Vec<(f64, f64, f64)>,
    /// `(sd of σ_x, sd of σ_z)` N/cm² per sample, drawn as a band of ± sd
    /// around it (a mean over beds); empty: no band.
    pub spread: Vec<(f64, f64)>,
    /// The fits of σ_x and σ_z.
    pub fits: Option<(StressLine, StressLine)>,
    /// The fit range, cm.
    pub fit_range_cm: [f64; 2],
}

impl Figure for StressPlot {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self).map_err(|e| e.to_string())
    }
}

/// Draws `plot` to `png` and to an SVG beside it.
pub fn plot_stress(plot: &StressPlot, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(plot, png, STRESS_PLOT_SIZE)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &StressPlot,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&plot.title, (FAMILY, 24))?;
    let depth = padded_range(plot.samples.iter().map(|s| s.0));
    let stress = padded_range(plot.samples.iter().flat_map(|s| [s.1, s.2]));
    let mut chart = xy_chart(
        &body,
        (depth, "depth below the surface (cm)"),
        (stress, "stress (N/cm²)"),
    )?;
    let [from, to] = plot.fit_range_cm;
    let components = [
        ("σz", RGBColor(0, 90, 200), 2usize),
        ("σx", RGBColor(220, 80, 0), 1usize),
    ];
    for (name, color, k) in components {
        let value = move |s: &(f64, f64, f64)| if k == 1 { s.1 } else { s.2 };
        if plot.spread.len() == plot.samples.len() && !plot.spread.is_empty() {
            let sd = |e: &(f64, f64)| if k == 1 { e.0 } else { e.1 };
            let pairs = || plot.samples.iter().zip(&plot.spread);
            let upper = pairs().map(|(s, e)| (s.0, value(s) + sd(e)));
            let lower = pairs().rev().map(|(s, e)| (s.0, value(s) - sd(e)));
            chart
                .draw_series(std::iter::once(Polygon::new(
                    upper.chain(lower).collect::<Vec<_>>(),
                    color.mix(0.18).filled(),
                )))?
                .label(format!("{name} ± sd over the beds"))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 24, y + 5)], color.mix(0.18).filled())
                });
        }
        chart
            .draw_series(
                plot.samples
                    .iter()
                    .map(|s| Circle::new((s.0, value(s)), 2, color.mix(0.5).filled())),
            )?
            .label(name)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        if let Some((fit_x, fit_z)) = plot.fits {
            let fit = if k == 1 { fit_x } else { fit_z };
            let line = |d: f64| fit.slope_n_per_cm3 * d + fit.intercept_n_per_cm2;
            chart
                .draw_series(LineSeries::new(
                    [(from, line(from)), (to, line(to))],
                    color.stroke_width(3),
                ))?
                .label(format!(
                    "{name} fit: α = {:.4} N/cm³, R² = {:.3}",
                    fit.slope_n_per_cm3, fit.r_squared
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                });
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
