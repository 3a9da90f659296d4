//! The DEM engine: Hertz–Mindlin contact laws, spheres in
//! structure-of-arrays storage kept in cell order, a flat cell grid and a half
//! Verlet list, plane walls, box bodies, the parallel,
//! thread-count-independent step and the time-step check, seeded beds with
//! settling, snapshots and the bench-kit data-file reader.
//!
//! It owns its parameter types ([`ContactLaw`], [`Lattice`], [`BedSpec`]);
//! with the `serde` feature they serialize, so a configuration can embed them.
//! It knows nothing of the robot, the bus or the configuration files.

pub mod bed;
pub mod checks;
pub mod grid;
pub mod intruder;
pub mod lammps;
pub mod law;
pub mod neighbours;
pub mod snapshot;
pub mod timestep;
pub mod world;

pub use bed::{settle, settle_for, BedError, BedSpec, Lattice, SplitMix64};
pub use checks::{SceneError, StepFault};
pub use intruder::{Intruder, Motion};
pub use lammps::{read_data, DataBed, DataError};
pub use law::{ContactLaw, ContactPair, ContactResult, CoulombCap, PreparedLaw};
pub use neighbours::NeighbourList;
pub use snapshot::{key_of, SnapshotError};
pub use timestep::{check as check_time_step, contact_times, TimeStepError};
pub use world::{simd_width, DemWorld, PairCensus, Particles, StageTimes, Wall};
