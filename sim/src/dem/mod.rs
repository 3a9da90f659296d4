//! The DEM engine: Hertz–Mindlin contact laws, spheres in
//! structure-of-arrays storage kept in cell order, a flat cell grid and a half
//! Verlet list, plane walls, box intruders, the parallel,
//! thread-count-independent step and the time-step check, seeded beds with
//! settling, snapshots and the bench-kit bed reader; scenes from configuration
//! with a settled-bed cache, and the plate-intrusion experiment of thesis
//! Chapter 2 (`granhop intrude`).

pub mod bed;
pub mod checks;
pub mod grid;
pub mod intruder;
pub mod intrusion;
pub mod lammps;
pub mod law;
pub mod neighbours;
pub mod scene;
pub mod snapshot;
pub mod timestep;
pub mod world;

pub use bed::{settle, BedError, BedSpec, SplitMix64};
pub use checks::{SceneError, StepFault};
pub use intruder::{Intruder, Motion};
pub use intrusion::{
    check_path, drive, fit_alpha, place_plate, plate_rotation, plate_velocity, DriveProgress,
    ForceSample, Intrusion, IntrusionError, LinearFit,
};
pub use lammps::{read_data, DataBed, DataError};
pub use law::{ContactLaw, ContactPair, ContactResult, PreparedLaw};
pub use neighbours::NeighbourList;
pub use scene::{prepare_bed, PreparedBed, SceneSetupError, SettleProgress};
pub use snapshot::{key_of, SnapshotError};
pub use timestep::{check as check_time_step, contact_times, TimeStepError};
pub use world::{DemWorld, Particles, Wall};
