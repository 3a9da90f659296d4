//! Settling a DEM bed into the bed cache with a progress bar: what `intrude`,
//! `sweep`, `run` and `experiment` do before their trials load it; and what
//! else a DEM run needs before its processes start.

use crate::intrude::setup_error;
use granhop_config::{BedSection, ContactLaw, GroundModel, RunConfig, StepSection};
use granhop_report::progress::Progress;
use granhop_sim::bed_scene::{prepare_bed, PreparedBed, SettleProgress};
use granhop_sim::dem_hop::first_contact_height;
use std::path::Path;
use std::time::Instant;

/// The settled bed of these sections from `cache` (settled and saved there
/// first if missing), with the time step checked against `speed_mps`; reports
/// what it did on stderr.
pub fn settled_bed(
    bed: &BedSection,
    contact: &ContactLaw,
    step: &StepSection,
    speed_mps: f64,
    cache: &Path,
) -> anyhow::Result<PreparedBed> {
    let started = Instant::now();
    let mut bar = Progress::new("settling");
    let seed = bed.seed;
    let prepared = prepare_bed(
        bed,
        contact,
        step,
        speed_mps,
        cache,
        &mut |p: SettleProgress| {
            bar.update(
                p.steps as f64 / p.max_steps.max(1) as f64,
                format!(
                    "bed seed {seed}: step budget used; KE {:.2e} J/sphere (settled below {:.1e})",
                    p.energy_per_sphere_j, p.threshold_j
                ),
            );
        },
    )
    .map_err(setup_error)?;
    bar.finish();
    let wall_s = started.elapsed().as_secs_f64();
    match prepared.settled_steps {
        Some(steps) => eprintln!(
            "settled {} spheres in {steps} steps ({wall_s:.1} s); cached as {}",
            prepared.world.particles.len(),
            prepared.snapshot.display()
        ),
        None => eprintln!("loaded the settled bed {}", prepared.snapshot.display()),
    }
    Ok(prepared)
}

/// Before a DEM run: the bed settled into `bed_cache`, the ground calibrated
/// if `ground.model = "calibrated"` names no calibration yet, and the bed's
/// depth under the foot measured for the planner. Returns the `--set`
/// overrides that tell the children (`ground.calibration_file`,
/// `planner.bed_depth_m`; each only where the config leaves it open).
pub fn prepare_dem_run(cfg: &RunConfig, bed_cache: &Path) -> anyhow::Result<Vec<String>> {
    let speed = cfg.hop.impact_velocity_mps.abs();
    let bed = settled_bed(&cfg.bed, &cfg.contact, &cfg.step, speed, bed_cache)?;
    let mut overrides = Vec::new();
    if cfg.ground.model == GroundModel::Calibrated && cfg.ground.calibration_file.is_none() {
        let cache = crate::calibrate::ground_cache(bed_cache);
        let calibration = crate::calibrate::calibrated(cfg, bed_cache, &cache)?;
        let m = &calibration.model;
        eprintln!(
            "calibrated ground: k_g = {:.1} N/m (alpha_z {:.4} N/cm^3), k_e = {:.1} N/m ({})",
            m.ground_stiffness_n_per_m,
            m.alpha_z_n_per_cm3,
            m.extraction_stiffness_n_per_m,
            calibration.file.display()
        );
        overrides.push(format!(
            "ground.calibration_file={}",
            toml_string(&calibration.file.display().to_string())
        ));
    }
    if cfg.planner.bed_depth_m.is_none() {
        let r = &cfg.robot;
        let [bx, by, _] = cfg.bed.box_size_m;
        let center = cfg.ground.foot_center_xy_m.unwrap_or([bx / 2.0, by / 2.0]);
        let depth = first_contact_height(&bed.world, center, [r.foot_width_m, r.foot_length_m]);
        overrides.push(format!("planner.bed_depth_m={depth:?}"));
    }
    Ok(overrides)
}

/// `text` as a TOML basic string.
fn toml_string(text: &str) -> String {
    toml::Value::String(text.to_owned()).to_string()
}
