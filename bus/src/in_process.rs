//! An in-process transport over channels, for unit tests of process loops. It has
//! no history: a subscriber sees only what is published after it subscribed.

use crate::frames::{FrameTransport, PublishFrame, SubscribeFrame};
use crate::transport::{BusError, BusMessage, Publish, Subscribe, Transport};
use crate::{FrameHeader, Sphere, Topic};
use std::any::Any;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

type Letter = Box<dyn Any + Send>;

/// A frame as the in-process bus hands it over (a copy: there is no shared memory).
type FrameLetter = (FrameHeader, Vec<Sphere>);

/// A bus inside one process; clones share the same topics.
#[derive(Clone, Default)]
pub struct InProcess {
    topics: Arc<Mutex<HashMap<Topic, Vec<Sender<Letter>>>>>,
    publishers: Arc<Mutex<HashMap<Topic, usize>>>,
    frames: Arc<Mutex<Vec<Sender<FrameLetter>>>>,
    stop: Arc<AtomicBool>,
}

impl InProcess {
    /// Asks every user of this bus to stop, as SIGTERM does for a process.
    pub fn request_termination(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Waits, for at most `within`, until `topic` has a subscriber; gives
    /// whether one came. A test that starts a process on a thread waits so
    /// before it publishes (the bus keeps no history).
    pub fn await_subscriber(&self, topic: Topic, within: Duration) -> bool {
        let deadline = Instant::now() + within;
        while self.subscribers_on(topic) == 0 {
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        true
    }

    /// How many subscribe to `topic`.
    fn subscribers_on(&self, topic: Topic) -> usize {
        self.topics
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .get(&topic)
            .map_or(0, Vec::len)
    }
}

/// Publisher of [`InProcess`].
pub struct InProcessPublisher {
    topic: Topic,
    bus: InProcess,
}

/// Subscriber of [`InProcess`].
pub struct InProcessSubscriber {
    topic: Topic,
    receiver: Receiver<Letter>,
}

impl InProcess {
    fn publishers_on(&self, topic: Topic, change: impl FnOnce(&mut usize)) -> usize {
        let mut all = self
            .publishers
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let count = all.entry(topic).or_default();
        change(count);
        *count
    }
}

impl Drop for InProcessPublisher {
    fn drop(&mut self) {
        self.bus
            .publishers_on(self.topic, |n| *n = n.saturating_sub(1));
    }
}

impl<M: BusMessage> Publish<M> for InProcessPublisher {
    fn publish(&self, message: &M) -> Result<(), BusError> {
        let mut topics = self
            .bus
            .topics
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        let senders = topics.entry(self.topic).or_default();
        senders.retain(|s| s.send(Box::new(*message)).is_ok());
        Ok(())
    }

    fn refresh(&self) -> Result<(), BusError> {
        Ok(())
    }
}

impl InProcessSubscriber {
    fn open<M: BusMessage>(&self, letter: Letter) -> Result<M, BusError> {
        letter
            .downcast::<M>()
            .map(|m| *m)
            .map_err(|_| BusError::Receive {
                topic: self.topic.to_string(),
                detail: "message of another type on this topic".into(),
            })
    }
}

impl<M: BusMessage> Subscribe<M> for InProcessSubscriber {
    fn try_receive(&self) -> Result<Option<M>, BusError> {
        self.receiver
            .try_recv()
            .ok()
            .map(|l| self.open(l))
            .transpose()
    }

    fn receive_timeout(&self, timeout: Duration) -> Result<Option<M>, BusError> {
        match self.receiver.recv_timeout(timeout) {
            Ok(letter) => self.open(letter).map(Some),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => Ok(None),
        }
    }
}

impl Transport for InProcess {
    type Publisher<M: BusMessage> = InProcessPublisher;
    type Subscriber<M: BusMessage> = InProcessSubscriber;

    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<InProcessPublisher, BusError> {
        self.publishers_on(topic, |n| *n += 1);
        Ok(InProcessPublisher {
            topic,
            bus: self.clone(),
        })
    }

    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<InProcessSubscriber, BusError> {
        let (sender, receiver) = channel();
        self.topics
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .entry(topic)
            .or_default()
            .push(sender);
        Ok(InProcessSubscriber { topic, receiver })
    }

    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        Ok(self.subscribers_on(topic))
    }

    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        Ok(self.publishers_on(topic, |_| {}))
    }

    fn termination_requested(&self) -> bool {
        self.stop.load(Ordering::SeqCst)
    }
}

/// Frame publisher of [`InProcess`].
pub struct InProcessFramePublisher {
    bus: InProcess,
}

/// Frame subscriber of [`InProcess`].
pub struct InProcessFrameSubscriber {
    receiver: Receiver<FrameLetter>,
}

impl PublishFrame for InProcessFramePublisher {
    fn publish_frame(
        &self,
        header: FrameHeader,
        count: usize,
        sphere_at: impl FnMut(usize) -> Sphere,
    ) -> Result<(), BusError> {
        let header = FrameHeader {
            sphere_count: count as u64,
            sent_unix_ns: crate::frames::unix_now_ns(),
            ..header
        };
        let spheres: Vec<Sphere> = (0..count).map(sphere_at).collect();
        self.bus
            .frames
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .retain(|s| s.send((header, spheres.clone())).is_ok());
        Ok(())
    }
}

impl SubscribeFrame for InProcessFrameSubscriber {
    fn receive_frame<R>(
        &self,
        timeout: Duration,
        read: impl FnOnce(&FrameHeader, &[Sphere]) -> R,
    ) -> Result<Option<R>, BusError> {
        Ok(self
            .receiver
            .recv_timeout(timeout)
            .ok()
            .map(|(header, spheres)| read(&header, &spheres)))
    }
}

impl FrameTransport for InProcess {
    type FramePublisher = InProcessFramePublisher;
    type FrameSubscriber = InProcessFrameSubscriber;

    fn frame_publisher(&self, _max_spheres: usize) -> Result<InProcessFramePublisher, BusError> {
        Ok(InProcessFramePublisher { bus: self.clone() })
    }

    fn frame_subscriber(&self) -> Result<InProcessFrameSubscriber, BusError> {
        let (sender, receiver) = channel();
        self.frames
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(sender);
        Ok(InProcessFrameSubscriber { receiver })
    }

    fn frame_subscriber_count(&self) -> Result<usize, BusError> {
        Ok(self
            .frames
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .len())
    }
}
