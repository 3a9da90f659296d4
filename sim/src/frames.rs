//! The sim's particle frames: at `frames.rate_hz` of sim time (rounded to
//! whole control ticks), the world as a frame on the frame topic, published
//! before the state of the same tick.

use crate::hop_world::{Counters, HopWorld};
use granhop_bus::{BusError, FrameTransport, PublishFrame};
use granhop_config::RunConfig;

/// When and where the sim publishes frames.
pub(crate) struct FrameSchedule<P> {
    /// The publisher and the ticks from one frame to the next (`None`: frames off).
    publisher: Option<(P, u64)>,
}

impl<P: PublishFrame> FrameSchedule<P> {
    /// A publisher sized for `world`'s spheres if `frames.rate_hz` asks for frames.
    pub(crate) fn open<T, W>(bus: &T, cfg: &RunConfig, world: &W) -> Result<Self, BusError>
    where
        T: FrameTransport<FramePublisher = P>,
        W: HopWorld,
    {
        let publisher = cfg
            .frames
            .ticks_per_frame(cfg.timing.control_rate_hz)
            .map(|every| Ok::<_, BusError>((bus.frame_publisher(world.sphere_count())?, every)))
            .transpose()?;
        Ok(Self { publisher })
    }

    /// Publishes the frame of tick `seq` if one is due, counting it.
    pub(crate) fn on_tick<W: HopWorld>(
        &self,
        world: &W,
        seq: u64,
        counters: &mut Counters,
    ) -> Result<(), BusError> {
        if let Some((publisher, every)) = &self.publisher {
            if seq % every == 0 {
                world.publish_frame(publisher, counters.frames_published)?;
                counters.frames_published += 1;
            }
        }
        Ok(())
    }

    /// Whether frames are published (the sim then waits for the recorder's
    /// frame subscriber as well before tick 0).
    pub(crate) fn enabled(&self) -> bool {
        self.publisher.is_some()
    }
}
