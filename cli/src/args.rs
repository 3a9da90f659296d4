//! Arguments shared by every process binary, and their common start-up.

use clap::Args;
use granhop_config::{ConfigError, RunConfig};
use std::path::PathBuf;
use std::process::ExitCode;

/// The arguments every process takes.
#[derive(Args, Clone, Debug)]
pub struct ProcessArgs {
    /// Run configuration (TOML).
    #[arg(long)]
    pub config: PathBuf,
    /// Run id: names the bus services `granhop/<run-id>/<topic>`.
    #[arg(long)]
    pub run_id: String,
    /// Override a config value, e.g. `--set hop.impact_velocity_mps=-1` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
}

/// Exit code for a refused configuration.
pub const EXIT_CONFIG: u8 = 2;

/// Starts logging to stderr (filter from `RUST_LOG`, default `info`), quiets
/// iceoryx2's own logger to errors only.
pub fn init_logging(process: &str) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_target(false)
        .try_init();
    granhop_bus::iceoryx::quiet_logging();
    tracing::debug!(process, "started");
}

/// Loads the config, printing a refusal and giving exit code 2 on error.
pub fn load_config(args: &ProcessArgs) -> Result<RunConfig, ExitCode> {
    granhop_config::load(&args.config, &args.overrides).map_err(|e: ConfigError| {
        eprintln!("error: {e}");
        ExitCode::from(EXIT_CONFIG)
    })
}

/// Runs a process body, turning its error into exit code 1 with a message.
pub fn exit_with(process: &str, result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {process}: {e:#}");
            ExitCode::FAILURE
        }
    }
}
