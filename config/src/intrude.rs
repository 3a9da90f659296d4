//! The configuration of a plate-intrusion experiment (`granhop intrude`,
//! thesis Chapter 2): a DEM bed, a rigid plate driven into it at a fixed
//! orientation and velocity, and how α is extracted from the force.

use crate::dem::{BedSection, StepSection};
use granhop_dem::ContactLaw;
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
}

impl Default for PlateSection {
    fn default() -> Self {
        Self {
            size_m: [0.05, 0.05, 0.005],
            center_xy_m: None,
            start_gap_m: 0.003,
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
