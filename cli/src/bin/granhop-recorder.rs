//! The recorder process: every topic into one MCAP file.

use clap::Parser;
use granhop::args::{exit_with, init_logging, load_config, ProcessArgs};
use granhop_bus::iceoryx::Iceoryx;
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
    init_logging("recorder");
    let cfg = match load_config(&cli.process) {
        Ok(c) => c,
        Err(code) => return code,
    };
    let resolved = toml::to_string(&cfg).unwrap_or_default();
    exit_with(
        "recorder",
        Iceoryx::new(&cli.process.run_id).map_err(Into::into).and_then(|bus| {
            let summary = granhop_recorder::process::run(&bus, &cfg, &resolved, &cli.process.run_id, &cli.out)?;
            tracing::info!(path = %summary.path.display(), total = summary.counts.total(), "recording closed");
            Ok(())
        }),
    )
}
