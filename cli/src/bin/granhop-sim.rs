//! The sim process: the world, in lockstep with the controller.

use clap::Parser;
use granhop::args::{exit_with, init_logging, load_config, ProcessArgs};
use granhop_bus::iceoryx::Iceoryx;
use granhop_sim::process::{run, Peers};
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "granhop world: the monopod on RFT ground")]
struct Cli {
    #[command(flatten)]
    process: ProcessArgs,
    /// Also wait for a recorder before tick 0.
    #[arg(long)]
    wait_for_recorder: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging("sim");
    let cfg = match load_config(&cli.process) {
        Ok(c) => c,
        Err(code) => return code,
    };
    exit_with(
        "sim",
        Iceoryx::new(&cli.process.run_id)
            .map_err(Into::into)
            .and_then(|bus| {
                let outcome = run(
                    &bus,
                    &cfg,
                    Peers {
                        recorder: cli.wait_for_recorder,
                    },
                )?;
                tracing::info!(
                    ticks = outcome.ticks,
                    status = outcome.run_status,
                    "sim done"
                );
                Ok(())
            }),
    )
}
