//! The configurations: one TOML file per run (read by every process) or per
//! experiment, one serde struct per concern, unknown keys refused, values
//! checked with errors that name the field and the value.

mod dem;
mod experiment;
mod intrude;
mod intrude_validate;
mod load;
mod sections;
mod sweep;
mod validate;
mod validate_dem;

pub use dem::{BedSection, StepSection};
pub use experiment::{
    load_experiment, ExperimentConfig, TrialSpec, VelocityOverrides, THESIS_FOOT_SIDES_M,
    THESIS_IMPACT_VELOCITIES_MPS,
};
pub use granhop_dem::{ContactLaw, Lattice};
pub use intrude::{IntrudeConfig, IntrusionSection, PlateSection};
pub use intrude_validate::load_intrude;
pub use load::{load, load_defaults, load_file, load_text, ConfigError, ConfigFile};
pub use sections::*;
pub use sweep::{load_sweep, SweepConfig, THESIS_BETA_DEG, THESIS_GAMMA_DEG};
