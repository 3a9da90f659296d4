//! The four processes as subcommands of the `granhop` binary
//! (`granhop sim|planner|controller|recorder`): `granhop run` starts each as a
//! separate OS process of the same executable, and each can be run on its own.

use crate::args::{run_process, ProcessArgs};
use clap::Subcommand;
use granhop_recorder::live::LiveAddress;
use granhop_sim::process::Peers;
use std::path::PathBuf;
use std::process::ExitCode;

/// A process of a run.
#[derive(Subcommand, Debug)]
pub enum Process {
    /// The world: the monopod on RFT ground, in lockstep with the controller.
    Sim {
        /// Arguments shared by every process.
        #[command(flatten)]
        process: ProcessArgs,
        /// Also wait for a recorder before tick 0.
        #[arg(long)]
        wait_for_recorder: bool,
    },
    /// The planner: answers plan requests with stance plans.
    Planner {
        /// Arguments shared by every process.
        #[command(flatten)]
        process: ProcessArgs,
    },
    /// The controller: sees state and plans, sends motor commands.
    Controller {
        /// Arguments shared by every process.
        #[command(flatten)]
        process: ProcessArgs,
    },
    /// The recorder: every topic into one MCAP file.
    Recorder {
        /// Arguments shared by every process.
        #[command(flatten)]
        process: ProcessArgs,
        /// Output MCAP file.
        #[arg(long)]
        out: PathBuf,
        /// Also serve every recorded topic over the Foxglove WebSocket protocol on this port.
        #[arg(long)]
        live_port: Option<u16>,
        /// The address the live view binds.
        #[arg(long, default_value = granhop_recorder::live::DEFAULT_LIVE_HOST)]
        live_host: String,
    },
}

impl Process {
    /// Runs the process to its end.
    pub fn run(self) -> ExitCode {
        match self {
            Process::Sim {
                process,
                wait_for_recorder,
            } => run_process("sim", &process, |bus, cfg| {
                let peers = Peers {
                    recorder: wait_for_recorder,
                };
                let outcome = granhop_sim::process::run(bus, cfg, peers)?;
                tracing::info!(
                    ticks = outcome.ticks,
                    status = outcome.run_status,
                    "sim done"
                );
                if outcome.run_status == granhop_bus::run_status::FAILED {
                    return Err(crate::args::RunFailed {
                        failure: granhop_bus::failure::name(outcome.failure),
                    }
                    .into());
                }
                Ok(())
            }),
            Process::Planner { process } => {
                run_process("planner", &process, granhop_planner::process::run)
            }
            Process::Controller { process } => {
                run_process("controller", &process, granhop_controller::process::run)
            }
            Process::Recorder {
                process,
                out,
                live_port,
                live_host,
            } => {
                let run_id = process.run_id.clone();
                let live = live_port.map(|port| LiveAddress {
                    host: live_host,
                    port,
                });
                run_process("recorder", &process, |bus, cfg| {
                    let resolved = toml::to_string(cfg)?;
                    let summary = granhop_recorder::process::run(
                        bus,
                        cfg,
                        &resolved,
                        &run_id,
                        &out,
                        live.as_ref(),
                    )?;
                    tracing::info!(path = %summary.path.display(), total = summary.counts.total(), "recording closed");
                    Ok(())
                })
            }
        }
    }
}
