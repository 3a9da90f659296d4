//! Particle frames on shared memory: one iceoryx2 publish-subscribe service of
//! `[Sphere]` slices with a [`FrameHeader`] user header per run, and an event
//! service to wake subscribers. The sim loans a slice from its segment and
//! writes every sphere in place; a subscriber reads the sample where it lies.

use crate::frames::{
    frames_service_name, unix_now_ns, FrameTransport, PublishFrame, SubscribeFrame, FRAMES_LEAF,
};
use crate::iceoryx::{
    open_error, poll_then_wait, retry_open, service_name, Iceoryx, MAX_NODES, MAX_PUBLISHERS,
};
use crate::transport::BusError;
use crate::{FrameHeader, Sphere};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::time::Duration;

/// Frames each subscriber can hold; later frames skip a subscriber that holds
/// this many until it reads (as on every topic, see [`crate::iceoryx::qos`]):
/// frames are big (a million spheres are 20 MB) and the segment holds this
/// many per subscriber.
pub const FRAME_BUFFER: usize = 4;
/// Frame subscribers a run admits (recorder, viewers, a benchmark).
pub const MAX_FRAME_SUBSCRIBERS: usize = 4;

type FramePorts = iceoryx2::service::port_factory::publish_subscribe::PortFactory<
    ipc::Service,
    [Sphere],
    FrameHeader,
>;

impl Iceoryx {
    fn frame_service(&self) -> Result<FramePorts, BusError> {
        let name = frames_service_name(&self.run_id);
        let service = service_name(&name)?;
        retry_open(|| {
            self.node
                .service_builder(&service)
                .publish_subscribe::<[Sphere]>()
                .user_header::<FrameHeader>()
                .enable_safe_overflow(false)
                .history_size(0)
                .subscriber_max_buffer_size(FRAME_BUFFER)
                .subscriber_max_borrowed_samples(1)
                .max_publishers(MAX_PUBLISHERS)
                .max_subscribers(MAX_FRAME_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
                .open_or_create()
        })
        .map_err(|e| open_error("frame service", &name, e))
    }

    fn frame_event(
        &self,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
        self.event(&service_name(&frames_service_name(&self.run_id))?)
    }
}

/// Publishes frames from the publisher's own shared-memory segment.
pub struct IceoryxFramePublisher {
    publisher: Publisher<ipc::Service, [Sphere], FrameHeader>,
    notifier: Notifier<ipc::Service>,
}

fn send_error(e: impl std::fmt::Debug) -> BusError {
    crate::iceoryx::send_error(FRAMES_LEAF, e)
}

fn receive_error(e: impl std::fmt::Debug) -> BusError {
    crate::iceoryx::receive_error(FRAMES_LEAF, e)
}

impl PublishFrame for IceoryxFramePublisher {
    fn publish_frame(
        &self,
        header: FrameHeader,
        count: usize,
        sphere_at: impl FnMut(usize) -> Sphere,
    ) -> Result<(), BusError> {
        let mut sample = self
            .publisher
            .loan_slice_uninit(count)
            .map_err(send_error)?;
        *sample.user_header_mut() = FrameHeader {
            sphere_count: count as u64,
            ..header
        };
        let mut sample = sample.write_from_fn(sphere_at);
        sample.user_header_mut().sent_unix_ns = unix_now_ns();
        sample.send().map_err(send_error)?;
        self.notifier.notify().map_err(send_error)?;
        Ok(())
    }
}

/// Receives frames as samples in the publisher's segment (no copy).
pub struct IceoryxFrameSubscriber {
    spin: Duration,
    subscriber: Subscriber<ipc::Service, [Sphere], FrameHeader>,
    listener: Listener<ipc::Service>,
}

impl SubscribeFrame for IceoryxFrameSubscriber {
    fn receive_frame<R>(
        &self,
        timeout: Duration,
        read: impl FnOnce(&FrameHeader, &[Sphere]) -> R,
    ) -> Result<Option<R>, BusError> {
        let sample = poll_then_wait(
            self.spin,
            timeout,
            &self.listener,
            || self.subscriber.receive().map_err(receive_error),
            receive_error,
        )?;
        Ok(sample.map(|s| read(s.user_header(), s.payload())))
    }
}

impl FrameTransport for Iceoryx {
    type FramePublisher = IceoryxFramePublisher;
    type FrameSubscriber = IceoryxFrameSubscriber;

    fn frame_publisher(&self, max_spheres: usize) -> Result<IceoryxFramePublisher, BusError> {
        let service = self.frame_service()?;
        let mut builder = service
            .publisher_builder()
            .initial_max_slice_len(max_spheres.max(1))
            .allocation_strategy(AllocationStrategy::Static)
            .backpressure_strategy(self.backpressure)
            .max_loaned_samples(1);
        if let Some(handler) = self.slow_subscriber_handler() {
            builder = builder.set_backpressure_handler(move |info| handler.handle(info));
        }
        let publisher = builder
            .create()
            .map_err(|e| open_error("frame publisher", FRAMES_LEAF, e))?;
        let notifier = self
            .frame_event()?
            .notifier_builder()
            .create()
            .map_err(|e| open_error("frame notifier", FRAMES_LEAF, e))?;
        Ok(IceoryxFramePublisher {
            publisher,
            notifier,
        })
    }

    fn frame_subscriber(&self) -> Result<IceoryxFrameSubscriber, BusError> {
        let subscriber = self
            .frame_service()?
            .subscriber_builder()
            .buffer_size(FRAME_BUFFER)
            .create()
            .map_err(|e| open_error("frame subscriber", FRAMES_LEAF, e))?;
        let listener = self
            .frame_event()?
            .listener_builder()
            .create()
            .map_err(|e| open_error("frame listener", FRAMES_LEAF, e))?;
        Ok(IceoryxFrameSubscriber {
            spin: self.spin,
            subscriber,
            listener,
        })
    }

    fn frame_subscriber_count(&self) -> Result<usize, BusError> {
        Ok(self
            .frame_service()?
            .dynamic_config()
            .number_of_subscribers())
    }
}
