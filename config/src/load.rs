//! Reading a config file, applying `--set key=value` overrides, and the errors.

use crate::{GroundModel, RunConfig};
use std::path::{Path, PathBuf};

/// Why a configuration was refused. Binaries exit with code 2 on any of these.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read config {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not TOML, or a key the config does not have, or a value of the wrong type.
    #[error("invalid config {path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What the parser said (names the key, line and column).
        message: String,
    },
    /// A `--set` override that is not `section.key=value` on one line.
    #[error("invalid override {0:?}: expected section.key=value on one line")]
    Override(String),
    /// A value outside its allowed range.
    #[error("invalid config: {field} = {value}: {reason}")]
    Invalid {
        /// Dotted field name, e.g. `robot.body_mass_kg`.
        field: &'static str,
        /// The offending value as written.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// The RFT coefficient file named by `ground.rft_coefficients` is unusable.
    #[error("invalid config: ground.rft_coefficients: {0}")]
    Rft(granhop_model::RftError),
    /// The calibration named by `ground.calibration_file` is unusable.
    #[error("invalid config: ground.calibration_file: {0}")]
    Calibration(granhop_model::CalibrationError),
}

// Not `#[from]`, for the same reason as the RFT error's.
impl From<granhop_model::CalibrationError> for ConfigError {
    fn from(e: granhop_model::CalibrationError) -> Self {
        Self::Calibration(e)
    }
}

// Not `#[from]`: that would make the RFT error a source as well, and printed twice.
impl From<granhop_model::RftError> for ConfigError {
    fn from(e: granhop_model::RftError) -> Self {
        Self::Rft(e)
    }
}

/// A configuration file type: parsed from TOML, its relative paths resolved
/// against the file's folder, then checked.
pub trait ConfigFile: serde::de::DeserializeOwned {
    /// Makes relative paths relative to `base` (the config file's folder).
    fn resolve_paths(&mut self, _base: &Path) {}
    /// Checks every value; the error names the first bad field and its value.
    fn check(&self) -> Result<(), ConfigError>;
}

impl ConfigFile for RunConfig {
    fn resolve_paths(&mut self, base: &Path) {
        self.bed.resolve_paths(base);
        let ground = &mut self.ground;
        for path in [&mut ground.rft_coefficients, &mut ground.calibration_file]
            .into_iter()
            .flatten()
        {
            if path.is_relative() {
                *path = base.join(&*path);
            }
        }
    }

    fn check(&self) -> Result<(), ConfigError> {
        self.validate()?;
        // The RFT file or calibration, if named, must exist and give a usable
        // ground now, not in a child (a calibration still to be made is not
        // named yet: `granhop run` makes it before the children start).
        if self.ground.model == GroundModel::Calibrated && self.ground.calibration_file.is_none() {
            return Ok(());
        }
        self.planner_ground().map(|_| ())
    }
}

/// Loads a run configuration from `path`, applies `overrides` (`section.key=value`,
/// the value in TOML syntax, bare words taken as strings), resolves relative
/// paths against the file's folder and validates the result.
pub fn load(path: &Path, overrides: &[String]) -> Result<RunConfig, ConfigError> {
    load_file(path, overrides)
}

/// [`load`] for any configuration file type.
pub fn load_file<T: ConfigFile>(path: &Path, overrides: &[String]) -> Result<T, ConfigError> {
    let text = granhop_model::input_file::read_text(path).map_err(|source| ConfigError::Read {
        path: path.to_owned(),
        source,
    })?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    load_text(&text, path, base, overrides)
}

/// [`load_file`] for a configuration held in `text` (e.g. the resolved config a
/// recording carries), named `origin` in errors, relative paths taken from `base`.
pub fn load_text<T: ConfigFile>(
    text: &str,
    origin: &Path,
    base: &Path,
    overrides: &[String],
) -> Result<T, ConfigError> {
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ConfigError::Parse {
            path: origin.to_owned(),
            message: e.to_string(),
        })?;
    from_table(table, origin, base, overrides)
}

/// The default run configuration (the thesis's values) with `overrides`
/// applied, relative paths taken from the working folder, validated.
pub fn load_defaults(overrides: &[String]) -> Result<RunConfig, ConfigError> {
    let table = toml::Table::try_from(RunConfig::default()).map_err(|e| ConfigError::Parse {
        path: "<defaults>".into(),
        message: e.to_string(),
    })?;
    from_table(table, Path::new("<defaults>"), Path::new("."), overrides)
}

fn from_table<T: ConfigFile>(
    mut table: toml::Table,
    path: &Path,
    base: &Path,
    overrides: &[String],
) -> Result<T, ConfigError> {
    for item in overrides {
        apply_override(&mut table, item)?;
    }
    let mut config: T = table
        .try_into()
        .map_err(|e: toml::de::Error| ConfigError::Parse {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
    config.resolve_paths(base);
    config.check()?;
    Ok(config)
}

fn apply_override(table: &mut toml::Table, item: &str) -> Result<(), ConfigError> {
    let bad = || ConfigError::Override(item.to_owned());
    // One line: a newline would let the value's text add sections of its own.
    if item.contains(['\n', '\r']) {
        return Err(bad());
    }
    let (key, raw) = item.split_once('=').ok_or_else(bad)?;
    let path: Vec<&str> = key.trim().split('.').collect();
    if path.iter().any(|p| p.is_empty()) {
        return Err(bad());
    }
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_owned()));
    let (last, sections) = path.split_last().ok_or_else(bad)?;
    let mut node = table;
    for section in sections {
        node = node
            .entry(section.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(bad)?;
    }
    node.insert(last.to_string(), value);
    Ok(())
}
