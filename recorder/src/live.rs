//! The live view: the recorder serves what it records over the Foxglove
//! WebSocket protocol (the `foxglove` crate's server), so Foxglove can watch a
//! run as it goes. Each message is sent as the same bytes the recording gets.
//! A slow or absent viewer never holds up the recorder: the server queues a
//! bounded backlog per client and drops beyond it.

use crate::com::{com_schema, COM_CHANNEL, COM_TYPE};
use crate::layout::{channel_topic, json_schema, type_name, MESSAGE_ENCODING, SCHEMA_ENCODING};
use crate::scene::{scene_encoding, scene_schemas, SceneMessages};
use foxglove::{
    Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use granhop_bus::Topic;
use std::collections::HashMap;
use std::sync::Arc;

/// The live view's default address: this machine only.
pub const DEFAULT_LIVE_HOST: &str = "127.0.0.1";

/// Where the live view listens.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LiveAddress {
    /// Host or IP address to bind (`127.0.0.1`: this machine only).
    pub host: String,
    /// TCP port (0: any free one).
    pub port: u16,
}

/// A running live view.
pub struct LiveView {
    /// Owns the channels (they close when their context goes).
    _context: Arc<Context>,
    server: Option<WebSocketServerHandle>,
    channels: HashMap<&'static str, Arc<RawChannel>>,
    topics: HashMap<Topic, Arc<RawChannel>>,
    com: Arc<RawChannel>,
}

/// Why the live view could not start.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// A channel could not be made.
    #[error("live view: cannot make channel {channel}: {detail}")]
    Channel {
        /// The channel.
        channel: String,
        /// Foxglove's error.
        detail: String,
    },
    /// The server could not listen.
    #[error("live view: cannot listen on {host}:{port}: {detail}")]
    Listen {
        /// The host.
        host: String,
        /// The port.
        port: u16,
        /// Foxglove's error.
        detail: String,
    },
}

impl LiveView {
    /// Starts the server on `address` with a channel per bus topic and, if
    /// `frames`, the scene channels.
    pub fn start(address: &LiveAddress, run_id: &str, frames: bool) -> Result<Self, LiveError> {
        let context = Context::new();
        let channel = |topic: &str, encoding: &str, schema: Schema| {
            context
                .channel_builder(topic)
                .message_encoding(encoding)
                .schema(schema)
                .build_raw()
                .map_err(|e| LiveError::Channel {
                    channel: topic.to_owned(),
                    detail: e.to_string(),
                })
        };
        let mut topics = HashMap::new();
        for topic in Topic::ALL {
            let schema = Schema::new(
                type_name(topic),
                SCHEMA_ENCODING,
                json_schema(topic).to_string().into_bytes(),
            );
            topics.insert(
                topic,
                channel(&channel_topic(topic), MESSAGE_ENCODING, schema)?,
            );
        }
        let com_schema = Schema::new(
            COM_TYPE,
            SCHEMA_ENCODING,
            com_schema().to_string().into_bytes(),
        );
        let com = channel(COM_CHANNEL, MESSAGE_ENCODING, com_schema)?;
        let mut channels = HashMap::new();
        if frames {
            for (name, schema) in scene_schemas() {
                channels.insert(name, channel(name, &scene_encoding(), schema)?);
            }
        }
        let listen_error = |detail: String| LiveError::Listen {
            host: address.host.clone(),
            port: address.port,
            detail,
        };
        let server = WebSocketServer::new()
            .name(format!("granhop {run_id}"))
            .bind(address.host.clone(), address.port)
            .context(&context)
            .start_blocking()
            .map_err(|e| listen_error(e.to_string()))?;
        Ok(Self {
            _context: context,
            server: Some(server),
            channels,
            topics,
            com,
        })
    }

    /// The port the server listens on.
    pub fn port(&self) -> u16 {
        self.server.as_ref().map_or(0, WebSocketServerHandle::port)
    }

    /// Sends a bus topic's message (its recorded JSON bytes).
    pub fn send(&self, topic: Topic, sim_time_ns: u64, data: &[u8]) {
        if let Some(channel) = self.topics.get(&topic) {
            channel.log_with_meta(data, PartialMetadata::with_log_time(sim_time_ns));
        }
    }

    /// Sends a `/com` message.
    pub fn send_com(&self, sim_time_ns: u64, data: &[u8]) {
        self.com
            .log_with_meta(data, PartialMetadata::with_log_time(sim_time_ns));
    }

    /// Sends a frame's scene messages.
    pub fn send_scene(&self, scene: &SceneMessages) {
        for (name, data) in scene.by_channel() {
            if let Some(channel) = self.channels.get(name) {
                channel.log_with_meta(data, PartialMetadata::with_log_time(scene.sim_time_ns));
            }
        }
    }
}

impl Drop for LiveView {
    /// Stops the server and waits until its client connections are closed.
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}
