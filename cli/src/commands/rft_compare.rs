//! `granhop rft-compare`: an RFT model against a finished DEM intrusion
//! ([`granhop_lab::rft_compare`]).

use std::path::PathBuf;
use std::process::ExitCode;

/// `granhop rft-compare`'s arguments.
#[derive(clap::Args, Debug)]
pub struct RftCompareArgs {
    /// The output folder of a `granhop intrude` run (its summary.json and forces.csv).
    run: PathBuf,
    /// RFT coefficient file, e.g. configs/thesis_rft_order2.toml or a fit-rft output.
    #[arg(long)]
    rft: PathBuf,
}

impl RftCompareArgs {
    /// Runs `granhop rft-compare`.
    pub fn run(self) -> anyhow::Result<ExitCode> {
        granhop_lab::rft_compare::rft_compare(&self.run, &self.rft).map(|()| ExitCode::SUCCESS)
    }
}
