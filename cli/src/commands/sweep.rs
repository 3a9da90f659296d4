//! `granhop sweep`: the (β, γ) × seed grid of intrusions ([`granhop_lab::sweep`]).

use super::exit_code;
use super::place::DemPlace;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop sweep`'s arguments.
#[derive(clap::Args, Debug)]
pub struct SweepArgs {
    /// Sweep configuration (TOML), e.g. configs/sweep_chapter3.toml.
    config: PathBuf,
    #[command(flatten)]
    place: DemPlace,
    /// Override a sweep value, e.g. `--set workers=2` or `--set seeds=[1]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl SweepArgs {
    /// Runs `granhop sweep`; fails when a trial failed.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let (out_dir, bed_cache) = self.place.resolve(&self.config, "sweep");
        let request = granhop_lab::sweep::SweepRequest {
            out_dir,
            bed_cache,
            config: self.config,
            overrides: self.overrides,
        };
        granhop_lab::sweep::sweep(&request).map(exit_code)
    }
}
