//! The recorder process: every topic into one MCAP file.

use clap::Parser;
use granhop::args::{run_process, ProcessArgs};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "granhop recorder: writes every topic to MCAP")]
struct Cli {
    #[command(flatten)]
    process: ProcessArgs,
    /// Output MCAP file.
    #[arg(long)]
    out: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let run_id = cli.process.run_id.clone();
    run_process("recorder", &cli.process, |bus, cfg| {
        let resolved = toml::to_string(cfg)?;
        let summary = granhop_recorder::process::run(bus, cfg, &resolved, &run_id, &cli.out)?;
        tracing::info!(path = %summary.path.display(), total = summary.counts.total(), "recording closed");
        Ok(())
    })
}
