//! Particle frames on Zenoh: each frame in its wire form
//! ([`crate::frames::encode_frame`]) on `granhop/<run-id>/frames`, sent
//! reliably with blocking congestion control (lossless), decoded and checked
//! on receipt; bytes that are not a frame are counted by reason and dropped.

use crate::frames::{
    decode_frame, encode_frame, frames_service_name, FrameTransport, PublishFrame, SubscribeFrame,
    FRAMES_LEAF,
};
use crate::transport::BusError;
use crate::wire::WireRejects;
use crate::zenoh_bus::{open_error, Role, Zenoh};
use crate::{FrameHeader, Sphere};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;
use zenoh::liveliness::LivelinessToken;
use zenoh::qos::CongestionControl;
use zenoh::Wait;

/// Publishes frames as their wire form.
pub struct ZenohFramePublisher {
    publisher: zenoh::pubsub::Publisher<'static>,
    _token: LivelinessToken,
}

impl PublishFrame for ZenohFramePublisher {
    fn publish_frame(
        &self,
        header: FrameHeader,
        count: usize,
        sphere_at: impl FnMut(usize) -> Sphere,
    ) -> Result<(), BusError> {
        self.publisher
            .put(encode_frame(&header, count, sphere_at))
            .wait()
            .map_err(|e| BusError::Send {
                topic: FRAMES_LEAF.into(),
                detail: e.to_string(),
            })
    }
}

/// Receives frames, decoded on arrival into an unbounded queue.
pub struct ZenohFrameSubscriber {
    queue: Receiver<(FrameHeader, Vec<Sphere>)>,
    rejects: Arc<Mutex<WireRejects>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _token: LivelinessToken,
}

impl SubscribeFrame for ZenohFrameSubscriber {
    fn receive_frame<R>(
        &self,
        timeout: Duration,
        read: impl FnOnce(&FrameHeader, &[Sphere]) -> R,
    ) -> Result<Option<R>, BusError> {
        match self.queue.recv_timeout(timeout) {
            Ok((header, spheres)) => Ok(Some(read(&header, &spheres))),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(BusError::Receive {
                topic: FRAMES_LEAF.into(),
                detail: "the zenoh session closed".into(),
            }),
        }
    }

    fn wire_rejects(&self) -> WireRejects {
        *self.rejects.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl FrameTransport for Zenoh {
    type FramePublisher = ZenohFramePublisher;
    type FrameSubscriber = ZenohFrameSubscriber;

    fn frame_publisher(&self, _max_spheres: usize) -> Result<ZenohFramePublisher, BusError> {
        let publisher = self
            .session
            .declare_publisher(frames_service_name(&self.run_id))
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| open_error("zenoh frame publisher", FRAMES_LEAF, e))?;
        Ok(ZenohFramePublisher {
            publisher,
            _token: self.announce(Role::Publisher, FRAMES_LEAF)?,
        })
    }

    fn frame_subscriber(&self) -> Result<ZenohFrameSubscriber, BusError> {
        let (sender, queue) = channel();
        let rejects = Arc::new(Mutex::new(WireRejects::default()));
        let counted = rejects.clone();
        let subscriber = self
            .session
            .declare_subscriber(frames_service_name(&self.run_id))
            .callback(move |sample| {
                let payload = sample.payload().to_bytes();
                match decode_frame(&payload) {
                    // A receiver that is gone has nobody left to tell.
                    Ok(frame) => drop(sender.send(frame)),
                    Err(e) => {
                        tracing::debug!(error = %e, "refused frame bytes");
                        counted
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .count(e);
                    }
                }
            })
            .wait()
            .map_err(|e| open_error("zenoh frame subscriber", FRAMES_LEAF, e))?;
        Ok(ZenohFrameSubscriber {
            queue,
            rejects,
            _subscriber: subscriber,
            _token: self.announce(Role::Subscriber, FRAMES_LEAF)?,
        })
    }

    fn frame_subscriber_count(&self) -> Result<usize, BusError> {
        self.count(Role::Subscriber, FRAMES_LEAF)
    }
}
