//! The controller process: sees state, sends motor commands.

use clap::Parser;
use granhop::args::{run_process, ProcessArgs};
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "granhop controller: FF / FF+PD stance control, flight PD")]
struct Cli {
    #[command(flatten)]
    process: ProcessArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    run_process("controller", &cli.process, granhop_controller::process::run)
}
