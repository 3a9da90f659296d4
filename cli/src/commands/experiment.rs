//! `granhop experiment`: the hop grid of thesis Chapter 4
//! ([`granhop_lab::experiment`]).

use super::exit_code;
use super::place::DemPlace;
use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop experiment`'s arguments.
#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// Experiment configuration (TOML), e.g. configs/experiment_chapter4.toml.
    config: PathBuf,
    #[command(flatten)]
    place: DemPlace,
    /// Override an experiment value, e.g. `--set workers=2` or `--set seeds=[1]`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    overrides: Vec<String>,
}

impl ExperimentArgs {
    /// Runs `granhop experiment`; fails when a trial failed.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        let (out_dir, bed_cache) = self.place.resolve(&self.config, "experiment");
        let request = granhop_lab::experiment::ExperimentRequest {
            out_dir,
            bed_cache,
            config: self.config,
            overrides: self.overrides,
        };
        granhop_lab::experiment::experiment(&request).map(exit_code)
    }
}
