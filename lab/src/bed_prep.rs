//! What a DEM run needs before its processes start: the bed settled, the
//! ground calibrated, the bed's depth under the foot.

use crate::beds::settled_bed;
use granhop_config::{GroundModel, RunConfig};
use granhop_sim::dem_hop::first_contact_height;
use std::path::Path;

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
        // Absolute: a relative path in an override is read against the run
        // config's folder, not the folder of a relative bed cache.
        let file = std::path::absolute(&calibration.file)?;
        overrides.push(format!(
            "ground.calibration_file={}",
            toml_string(&file.display().to_string())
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
