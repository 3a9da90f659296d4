//! `granhop render <run.mcap>`: pictures of a recorded run without Foxglove.
//! `--at T --out frame.png` draws the frame nearest sim time T as a side
//! section of the bed ([`section`]); `--video hop.mp4` draws every frame and
//! has ffmpeg encode them ([`video`]).

pub mod section;
pub mod video;

use anyhow::{bail, Context};
use granhop_recorder::scene_reader::{for_each_frame, SceneFrame};
use section::View;
use std::path::Path;

/// Draws from the recording `mcap`: with `picture = (t, out)` the frame
/// nearest sim time `t` (s) as a PNG at `out`, with `video = (out, fps)` every
/// frame as an MP4; `speed_max` (m/s) tops the colour scale (default: the
/// 99th percentile of the drawn frames' sphere speeds).
pub fn render(
    mcap: &Path,
    picture: Option<(f64, &Path)>,
    video: Option<(&Path, u32)>,
    speed_max: Option<f64>,
) -> anyhow::Result<()> {
    if picture.is_none() && video.is_none() {
        bail!("nothing to render: give --at T --out PATH.png, or --video PATH.mp4");
    }
    if let Some(max) = speed_max {
        if !(max.is_finite() && max > 0.0) {
            bail!("--speed-max {max}: must be a finite speed > 0 (m/s)");
        }
    }
    if let Some((at, out)) = picture {
        if !at.is_finite() {
            bail!("--at {at}: must be a finite sim time in s");
        }
        let frame = nearest_frame(mcap, at)?;
        let view = view_of(std::slice::from_ref(&frame), speed_max);
        write_whole(out, |part| {
            section::draw_png(&frame, &view, part).map_err(anyhow::Error::msg)
        })?;
        println!(
            "{}: frame at t = {:.4} s, {} spheres",
            out.display(),
            frame.sim_time_ns as f64 * 1e-9,
            frame.spheres.len()
        );
    }
    if let Some((out, fps)) = video {
        video::render_video(mcap, out, fps, speed_max)?;
    }
    Ok(())
}

/// Has `write` make the file `out` under a temporary name beside it (same
/// extension: it picks the format) and moves it into place only once it is
/// complete, so a failure leaves no half-written picture or video.
pub fn write_whole(
    out: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let dir = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let suffix = out
        .extension()
        .map(|e| format!(".{}", e.to_string_lossy()))
        .unwrap_or_default();
    let part = tempfile::Builder::new()
        .prefix(".granhop-render-")
        .suffix(&suffix)
        .tempfile_in(dir)
        .with_context(|| format!("cannot write into {}", dir.display()))?;
    write(part.path())?;
    part.persist(out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    Ok(())
}

/// The frame of the recording nearest sim time `at_s`.
pub fn nearest_frame(mcap: &Path, at_s: f64) -> anyhow::Result<SceneFrame> {
    let target_ns = (at_s.max(0.0) * 1e9).round() as u64;
    let mut best: Option<SceneFrame> = None;
    for_each_frame(mcap, |frame| {
        let closer = best.as_ref().is_none_or(|b| {
            frame.sim_time_ns.abs_diff(target_ns) < b.sim_time_ns.abs_diff(target_ns)
        });
        let past = frame.sim_time_ns > target_ns;
        if closer {
            best = Some(frame);
        }
        // Frames come in time order: once past the target, none is nearer.
        Ok(!past)
    })
    .with_context(|| format!("reading frames of {}", mcap.display()))?;
    best.with_context(|| {
        format!(
            "{} has no particle frames (record with frames.rate_hz > 0)",
            mcap.display()
        )
    })
}

/// Bounds of what `frames` show.
#[derive(Clone, Debug, Default)]
pub struct Bounds {
    x: (f64, f64),
    z: (f64, f64),
    surface_z_m: f64,
    speeds: Vec<f64>,
    any: bool,
}

impl Bounds {
    /// Widens the bounds to take in `frame`.
    pub fn take(&mut self, frame: &SceneFrame) {
        let [fx, _, fz] = frame.foot_center_m;
        let [fw, _, ft] = frame.foot_size_m;
        let mut x = (fx - fw, fx + fw);
        let mut z = (fz - ft / 2.0, frame.body_center_m[2] + fw / 4.0);
        for s in &frame.spheres {
            let r = f64::from(s.radius_m);
            let [sx, _, sz] = s.position_m.map(f64::from);
            x = (x.0.min(sx - r), x.1.max(sx + r));
            z = (z.0.min(sz - r), z.1.max(sz + r));
            self.speeds.push(f64::from(s.speed_mps));
        }
        if self.any {
            x = (x.0.min(self.x.0), x.1.max(self.x.1));
            z = (z.0.min(self.z.0), z.1.max(self.z.1));
        } else {
            self.surface_z_m = frame.surface_z_m;
        }
        (self.x, self.z, self.any) = (x, z, true);
    }

    /// The view: these bounds padded by 5 mm, the colour scale to `speed_max`
    /// or else the 99th percentile speed.
    pub fn view(mut self, speed_max: Option<f64>) -> View {
        let pad = 0.005;
        self.speeds.retain(|v| v.is_finite());
        self.speeds.sort_by(f64::total_cmp);
        let percentile = self
            .speeds
            .get(self.speeds.len() * 99 / 100)
            .copied()
            .unwrap_or(0.0);
        View {
            x_m: self.x.0 - pad..self.x.1 + pad,
            z_m: self.z.0 - pad..self.z.1 + pad,
            speed_max_mps: speed_max.unwrap_or(percentile.max(1e-3)),
            surface_z_m: self.surface_z_m,
        }
    }
}

/// The view of `frames`.
pub fn view_of(frames: &[SceneFrame], speed_max: Option<f64>) -> View {
    let mut bounds = Bounds::default();
    for f in frames {
        bounds.take(f);
    }
    bounds.view(speed_max)
}
