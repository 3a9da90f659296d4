//! the world: hopper on RFT ground, pure step, sim process
