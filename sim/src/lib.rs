//! The world: the monopod on the RFT (unidirectional-spring) ground or on a
//! DEM bed, advanced one control tick at a time by a pure step, and the sim
//! process that runs it against the controller over the bus, in lockstep or in
//! real time, through one tick loop.

pub mod bed_file;
pub mod bed_scene;
mod clock;
mod command_wait;
pub mod dem_hop;
mod frames;
pub mod hop_world;
mod pacing;
pub mod process;
mod run_end;
mod tick_loop;
pub mod world;

pub use dem_hop::DemHopWorld;
pub use hop_world::{Counters, HopWorld, TickReport, WorldError};
pub use world::RftWorld;
