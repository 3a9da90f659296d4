//! `granhop run --live [--port N] [--live-host H]`: the recorder serves the
//! run over the Foxglove WebSocket protocol while it goes on.

use clap::Args;
use granhop_recorder::live::LiveAddress;

/// Foxglove's default WebSocket port.
pub const DEFAULT_LIVE_PORT: u16 = 8765;

/// The live-view arguments of `granhop run`.
#[derive(Args, Clone, Debug)]
pub struct LiveArgs {
    /// Serve the run live over the Foxglove WebSocket protocol (open
    /// `ws://HOST:PORT` in Foxglove: Open connection → Foxglove WebSocket).
    #[arg(long)]
    pub live: bool,
    /// The live view's TCP port.
    #[arg(long, default_value_t = DEFAULT_LIVE_PORT, requires = "live")]
    pub port: u16,
    /// The address the live view binds (0.0.0.0: every interface, for a
    /// viewer on another machine).
    #[arg(long, default_value = granhop_recorder::live::DEFAULT_LIVE_HOST, requires = "live")]
    pub live_host: String,
}

impl LiveArgs {
    /// Where to serve, if asked to.
    pub fn address(&self) -> Option<LiveAddress> {
        self.live.then(|| LiveAddress {
            host: self.live_host.clone(),
            port: self.port,
        })
    }
}
