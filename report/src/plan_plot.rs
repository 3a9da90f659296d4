//! The plan plot of thesis Fig. 4.4: one planned hop from touchdown over the
//! stance and the lift-off, in three panels that share the time axis: body and
//! foot height, body and foot velocity, and the motor force (the per-tick
//! zero-order-hold commands, the continuous polynomial and the lift-off force);
//! written as PNG and as SVG.

use super::error::ReportError;
use super::plot::{padded_range, time_chart, write_png_and_svg, Figure, FAMILY};
use granhop_model::HopperState;
use granhop_planner::{PlanStatus, Planned};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::path::Path;

/// Size of the plan plot in pixels (width, height).
pub const PLAN_PLOT_SIZE: (u32, u32) = (1200, 900);

/// Width of the legend column right of the panels, px.
const LEGEND_WIDTH: u32 = 220;
/// Points the continuous force polynomial is drawn with over the stance.
const POLYNOMIAL_SAMPLES: usize = 1000;
/// Points the lift-off states are drawn with.
const LIFT_OFF_SAMPLES: usize = 60;
/// The colour of the ground surface line.
const GROUND: RGBColor = RGBColor(140, 90, 40);
/// The colour of the lift-off force.
const LIFT_OFF: RGBColor = RGBColor(0, 150, 0);

/// How a series is stroked.
#[derive(Clone, Copy)]
enum Stroke {
    Solid,
    Dashed,
}

/// One line of a panel.
struct Series {
    label: &'static str,
    color: RGBColor,
    width: u32,
    stroke: Stroke,
    points: Vec<(f64, f64)>,
}

impl Series {
    fn style(&self) -> ShapeStyle {
        self.color.stroke_width(self.width)
    }
}

/// One panel: its y-axis label and its lines.
struct Panel {
    y_label: &'static str,
    series: Vec<Series>,
}

/// What is drawn.
struct PlanPlot {
    title: String,
    time: Range<f64>,
    stance_end_s: f64,
    panels: [Panel; 3],
}

/// Draws the plan of `planned` like thesis Fig. 4.4 to `png` (1200×900) and to
/// an SVG next to it (same stem, `.svg`): body and foot height with the ground
/// surface, body and foot velocity, and the motor force — the per-tick
/// zero-order-hold commands as steps, the polynomial `u(t)` over the stance and
/// the lift-off force over the pull and the exit — against the time from
/// touchdown, the end of the stance `T_s` dotted. An infeasible plan is drawn
/// too (its status is in the title). `png` must end in `.png`.
pub fn plot_plan(planned: &Planned, png: &Path) -> Result<(), ReportError> {
    let plot_error = |path: &Path, detail: String| ReportError::Plot {
        path: path.to_owned(),
        detail,
    };
    let is_png = png
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(plot_error(
            png,
            "the plot path must end in .png (the SVG is written next to it)".to_owned(),
        ));
    }
    let data = plan_plot_data(planned);
    write_png_and_svg(&data, png, PLAN_PLOT_SIZE)
}

impl Figure for PlanPlot {
    fn draw_on<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        draw(root, self)
    }
}

/// The lines of the three panels, from the plan.
fn plan_plot_data(planned: &Planned) -> PlanPlot {
    let s = &planned.solution;
    let model = &planned.formulation.model;
    let tick = model.tick_s;
    let t_s = model.stance_duration_s;
    let d = s.decision.terminal_foot_height_m;
    let a_f = s.decision.lift_off_accel_mps2;
    let lift = &s.lift_off;
    // The pull and, if the foot is still in the bed, the exit.
    let pulled = lift.duration_s + lift.exit_duration_s;
    let tau = if pulled.is_finite() && pulled > 0.0 {
        pulled
    } else {
        0.0
    };
    // States over the stance (at the ticks), then over the lift-off.
    let mut states: Vec<(f64, HopperState)> = s
        .stance
        .states
        .iter()
        .enumerate()
        .map(|(k, x)| (k as f64 * tick, *x))
        .collect();
    if tau > 0.0 {
        states.extend((0..=LIFT_OFF_SAMPLES).map(|i| {
            let t = tau * i as f64 / LIFT_OFF_SAMPLES as f64;
            (t_s + t, lift.state_at(t))
        }));
    }
    let line = |label, color, of: fn(&HopperState) -> f64| Series {
        label,
        color,
        width: 2,
        stroke: Stroke::Solid,
        points: states.iter().map(|(t, x)| (*t, of(x))).collect(),
    };
    let end = t_s + tau;
    let time = 0.0..(end + 0.02 * end).max(f64::EPSILON);
    let heights = Panel {
        y_label: "height (m)",
        series: vec![
            Series {
                label: "ground surface",
                color: GROUND,
                width: 1,
                stroke: Stroke::Solid,
                points: vec![(time.start, 0.0), (time.end, 0.0)],
            },
            line("body q_b", BLUE, |x| x.body_height_m),
            line("foot q_f", RED, |x| x.foot_height_m),
        ],
    };
    let velocities = Panel {
        y_label: "velocity (m/s)",
        series: vec![
            line("body v_b", BLUE, |x| x.body_velocity_mps),
            line("foot v_f", RED, |x| x.foot_velocity_mps),
        ],
    };
    let steps = s
        .stance
        .forces_n
        .iter()
        .enumerate()
        .flat_map(|(k, &f)| [(k as f64 * tick, f), ((k + 1) as f64 * tick, f)])
        .collect();
    let polynomial = (0..=POLYNOMIAL_SAMPLES)
        .map(|i| {
            let t = t_s * i as f64 / POLYNOMIAL_SAMPLES as f64;
            (t, s.decision.u.value(t))
        })
        .collect();
    let mut force_series = vec![
        Series {
            label: "per-tick u (ZOH)",
            color: BLUE,
            width: 2,
            stroke: Stroke::Solid,
            points: steps,
        },
        Series {
            label: "polynomial u(t)",
            color: RED,
            width: 2,
            stroke: Stroke::Dashed,
            points: polynomial,
        },
    ];
    if tau > 0.0 {
        force_series.push(Series {
            label: "lift-off force",
            color: LIFT_OFF,
            width: 3,
            stroke: Stroke::Solid,
            points: (0..=LIFT_OFF_SAMPLES)
                .map(|i| {
                    let t = tau * i as f64 / LIFT_OFF_SAMPLES as f64;
                    (t_s + t, lift.motor_force_at(t))
                })
                .collect(),
        });
    }
    let forces = Panel {
        y_label: "motor force u (N)",
        series: force_series,
    };
    let status = match s.status {
        PlanStatus::Solved => "solved",
        PlanStatus::Infeasible => "infeasible",
    };
    PlanPlot {
        title: format!(
            "Plan V0 = {} m/s, D = {:.4} m, a_f = {:.2} m/s², cost {:.3} N²s, status {status}",
            model.impact_velocity_mps, d, a_f, s.cost_n2_s
        ),
        time,
        stance_end_s: t_s,
        panels: [heights, velocities, forces],
    }
}

/// Draws the title, the three panels and their legends on `root`.
fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, data: &PlanPlot) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let body = root
        .titled(&data.title, (FAMILY, 28))
        .map_err(|e| e.to_string())?;
    let width = body.dim_in_pixel().0;
    let (charts, legends) = body.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let charts = charts.split_evenly((3, 1));
    let legends = legends.split_evenly((3, 1));
    for ((chart, legend), panel) in charts.iter().zip(&legends).zip(&data.panels) {
        draw_panel(chart, data, panel).map_err(|e| e.to_string())?;
        draw_legend(legend, panel).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The value range of a panel, padded by 5 % (never empty).
fn value_range(panel: &Panel) -> Range<f64> {
    let values = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite());
    padded_range(values)
}

/// The style of the dotted end-of-stance line.
fn stance_end_style() -> ShapeStyle {
    BLACK.mix(0.6).filled()
}

/// Draws one panel: its lines in order, then the end of the stance.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    data: &PlanPlot,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let y = value_range(panel);
    let mut chart = time_chart(area, data.time.clone(), y.clone(), panel.y_label)?;
    for series in &panel.series {
        let points = series
            .points
            .iter()
            .copied()
            .filter(|p| p.1.is_finite())
            .collect::<Vec<_>>();
        let style = series.style();
        match series.stroke {
            Stroke::Solid => {
                chart.draw_series(LineSeries::new(points, style))?;
            }
            Stroke::Dashed => {
                chart.draw_series(DashedLineSeries::new(points, 8, 5, style))?;
            }
        }
    }
    let t = data.stance_end_s;
    let end_style = stance_end_style();
    chart.draw_series(DottedLineSeries::new(
        vec![(t, y.start), (t, y.end)],
        0,
        6,
        move |c| Circle::new(c, 1, end_style),
    ))?;
    Ok(())
}

/// Draws the legend of `panel` (and the end-of-stance line) in its column.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text = TextStyle::from((FAMILY, 16).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    let (x, top) = (8, 30);
    let row = 26;
    let dots =
        |y: i32, style: ShapeStyle| (0..5).map(move |i| Circle::new((x + 6 * i, y), 1, style));
    let mut y = top;
    for series in &panel.series {
        let style = series.style();
        let line = vec![(x, y), (x + 24, y)];
        match series.stroke {
            Stroke::Solid => area.draw(&PathElement::new(line, style))?,
            Stroke::Dashed => area.draw(&DashedPathElement::new(line, 8, 5, style))?,
        }
        area.draw(&Text::new(series.label, (x + 34, y), text.clone()))?;
        y += row;
    }
    for dot in dots(y, stance_end_style()) {
        area.draw(&dot)?;
    }
    area.draw(&Text::new("end of stance T_s", (x + 34, y), text))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_config::RunConfig;

    #[test]
    fn plots_a_real_plan_as_png_and_svg() {
        let cfg = RunConfig::default();
        let planned = granhop_planner::plan_for(&cfg, -0.2).expect("plans");
        assert_eq!(planned.solution.status, PlanStatus::Solved);
        let dir = tempfile::tempdir().expect("temp dir");
        let png = dir.path().join("plan.png");
        plot_plan(&planned, &png).expect("plots");
        let bytes = std::fs::read(&png).expect("reads the PNG");
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "PNG magic bytes");
        let be =
            |i: usize| u32::from_be_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        assert_eq!((be(16), be(20)), PLAN_PLOT_SIZE, "IHDR width, height");
        let svg = std::fs::read_to_string(dir.path().join("plan.svg")).expect("reads the SVG");
        assert!(svg.contains("<svg"), "an SVG document");
        assert!(svg.contains("Plan V0 = -0.2 m/s"), "the title");
        assert!(svg.contains("<polyline"), "lines");
    }

    #[test]
    fn rejects_a_path_that_is_not_png() {
        let planned = granhop_planner::plan_for(&RunConfig::default(), -0.2).expect("plans");
        let dir = tempfile::tempdir().expect("temp dir");
        let e = plot_plan(&planned, &dir.path().join("plan.svg")).expect_err("not a PNG path");
        assert!(matches!(e, ReportError::Plot { .. }), "{e}");
    }
}
