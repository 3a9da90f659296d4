//! What the world (`sim`) and the planner both need: the monopod's parameters, the
//! 1D hybrid hopper dynamics on a unidirectional-spring ground (thesis §4.1–4.2),
//! the RFT α(β, γ) Fourier model (thesis Chapter 3) whose α_z at the foot's
//! attitude is a ground's stiffness, the ground calibrated from DEM
//! intrusions of the foot, the drag on a foot pulled out of the grains and
//! the bed's elastic push as it lets the foot go.
//!
//! Everything here is SI (m, kg, s, N). The thesis's N/cm³ appears only at the
//! edges, in names ending `_n_per_cm3`.

pub mod calibrated_ground;
pub mod dynamics;
pub mod extraction;
pub mod hopper;
pub mod input_file;
pub mod poly;
pub mod rebound;
pub mod rft;

pub use calibrated_ground::{CalibratedGround, CalibrationError, ReleaseTest, SpeedFit};
pub use dynamics::{
    step, step_with_tangent, time_to_rest, time_to_rest_tangent, GroundPhase, StepError,
    StepReport, Tangent,
};
pub use extraction::ExtractionDrag;
pub use hopper::{GroundSpring, HopperParams, HopperState};
pub use poly::Polynomial;
pub use rebound::Rebound;
pub use rft::{RftError, RftModel};
