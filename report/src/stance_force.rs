//! The foot's ground force in a DEM stance against the RFT spring's under the
//! same motor forces (thesis §4.1's `k_g` assumption): force over time and
//! force over depth with the planner's `k_g` and the stiffness fitted to the
//! DEM's yielding samples; written as PNG and as SVG.

use super::error::ReportError;
use super::plot::{draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the plot in pixels.
pub const STANCE_FORCE_SIZE: (u32, u32) = (1200, 900);

/// One tick of both worlds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StanceSample {
    /// Sim time, s.
    pub t_s: f64,
    /// DEM: foot height (m) and mean ground force over the tick (N).
    pub dem: (f64, f64),
    /// RFT spring under the same motor force: foot height, ground force.
    pub rft: (f64, f64),
}

/// What the plot shows.
#[derive(Clone, Debug, PartialEq)]
pub struct StanceForce {
    /// Title line.
    pub title: String,
    /// The samples of the compared stance.
    pub samples: Vec<StanceSample>,
    /// The planner's ground stiffness, N/m.
    pub planner_stiffness_n_per_m: f64,
    /// The stiffness fitted to the DEM's yielding samples, N/m.
    pub dem_stiffness_n_per_m: f64,
}

impl Figure for StanceForce {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self).map_err(|e| e.to_string())
    }
}

/// Draws `plot` to `png` and an SVG beside it.
pub fn plot_stance_force(plot: &StanceForce, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(plot, png, STANCE_FORCE_SIZE)
}

const DEM_COLOUR: RGBColor = RGBColor(0, 90, 200);
const RFT_COLOUR: RGBColor = RGBColor(220, 60, 0);

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    plot: &StanceForce,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&plot.title, (FAMILY, 22))?;
    let panels = body.split_evenly((2, 1));
    let s = &plot.samples;
    let force = padded_range(s.iter().flat_map(|p| [p.dem.1, p.rft.1]));
    let time = padded_range(s.iter().map(|p| p.t_s));
    let mut chart = xy_chart(
        &panels[0],
        (time, "t (s)"),
        (force.clone(), "ground force (N)"),
    )?;
    for (label, colour, pick) in [
        (
            "DEM",
            DEM_COLOUR,
            (|p: &StanceSample| p.dem) as fn(&StanceSample) -> (f64, f64),
        ),
        (
            "RFT spring, same motor force",
            RFT_COLOUR,
            |p: &StanceSample| p.rft,
        ),
    ] {
        chart
            .draw_series(LineSeries::new(
                s.iter().map(|p| (p.t_s, pick(p).1)),
                colour.stroke_width(2),
            ))?
            .label(label)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], colour.stroke_width(2))
            });
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
    let depth_cm = |q: f64| -q * 100.0;
    let depth = padded_range(
        s.iter()
            .flat_map(|p| [depth_cm(p.dem.0), depth_cm(p.rft.0)])
            .chain([0.0]),
    );
    let mut chart = xy_chart(
        &panels[1],
        (depth.clone(), "foot depth (cm)"),
        (force.clone(), "ground force (N)"),
    )?;
    chart
        .draw_series(
            s.iter()
                .map(|p| Circle::new((depth_cm(p.dem.0), p.dem.1), 2, DEM_COLOUR.filled())),
        )?
        .label("DEM, every tick")
        .legend(|(x, y)| Circle::new((x + 10, y), 3, DEM_COLOUR.filled()));
    let lines = [
        (
            format!("planner k_g = {:.0} N/m", plot.planner_stiffness_n_per_m),
            plot.planner_stiffness_n_per_m,
            RFT_COLOUR,
        ),
        (
            format!("DEM fit (yielding) = {:.0} N/m", plot.dem_stiffness_n_per_m),
            plot.dem_stiffness_n_per_m,
            DEM_COLOUR,
        ),
    ];
    for (label, k, colour) in lines {
        let style = colour.stroke_width(2);
        // Ended inside the chart (plotters drops a line that leaves it).
        let end = depth.end.min(force.end * 100.0 / k);
        chart
            .draw_series(LineSeries::new(
                [depth.start.max(0.0), end].map(|d| (d, k * d / 100.0)),
                style,
            ))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)
}
