//! Range checks on a DEM scene and an intrusion experiment. The time step is
//! checked against the contact law by the sim when it builds the scene (the
//! contact-time formulas live with the law).

use crate::dem::{BedSection, StepSection};
use crate::intrude::IntrudeConfig;
use crate::load::ConfigFile;
use crate::validate::{duration, invalid, non_negative, positive};
use crate::ConfigError;
use granhop_dem::ContactLaw;

/// Longest box edge accepted, m.
const MAX_BOX_M: f64 = 100.0;
/// Most spheres a bed may have.
const MAX_SPHERES: u32 = 20_000_000;

/// `value` must lie in `[lo, hi]`.
fn within(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(invalid(field, value, format!("must be in [{lo}, {hi}]")))
    }
}

impl BedSection {
    /// Checks the bed's values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        const BOX: [&str; 3] = [
            "bed.box_size_m[0]",
            "bed.box_size_m[1]",
            "bed.box_size_m[2]",
        ];
        for (field, &edge) in BOX.iter().zip(&self.box_size_m) {
            positive(field, edge)?;
            within(field, edge, 0.0, MAX_BOX_M)?;
        }
        positive("bed.sphere_radius_m", self.sphere_radius_m)?;
        let narrowest = self.box_size_m[0].min(self.box_size_m[1]);
        if 2.0 * self.sphere_radius_m > narrowest {
            return Err(invalid(
                "bed.sphere_radius_m",
                self.sphere_radius_m,
                format!("a sphere must fit the box ({narrowest} m wide)"),
            ));
        }
        positive(
            "bed.sphere_density_kg_per_m3",
            self.sphere_density_kg_per_m3,
        )?;
        if !(1..=MAX_SPHERES).contains(&self.spheres) {
            return Err(invalid(
                "bed.spheres",
                self.spheres,
                format!("must be in 1..={MAX_SPHERES}"),
            ));
        }
        within(
            "bed.lattice_spacing_factor",
            self.lattice_spacing_factor,
            1.0,
            10.0,
        )?;
        let room = (self.lattice_spacing_factor - 1.0) / 2.0;
        if !(self.lattice_jitter_fraction.is_finite()
            && self.lattice_jitter_fraction >= 0.0
            && self.lattice_jitter_fraction < room)
        {
            return Err(invalid(
                "bed.lattice_jitter_fraction",
                self.lattice_jitter_fraction,
                format!(
                    "must be in [0, {room}) so that lattice neighbours cannot overlap at spacing factor {}",
                    self.lattice_spacing_factor
                ),
            ));
        }
        within(
            "bed.lattice_floor_gap_m",
            self.lattice_floor_gap_m,
            0.0,
            MAX_BOX_M,
        )?;
        within(
            "bed.lattice_wall_gap_m",
            self.lattice_wall_gap_m,
            0.0,
            (narrowest / 2.0 - self.sphere_radius_m).max(0.0),
        )?;
        let [lo, hi] = self.initial_speed_range_mps;
        within("bed.initial_speed_range_mps[0]", lo, 0.0, 100.0)?;
        within("bed.initial_speed_range_mps[1]", hi, lo, 100.0)?;
        positive(
            "bed.settled_kinetic_energy_j",
            self.settled_kinetic_energy_j,
        )?;
        duration("bed.max_settle_time_s", self.max_settle_time_s)
    }
}

/// Checks the contact law's parameters (the `[contact]` section).
pub(crate) fn validate_contact(law: &ContactLaw) -> Result<(), ConfigError> {
    match *law {
        ContactLaw::Chrono {
            normal_stiffness_n_per_m,
            normal_damping_per_s,
            tangential_stiffness_n_per_m,
            tangential_damping_per_s,
            friction,
        } => {
            positive("contact.normal_stiffness_n_per_m", normal_stiffness_n_per_m)?;
            non_negative("contact.normal_damping_per_s", normal_damping_per_s)?;
            non_negative(
                "contact.tangential_stiffness_n_per_m",
                tangential_stiffness_n_per_m,
            )?;
            non_negative("contact.tangential_damping_per_s", tangential_damping_per_s)?;
            within("contact.friction", friction, 0.0, 10.0)
        }
        ContactLaw::Material {
            youngs_modulus_pa,
            poisson_ratio,
            restitution,
            friction,
        } => {
            positive("contact.youngs_modulus_pa", youngs_modulus_pa)?;
            if !(poisson_ratio.is_finite() && poisson_ratio > -1.0 && poisson_ratio < 0.5) {
                return Err(invalid(
                    "contact.poisson_ratio",
                    poisson_ratio,
                    "must be in (-1, 0.5)",
                ));
            }
            if !(restitution.is_finite() && restitution > 0.0 && restitution <= 1.0) {
                return Err(invalid(
                    "contact.restitution",
                    restitution,
                    "must be in (0, 1]",
                ));
            }
            within("contact.friction", friction, 0.0, 10.0)
        }
    }
}

impl StepSection {
    /// Checks the step's values (the contact-time check is the sim's).
    pub fn validate(&self) -> Result<(), ConfigError> {
        positive("step.dt_s", self.dt_s)?;
        within("step.dt_s", self.dt_s, 0.0, 0.01)?;
        positive("step.skin_factor", self.skin_factor)?;
        within("step.skin_factor", self.skin_factor, 0.0, 2.0)?;
        if !(self.gravity_z_mps2.is_finite() && self.gravity_z_mps2 < 0.0) {
            return Err(invalid(
                "step.gravity_z_mps2",
                self.gravity_z_mps2,
                "must be a finite number < 0 (the bed rests on the floor)",
            ));
        }
        Ok(())
    }
}

impl IntrudeConfig {
    /// Checks every value; the error names the first bad field and its value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.bed.validate()?;
        validate_contact(&self.contact)?;
        self.step.validate()?;
        self.validate_plate()?;
        self.validate_intrusion()
    }

    fn validate_plate(&self) -> Result<(), ConfigError> {
        const SIZE: [&str; 3] = ["plate.size_m[0]", "plate.size_m[1]", "plate.size_m[2]"];
        for (field, &edge) in SIZE.iter().zip(&self.plate.size_m) {
            positive(field, edge)?;
            within(field, edge, 0.0, MAX_BOX_M)?;
        }
        if let Some([x, y]) = self.plate.center_xy_m {
            within("plate.center_xy_m[0]", x, 0.0, self.bed.box_size_m[0])?;
            within("plate.center_xy_m[1]", y, 0.0, self.bed.box_size_m[1])?;
        }
        within("plate.start_gap_m", self.plate.start_gap_m, 0.0, 1.0)
    }

    fn validate_intrusion(&self) -> Result<(), ConfigError> {
        let i = &self.intrusion;
        within("intrusion.beta_deg", i.beta_deg, -90.0, 90.0)?;
        if !(i.gamma_deg.is_finite() && i.gamma_deg.abs() < 180.0 && i.gamma_deg != 0.0) {
            return Err(invalid(
                "intrusion.gamma_deg",
                i.gamma_deg,
                "must be in (0, 180) for an intrusion (the plate moves down into the bed) or in \
                 (-180, 0) for an extraction (inserted straight down, then moved up along gamma)",
            ));
        }
        positive("intrusion.speed_mps", i.speed_mps)?;
        within("intrusion.speed_mps", i.speed_mps, 0.0, 10.0)?;
        positive("intrusion.final_depth_m", i.final_depth_m)?;
        within(
            "intrusion.final_depth_m",
            i.final_depth_m,
            0.0,
            self.bed.box_size_m[2],
        )?;
        positive("intrusion.surface_force_n", i.surface_force_n)?;
        let [from, to] = i.fit_depth_m;
        within("intrusion.fit_depth_m[0]", from, 0.0, i.final_depth_m)?;
        if !(to.is_finite() && to > from && to <= i.final_depth_m) {
            return Err(invalid(
                "intrusion.fit_depth_m[1]",
                to,
                format!(
                    "must be in ({from}, {}] (above the start, at most intrusion.final_depth_m)",
                    i.final_depth_m
                ),
            ));
        }
        duration("intrusion.sample_interval_s", i.sample_interval_s)?;
        if i.sample_interval_s < self.step.dt_s {
            return Err(invalid(
                "intrusion.sample_interval_s",
                i.sample_interval_s,
                format!("must be at least one step ({} s)", self.step.dt_s),
            ));
        }
        Ok(())
    }
}

impl ConfigFile for IntrudeConfig {
    fn check(&self) -> Result<(), ConfigError> {
        self.validate()
    }
}

/// Loads an intrusion experiment from `path` with `overrides` (see [`crate::load`]).
pub fn load_intrude(
    path: &std::path::Path,
    overrides: &[String],
) -> Result<IntrudeConfig, ConfigError> {
    crate::load::load_file(path, overrides)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn configs() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
    }

    fn refused(overrides: &[&str]) -> String {
        let path = configs().join("intrude_small.toml");
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        load_intrude(&path, &overrides)
            .expect_err("must be refused")
            .to_string()
    }

    #[test]
    fn defaults_and_the_shipped_scenes_are_valid() {
        IntrudeConfig::default().validate().expect("defaults");
        for name in [
            "intrude_small.toml",
            "intrude_chapter2.toml",
            "intrude_chapter3.toml",
            "intrude_chapter3_grid.toml",
        ] {
            load_intrude(&configs().join(name), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn bad_values_are_refused_naming_the_field() {
        for (set, field) in [
            (
                &["bed.lattice_jitter_fraction=0.2"][..],
                "bed.lattice_jitter_fraction = 0.2",
            ),
            (&["bed.spheres=0"], "bed.spheres = 0"),
            (
                &["bed.box_size_m=[0.06, -0.06, 0.2]"],
                "bed.box_size_m[1] = -0.06",
            ),
            (
                &["bed.initial_speed_range_mps=[0.5, 0.4]"],
                "bed.initial_speed_range_mps[1] = 0.4",
            ),
            (&["contact.friction=-1.0"], "contact.friction = -1"),
            (
                &["intrusion.fit_depth_m=[0.01, 0.005]"],
                "intrusion.fit_depth_m[1] = 0.005",
            ),
            (
                &["intrusion.fit_depth_m=[0.01, 0.5]"],
                "intrusion.fit_depth_m[1] = 0.5",
            ),
            (&["intrusion.gamma_deg=0.0"], "intrusion.gamma_deg = 0"),
            (
                &["intrusion.gamma_deg=-180.0"],
                "intrusion.gamma_deg = -180",
            ),
            (&["intrusion.beta_deg=120.0"], "intrusion.beta_deg = 120"),
            (
                &["intrusion.sample_interval_s=1e-5"],
                "intrusion.sample_interval_s = 0.00001",
            ),
            (&["step.gravity_z_mps2=9.81"], "step.gravity_z_mps2 = 9.81"),
            (
                &["plate.center_xy_m=[0.5, 0.03]"],
                "plate.center_xy_m[0] = 0.5",
            ),
        ] {
            let e = refused(set);
            assert!(e.contains(field), "{set:?}: expected `{field}` in: {e}");
        }
        let e = refused(&["contact.law=\"hooke\""]);
        assert!(e.contains("hooke"), "{e}");
        let e = refused(&["contact.youngs_modulus_pa=1e8"]);
        assert!(
            e.contains("youngs_modulus_pa"),
            "a chrono law has no E: {e}"
        );
    }
}
