//! The Zenoh session settings a process takes on its command line: explicit
//! endpoints, multicast scouting off unless asked for, and an optional JSON5
//! file for the rest (TLS, authentication, access control).

use crate::transport::BusError;
use std::path::PathBuf;
use zenoh::Config;

/// What a process needs to open its Zenoh session.
#[derive(Clone, Debug, Default)]
pub struct ZenohSettings {
    /// A Zenoh JSON5 config file (TLS, `transport/auth`, `access_control`, …);
    /// the fields below override it.
    pub config_file: Option<PathBuf>,
    /// `peer`, `client` or `router` (the file's, or `peer`, when not given).
    pub mode: Option<String>,
    /// Endpoints to listen on, e.g. `tcp/0.0.0.0:7447` or `tls/10.0.0.1:7447`.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Find peers by UDP multicast (off: only the endpoints given are used).
    pub multicast_scouting: bool,
}

impl ZenohSettings {
    /// The Zenoh config these settings describe.
    pub fn to_config(&self) -> Result<Config, BusError> {
        let mut config = match &self.config_file {
            Some(path) => Config::from_file(path).map_err(|e| {
                config_error(format!("cannot use zenoh config {}: {e}", path.display()))
            })?,
            None => Config::default(),
        };
        let mut set = |key: &str, value: serde_json::Value| {
            config
                .insert_json5(key, &value.to_string())
                .map_err(|e| config_error(format!("zenoh config {key} = {value}: {e}")))
        };
        if let Some(mode) = &self.mode {
            set("mode", serde_json::json!(mode))?;
        } else if self.config_file.is_none() {
            set("mode", serde_json::json!("peer"))?;
        }
        if !self.listen.is_empty() {
            set("listen/endpoints", serde_json::json!(self.listen))?;
        }
        if !self.connect.is_empty() {
            set("connect/endpoints", serde_json::json!(self.connect))?;
        }
        set(
            "scouting/multicast/enabled",
            serde_json::json!(self.multicast_scouting),
        )?;
        Ok(config)
    }
}

fn config_error(detail: String) -> BusError {
    BusError::Config(detail)
}
