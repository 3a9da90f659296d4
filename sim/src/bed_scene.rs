//! DEM scenes from configuration: the contact law and the bed of the config
//! sections, the time-step check at the scene's highest speed, and settled beds
//! cached as snapshots keyed by everything that defines them, so a second run
//! with the same bed loads it instead of settling again (or, with
//! `bed.data_file`, the settled bed that file holds).

use crate::bed_file::{bed_from_file, BedFileError};
use granhop_config::{BedSection, ContactLaw, StepSection};
use granhop_dem::{
    check_time_step, key_of, settle, settle_for, BedError, BedSpec, DemWorld, SceneError,
    SnapshotError, TimeStepError,
};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// Why a scene could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SceneSetupError {
    /// A time step (`field`: `step.dt_s` or `step.settle_dt_s`) is too large
    /// for the contact law at the speeds of the phase it is used for.
    #[error("invalid config: {field} = {dt_s}: {source}", dt_s = .source.dt_s)]
    TimeStep {
        /// The step's config field.
        field: &'static str,
        /// Why it is too large.
        source: TimeStepError,
    },
    /// The bed could not be filled or settled.
    #[error("bed")]
    Bed(#[from] BedError),
    /// `bed.data_file` does not hold the config's bed.
    #[error(transparent)]
    BedFile(#[from] BedFileError),
    /// The scene must not run.
    #[error("scene")]
    Scene(#[from] SceneError),
    /// The bed cache could not be written.
    #[error("bed cache")]
    Snapshot(#[from] SnapshotError),
    /// The cache folder could not be made.
    #[error("bed cache {path}: {source}")]
    CacheDir {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}

/// The bed cache when none is named: `$GRANHOP_BED_CACHE`, else
/// `$HOME/.cache/granhop/beds`, else `.granhop/beds`.
pub fn default_bed_cache() -> PathBuf {
    if let Some(dir) = std::env::var_os("GRANHOP_BED_CACHE") {
        return dir.into();
    }
    match std::env::var_os("HOME") {
        Some(home) => Path::new(&home).join(".cache/granhop/beds"),
        None => PathBuf::from(".granhop/beds"),
    }
}

/// The bed a config section describes.
pub fn bed_spec(section: &BedSection) -> BedSpec {
    BedSpec {
        box_size: Vector3::from(section.box_size_m),
        radius: section.sphere_radius_m,
        density: section.sphere_density_kg_per_m3,
        count: section.spheres as usize,
        lattice: section.lattice,
        spacing_factor: section.lattice_spacing_factor,
        jitter_fraction: section.lattice_jitter_fraction,
        floor_gap: section.lattice_floor_gap_m,
        wall_gap: section.lattice_wall_gap_m,
        initial_speed_range: section.initial_speed_range_mps,
        seed: section.seed,
    }
}

/// A bed ready to use, and where it came from.
#[derive(Debug)]
pub struct PreparedBed {
    /// The settled bed.
    pub world: DemWorld,
    /// The key of its snapshot.
    pub key: u64,
    /// The snapshot file (or `bed.data_file`).
    pub snapshot: PathBuf,
    /// Steps settled in this call (`None`: loaded from the snapshot or the
    /// data file).
    pub settled_steps: Option<usize>,
}

/// What [`prepare_bed`] reports while it settles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SettleProgress {
    /// Steps so far.
    pub steps: usize,
    /// Most steps settling may take.
    pub max_steps: usize,
    /// Kinetic energy per sphere now, J.
    pub energy_per_sphere_j: f64,
    /// The energy it must fall below, J.
    pub threshold_j: f64,
}

/// The highest relative speed the bed's spheres reach while settling: free fall
/// from the lattice's top plus the largest initial velocity, m/s.
fn settling_speed_mps(world: &DemWorld, bed: &BedSection, gravity_z: f64) -> f64 {
    let top = world
        .particles()
        .position
        .iter()
        .map(|x| x.z)
        .fold(0.0, f64::max);
    let initial = 3f64.sqrt() * bed.initial_speed_range_mps[1];
    (2.0 * gravity_z.abs() * top).sqrt() + 2.0 * initial
}

/// Refuses the step `dt_s` (the config's `field`) if a collision at
/// `speed_mps` would take fewer steps than the law needs.
pub fn check_step(
    bed: &BedSection,
    contact: &ContactLaw,
    (field, dt_s): (&'static str, f64),
    speed_mps: f64,
) -> Result<(), SceneSetupError> {
    check_time_step(
        contact,
        bed.sphere_radius_m,
        bed.sphere_density_kg_per_m3,
        speed_mps.max(1e-3),
        dt_s,
    )
    .map_err(|source| SceneSetupError::TimeStep { field, source })
}

/// The settled bed of these sections: loaded from `cache_dir` if a snapshot of
/// the same bed, law and step is there, else filled, checked, settled and
/// saved; with `bed.data_file`, that file's bed as it is. `extra_speed_mps`
/// is the fastest the scene's bodies will hit the grains later (the time step
/// is checked against it too).
pub fn prepare_bed(
    bed: &BedSection,
    contact: &ContactLaw,
    step: &StepSection,
    extra_speed_mps: f64,
    cache_dir: &Path,
    progress: &mut dyn FnMut(SettleProgress),
) -> Result<PreparedBed, SceneSetupError> {
    if let Some(path) = &bed.data_file {
        return file_bed(bed, contact, step, extra_speed_mps, path);
    }
    let spec = bed_spec(bed);
    let law = *contact;
    let gravity = Vector3::new(0.0, 0.0, step.gravity_z_mps2);
    let settle_dt = step.settle_dt_s.unwrap_or(step.dt_s);
    let mut world = scene_world(spec.fill()?, bed, contact, step, settle_dt);
    let settling = settling_speed_mps(&world, bed, step.gravity_z_mps2);
    match step.settle_dt_s {
        // One step for both phases: the fastest of either.
        None => check_step(
            bed,
            contact,
            ("step.dt_s", step.dt_s),
            settling.max(extra_speed_mps),
        )?,
        Some(settle) => {
            check_step(bed, contact, ("step.settle_dt_s", settle), settling)?;
            check_step(bed, contact, ("step.dt_s", step.dt_s), extra_speed_mps)?;
        }
    }
    world.check_scene()?;
    let max_steps = (bed.max_settle_time_s / settle_dt).ceil() as usize;
    let fixed_steps = bed
        .settle_time_s
        .map(|t| ((t / settle_dt).round() as usize).max(1));
    let mut parts: Vec<&dyn std::fmt::Debug> = vec![
        &spec,
        &law,
        &settle_dt,
        &step.skin_factor,
        &gravity,
        &bed.settled_kinetic_energy_j,
        &max_steps,
    ];
    // Only a fixed settle adds a part: the keys of the beds settled by energy stay.
    if let Some(steps) = &fixed_steps {
        parts.push(steps);
    }
    let key = key_of(&parts);
    std::fs::create_dir_all(cache_dir).map_err(|source| SceneSetupError::CacheDir {
        path: cache_dir.to_owned(),
        source,
    })?;
    let snapshot = cache_dir.join(format!("bed-{key:016x}.snap"));
    if snapshot.exists() {
        match world.load_snapshot(&snapshot, key) {
            Ok(()) => {
                world.dt = step.dt_s;
                return Ok(PreparedBed {
                    world,
                    key,
                    snapshot,
                    settled_steps: None,
                });
            }
            Err(e) => tracing::warn!("{e}; settling the bed again"),
        }
    }
    let threshold_j = bed.settled_kinetic_energy_j;
    let mut report = |steps, energy| {
        progress(SettleProgress {
            steps,
            max_steps: fixed_steps.unwrap_or(max_steps),
            energy_per_sphere_j: energy,
            threshold_j,
        })
    };
    let steps = match fixed_steps {
        Some(steps) => settle_for(&mut world, steps, &mut report)?,
        None => settle(&mut world, threshold_j, max_steps, &mut report)?,
    };
    // Written beside, then renamed: a crash never leaves a half-written bed,
    // and processes settling the same bed at once never share a partial file.
    static PARTIALS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = PARTIALS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let partial = snapshot.with_extension(format!("snap.partial-{}-{n}", std::process::id()));
    world.save_snapshot(&partial, key)?;
    std::fs::rename(&partial, &snapshot).map_err(|source| SnapshotError::Io {
        path: snapshot.clone(),
        source,
    })?;
    world.dt = step.dt_s;
    Ok(PreparedBed {
        world,
        key,
        snapshot,
        settled_steps: Some(steps),
    })
}

/// The world of `particles` in the section's box under its law, gravity and
/// skin, stepping at `dt_s`.
fn scene_world(
    particles: granhop_dem::Particles,
    bed: &BedSection,
    contact: &ContactLaw,
    step: &StepSection,
    dt_s: f64,
) -> DemWorld {
    DemWorld::new(
        particles,
        bed_spec(bed).walls(),
        *contact,
        Vector3::new(0.0, 0.0, step.gravity_z_mps2),
        dt_s,
        step.skin_factor * 2.0 * bed.sphere_radius_m,
    )
}

/// The bed `path` (the section's `data_file`) holds, as it is: settled (see
/// [`bed_from_file`]), so nothing is settled or cached, and the time step is checked only
/// against `extra_speed_mps` and the file's fastest sphere (twice its speed:
/// two such spheres meeting head on). Its key is that of its spheres.
fn file_bed(
    bed: &BedSection,
    contact: &ContactLaw,
    step: &StepSection,
    extra_speed_mps: f64,
    path: &Path,
) -> Result<PreparedBed, SceneSetupError> {
    let particles = bed_from_file(bed, path)?;
    let key = key_of(&[
        &particles.position,
        &particles.velocity,
        &particles.angular_velocity,
        &particles.radius,
        &particles.mass,
    ]);
    let world = scene_world(particles, bed, contact, step, step.dt_s);
    // Non-finite or overlapping spheres are refused before their speeds count.
    world.check_scene()?;
    let fastest = world
        .particles()
        .velocity
        .iter()
        .map(|v| v.norm())
        .fold(0.0, f64::max);
    check_step(
        bed,
        contact,
        ("step.dt_s", step.dt_s),
        extra_speed_mps.max(2.0 * fastest),
    )?;
    Ok(PreparedBed {
        world,
        key,
        snapshot: path.to_owned(),
        settled_steps: None,
    })
}
