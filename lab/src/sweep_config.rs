//! `granhop sweep`'s configuration: an intrusion scene (an `intrude` config
//! file) and the (β, γ) grid and bed seeds to run it over (thesis Chapter 3).

use crate::trial_pool::check_pool_size;
use granhop_config::validate::invalid;
use granhop_config::{ConfigError, ConfigFile};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The 14 intrusion angles of the thesis author's α tables, degrees (the
/// radians of `data/foot_robot/data1.csv`'s header; negative: extraction).
pub const THESIS_GAMMA_DEG: [f64; 14] = [
    -90.0, -71.5624, -56.3218, -44.9772, -33.6899, -18.4492, -11.4592, 11.4592, 18.4492, 33.6899,
    44.9772, 56.3218, 71.5624, 90.0,
];

/// The thesis's attack angles, degrees (−90 and 90 are one plate: run once).
pub const THESIS_BETA_DEG: [f64; 7] = [90.0, 60.0, 30.0, 0.0, -30.0, -60.0, -90.0];

/// A sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// The scene: an intrusion config (relative to this file).
    pub intrude_config: PathBuf,
    /// `section.key=value` overrides of the scene for every trial, e.g.
    /// `["intrusion.speed_mps=0.01"]`.
    #[serde(default)]
    pub scene_overrides: Vec<String>,
    /// Attack angles β, degrees in [−90, 90] (the rows of the α tables).
    #[serde(default = "thesis_beta")]
    pub beta_deg: Vec<f64>,
    /// Intrusion angles γ, degrees in [−90, 90], not 0, increasing (the columns;
    /// negative: extraction).
    #[serde(default = "thesis_gamma")]
    pub gamma_deg: Vec<f64>,
    /// Bed seeds: one α table per seed (the thesis's three repeats).
    #[serde(default = "thesis_seeds")]
    pub seeds: Vec<u64>,
    /// Trials run at once, each its own process.
    #[serde(default = "one")]
    pub workers: usize,
    /// DEM threads per trial.
    #[serde(default = "one")]
    pub threads_per_trial: usize,
}

fn thesis_beta() -> Vec<f64> {
    THESIS_BETA_DEG.to_vec()
}
fn thesis_gamma() -> Vec<f64> {
    THESIS_GAMMA_DEG.to_vec()
}
fn thesis_seeds() -> Vec<u64> {
    vec![1, 2, 3]
}
fn one() -> usize {
    1
}

impl ConfigFile for SweepConfig {
    fn resolve_paths(&mut self, base: &Path) {
        if self.intrude_config.is_relative() {
            self.intrude_config = base.join(&self.intrude_config);
        }
    }

    fn check(&self) -> Result<(), ConfigError> {
        let list = |field: &'static str, values: &[f64], ok: &dyn Fn(f64) -> bool, what: &str| {
            if values.is_empty() {
                return Err(invalid(field, "[]", "must list at least one angle"));
            }
            match values.iter().find(|v| !ok(**v)) {
                Some(v) => Err(invalid(field, v, what.to_owned())),
                None => Ok(()),
            }
        };
        list(
            "beta_deg",
            &self.beta_deg,
            &|b| b.is_finite() && b.abs() <= 90.0,
            "each must be in [-90, 90]",
        )?;
        list(
            "gamma_deg",
            &self.gamma_deg,
            &|g| g.is_finite() && g.abs() <= 90.0 && g != 0.0,
            "each must be in [-90, 90] and not 0",
        )?;
        if let Some(w) = self.gamma_deg.windows(2).find(|w| w[1] <= w[0]) {
            return Err(invalid(
                "gamma_deg",
                w[1],
                format!("must increase (it follows {})", w[0]),
            ));
        }
        if let Some((i, b)) = self
            .beta_deg
            .iter()
            .enumerate()
            .find(|(i, b)| self.beta_deg[..*i].contains(b))
        {
            return Err(invalid(
                "beta_deg",
                b,
                format!("is listed twice (again at position {})", i + 1),
            ));
        }
        if self.seeds.is_empty() {
            return Err(invalid("seeds", "[]", "must list at least one bed seed"));
        }
        check_pool_size(self.workers, self.threads_per_trial)?;
        // The scene must load too, now rather than in every trial.
        let scene =
            crate::intrude_config::load_intrude(&self.intrude_config, &self.scene_overrides)?;
        scene.bed.check_realisations("seeds", self.seeds.len())
    }
}

/// Loads a sweep from `path` with `overrides` (see [`granhop_config::load`]).
pub fn load_sweep(path: &Path, overrides: &[String]) -> Result<SweepConfig, ConfigError> {
    granhop_config::load_file(path, overrides)
}
