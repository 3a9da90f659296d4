//! The sim process: the world, in lockstep with the controller.

use clap::Parser;
use granhop::args::{run_process, ProcessArgs};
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
    let peers = Peers {
        recorder: cli.wait_for_recorder,
    };
    run_process("sim", &cli.process, |bus, cfg| {
        let outcome = run(bus, cfg, peers)?;
        tracing::info!(
            ticks = outcome.ticks,
            status = outcome.run_status,
            "sim done"
        );
        Ok(())
    })
}
