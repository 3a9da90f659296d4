//! The offline thesis lab: experiments that run the DEM engine or the hop
//! outside the robot's processes: the plate-intrusion experiment of thesis
//! Chapter 2 (`granhop intrude`, and the foot drives of `granhop calibrate`),
//! and the re-execution of a recorded run's controller (`granhop replay
//! --reexecute`).

pub mod intrusion;
pub mod reexecute;

pub use intrusion::{
    check_path, drive, fit_alpha, place_plate, plate_rotation, plate_velocity, DriveProgress,
    ForceSample, Intrusion, IntrusionError, LinearFit,
};
