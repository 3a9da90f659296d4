//! `granhop experiment`'s configuration: the hop grid of thesis Chapter 4
//! (§4.3–4.4) over a base run config — single hops over impact velocities ×
//! foot sizes × bed seeds × controllers, and multi-hop runs on the disturbed
//! bed over impact velocities × seeds × controllers.

use crate::trial_pool::check_pool_size;
use granhop_config::validate::invalid;
use granhop_config::{ConfigError, ConfigFile, ControllerMode, RunConfig};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The thesis's impact velocities, m/s.
pub const THESIS_IMPACT_VELOCITIES_MPS: [f64; 6] = [0.0, -0.2, -0.5, -1.0, -2.0, -4.0];
/// The thesis's foot sides (square feet), m.
pub const THESIS_FOOT_SIDES_M: [f64; 4] = [0.01, 0.02, 0.03, 0.05];

/// An experiment grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The base run config (relative to this file): robot, bed, law, planner,
    /// controller gains. Its robot is the one with the reference foot.
    pub run_config: PathBuf,
    /// `section.key=value` overrides of the base config for every trial.
    #[serde(default)]
    pub overrides: Vec<String>,
    /// Impact velocities `V0`, m/s (≤ 0).
    #[serde(default = "thesis_velocities")]
    pub impact_velocities_mps: Vec<f64>,
    /// Extra overrides for the trials at one impact velocity, e.g. a stronger
    /// motor for −4 m/s (unused for a velocity not in the grid).
    #[serde(default)]
    pub velocity_overrides: Vec<VelocityOverrides>,
    /// Square foot sides of the single-hop trials, m.
    #[serde(default = "thesis_feet")]
    pub foot_sides_m: Vec<f64>,
    /// The base config's foot side, m: another foot of side `s` scales the
    /// masses, the motor's force limit and the controller's gains by
    /// `(s / reference)²`, so total mass over foot area stays fixed (thesis
    /// §4.3.2) and the planned motion is the same.
    #[serde(default = "reference_foot")]
    pub reference_foot_side_m: f64,
    /// Bed seeds: the repeated trials.
    #[serde(default = "thesis_seeds")]
    pub seeds: Vec<u64>,
    /// Controllers compared.
    #[serde(default = "both_controllers")]
    pub controllers: Vec<ControllerMode>,
    /// Run the single hops.
    #[serde(default = "yes")]
    pub single_hops: bool,
    /// Hops of each multi-hop run (0: none), on the reference foot.
    #[serde(default = "five")]
    pub multi_hops: u32,
    /// Trials run at once, each its own `granhop run`.
    #[serde(default = "one")]
    pub workers: usize,
    /// DEM threads per trial.
    #[serde(default = "one")]
    pub threads_per_trial: usize,
}

/// Overrides for the trials at one impact velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityOverrides {
    /// The impact velocity they apply to, m/s.
    pub impact_velocity_mps: f64,
    /// `section.key=value` overrides (applied before the foot scaling).
    pub set: Vec<String>,
}

fn thesis_velocities() -> Vec<f64> {
    THESIS_IMPACT_VELOCITIES_MPS.to_vec()
}
fn thesis_feet() -> Vec<f64> {
    THESIS_FOOT_SIDES_M.to_vec()
}
fn reference_foot() -> f64 {
    0.05
}
fn thesis_seeds() -> Vec<u64> {
    vec![1, 2, 3]
}
fn both_controllers() -> Vec<ControllerMode> {
    vec![
        ControllerMode::Feedforward,
        ControllerMode::FeedforwardFeedback,
    ]
}
fn yes() -> bool {
    true
}
fn five() -> u32 {
    5
}
fn one() -> usize {
    1
}

impl ExperimentConfig {
    /// The overrides of one trial's run: the experiment's, the velocity's,
    /// then the hop, seed, controller and foot, the foot's masses, motor limit
    /// and gains scaled from the config those first two give.
    pub fn trial_overrides(&self, trial: &TrialSpec) -> Result<Vec<String>, ConfigError> {
        let mut out = self.overrides.clone();
        if let Some(extra) = self
            .velocity_overrides
            .iter()
            .find(|o| o.impact_velocity_mps == trial.impact_velocity_mps)
        {
            out.extend(extra.set.iter().cloned());
        }
        let base: RunConfig = granhop_config::load_file(&self.run_config, &out)?;
        let scale = (trial.foot_side_m / self.reference_foot_side_m).powi(2);
        let (r, c) = (&base.robot, &base.controller);
        let mode = trial.controller.name();
        out.extend([
            format!("run.hops={}", trial.hops),
            format!("hop.impact_velocity_mps={:?}", trial.impact_velocity_mps),
            format!("bed.seed={}", trial.seed),
            format!("controller.mode=\"{mode}\""),
            format!("robot.foot_width_m={:?}", trial.foot_side_m),
            format!("robot.foot_length_m={:?}", trial.foot_side_m),
            format!("robot.body_mass_kg={:?}", r.body_mass_kg * scale),
            format!("robot.foot_mass_kg={:?}", r.foot_mass_kg * scale),
            format!(
                "robot.motor_force_limit_n={:?}",
                r.motor_force_limit_n * scale
            ),
            format!("controller.com_kp_n_per_m={:?}", c.com_kp_n_per_m * scale),
            format!(
                "controller.com_kd_n_s_per_m={:?}",
                c.com_kd_n_s_per_m * scale
            ),
            format!("controller.leg_kp_n_per_m={:?}", c.leg_kp_n_per_m * scale),
            format!(
                "controller.leg_kd_n_s_per_m={:?}",
                c.leg_kd_n_s_per_m * scale
            ),
        ]);
        Ok(out)
    }

    /// Every trial of the grid: the single hops, then the multi-hop runs.
    pub fn trials(&self) -> Vec<TrialSpec> {
        let mut out = Vec::new();
        let feet: &[f64] = if self.single_hops {
            &self.foot_sides_m
        } else {
            &[]
        };
        let runs = feet
            .iter()
            .map(|&side| (1, side))
            .chain((self.multi_hops > 0).then_some((self.multi_hops, self.reference_foot_side_m)));
        for (hops, foot_side_m) in runs {
            for &impact_velocity_mps in &self.impact_velocities_mps {
                for &seed in &self.seeds {
                    for &controller in &self.controllers {
                        out.push(TrialSpec {
                            hops,
                            impact_velocity_mps,
                            foot_side_m,
                            seed,
                            controller,
                        });
                    }
                }
            }
        }
        out
    }
}

/// One trial of the grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrialSpec {
    /// Hops in the run (1: a single hop).
    pub hops: u32,
    /// `V0`, m/s.
    pub impact_velocity_mps: f64,
    /// Square foot side, m.
    pub foot_side_m: f64,
    /// Bed seed.
    pub seed: u64,
    /// Controller.
    pub controller: ControllerMode,
}

impl ConfigFile for ExperimentConfig {
    fn resolve_paths(&mut self, base: &Path) {
        if self.run_config.is_relative() {
            self.run_config = base.join(&self.run_config);
        }
    }

    fn check(&self) -> Result<(), ConfigError> {
        let nonempty = |field: &'static str, len: usize| {
            if len == 0 {
                Err(invalid(field, "[]", "must list at least one value"))
            } else {
                Ok(())
            }
        };
        nonempty("impact_velocities_mps", self.impact_velocities_mps.len())?;
        nonempty("seeds", self.seeds.len())?;
        nonempty("controllers", self.controllers.len())?;
        if self.single_hops {
            nonempty("foot_sides_m", self.foot_sides_m.len())?;
        }
        if let Some(v) = self
            .impact_velocities_mps
            .iter()
            .find(|v| !(v.is_finite() && (-20.0..=0.0).contains(*v)))
        {
            return Err(invalid(
                "impact_velocities_mps",
                v,
                "each must be in [-20, 0] m/s",
            ));
        }
        if let Some(s) = self
            .foot_sides_m
            .iter()
            .chain([&self.reference_foot_side_m])
            .find(|s| !(s.is_finite() && **s > 0.0 && **s <= 1.0))
        {
            return Err(invalid("foot_sides_m", s, "each side must be in (0, 1] m"));
        }
        check_pool_size(self.workers, self.threads_per_trial)?;
        // Every trial's run config must load, now rather than in a child.
        for trial in self.trials() {
            let overrides = self.trial_overrides(&trial)?;
            let run = granhop_config::load_file::<RunConfig>(&self.run_config, &overrides)?;
            run.bed.check_realisations("seeds", self.seeds.len())?;
        }
        Ok(())
    }
}

/// Loads an experiment from `path` with `overrides` (see [`granhop_config::load`]).
pub fn load_experiment(path: &Path, overrides: &[String]) -> Result<ExperimentConfig, ConfigError> {
    granhop_config::load_file(path, overrides)
}
