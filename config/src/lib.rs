//! The run configuration: one TOML file per run, read by every process, one
//! serde struct per concern, unknown keys refused, values checked with errors
//! that name the field and the value; the DEM scene sections (`[bed]`,
//! `[contact]`: `granhop_dem::ContactLaw` itself, `[step]`); and the path
//! every configuration file is loaded through ([`ConfigFile`], [`load_file`],
//! with `--set` overrides) with the field checks ([`validate`]) the lab's
//! files use too.

mod dem;
mod load;
mod sections;
pub mod validate;
pub mod validate_dem;

pub use dem::{BedSection, StepSection};
pub use granhop_dem::{ContactLaw, Lattice};
pub use load::{load, load_defaults, load_file, load_text, ConfigError, ConfigFile};
pub use sections::*;
