//! The RFT fit's pictures: the error maps of thesis Fig. 3.4–3.6 (fitted − data
//! over the (γ, β) plane, α_z and α_x side by side, one figure per order) and
//! the mean absolute error against order of Fig. 3.7; PNG and SVG.

use super::error::ReportError;
use super::plot::{
    draw_colour_bar, draw_legend, padded_range, write_png_and_svg, xy_chart, Figure, FAMILY,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::f64::consts::{FRAC_PI_2, PI};
use std::path::Path;

/// Size of an error-map figure in pixels.
pub const ERROR_MAP_SIZE: (u32, u32) = (1500, 600);
/// Size of the error-against-order figure in pixels.
pub const FIT_ERRORS_SIZE: (u32, u32) = (900, 650);

/// Errors at scattered (β, γ) points, rad, N/cm³.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorPanel {
    /// Panel title, e.g. "α_z error".
    pub title: String,
    /// `(β, γ, error)` per point.
    pub points: Vec<(f64, f64, f64)>,
}

/// One error-map figure.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorMap {
    /// Title line.
    pub title: String,
    /// The panels, left to right.
    pub panels: Vec<ErrorPanel>,
    /// Colour scale ±limit, N/cm³ (errors beyond it saturate).
    pub limit: f64,
}

/// One order's absolute-error statistics for Fig. 3.7.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrderErrors {
    /// Fourier order.
    pub order: u32,
    /// (mean, sd) of |α_z error|, N/cm³.
    pub z: (f64, f64),
    /// (mean, sd) of |α_x error|, N/cm³.
    pub x: (f64, f64),
}

impl Figure for ErrorMap {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_map(root, self).map_err(|e| e.to_string())
    }
}

struct FitErrorsFigure<'a>(&'a [OrderErrors]);

impl Figure for FitErrorsFigure<'_> {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw_errors(root, self.0).map_err(|e| e.to_string())
    }
}

/// Draws `map` to `png` and to an SVG beside it.
pub fn plot_error_map(map: &ErrorMap, png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(map, png, ERROR_MAP_SIZE)
}

/// Draws mean ± sd of the absolute errors against order to `png` and an SVG.
pub fn plot_fit_errors(orders: &[OrderErrors], png: &Path) -> Result<(), ReportError> {
    write_png_and_svg(&FitErrorsFigure(orders), png, FIT_ERRORS_SIZE)
}

/// Blue (−1) through white (0) to red (+1).
fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let fade = |full: u8| (255.0 - (255.0 - f64::from(full)) * t.abs()).round() as u8;
    if t < 0.0 {
        RGBColor(fade(30), fade(70), 255)
    } else {
        RGBColor(255, fade(40), fade(30))
    }
}

/// Cell edges around sorted centres: midpoints, the ends clipped to `lo..hi`.
fn edges(centres: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut e = Vec::with_capacity(centres.len() + 1);
    e.push(lo);
    e.extend(centres.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(hi);
    e
}

/// Sorted distinct values (those within 1e-6 merged).
fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v
}

fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    map: &ErrorMap,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(&map.title, (FAMILY, 24))?;
    let (panels, bar) = body.split_horizontally(body.dim_in_pixel().0 as i32 - 130);
    for (area, panel) in panels
        .split_evenly((1, map.panels.len()))
        .iter()
        .zip(&map.panels)
    {
        draw_panel(area, panel, map.limit)?;
    }
    draw_colour_bar(&bar, -map.limit..map.limit, "N/cm³", |v| {
        diverging(v / map.limit)
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &ErrorPanel,
    limit: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let area = area.titled(&panel.title, (FAMILY, 20))?;
    // β = ±π/2 is one plate: draw its row at both edges.
    let mut points = panel.points.clone();
    points.extend(
        panel
            .points
            .iter()
            .filter(|p| (p.0.abs() - FRAC_PI_2).abs() < 2e-3)
            .map(|&(b, g, e)| (-b, g, e)),
    );
    let betas = distinct(points.iter().map(|p| p.0));
    let gammas = distinct(points.iter().map(|p| p.1));
    let beta_edges = edges(&betas, -FRAC_PI_2 - 0.02, FRAC_PI_2 + 0.02);
    let gamma_edges = edges(&gammas, -PI, PI);
    let mut chart = xy_chart(
        &area,
        (-PI..PI, "intrusion angle γ (rad)"),
        (-FRAC_PI_2 - 0.02..FRAC_PI_2 + 0.02, "attack angle β (rad)"),
    )?;
    let index = |sorted: &[f64], v: f64| {
        sorted
            .iter()
            .position(|&s| (s - v).abs() < 1e-6)
            .expect("value is among the distinct values")
    };
    chart.draw_series(points.iter().map(|&(b, g, e)| {
        let (i, j) = (index(&betas, b), index(&gammas, g));
        Rectangle::new(
            [
                (gamma_edges[j], beta_edges[i]),
                (gamma_edges[j + 1], beta_edges[i + 1]),
            ],
            diverging(e / limit).filled(),
        )
    }))?;
    Ok(())
}

fn draw_errors<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    orders: &[OrderErrors],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let body = root.titled(
        "RFT fit: mean ± sd of |fitted − data| against order",
        (FAMILY, 22),
    )?;
    let first = orders.iter().map(|o| o.order).min().unwrap_or(1) as f64;
    let last = orders.iter().map(|o| o.order).max().unwrap_or(1) as f64;
    let top = orders
        .iter()
        .flat_map(|o| [o.z.0 + o.z.1, o.x.0 + o.x.1])
        .fold(0.0, f64::max);
    let y = padded_range([0.0, top].into_iter());
    let mut chart = xy_chart(
        &body,
        (first - 0.5..last + 0.5, "Fourier order N"),
        (0.0..y.end, "absolute error (N/cm³)"),
    )?;
    let components = [
        ("α_z", RGBColor(0, 90, 200), -0.08),
        ("α_x", RGBColor(220, 80, 0), 0.08),
    ];
    for (name, colour, shift) in components {
        let pick = move |o: &OrderErrors| if shift < 0.0 { o.z } else { o.x };
        chart
            .draw_series(orders.iter().map(|o| {
                let (mean, sd) = pick(o);
                let x = f64::from(o.order) + shift;
                ErrorBar::new_vertical(
                    x,
                    (mean - sd).max(0.0),
                    mean,
                    mean + sd,
                    colour.stroke_width(2),
                    12,
                )
            }))?
            .label(format!("{name}: mean ± sd"))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, colour.filled()));
        chart.draw_series(
            orders
                .iter()
                .map(|o| Circle::new((f64::from(o.order) + shift, pick(o).0), 4, colour.filled())),
        )?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}
