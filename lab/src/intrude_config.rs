//! The configuration of a plate-intrusion experiment (`granhop intrude`,
//! thesis Chapter 2): a DEM bed, a rigid plate driven into it at a fixed
//! orientation and velocity, and how α is extracted from the force.

use granhop_config::validate::{duration, invalid, positive, within};
use granhop_config::validate_dem::{validate_contact, MAX_BOX_M};
use granhop_config::{BedSection, ConfigError, ConfigFile, ContactLaw, StepSection};
use serde::{Deserialize, Serialize};

/// A whole intrusion experiment.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntrudeConfig {
    /// The granular bed.
    pub bed: BedSection,
    /// The contact law (sphere–sphere, sphere–wall and sphere–plate).
    pub contact: ContactLaw,
    /// Time step, neighbour skin, gravity.
    pub step: StepSection,
    /// The plate.
    pub plate: PlateSection,
    /// Its motion and the α fit.
    pub intrusion: IntrusionSection,
}

/// The rigid plate (an oriented box).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlateSection {
    /// Edge lengths (x: along the motion's horizontal direction, y, z:
    /// thickness) before the attack-angle rotation, m.
    pub size_m: [f64; 3],
    /// Plate centre in x and y at the start, m (default: the path of the
    /// plate centred in the box).
    pub center_xy_m: Option<[f64; 2]>,
    /// Gap between the plate's lowest point and the top of the bed (the highest
    /// sphere at rest) at the start, m.
    pub start_gap_m: f64,
    /// Coulomb friction of the sphere–plate contacts, when it differs from
    /// the contact law's (0: a frictionless plate, e.g. to gauge Chrono's 2020
    /// mesh-torque bug, `docs/VALIDATION.md`).
    pub friction: Option<f64>,
    /// The plate's mass in its contacts' effective mass, `m M / (m + M)`, kg
    /// (Chrono::Gpu pairs each sphere with the plate mesh's mass: the thesis's
    /// Chapter 2 plate is 16.7 g); without it a sphere's own mass, as on a
    /// wall. The plate's motion is set, so only the contact law sees it.
    pub mass_kg: Option<f64>,
}

impl Default for PlateSection {
    fn default() -> Self {
        Self {
            size_m: [0.05, 0.05, 0.005],
            center_xy_m: None,
            start_gap_m: 0.003,
            friction: None,
            mass_kg: None,
        }
    }
}

/// The plate's motion and the extraction of α (as the thesis's tables were
/// extracted: `docs/VALIDATION.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntrusionSection {
    /// Attack angle β, degrees in [−90, 90]: the plate is turned about y by β,
    /// its leading (−x) edge raised for β > 0 (the thesis's tables' convention).
    pub beta_deg: f64,
    /// Intrusion angle γ, degrees: the plate moves with
    /// `v = speed (−cos γ, 0, −sin γ)` (90: straight down; α_x > 0 is a force
    /// against the horizontal motion, as in the thesis's tables). In (0, 180)
    /// an intrusion from above the surface; in (−180, 0) an extraction, as the
    /// thesis author's: the plate is first driven straight down at the same
    /// speed to `final_depth_m`, then moved along γ until its centre is back at
    /// the surface, and only that part is sampled.
    pub gamma_deg: f64,
    /// Speed, m/s (thesis: 0.01, 0.03, 0.05).
    pub speed_mps: f64,
    /// An intrusion ends when the plate centre is this deep below the surface;
    /// an extraction starts from this depth, m.
    pub final_depth_m: f64,
    /// The surface is the plate centre's height at the first `F_z` ≥ this, N
    /// (of a contact that lasts: one followed by a sample window without force
    /// was a stray sphere above the bed).
    pub surface_force_n: f64,
    /// Depths over which stress is fitted linearly, m (thesis: 2–7.5 cm).
    pub fit_depth_m: [f64; 2],
    /// Forces are averaged over windows of this length, one CSV row each, s.
    pub sample_interval_s: f64,
}

impl Default for IntrusionSection {
    fn default() -> Self {
        Self {
            beta_deg: 0.0,
            gamma_deg: 90.0,
            speed_mps: 0.03,
            final_depth_m: 0.08,
            surface_force_n: 0.01,
            fit_depth_m: [0.02, 0.075],
            sample_interval_s: 1e-3,
        }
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
        if let Some(mass) = self.plate.mass_kg {
            positive("plate.mass_kg", mass)?;
        }
        if let Some(mu) = self.plate.friction {
            within("plate.friction", mu, 0.0, 10.0)?;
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
    fn resolve_paths(&mut self, base: &std::path::Path) {
        self.bed.resolve_paths(base);
    }

    fn check(&self) -> Result<(), ConfigError> {
        self.validate()
    }
}

/// Loads an intrusion experiment from `path` with `overrides` (see [`granhop_config::load`]).
pub fn load_intrude(
    path: &std::path::Path,
    overrides: &[String],
) -> Result<IntrudeConfig, ConfigError> {
    granhop_config::load_file(path, overrides)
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
            "intrude_kit_small.toml",
            "intrude_chapter2_calibrated.toml",
            "intrude_chapter3.toml",
            "intrude_chapter3_grid.toml",
        ] {
            load_intrude(&configs().join(name), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }

    #[test]
    fn the_kit_scene_finds_its_bed_beside_the_config_and_caps_the_spring() {
        let cfg = load_intrude(&configs().join("intrude_kit_small.toml"), &[]).expect("loads");
        assert_eq!(
            cfg.bed.data_file,
            Some(configs().join("../../shared/bench/dem-peers/beds/bed_small.data.gz")),
            "a relative data_file is taken from the config's folder"
        );
        match cfg.contact {
            ContactLaw::Material { coulomb_cap, .. } => {
                assert_eq!(coulomb_cap, granhop_dem::CoulombCap::Spring, "the default")
            }
            other => panic!("the kit's law is the material one: {other:?}"),
        }
        let kit = configs().join("intrude_kit_small.toml");
        let e = load_intrude(&kit, &["bed.settle_time_s=0.5".to_owned()])
            .expect_err("a data file is not settled here")
            .to_string();
        assert!(
            e.contains("bed.settle_time_s = 0.5") && e.contains("data_file"),
            "{e}"
        );
    }

    #[test]
    fn the_chrono_law_cuts_its_normal_force_unless_told_it_may_pull() {
        let small = configs().join("intrude_small.toml");
        let pulls = |set: &[&str]| {
            let overrides: Vec<String> = set.iter().map(|s| s.to_string()).collect();
            load_intrude(&small, &overrides)
                .expect("loads")
                .contact
                .normal_force_may_pull()
        };
        assert!(!pulls(&[]), "the default cuts it at zero");
        assert!(pulls(&["contact.normal_force_may_pull=true"]));
        // The tagged law loses the field's name in serde's message; the section and the type stay.
        let e = refused(&["contact.normal_force_may_pull=1"]);
        assert!(e.contains("contact") && e.contains("boolean"), "{e}");
    }

    #[test]
    fn bad_values_are_refused_naming_the_field() {
        for (set, field) in [
            (
                &["bed.lattice_jitter_fraction=0.2"][..],
                "bed.lattice_jitter_fraction = 0.2",
            ),
            (&["bed.spheres=0"], "bed.spheres = 0"),
            (&["plate.friction=-1"], "plate.friction = -1"),
            (&["plate.mass_kg=0.0"], "plate.mass_kg = 0"),
            (&["bed.settle_time_s=9.0"], "bed.settle_time_s = 9"),
            (&["bed.settle_time_s=0.0"], "bed.settle_time_s = 0"),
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
