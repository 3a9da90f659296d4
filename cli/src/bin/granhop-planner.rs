//! The planner process: answers plan requests.

use clap::Parser;
use granhop::args::{run_process, ProcessArgs};
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "granhop planner: stance trajectory optimisation")]
struct Cli {
    #[command(flatten)]
    process: ProcessArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    run_process("planner", &cli.process, granhop_planner::process::run)
}
