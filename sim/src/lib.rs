//! The world: the monopod on the RFT (unidirectional-spring) ground, advanced one
//! control tick at a time by a pure step, and the sim process that runs it in
//! lockstep with the controller over the bus.

pub mod dem;
pub mod process;
pub mod world;

pub use world::{RftWorld, TickReport};
