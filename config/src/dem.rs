//! The sections that describe a DEM scene: the granular bed, the
//! contact law and the time step. Shared by every command that simulates grains
//! (`granhop intrude`, and later the monopod on a DEM bed). SI units throughout;
//! the Chrono JSON files of the thesis are in CGS, and the conversions are
//! written next to each field.

use granhop_dem::Lattice;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A granular bed: equal spheres in an open box (floor and four side walls,
/// planes of unbounded extent), filled layer by layer on a jittered lattice and
/// settled under gravity, or read already settled from a LAMMPS data file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BedSection {
    /// Box interior (x, y, z), m; the floor is at z = 0. The walls are planes,
    /// so z only bounds the initial lattice, which must fit below it.
    pub box_size_m: [f64; 3],
    /// Sphere radius, m.
    pub sphere_radius_m: f64,
    /// Sphere density, kg/m³ (the thesis's 2.6 g/cm³ is 2600).
    pub sphere_density_kg_per_m3: f64,
    /// Number of spheres.
    pub spheres: u32,
    /// How the spheres are laid out before they settle.
    pub lattice: Lattice,
    /// Lattice spacing (nearest neighbours) over the sphere diameter (≥ 1;
    /// the bench kit's 1.2, Chrono's `HCPSampler(2.05 r)` of the thesis 1.025).
    pub lattice_spacing_factor: f64,
    /// Uniform jitter of each lattice coordinate, as a fraction of the diameter.
    pub lattice_jitter_fraction: f64,
    /// Gap between the lowest layer and the floor, m (the thesis's Chrono
    /// code starts the first layer's centres 5 r up: a gap of 4 r).
    pub lattice_floor_gap_m: f64,
    /// Gap between the outermost spheres and the side walls, m (the thesis's
    /// code keeps centres 0.5 cm from the walls: a gap of 0.5 cm − r).
    pub lattice_wall_gap_m: f64,
    /// Each initial velocity component's magnitude is drawn in this range with a
    /// random sign, m/s (thesis Chapter 3: [0.40, 0.45]; [0, 0] drops at rest).
    pub initial_speed_range_mps: [f64; 2],
    /// Seed of the jitter and the initial velocities.
    pub seed: u64,
    /// The bed is settled when the kinetic energy per sphere is below this, J.
    pub settled_kinetic_energy_j: f64,
    /// Longest settling, in simulated s; a bed still moving then is an error.
    pub max_settle_time_s: f64,
    /// Settle for exactly this long, in simulated s, however much the bed
    /// still moves then (the thesis's Chrono driver starts the plate at
    /// 0.5 s), instead of until its kinetic energy per sphere is below
    /// `settled_kinetic_energy_j`; at most `max_settle_time_s`.
    pub settle_time_s: Option<f64>,
    /// A settled bed to start from instead of filling and settling one: a
    /// LAMMPS data file (`write_data`, `atom_style sphere`, SI; plain or
    /// `.gz`, e.g. the peer benchmark kit's `beds/bed_small.data.gz`), so
    /// granhop and the peer codes start from the very same spheres. Relative
    /// to the config file. Its box must have its corner at the origin and
    /// match `box_size_m`, and its spheres `spheres`, `sphere_radius_m` and
    /// `sphere_density_kg_per_m3`; the lattice fields and `seed` are unused.
    pub data_file: Option<PathBuf>,
}

impl BedSection {
    /// Makes a relative `data_file` relative to `base` (the config's folder).
    pub fn resolve_paths(&mut self, base: &Path) {
        if let Some(path) = self.data_file.as_mut().filter(|p| p.is_relative()) {
            *path = base.join(&*path);
        }
    }
}

impl Default for BedSection {
    fn default() -> Self {
        Self {
            box_size_m: [0.1, 0.1, 0.2],
            sphere_radius_m: 3e-3,
            sphere_density_kg_per_m3: 2600.0,
            spheres: 2000,
            lattice: Lattice::Cubic,
            lattice_spacing_factor: 1.2,
            lattice_jitter_fraction: 0.08,
            lattice_floor_gap_m: 0.0,
            lattice_wall_gap_m: 0.0,
            initial_speed_range_mps: [0.0, 0.0],
            seed: 1,
            settled_kinetic_energy_j: 1e-9,
            max_settle_time_s: 5.0,
            settle_time_s: None,
            data_file: None,
        }
    }
}

/// The DEM time step and neighbour search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StepSection {
    /// Time step, s; checked against the contact time of the law at the
    /// scene's highest speed (the largest safe value is named if refused).
    /// Without `settle_dt_s` it is also the settling step, and the settling
    /// speeds count.
    pub dt_s: f64,
    /// Time step while the bed settles, s, when it differs: a bed dropped
    /// from high hits harder than the slow intrusion that follows, so the
    /// settle is checked against its own speeds with this step and `dt_s`
    /// only against the speeds after it. The settled bed is cached by this
    /// step, whatever `dt_s` then is.
    pub settle_dt_s: Option<f64>,
    /// Verlet skin over the sphere diameter (the kit: 0.2).
    pub skin_factor: f64,
    /// Gravity along z, m/s² (negative: down).
    pub gravity_z_mps2: f64,
}

impl Default for StepSection {
    fn default() -> Self {
        Self {
            dt_s: 5e-5,
            settle_dt_s: None,
            skin_factor: 0.2,
            gravity_z_mps2: -9.81,
        }
    }
}
