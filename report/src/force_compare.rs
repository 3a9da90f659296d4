//! The DEM-against-RFT plot: the plate's force over depth from the DEM
//! intrusion (dots) and from the RFT plate model on the same trajectory
//! (lines), z and x; written as PNG and as SVG.

use super::error::ReportError;
use super::plot::{draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the plot in pixels.
pub const FORCE_COMPARE_SIZE: (u32, u32) = (1000, 750);

/// One sample: depth (cm), DEM (F_x, F_z) and RFT (F_x, F_z), N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForcePair {
    /// Depth of the plate centre below the surface, cm.
    pub depth_cm: f64,
    /// DEM force (x, z), N.
    pub dem_n: [f64; 2],
    /// RFT force (x, z), N.
    pub rft_n: [f64; 2],
}

/// What the plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceCompare {
    /// Title line.
    pub title: String,
    /// The samples.
    pub samples: Vec<ForcePair>,
    /// The compared depth range, cm (shaded).
    pub range_cm: [f64; 2],
}

impl Figure for ForceCompare {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self).map_err(|e| e.to_string())
    }
}

/// Draws `plot` to `png` and an SVG beside it.
pub fn plot_force_compare(plot: &ForceCompare, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(plot, png, FORCE_COMPARE_SIZE)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &ForceCompare,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&plot.title, (FAMILY, 22))?;
    let depth = padded_range(plot.samples.iter().map(|s| s.depth_cm));
    let force = padded_range(
        plot.samples
            .iter()
            .flat_map(|s| [s.dem_n[0], s.dem_n[1], s.rft_n[0], s.rft_n[1]]),
    );
    let mut chart = xy_chart(
        &body,
        (depth, "depth below the surface (cm)"),
        (force.clone(), "force on the plate (N)"),
    )?;
    let [from, to] = plot.range_cm;
    chart.draw_series([Rectangle::new(
        [(from, force.start), (to, force.end)],
        BLACK.mix(0.05).filled(),
    )])?;
    for (k, name, colour) in [
        (1, "F_z", RGBColor(0, 90, 200)),
        (0, "F_x", RGBColor(220, 80, 0)),
    ] {
        chart
            .draw_series(
                plot.samples
                    .iter()
                    .map(|s| Circle::new((s.depth_cm, s.dem_n[k]), 2, colour.mix(0.45).filled())),
            )?
            .label(format!("{name} DEM"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        chart
            .draw_series(LineSeries::new(
                plot.samples.iter().map(|s| (s.depth_cm, s.rft_n[k])),
                colour.stroke_width(3),
            ))?
            .label(format!("{name} RFT"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(3))
            });
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
