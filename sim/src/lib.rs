//! The world: the monopod on the RFT (unidirectional-spring) ground or on a
//! DEM bed, advanced one control tick at a time by a pure step, and the sim
//! process that runs it in lockstep with the controller over the bus.

pub mod bed_scene;
mod command_wait;
pub mod dem_hop;
mod frames;
pub mod hop_world;
pub mod process;
mod realtime;
pub mod world;

pub use dem_hop::DemHopWorld;
pub use hop_world::{Counters, HopWorld, TickReport, WorldError};
pub use world::RftWorld;
