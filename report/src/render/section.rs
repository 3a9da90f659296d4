//! One picture of a frame: the side section of the bed through the foot's
//! centre (each sphere the plane cuts, drawn as its cut circle, coloured by
//! speed), the foot, leg and body, and the undisturbed surface; equal scale
//! on both axes.

use crate::plot::{draw_colour_bar, register_font, FAMILY};
use granhop_recorder::scene_reader::SceneFrame;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::ops::Range;
use std::path::Path;

/// What every picture of one rendering shares, so a video's frames line up.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// Horizontal extent (bed x), m.
    pub x_m: Range<f64>,
    /// Vertical extent (bed z), m.
    pub z_m: Range<f64>,
    /// Speed at the top of the colour scale, m/s.
    pub speed_max_mps: f64,
    /// The height of the undisturbed surface, m.
    pub surface_z_m: f64,
}

/// Pixels per metre: the section fits in this many pixels each way.
const MAX_SECTION_PX: (f64, f64) = (900.0, 1300.0);
/// Room around the section: left (axis labels), right (colour bar), top (title), bottom (axis).
const MARGIN_PX: (u32, u32, u32, u32) = (70, 150, 70, 50);

impl View {
    /// Pixels per metre of the section.
    fn scale(&self) -> f64 {
        let w = self.x_m.end - self.x_m.start;
        let h = self.z_m.end - self.z_m.start;
        (MAX_SECTION_PX.0 / w).min(MAX_SECTION_PX.1 / h)
    }

    /// The picture's size in pixels (even, as video encoders want).
    pub fn size_px(&self) -> (u32, u32) {
        let s = self.scale();
        let even = |v: f64| ((v.round() as u32).max(2) + 1) & !1;
        let (l, r, t, b) = MARGIN_PX;
        (
            even((self.x_m.end - self.x_m.start) * s) + l + r,
            even((self.z_m.end - self.z_m.start) * s) + t + b,
        )
    }
}

/// The spheres the vertical plane `y = y0` cuts, as (x, z, cut radius, speed).
pub fn cut_circles(frame: &SceneFrame, y0: f64) -> Vec<(f64, f64, f64, f64)> {
    frame
        .spheres
        .iter()
        .filter_map(|s| {
            let [x, y, z] = s.position_m.map(f64::from);
            let r = f64::from(s.radius_m);
            let dy = y - y0;
            (dy.abs() < r).then(|| (x, z, (r * r - dy * dy).sqrt(), f64::from(s.speed_mps)))
        })
        .collect()
}

/// A perceptually ordered colour for `t` in 0..1 (dark blue → teal → yellow,
/// after viridis).
pub fn sequential(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let at = t * (STOPS.len() - 1) as f64;
    let i = (at.floor() as usize).min(STOPS.len() - 2);
    let f = at - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `frame` in `view` to the PNG `path`.
pub fn draw_png(frame: &SceneFrame, view: &View, path: &Path) -> Result<(), String> {
    register_font()?;
    let root = BitMapBackend::new(path, view.size_px()).into_drawing_area();
    draw(&root, frame, view).map_err(|e| e.to_string())?;
    root.present()
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    frame: &SceneFrame,
    view: &View,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let [fx, fy, fz] = frame.foot_center_m;
    let [fw, _, ft] = frame.foot_size_m;
    let depth_cm = (view.surface_z_m - (fz - ft / 2.0)).max(0.0) * 100.0;
    let title = format!(
        "t = {:.3} s · foot {depth_cm:.2} cm deep",
        frame.sim_time_ns as f64 * 1e-9
    );
    let (width, _) = root.dim_in_pixel();
    let (l, r, t, b) = MARGIN_PX;
    let (main, bar) = root.split_horizontally(width - r + 20);
    let mut chart = ChartBuilder::on(&main)
        .caption(title, (FAMILY, 18))
        .margin_top(t - 40)
        .margin_right(10)
        .x_label_area_size(b)
        .y_label_area_size(l)
        .build_cartesian_2d(
            view.x_m.start * 100.0..view.x_m.end * 100.0,
            view.z_m.start * 100.0..view.z_m.end * 100.0,
        )?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("x (cm), section at y = {:.2} cm", fy * 100.0))
        .y_desc("z (cm)")
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .draw()?;
    let px_per_cm = view.scale() / 100.0;
    let circles = cut_circles(frame, fy);
    chart.draw_series(circles.iter().map(|&(x, z, r, speed)| {
        let radius = (r * 100.0 * px_per_cm).round().max(1.0) as i32;
        let colour = sequential(speed / view.speed_max_mps);
        Circle::new((x * 100.0, z * 100.0), radius, colour.filled())
    }))?;
    let surface = view.surface_z_m * 100.0;
    chart.draw_series(DashedLineSeries::new(
        [
            (view.x_m.start * 100.0, surface),
            (view.x_m.end * 100.0, surface),
        ],
        8,
        6,
        RGBColor(120, 120, 120).stroke_width(1),
    ))?;
    let cm = |v: f64| v * 100.0;
    let foot_top = fz + ft / 2.0;
    let body_z = frame.body_center_m[2];
    chart.draw_series([Rectangle::new(
        [
            (cm(fx - fw / 12.0), cm(foot_top)),
            (cm(fx + fw / 12.0), cm(body_z)),
        ],
        RGBColor(50, 50, 64).filled(),
    )])?;
    chart.draw_series([
        Rectangle::new(
            [
                (cm(fx - fw / 2.0), cm(fz - ft / 2.0)),
                (cm(fx + fw / 2.0), cm(foot_top)),
            ],
            RGBColor(140, 153, 173).filled(),
        ),
        Rectangle::new(
            [
                (cm(fx - fw / 2.0), cm(body_z - fw / 4.0)),
                (cm(fx + fw / 2.0), cm(body_z + fw / 4.0)),
            ],
            RGBColor(237, 125, 33).filled(),
        ),
    ])?;
    draw_colour_bar(&bar, 0.0..view.speed_max_mps, "sphere speed (m/s)", |v| {
        sequential(v / view.speed_max_mps)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_bus::Sphere;

    fn at(x: f32, y: f32) -> Sphere {
        Sphere {
            position_m: [x, y, 0.01],
            radius_m: 0.003,
            speed_mps: 0.5,
        }
    }

    #[test]
    fn the_plane_cuts_only_spheres_it_meets_with_their_cut_radius() {
        let frame = SceneFrame {
            spheres: vec![
                at(0.0, 0.03),
                at(0.01, 0.032),
                at(0.02, 0.0335),
                at(0.03, 0.04),
            ],
            ..SceneFrame::default()
        };
        let cut = cut_circles(&frame, 0.03);
        assert_eq!(cut.len(), 2, "{cut:?}");
        assert!(
            (cut[0].2 - 0.003).abs() < 1e-9,
            "through the centre: the full radius"
        );
        // 2 mm off the plane: sqrt(3² − 2²) mm.
        assert!((cut[1].2 - (9e-6f64 - 4e-6).sqrt()).abs() < 1e-6, "{cut:?}");
    }

    #[test]
    fn the_colour_scale_runs_from_dark_to_bright_and_clamps() {
        let lum = |c: RGBColor| u32::from(c.0) + u32::from(c.1) + u32::from(c.2);
        assert!(lum(sequential(0.0)) < lum(sequential(0.5)));
        assert!(lum(sequential(0.5)) < lum(sequential(1.0)));
        assert_eq!(sequential(-1.0), sequential(0.0));
        assert_eq!(sequential(7.0), sequential(1.0));
        assert_eq!(sequential(f64::NAN), sequential(0.0));
    }
}
