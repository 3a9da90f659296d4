//! The offline thesis lab: experiments that run the DEM engine or the hop
//! outside the robot's processes. The plate-intrusion experiment of thesis
//! Chapter 2 (`granhop intrude`, and the foot drives of `granhop calibrate`).

pub mod intrusion;

pub use intrusion::{
    check_path, drive, fit_alpha, place_plate, plate_rotation, plate_velocity, DriveProgress,
    ForceSample, Intrusion, IntrusionError, LinearFit,
};
