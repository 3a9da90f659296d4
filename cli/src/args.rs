//! Arguments shared by every process binary, and their common start-up.

use crate::transport_args::TransportArgs;
use clap::Args;
use granhop_config::{ConfigError, RunConfig};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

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
    /// The bus to use.
    #[command(flatten)]
    pub transport: TransportArgs,
}

/// Exit code for a refused configuration.
pub const EXIT_CONFIG: u8 = 2;

/// Exit code of a process that ran as it should while the run it served ended
/// failed (the sim, when the robot's run failed: a silent controller, a stroke
/// end stop, a stop request); why is in its last state and its error line.
pub const EXIT_RUN_FAILED: u8 = 3;

/// The error a process body returns when the run it served ended failed
/// (exit code [`EXIT_RUN_FAILED`]).
#[derive(Debug)]
pub struct RunFailed {
    /// The failure's name (`granhop_bus::failure::name`).
    pub failure: &'static str,
}

impl std::fmt::Display for RunFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the run failed: {}", self.failure)
    }
}

impl std::error::Error for RunFailed {}

/// Starts logging to stderr (filter from `RUST_LOG`, default `info`), quiets
/// iceoryx2's own logger to errors only. Colour only when stderr is a terminal
/// and `NO_COLOR` is unset or empty (<https://no-color.org>).
pub fn init_logging(process: &str) {
    use std::io::IsTerminal;
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(colour_wanted(
            std::io::stderr().is_terminal(),
            std::env::var_os("NO_COLOR").as_deref(),
        ))
        .with_target(false)
        // A log line that cannot be written (a launcher that died closed the
        // pipe) is dropped, not reported on that same stderr.
        .log_internal_errors(false)
        .try_init();
    granhop_bus::iceoryx::quiet_logging();
    tracing::debug!(process, "started");
}

/// Whether log lines carry ANSI colour: on a terminal, unless `NO_COLOR` is
/// set to a non-empty value.
fn colour_wanted(terminal: bool, no_color: Option<&std::ffi::OsStr>) -> bool {
    terminal && no_color.is_none_or(|v| v.is_empty())
}

/// Writes `line` to stderr, ignoring a closed stderr (see
/// [`crate::launcher_watch::make_stderr_harmless`]).
fn say(line: &str) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Loads the config, printing a refusal and giving exit code 2 on error.
fn load_config(args: &ProcessArgs) -> Result<RunConfig, ExitCode> {
    granhop_config::load(&args.config, &args.overrides).map_err(|e: ConfigError| {
        say(&format!("error: {e}"));
        ExitCode::from(EXIT_CONFIG)
    })
}

/// Runs a process body, turning its error into exit code 1 with a message.
fn exit_with(process: &str, result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            say(&format!("error: {process}: {e:#}"));
            if e.downcast_ref::<RunFailed>().is_some() {
                ExitCode::from(EXIT_RUN_FAILED)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

/// Lockstep: how long a publisher waits for a subscriber whose buffer is full
/// (a recorder starved of CPU) before it skips it as stalled
/// (`granhop_bus::slow_subscribers`). In real time nothing waits.
pub const LOCKSTEP_SUBSCRIBER_WAIT: Duration = Duration::from_millis(50);

/// The whole life of a process binary: logging, config (exit 2 if refused), the
/// chosen bus on the run id, then `body`; its error becomes exit code 1.
pub fn run_process(
    name: &str,
    args: &ProcessArgs,
    body: impl FnOnce(&granhop_bus::AnyBus, &RunConfig) -> anyhow::Result<()>,
) -> ExitCode {
    init_logging(name);
    crate::launcher_watch::end_with_launcher();
    let cfg = match load_config(args) {
        Ok(c) => c,
        Err(code) => return code,
    };
    crate::realtime_os::apply(name, &cfg.timing);
    let lockstep = cfg.timing.mode == granhop_config::ClockMode::Lockstep;
    exit_with(
        name,
        args.transport
            .open(&args.run_id)
            .map(|bus| {
                if lockstep {
                    bus.waiting_for_slow_subscribers(LOCKSTEP_SUBSCRIBER_WAIT)
                } else {
                    bus
                }
            })
            .map_err(Into::into)
            .and_then(|bus| body(&bus, &cfg)),
    )
}

#[cfg(test)]
mod tests {
    use super::colour_wanted;
    use std::ffi::OsStr;

    #[test]
    fn colour_only_on_a_terminal_without_no_color() {
        assert!(colour_wanted(true, None));
        assert!(colour_wanted(true, Some(OsStr::new(""))));
        assert!(!colour_wanted(true, Some(OsStr::new("1"))));
        assert!(!colour_wanted(false, None));
        assert!(!colour_wanted(false, Some(OsStr::new(""))));
    }
}
