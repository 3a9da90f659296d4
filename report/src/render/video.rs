//! `granhop render --video`: every frame drawn as a PNG into a temporary
//! folder (one view for all, so they line up), then encoded by ffmpeg
//! (H.264, yuv420p: plays in browsers and players).

use super::section::draw_png;
use super::Bounds;
use crate::progress::Progress;
use anyhow::{bail, Context};
use granhop_recorder::scene_reader::for_each_frame;
use std::path::Path;
use std::process::Command;

/// Renders every frame of `mcap` into the video `out` at `fps`.
pub fn render_video(
    mcap: &Path,
    out: &Path,
    fps: u32,
    speed_max: Option<f64>,
) -> anyhow::Result<()> {
    if fps == 0 {
        bail!("--fps 0: must be at least 1");
    }
    let ffmpeg_found = Command::new("ffmpeg").arg("-version").output().is_ok();
    if !ffmpeg_found {
        bail!("--video needs ffmpeg on the PATH (Debian: apt-get install ffmpeg)");
    }
    // First pass: one view for every frame.
    let mut bounds = Bounds::default();
    let mut frames = 0usize;
    for_each_frame(mcap, |frame| {
        bounds.take(&frame);
        frames += 1;
        Ok(true)
    })
    .with_context(|| format!("reading frames of {}", mcap.display()))?;
    if frames == 0 {
        bail!(
            "{} has no particle frames (record with frames.rate_hz > 0)",
            mcap.display()
        );
    }
    let view = bounds.view(speed_max);
    let dir = tempfile::tempdir().context("making a folder for the video's frames")?;
    let mut bar = Progress::new("rendering");
    let mut drawn = 0usize;
    let mut failure = None;
    for_each_frame(mcap, |frame| {
        let png = dir.path().join(format!("frame_{drawn:06}.png"));
        if let Err(e) = draw_png(&frame, &view, &png) {
            failure = Some(e);
            return Ok(false);
        }
        drawn += 1;
        bar.update(
            drawn as f64 / frames as f64,
            format!("frame {drawn} of {frames}"),
        );
        Ok(true)
    })?;
    bar.finish();
    if let Some(e) = failure {
        bail!("drawing frame {drawn}: {e}");
    }
    super::write_whole(out, |part| {
        let status = Command::new("ffmpeg")
            .args(["-nostdin", "-y", "-loglevel", "error"])
            .args(["-framerate", &fps.to_string(), "-i"])
            .arg(dir.path().join("frame_%06d.png"))
            .args(["-c:v", "libx264", "-pix_fmt", "yuv420p"])
            .arg(part)
            .status()
            .context("running ffmpeg")?;
        if !status.success() {
            bail!("ffmpeg failed ({status}) encoding {}", out.display());
        }
        Ok(())
    })?;
    println!(
        "{}: {drawn} frames at {fps} fps ({:.1} s)",
        out.display(),
        drawn as f64 / f64::from(fps)
    );
    Ok(())
}
