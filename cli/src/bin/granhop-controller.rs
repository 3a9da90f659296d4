//! The controller process: sees state, sends motor commands.

use clap::Parser;
use granhop::args::{exit_with, init_logging, load_config, ProcessArgs};
use granhop_bus::iceoryx::Iceoryx;
use std::process::ExitCode;

#[derive(Parser)]
#[command(about = "granhop controller: FF / FF+PD stance control, flight PD")]
struct Cli {
    #[command(flatten)]
    process: ProcessArgs,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging("controller");
    let cfg = match load_config(&cli.process) {
        Ok(c) => c,
        Err(code) => return code,
    };
    exit_with(
        "controller",
        Iceoryx::new(&cli.process.run_id)
            .map_err(Into::into)
            .and_then(|bus| granhop_controller::process::run(&bus, &cfg)),
    )
}
