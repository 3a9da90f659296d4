//! The RFT force on a flat plate in the x–z plane (Li et al. 2013, thesis
//! Chapter 3): every element of the plate below the surface feels a stress
//! α(β, γ)·depth, with β the plate's attack angle and γ the angle of its
//! velocity; the fitted |α| give the magnitudes and each component opposes the
//! motion, as the thesis prescribes.
//!
//! Conventions are the DEM intrusion's (`granhop_lab::intrusion`): the
//! plate's long axis is its local x turned by β about +y, so the axis runs
//! along `(cos β, −sin β)` in (x, z); the velocity is `v (−cos γ, −sin γ)`, so
//! γ = π/2 is straight down and γ < 0 extracts.

use granhop_model::rft::RftModel;

/// N/cm³ in N/m³.
const N_PER_M3_PER_N_PER_CM3: f64 = 1e6;

/// A thin rigid plate: length along its axis, width across (y), attack angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RftPlate {
    /// Extent along the plate's axis, m.
    pub length_m: f64,
    /// Extent across (y), m.
    pub width_m: f64,
    /// Attack angle β, rad.
    pub beta_rad: f64,
}

/// The intrusion angle γ of a velocity `(v_x, v_z)`, rad in (−π, π]
/// (γ = π/2 for straight down).
pub fn intrusion_angle(velocity_xz_mps: [f64; 2]) -> f64 {
    (-velocity_xz_mps[1]).atan2(-velocity_xz_mps[0])
}

impl RftPlate {
    /// ∫ depth dA over the part of the plate below the surface, m³, with its
    /// centre `center_depth_m` below the surface (negative: above).
    pub fn depth_integral_m3(&self, center_depth_m: f64) -> f64 {
        // Depth along the axis: d(s) = d_c + s sin β for s in −L/2 … L/2.
        let half = self.length_m / 2.0;
        let slope = self.beta_rad.sin().abs();
        let deepest = center_depth_m + slope * half;
        let shallowest = center_depth_m - slope * half;
        let along = if shallowest >= 0.0 {
            self.length_m * center_depth_m
        } else if deepest <= 0.0 {
            0.0
        } else {
            // Only a triangle of the depth profile is below the surface.
            deepest * deepest / (2.0 * slope)
        };
        along * self.width_m
    }

    /// The ground's force on the plate `(F_x, F_z)`, N, with its centre
    /// `center_depth_m` below a flat surface and moving at `velocity_xz_mps`.
    /// A component of the velocity that is zero (below 1e-9 of the speed, as
    /// `cos 90°` computes) gets no force.
    pub fn force_n(
        &self,
        model: &RftModel,
        center_depth_m: f64,
        velocity_xz_mps: [f64; 2],
    ) -> [f64; 2] {
        let [vx, vz] = velocity_xz_mps;
        if vx == 0.0 && vz == 0.0 {
            return [0.0, 0.0];
        }
        let gamma = intrusion_angle(velocity_xz_mps);
        let integral = self.depth_integral_m3(center_depth_m) * N_PER_M3_PER_N_PER_CM3;
        let speed = vx.hypot(vz);
        let against = |v: f64| {
            if v.abs() <= 1e-9 * speed {
                0.0
            } else {
                -v.signum()
            }
        };
        [
            against(vx) * model.alpha_x_n_per_cm3(self.beta_rad, gamma).abs() * integral,
            against(vz) * model.alpha_z_n_per_cm3(self.beta_rad, gamma).abs() * integral,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_model::rft::FourierTerm;
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_6};

    /// α_z = 0.3, α_x = 0.1 N/cm³ everywhere.
    fn flat_model() -> RftModel {
        RftModel {
            order: 1,
            terms: vec![FourierTerm {
                m: 0,
                n: 0,
                a: 0.3,
                b: 0.0,
                c: 0.1,
                d: 0.0,
            }],
        }
    }

    fn plate(beta_rad: f64) -> RftPlate {
        RftPlate {
            length_m: 0.05,
            width_m: 0.05,
            beta_rad,
        }
    }

    #[test]
    fn a_level_plate_going_down_feels_alpha_z_area_depth_upwards() {
        let f = plate(0.0).force_n(&flat_model(), 0.04, [0.0, -0.03]);
        // 0.3 N/cm³ · 25 cm² · 4 cm = 30 N.
        assert!((f[1] - 30.0).abs() < 1e-9, "{f:?}");
        assert_eq!(f[0], 0.0);
        let rounded = plate(0.0).force_n(
            &flat_model(),
            0.04,
            [-0.03 * 90f64.to_radians().cos(), -0.03],
        );
        assert_eq!(rounded[0], 0.0, "cos 90° is not a horizontal motion");
        let up = plate(0.0).force_n(&flat_model(), 0.04, [0.0, 0.03]);
        assert!((up[1] + 30.0).abs() < 1e-9, "extraction pulls down: {up:?}");
    }

    #[test]
    fn each_component_opposes_the_motion() {
        let f = plate(0.0).force_n(&flat_model(), 0.02, [-0.02, -0.02]);
        assert!(f[0] > 0.0 && f[1] > 0.0, "{f:?}");
        assert!((f[0] / f[1] - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn a_tilted_plate_integrates_its_depth_profile() {
        let p = plate(FRAC_PI_6);
        // Fully buried: the mean depth is the centre's.
        assert!((p.depth_integral_m3(0.03) - 0.05 * 0.05 * 0.03).abs() < 1e-15);
        // Centre at the surface: a triangle of length L/2, deepest L/2 sin β.
        let deepest = 0.025 * 0.5;
        assert!((p.depth_integral_m3(0.0) - 0.5 * 0.025 * deepest * 0.05).abs() < 1e-15);
        assert_eq!(p.depth_integral_m3(-0.02), 0.0);
        assert_eq!(plate(0.0).depth_integral_m3(-1e-9), 0.0);
    }

    #[test]
    fn intrusion_angles_follow_the_dem_convention() {
        assert!((intrusion_angle([0.0, -1.0]) - FRAC_PI_2).abs() < 1e-15);
        assert!((intrusion_angle([0.0, 1.0]) + FRAC_PI_2).abs() < 1e-15);
        assert!((intrusion_angle([-1.0, -1.0]) - FRAC_PI_2 / 2.0).abs() < 1e-15);
    }
}
