//! `granhop render`: pictures and videos of a recording's particle frames
//! ([`granhop_report::render`]).

use granhop_report::render::render;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop render`'s arguments.
#[derive(clap::Args, Clone, Debug)]
pub struct RenderArgs {
    /// The recording (`run.mcap` of a run with `frames.rate_hz` > 0).
    mcap: PathBuf,
    /// Sim time of the picture, s (the nearest frame is drawn).
    #[arg(long, requires = "out")]
    at: Option<f64>,
    /// The picture (PNG).
    #[arg(long, value_name = "PATH.png", requires = "at")]
    out: Option<PathBuf>,
    /// A video of every frame (MP4, H.264; needs ffmpeg on the PATH).
    #[arg(long, value_name = "PATH.mp4")]
    video: Option<PathBuf>,
    /// Video frames per second (the default, 25, shows 100 Hz frames at quarter speed).
    #[arg(long, default_value_t = 25)]
    fps: u32,
    /// Speed at the top of the colour scale, m/s (default: the 99th
    /// percentile of the drawn frames' sphere speeds).
    #[arg(long)]
    speed_max: Option<f64>,
}

impl RenderArgs {
    /// Runs `granhop render`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        // clap makes --at and --out come together.
        let picture = self.at.zip(self.out.as_deref());
        let video = self.video.as_deref().map(|v| (v, self.fps));
        render(&self.mcap, picture, video, self.speed_max).map(|()| ExitCode::SUCCESS)
    }
}
