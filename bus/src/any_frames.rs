//! Particle frames of [`AnyBus`]: each call goes to the chosen transport.

use crate::any_bus::AnyBus;
use crate::frames::{FrameTransport, PublishFrame, SubscribeFrame};
use crate::iceoryx_frames::{IceoryxFramePublisher, IceoryxFrameSubscriber};
use crate::transport::BusError;
use crate::wire::WireRejects;
use crate::zenoh_frames::{ZenohFramePublisher, ZenohFrameSubscriber};
use crate::{FrameHeader, Sphere};
use std::time::Duration;

/// A frame publisher of [`AnyBus`].
pub enum AnyFramePublisher {
    /// Shared memory (boxed: the ports differ much in size).
    Iceoryx(Box<IceoryxFramePublisher>),
    /// Zenoh.
    Zenoh(Box<ZenohFramePublisher>),
}

/// A frame subscriber of [`AnyBus`].
pub enum AnyFrameSubscriber {
    /// Shared memory (boxed, as the publisher).
    Iceoryx(Box<IceoryxFrameSubscriber>),
    /// Zenoh.
    Zenoh(Box<ZenohFrameSubscriber>),
}

impl PublishFrame for AnyFramePublisher {
    fn publish_frame(
        &self,
        header: FrameHeader,
        count: usize,
        sphere_at: impl FnMut(usize) -> Sphere,
    ) -> Result<(), BusError> {
        match self {
            Self::Iceoryx(p) => p.publish_frame(header, count, sphere_at),
            Self::Zenoh(p) => p.publish_frame(header, count, sphere_at),
        }
    }
}

impl SubscribeFrame for AnyFrameSubscriber {
    fn receive_frame<R>(
        &self,
        timeout: Duration,
        read: impl FnOnce(&FrameHeader, &[Sphere]) -> R,
    ) -> Result<Option<R>, BusError> {
        match self {
            Self::Iceoryx(s) => s.receive_frame(timeout, read),
            Self::Zenoh(s) => s.receive_frame(timeout, read),
        }
    }

    fn wire_rejects(&self) -> WireRejects {
        match self {
            Self::Iceoryx(s) => s.wire_rejects(),
            Self::Zenoh(s) => s.wire_rejects(),
        }
    }
}

impl FrameTransport for AnyBus {
    type FramePublisher = AnyFramePublisher;
    type FrameSubscriber = AnyFrameSubscriber;

    fn frame_publisher(&self, max_spheres: usize) -> Result<AnyFramePublisher, BusError> {
        Ok(match self {
            Self::Iceoryx(b) => {
                AnyFramePublisher::Iceoryx(Box::new(b.frame_publisher(max_spheres)?))
            }
            Self::Zenoh(b) => AnyFramePublisher::Zenoh(Box::new(b.frame_publisher(max_spheres)?)),
        })
    }

    fn frame_subscriber(&self) -> Result<AnyFrameSubscriber, BusError> {
        Ok(match self {
            Self::Iceoryx(b) => AnyFrameSubscriber::Iceoryx(Box::new(b.frame_subscriber()?)),
            Self::Zenoh(b) => AnyFrameSubscriber::Zenoh(Box::new(b.frame_subscriber()?)),
        })
    }

    fn frame_subscriber_count(&self) -> Result<usize, BusError> {
        match self {
            Self::Iceoryx(b) => b.frame_subscriber_count(),
            Self::Zenoh(b) => b.frame_subscriber_count(),
        }
    }
}
