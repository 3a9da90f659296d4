//! The CoM plot of thesis Fig. 4.6: CoM height and CoM velocity against time,
//! actual (every recorded state) against desired (the plan, hop after hop),
//! with the hop ends marked; written as PNG and as SVG.

use super::analysis::{first_solved_plan, last_time_s, RunAnalysis};
use super::com::{com, desired_hop, hop_starts, solved_plan, time_s, Point};
use super::error::ReportError;
use granhop_model::HopperParams;
use granhop_recorder::RunRecord;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

/// Size of the plot in pixels (width, height).
pub const PLOT_SIZE: (u32, u32) = (1200, 800);

/// DejaVu Sans (see `assets/DejaVuSans-LICENSE.txt`), the font of all text.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The family name every text style uses.
pub(crate) const FAMILY: &str = "sans-serif";

/// Registers [`FONT`] with plotters once per process.
pub(crate) fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FAMILY, FontStyle::Normal, FONT)
                .map_err(|_| "the embedded font is not a valid TrueType font".to_owned())
        })
        .clone()
}

/// What is drawn.
struct PlotData {
    title: String,
    /// The recorded CoM of one or more runs, each with its legend label.
    actual: Vec<(String, Vec<Point>)>,
    /// One trajectory per hop (not joined across hops).
    desired: Vec<Vec<Point>>,
    hop_ends: Vec<f64>,
    time: Range<f64>,
}

/// Draws the CoM plot of a run to `png` (1200×800) and to an SVG next to it
/// (same stem, `.svg`). The desired trajectory of hop k is the plan's samples
/// from t_k over stance and lift-off, then ballistic flight to t_k + the hop
/// duration; every touchdown of the recording starts one, cut at the last state.
pub fn plot_com(
    record: &RunRecord,
    analysis: &RunAnalysis,
    params: &HopperParams,
    png: &Path,
) -> Result<(), ReportError> {
    let title = format!(
        "CoM, V0 = {:.2} m/s, controller {}",
        analysis.plan.v0_mps, analysis.controller
    );
    let data = com_plot_data(title, &[("actual".to_owned(), record)], analysis, params)?;
    write_png_and_svg(&data, png, PLOT_SIZE)
}

/// Draws the CoM of several recorded runs of one plan (e.g. FF and FF+FB,
/// thesis Fig. 4.6 and 4.9) against the first run's desired trajectory, to
/// `png` and an SVG beside it.
pub fn plot_com_runs(
    title: String,
    runs: &[(String, &RunRecord)],
    analysis: &RunAnalysis,
    params: &HopperParams,
    png: &Path,
) -> Result<(), ReportError> {
    let data = com_plot_data(title, runs, analysis, params)?;
    write_png_and_svg(&data, png, PLOT_SIZE)
}

/// The CoM plot of several runs of one plan (e.g. FF and FF+FB) against the
/// desired trajectory of the first run's hops; `analysis` marks the hop ends.
fn com_plot_data(
    title: String,
    runs: &[(String, &RunRecord)],
    analysis: &RunAnalysis,
    params: &HopperParams,
) -> Result<PlotData, ReportError> {
    let Some((_, first)) = runs.first() else {
        return Err(ReportError::NoSolvedPlan {
            file: "(no run)".to_owned(),
            plans: 0,
        });
    };
    let plan = first_solved_plan(first)?;
    let t_stop = runs.iter().map(|(_, r)| last_time_s(r)).fold(0.0, f64::max);
    let actual: Vec<(String, Vec<Point>)> = runs
        .iter()
        .map(|(label, record)| {
            let points = record
                .states
                .iter()
                .map(|s| {
                    let (h, v) = com(s, params);
                    Point { t: time_s(s), h, v }
                })
                .collect();
            (label.clone(), points)
        })
        .collect();
    let desired: Vec<Vec<Point>> = hop_starts(&first.commands)
        .into_iter()
        .map(|h| {
            let plan = solved_plan(&first.plans, h.plan_seq).unwrap_or(plan);
            desired_hop(plan, params.gravity_mps2, h.start_s, t_stop)
        })
        .filter(|d| !d.is_empty())
        .collect();
    let start = actual
        .iter()
        .filter_map(|(_, points)| points.first())
        .map(|p| p.t)
        .fold(0.0, f64::min);
    let end = if t_stop > start { t_stop } else { start + 1.0 };
    Ok(PlotData {
        title,
        actual,
        desired,
        hop_ends: analysis.hops.iter().map(|h| h.end_s).collect(),
        time: start..end,
    })
}

/// A picture that can be drawn on any plotters backend.
pub(crate) trait Figure {
    /// Draws the whole picture on `root`.
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

impl Figure for PlotData {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self)
    }
}

/// Writes `figure` as a PNG of `size` pixels at `png` and as an SVG beside it
/// (same stem, `.svg`), with the embedded font registered first.
pub(crate) fn write_png_and_svg(
    figure: &impl Figure,
    png: &Path,
    size: (u32, u32),
) -> Result<(), ReportError> {
    let plot_error = |path: &Path, detail: String| ReportError::Plot {
        path: path.to_owned(),
        detail,
    };
    register_font().map_err(|d| plot_error(png, d))?;
    let root = BitMapBackend::new(png, size).into_drawing_area();
    figure.draw_on(&root).map_err(|d| plot_error(png, d))?;
    root.present().map_err(|e| plot_error(png, e.to_string()))?;
    drop(root);
    let svg = png.with_extension("svg");
    let root = SVGBackend::new(&svg, size).into_drawing_area();
    figure.draw_on(&root).map_err(|d| plot_error(&svg, d))?;
    root.present().map_err(|e| plot_error(&svg, e.to_string()))
}

/// Which quantity a panel shows.
#[derive(Clone, Copy)]
enum Panel {
    Height,
    Velocity,
}

impl Panel {
    fn value(self, p: &Point) -> f64 {
        match self {
            Self::Height => p.h,
            Self::Velocity => p.v,
        }
    }

    fn label(self) -> &'static str {
        match self {
            Self::Height => "CoM height (m)",
            Self::Velocity => "CoM velocity (m/s)",
        }
    }
}

/// Draws the title and the two panels on `root`.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, data: &PlotData) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root
        .titled(&data.title, (FAMILY, 28))
        .map_err(|e| e.to_string())?;
    let panels = body.split_evenly((2, 1));
    for (area, panel) in panels.iter().zip([Panel::Height, Panel::Velocity]) {
        draw_panel(area, data, panel).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The value range of a panel, padded by 5 % (never empty).
fn value_range(data: &PlotData, panel: Panel) -> Range<f64> {
    let values = data
        .actual
        .iter()
        .flat_map(|(_, points)| points)
        .chain(data.desired.iter().flatten())
        .map(|p| panel.value(p))
        .filter(|v| v.is_finite());
    padded_range(values)
}

/// A chart with f64 axes.
pub(crate) type XyChart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A chart over time `t (s)` with its mesh drawn, the style every panel shares.
pub(crate) fn time_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    time: Range<f64>,
    y: Range<f64>,
    y_label: &str,
) -> Result<XyChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    xy_chart(area, (time, "t (s)"), (y, y_label))
}

/// A chart over `x` with its mesh drawn, in the style of every panel.
pub(crate) fn xy_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    (x, x_label): (Range<f64>, &str),
    (y, y_label): (Range<f64>, &str),
) -> Result<XyChart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(BLACK.mix(0.05))
        .draw()?;
    Ok(chart)
}

/// The span of `values` with 5 % padding (at least 1e-3), or −1..1 if empty.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>) -> Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return -1.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-3);
    (lo - pad)..(hi + pad)
}

/// Draws one panel: actual, then desired on top (dashed), hop ends, legend.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &PlotData,
    panel: Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let y = value_range(data, panel);
    let mut chart = time_chart(area, data.time.clone(), y.clone(), panel.label())?;
    for (k, (label, points)) in data.actual.iter().enumerate() {
        let style = Palette99::pick(k).stroke_width(2);
        let style = if k == 0 { BLUE.stroke_width(2) } else { style };
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|p| (p.t, panel.value(p))),
                style,
            ))?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    }
    let hop_end_style = BLACK.mix(0.6).filled();
    for (i, &t) in data.hop_ends.iter().enumerate() {
        let line = DottedLineSeries::new(vec![(t, y.start), (t, y.end)], 0, 6, move |c| {
            Circle::new(c, 1, hop_end_style)
        });
        let series = chart.draw_series(line)?;
        if i == 0 {
            series.label("hop end").legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Circle::new((0, 0), 1, hop_end_style)
                    + Circle::new((8, 0), 1, hop_end_style)
                    + Circle::new((16, 0), 1, hop_end_style)
                    + Circle::new((24, 0), 1, hop_end_style)
            });
        }
    }
    let desired_style = RED.stroke_width(2);
    for (i, hop) in data.desired.iter().enumerate() {
        let points: Vec<(f64, f64)> = hop.iter().map(|p| (p.t, panel.value(p))).collect();
        let series = chart.draw_series(DashedLineSeries::new(points, 8, 5, desired_style))?;
        if i == 0 {
            series.label("desired (plan)").legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 24, y)], 8, 5, desired_style)
            });
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// The legend of a chart's labelled series, in the style every plot shares.
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut XyChart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FAMILY, 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .draw()
}

/// A vertical colour bar on `area`: `colour(v)` for v over `range`, labelled `label`.
pub(crate) fn draw_colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    range: Range<f64>,
    label: &str,
    colour: impl Fn(f64) -> RGBColor,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(60)
        .margin_right(10)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, range.clone())?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .y_desc(label)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()?;
    let steps = 100;
    let span = range.end - range.start;
    chart.draw_series((0..steps).map(|k| {
        let lo = range.start + span * f64::from(k) / f64::from(steps);
        let hi = lo + span / f64::from(steps);
        Rectangle::new([(0.0, lo), (1.0, hi)], colour((lo + hi) / 2.0).filled())
    }))?;
    Ok(())
}
