//! `granhop calibrate`: the planner's ground fitted to the run's DEM bed
//! ([`granhop_lab::calibrate`]).

use super::place::DemPlace;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop calibrate`'s arguments.
#[derive(clap::Args, Debug)]
pub struct CalibrateArgs {
    /// Run configuration (TOML) with a DEM bed, e.g. configs/demo.toml.
    config: PathBuf,
    #[command(flatten)]
    place: DemPlace,
    /// Override a config value, e.g. `--set calibration.bed_seed=2`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl CalibrateArgs {
    /// Runs `granhop calibrate`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let out_dir = self.place.out.clone();
        let (_, bed_cache) = self.place.resolve(&self.config, "calibrate");
        let request = granhop_lab::calibrate::CalibrateRequest {
            config: self.config,
            overrides: self.overrides,
            out_dir,
            bed_cache,
        };
        granhop_lab::calibrate::calibrate(&request).map(|()| ExitCode::SUCCESS)
    }
}
