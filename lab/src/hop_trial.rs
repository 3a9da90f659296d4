//! One trial of a hop experiment's grid: what it runs, how, and where its
//! outputs are.

use crate::experiment_config::TrialSpec;
use std::path::PathBuf;

/// One run of the grid.
#[derive(Clone, Debug)]
pub struct Trial {
    /// What it runs.
    pub spec: TrialSpec,
    /// Its `--set` overrides of the base run config.
    pub overrides: Vec<String>,
    /// Its output folder.
    pub dir: PathBuf,
}

impl Trial {
    /// The trial's `summary.json`, if it ran to a summary.
    pub fn summary(&self) -> Option<serde_json::Value> {
        let text = std::fs::read_to_string(self.dir.join("summary.json")).ok()?;
        serde_json::from_str(&text).ok()
    }
}
