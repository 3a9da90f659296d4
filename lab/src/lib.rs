//! The offline thesis lab: experiments that run the DEM engine or the hop
//! outside the robot's processes, and what they write (CSV, JSON, plots).
//!
//! - [`intrusion`]: the plate-intrusion experiment of thesis Chapter 2 (a plate
//!   driven into a settled bed, α fitted); [`intrude`] runs one from a config
//!   (`granhop intrude`), [`intrude_seeds`] the same on several bed
//!   realisations with α as mean ± sd (`granhop intrude --seeds N`), [`sweep`] a (β, γ) grid of them as separate
//!   processes ([`trial_pool`]) into α tables (`granhop sweep`).
//! - [`alpha_table`]: α tables (a sweep's output, the thesis's data files);
//!   [`rft_fit`]: the RFT Fourier series fitted to them, [`fit_rft`] run from
//!   the command line (`granhop fit-rft`); [`rft_plate`]: the RFT force on a
//!   plate, [`rft_compare`] against a DEM intrusion (`granhop rft-compare`); [`stance_compare`]: a recorded DEM stance
//!   against the RFT ground (`granhop stance-compare`).
//! - [`calibrate`]: the planner's ground fitted to DEM drives of the robot's
//!   foot (`granhop calibrate`, and `granhop run` on demand); [`beds`]: beds
//!   settled into the cache with a progress bar; [`bed_prep`]: what a DEM run
//!   needs made before its processes start.
//! - [`experiment`]: hop trials ([`hop_trial`]) over impact velocities and foot
//!   sizes (thesis Chapter 4) as `granhop run` processes, and
//!   [`experiment_report`] their tables and figures (`granhop experiment`).
//! - [`grid_run`]: where a sweep's or experiment's trials run: the local pool
//!   ([`trial_pool`]) or a Slurm job array ([`slurm_grid`], through Slurm's
//!   commands in [`slurm`]).
//! - [`reexecute`]: a recorded run's states fed to the controller law again,
//!   its commands compared bit for bit (`granhop replay --reexecute`).

pub mod alpha_table;
pub mod bed_prep;
pub mod beds;
pub mod calibrate;
mod csv_columns;
pub mod experiment;
pub mod experiment_config;
pub mod experiment_report;
pub mod fit_rft;
pub mod grid_run;
pub mod hop_trial;
pub mod intrude;
pub mod intrude_config;
pub mod intrude_mean;
pub mod intrude_seeds;
mod intrude_trials;
pub mod intrusion;
pub mod reexecute;
pub mod rft_compare;
pub mod rft_fit;
pub mod rft_plate;
pub mod slurm;
pub mod slurm_grid;
pub mod stance_compare;
pub mod stats;
pub mod sweep;
pub mod sweep_config;
pub mod trial_pool;

use std::path::PathBuf;

/// What `granhop intrude`, `sweep` and `experiment` are asked to do.
#[derive(Clone, Debug)]
pub struct LabRequest {
    /// The experiment's config file.
    pub config: PathBuf,
    /// `section.key=value` overrides of it.
    pub overrides: Vec<String>,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Where settled beds are cached.
    pub bed_cache: PathBuf,
}

pub use intrusion::{
    check_path, drive, fit_alpha, place_plate, plate_rotation, plate_velocity, DriveProgress,
    ForceSample, Intrusion, IntrusionError, LinearFit,
};
