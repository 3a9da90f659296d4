//! Checks of the DEM scene sections (the bed, the contact law, the step; of a
//! run and of the lab's files alike) and of a run on DEM ground
//! (`ground.world = "dem"`): how the robot's foot and clock fit them. The
//! time step is checked against the contact law when the scene is built (the
//! contact-time formulas live with the law).

use crate::dem::{BedSection, StepSection};
use crate::validate::{duration, invalid, is_multiple, non_negative, positive, within};
use crate::{ConfigError, GroundWorld, RunConfig};
use granhop_dem::ContactLaw;

/// Longest box edge accepted, m.
pub const MAX_BOX_M: f64 = 100.0;
/// Most spheres a bed may have.
const MAX_SPHERES: u32 = 20_000_000;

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
        duration("bed.max_settle_time_s", self.max_settle_time_s)?;
        if let Some(t) = self.settle_time_s {
            positive("bed.settle_time_s", t)?;
            within("bed.settle_time_s", t, 0.0, self.max_settle_time_s)?;
            if self.data_file.is_some() {
                return Err(invalid(
                    "bed.settle_time_s",
                    t,
                    "a bed read from bed.data_file is not settled here".to_owned(),
                ));
            }
        }
        Ok(())
    }

    /// Why `seed` cannot change this bed, if it cannot: it is read from
    /// `data_file` (the file holds one bed), or it is a lattice without
    /// jitter dropped at rest (the seed draws only those).
    pub fn seed_changes_nothing(&self) -> Option<String> {
        match &self.data_file {
            Some(path) => Some(format!("bed.data_file ({}) holds one bed", path.display())),
            None if self.lattice_jitter_fraction == 0.0
                && self.initial_speed_range_mps == [0.0, 0.0] =>
            {
                Some(
                    "bed.seed changes nothing in a lattice without jitter dropped at rest \
                     (bed.lattice_jitter_fraction = 0, bed.initial_speed_range_mps = [0, 0]); \
                     set either"
                        .to_owned(),
                )
            }
            None => None,
        }
    }

    /// Refuses `count` > 1 bed realisations (the values of `field`, e.g. a
    /// sweep's `seeds`) where the seed cannot change the bed
    /// ([`BedSection::seed_changes_nothing`]): its seeds would all be the
    /// same spheres, and their spread a silent zero.
    pub fn check_realisations(&self, field: &'static str, count: usize) -> Result<(), ConfigError> {
        match self.seed_changes_nothing() {
            Some(why) if count > 1 => Err(invalid(
                field,
                count,
                format!("{why}: its seeds would all be the same spheres"),
            )),
            _ => Ok(()),
        }
    }
}

/// Checks the contact law's parameters (the `[contact]` section).
pub fn validate_contact(law: &ContactLaw) -> Result<(), ConfigError> {
    match *law {
        ContactLaw::Chrono {
            normal_stiffness_n_per_m,
            normal_damping_per_s,
            tangential_stiffness_n_per_m,
            tangential_damping_per_s,
            friction,
            ..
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
            ..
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
        if let Some(settle) = self.settle_dt_s {
            positive("step.settle_dt_s", settle)?;
            within("step.settle_dt_s", settle, 0.0, 0.01)?;
        }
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

impl RunConfig {
    /// The DEM sections and the foot in the bed, when the world is DEM.
    pub(crate) fn validate_dem_ground(&self) -> Result<(), ConfigError> {
        positive("robot.foot_thickness_m", self.robot.foot_thickness_m)?;
        if self.ground.world != GroundWorld::Dem {
            return Ok(());
        }
        self.bed.validate()?;
        validate_contact(&self.contact)?;
        self.step.validate()?;
        if self.ground.world_stiffness_scale != 1.0 {
            return Err(invalid(
                "ground.world_stiffness_scale",
                self.ground.world_stiffness_scale,
                "scales the RFT world only: on DEM ground the grains are the ground (set 1)",
            ));
        }
        let g = self.robot.gravity_mps2;
        if (self.step.gravity_z_mps2 + g).abs() > 1e-9 * g {
            return Err(invalid(
                "step.gravity_z_mps2",
                self.step.gravity_z_mps2,
                format!(
                    "must be -robot.gravity_mps2 = {}: grains and robot fall alike",
                    -g
                ),
            ));
        }
        let period = self.timing.control_period_s();
        if !is_multiple(period, self.step.dt_s) {
            return Err(invalid(
                "step.dt_s",
                self.step.dt_s,
                format!("the control period {period} s must be a whole multiple of the DEM step"),
            ));
        }
        self.validate_foot_in_box()
    }

    /// The foot, with a sphere diameter to spare, inside the box's footprint.
    fn validate_foot_in_box(&self) -> Result<(), ConfigError> {
        let [bx, by, _] = self.bed.box_size_m;
        let [cx, cy] = self.ground.foot_center_xy_m.unwrap_or([bx / 2.0, by / 2.0]);
        let gap = 2.0 * self.bed.sphere_radius_m;
        let spans = [
            (cx, self.robot.foot_width_m, bx),
            (cy, self.robot.foot_length_m, by),
        ];
        for (centre, side, edge) in spans {
            let fits = centre.is_finite()
                && centre - side / 2.0 >= gap
                && centre + side / 2.0 <= edge - gap;
            if !fits {
                return Err(invalid(
                    "ground.foot_center_xy_m",
                    format!("[{cx}, {cy}]"),
                    format!(
                        "the {}×{} m foot must lie inside the {bx}×{by} m box with a sphere diameter ({gap} m) to the walls",
                        self.robot.foot_width_m, self.robot.foot_length_m
                    ),
                ));
            }
        }
        Ok(())
    }
}
