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
            return on_pool_worker(|| process.run());
        }
        other => other,
    };
    granhop::args::init_logging("granhop");
    let result = on_pool_worker(|| command.run());
    result.unwrap_or_else(|e| {
        eprintln!("error: {e:#}");
        let config_error = e.downcast_ref::<granhop_config::ConfigError>().is_some();
        ExitCode::from(if config_error { EXIT_CONFIG } else { 1 })
    })
}

/// Runs `work` on a thread of a rayon pool of the usual size
/// (`RAYON_NUM_THREADS`, else one a CPU), with the main thread's stack.
///
/// The DEM's step is a parallel region a step. Started from a thread outside
/// the pool, each region hands its work to a sleeping worker and sleeps until
/// the pool is done, two wake-ups a step that a virtual machine is slow to
/// give (tens to hundreds of µs in a step of a few ms); from a worker it
/// starts at once and the calling thread takes its share.
fn on_pool_worker<R: Send>(work: impl FnOnce() -> R + Send) -> R {
    const MAIN_STACK_BYTES: usize = 8 << 20;
    match rayon::ThreadPoolBuilder::new()
        .stack_size(MAIN_STACK_BYTES)
        .build()
    {
        Ok(pool) => pool.install(work),
        // No threads to be had: the work runs here, on rayon's global pool.
        Err(_) => work(),
    }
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
