//! `granhop`: run a hopping experiment as separate processes, plan, benchmark.

use clap::Parser;
use granhop::args::EXIT_CONFIG;
use granhop::commands::Cmd;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "granhop",
    version,
    about = "A hopping monopod on simulated granular ground"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

fn main() -> ExitCode {
    // Output piped into `head` and closed early ends the process quietly, as
    // for any Unix tool, rather than panicking in `println!`.
    // SAFETY: called first, before any thread exists; SIG_DFL is always valid.
    #[allow(unsafe_code)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let command = match cli.command {
        Cmd::Process(process) => {
            granhop::launcher_watch::make_stderr_harmless();
            return process.run();
        }
        other => other,
    };
    granhop::args::init_logging("granhop");
    let result = command.run();
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        let config_error = e.downcast_ref::<granhop_config::ConfigError>().is_some();
        ExitCode::from(if config_error { EXIT_CONFIG } else { 1 })
    })
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    #[test]
    fn every_subcommand_has_consistent_arguments() {
        Cli::command().debug_assert();
    }
}
