//! The run configuration: one TOML file read by every process, one serde struct
//! per concern, unknown keys refused, values checked by [`RunConfig::validate`]
//! with errors that name the field and the value.

mod load;
mod sections;
mod validate;

pub use load::{load, load_defaults, ConfigError};
pub use sections::*;
