//! Checks of a run on DEM ground (`ground.world = "dem"`): the bed, law and
//! step sections, and how the robot's foot and clock fit them.

use crate::intrude_validate::validate_contact;
use crate::validate::{invalid, is_multiple, positive};
use crate::{ConfigError, GroundWorld, RunConfig};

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
