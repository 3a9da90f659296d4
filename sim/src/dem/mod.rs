//! The DEM engine (issue 2), in progress: the contact laws so far. Particles,
//! neighbour search, walls, intruders and beds come next (see the issue).

pub mod law;

pub use law::{ContactLaw, ContactPair, ContactResult};
