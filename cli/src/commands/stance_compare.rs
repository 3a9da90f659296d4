//! `granhop stance-compare`: a DEM run's first stance against the RFT spring
//! ([`granhop_lab::stance_compare`]).

use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop stance-compare`'s arguments.
#[derive(clap::Args, Debug)]
pub struct StanceCompareArgs {
    /// The output folder of a `granhop run` on DEM ground (its run.mcap).
    run: PathBuf,
}

impl StanceCompareArgs {
    /// Runs `granhop stance-compare`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        granhop_lab::stance_compare::stance_compare(&self.run).map(|()| ExitCode::SUCCESS)
    }
}
