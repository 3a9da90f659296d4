//! The `--transport` choice every bus-using command shares, with the Zenoh
//! session settings (`--zenoh-*`).

use clap::{Args, ValueEnum};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::zenoh_config::ZenohSettings;
use granhop_bus::{AnyBus, BusError};
use std::path::PathBuf;

/// Which bus a process uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum TransportKind {
    /// iceoryx2 shared memory: processes on this machine.
    #[default]
    Iceoryx,
    /// Zenoh: processes on other machines (TCP or TLS).
    Zenoh,
}

/// How to open the Zenoh session.
#[derive(Args, Clone, Debug, Default)]
pub struct ZenohArgs {
    /// Zenoh JSON5 config file (TLS, `transport.auth`, `access_control`; see
    /// docs/REMOTE.md); the other `--zenoh-*` options override it.
    #[arg(long = "zenoh-config", value_name = "FILE.json5")]
    pub zenoh_config: Option<PathBuf>,
    /// Zenoh mode (default: the file's, or `peer`).
    #[arg(long = "zenoh-mode", value_parser = ["peer", "client", "router"])]
    pub zenoh_mode: Option<String>,
    /// Endpoint to listen on, e.g. `tcp/0.0.0.0:7447` (repeatable).
    #[arg(long = "zenoh-listen", value_name = "ENDPOINT")]
    pub zenoh_listen: Vec<String>,
    /// Endpoint to connect to, e.g. `tls/10.0.0.1:7447` (repeatable).
    #[arg(long = "zenoh-connect", value_name = "ENDPOINT")]
    pub zenoh_connect: Vec<String>,
    /// Also find peers by UDP multicast scouting (off: only explicit endpoints).
    #[arg(long = "zenoh-multicast-scouting")]
    pub zenoh_multicast_scouting: bool,
}

impl ZenohArgs {
    /// The session settings.
    pub fn settings(&self) -> ZenohSettings {
        ZenohSettings {
            config_file: self.zenoh_config.clone(),
            mode: self.zenoh_mode.clone(),
            listen: self.zenoh_listen.clone(),
            connect: self.zenoh_connect.clone(),
            multicast_scouting: self.zenoh_multicast_scouting,
        }
    }

    /// Opens the Zenoh session for `run_id`.
    pub fn open(&self, run_id: &str) -> Result<Zenoh, BusError> {
        Zenoh::open(run_id, self.settings().to_config()?)
    }
}

/// The bus a process uses, and how to reach it.
#[derive(Args, Clone, Debug, Default)]
pub struct TransportArgs {
    /// Bus: `iceoryx` (shared memory, this machine) or `zenoh` (network).
    #[arg(long, value_enum, default_value_t = TransportKind::Iceoryx)]
    pub transport: TransportKind,
    /// Zenoh session settings (with `--transport zenoh`).
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

impl TransportArgs {
    /// Opens the chosen bus for `run_id`.
    pub fn open(&self, run_id: &str) -> Result<AnyBus, BusError> {
        Ok(match self.transport {
            TransportKind::Iceoryx => AnyBus::Iceoryx(Iceoryx::new(run_id)?),
            TransportKind::Zenoh => AnyBus::Zenoh(self.zenoh.open(run_id)?),
        })
    }
}
