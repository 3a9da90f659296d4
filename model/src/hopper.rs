//! Monopod parameters and state (thesis Table 4.1, Fig. 4.1).

use serde::{Deserialize, Serialize};

/// Physical parameters of the two-mass monopod: a body and a flat foot joined by a
/// linear motor whose force `u > 0` pushes them apart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HopperParams {
    /// Body mass `m_b` in kg (thesis: 1.25).
    pub body_mass_kg: f64,
    /// Foot mass `m_f` in kg (thesis: 0.25).
    pub foot_mass_kg: f64,
    /// Foot width (x) in m (thesis: 0.05).
    pub foot_width_m: f64,
    /// Foot length (y) in m (thesis: 0.05).
    pub foot_length_m: f64,
    /// Foot thickness (z) in m (thesis: 0.1, so that no grains heap on top of
    /// it); used by the DEM ground only.
    pub foot_thickness_m: f64,
    /// Body–foot spacing `q_b − q_f` at impact and in flight, in m (thesis: 0.25).
    pub leg_length_m: f64,
    /// Lower stroke limit of `q_b − q_f`, in m (thesis: 0).
    pub stroke_min_m: f64,
    /// Upper stroke limit of `q_b − q_f`, in m (thesis: 0.5).
    pub stroke_max_m: f64,
    /// Largest motor force magnitude, in N (default 90).
    pub motor_force_limit_n: f64,
    /// Gravitational acceleration, in m/s² (thesis: 9.81).
    pub gravity_mps2: f64,
}

impl Default for HopperParams {
    fn default() -> Self {
        Self {
            body_mass_kg: 1.25,
            foot_mass_kg: 0.25,
            foot_width_m: 0.05,
            foot_length_m: 0.05,
            foot_thickness_m: 0.1,
            leg_length_m: 0.25,
            stroke_min_m: 0.0,
            stroke_max_m: 0.5,
            motor_force_limit_n: 90.0,
            gravity_mps2: 9.81,
        }
    }
}

impl HopperParams {
    /// Total mass `m_b + m_f` in kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.body_mass_kg + self.foot_mass_kg
    }

    /// Foot contact area in m².
    pub fn foot_area_m2(&self) -> f64 {
        self.foot_width_m * self.foot_length_m
    }

    /// The state at touchdown: foot at the surface, body at the leg length above it,
    /// both moving at the impact velocity `v0` (thesis Eq. 4.5).
    pub fn touchdown_state(&self, v0: f64) -> HopperState {
        HopperState {
            body_height_m: self.leg_length_m,
            foot_height_m: 0.0,
            body_velocity_mps: v0,
            foot_velocity_mps: v0,
        }
    }
}

/// The unidirectional ground spring of thesis Eq. 4.1: `f_g = −k_g q_f` while yielding.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroundSpring {
    /// Ground stiffness `k_g` in N/m (thesis: 625).
    pub stiffness_n_per_m: f64,
}

impl GroundSpring {
    /// `k_g = α_z · A` from a stress gradient in N/cm³ and a foot area in m².
    pub fn from_alpha(alpha_z_n_per_cm3: f64, foot_area_m2: f64) -> Self {
        Self {
            stiffness_n_per_m: alpha_z_n_per_cm3 * 1e6 * foot_area_m2,
        }
    }
}

/// Heights are measured from the undisturbed ground surface, upward positive; the
/// foot is below the surface when `foot_height_m < 0`.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct HopperState {
    /// Body height `q_b` in m.
    pub body_height_m: f64,
    /// Foot height `q_f` in m.
    pub foot_height_m: f64,
    /// Body velocity `q̇_b` in m/s.
    pub body_velocity_mps: f64,
    /// Foot velocity `q̇_f` in m/s.
    pub foot_velocity_mps: f64,
}

impl HopperState {
    /// Centre-of-mass height in m.
    pub fn com_height_m(&self, p: &HopperParams) -> f64 {
        (p.body_mass_kg * self.body_height_m + p.foot_mass_kg * self.foot_height_m)
            / p.total_mass_kg()
    }

    /// Centre-of-mass velocity in m/s.
    pub fn com_velocity_mps(&self, p: &HopperParams) -> f64 {
        (p.body_mass_kg * self.body_velocity_mps + p.foot_mass_kg * self.foot_velocity_mps)
            / p.total_mass_kg()
    }

    /// Leg length `q_b − q_f` in m.
    pub fn spacing_m(&self) -> f64 {
        self.body_height_m - self.foot_height_m
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.body_height_m.is_finite()
            && self.foot_height_m.is_finite()
            && self.body_velocity_mps.is_finite()
            && self.foot_velocity_mps.is_finite()
    }
}
