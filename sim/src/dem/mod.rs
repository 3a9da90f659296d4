//! The DEM engine (issue 2), in progress: Hertz–Mindlin contact laws, spheres in
//! structure-of-arrays storage, a cell-grid Verlet list, plane walls, box
//! intruders, the parallel, thread-count-independent step and the time-step
//! check. Beds, snapshots and the intrusion experiment come next (see the issue).

pub mod bed;
pub mod intruder;
pub mod law;
pub mod neighbours;
pub mod timestep;
pub mod world;

pub use bed::{settle, BedError, BedSpec, SplitMix64};
pub use intruder::{Intruder, Motion};
pub use law::{ContactLaw, ContactPair, ContactResult};
pub use neighbours::NeighbourList;
pub use timestep::{check as check_time_step, contact_times, TimeStepError};
pub use world::{DemWorld, Particles, Wall};
