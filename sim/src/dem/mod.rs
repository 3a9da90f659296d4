//! The DEM engine (issue 2), in progress: Hertz–Mindlin contact laws, spheres in
//! structure-of-arrays storage, a cell-grid Verlet list, plane walls and the
//! parallel, thread-count-independent step. Intruders, beds, snapshots, the
//! time-step check and the intrusion experiment come next (see the issue).

pub mod law;
pub mod neighbours;
pub mod timestep;
pub mod world;

pub use law::{ContactLaw, ContactPair, ContactResult};
pub use neighbours::NeighbourList;
pub use timestep::{check as check_time_step, contact_times, TimeStepError};
pub use world::{DemWorld, Particles, Wall};
