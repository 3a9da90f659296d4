//! The transport trait family: each process picks an implementation at its edge.

use crate::wire::{Wire, WireRejects};
use crate::{Schema, Topic};
use iceoryx2::prelude::ZeroCopySend;
use std::fmt::Debug;
use std::time::Duration;

/// A message type the bus can carry.
pub trait BusMessage: Schema + Wire + Copy + Debug + ZeroCopySend + Send + 'static {}
impl<T: Schema + Wire + Copy + Debug + ZeroCopySend + Send + 'static> BusMessage for T {}

/// A failure of the bus itself (not of a message's content).
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// A service or port could not be created or opened.
    #[error("cannot open {what} for topic {topic}: {detail}")]
    Open {
        /// Which kind of port.
        what: &'static str,
        /// The topic.
        topic: String,
        /// The transport's error.
        detail: String,
    },
    /// The transport's settings are unusable.
    #[error("{0}")]
    Config(String),
    /// Sending failed.
    #[error("cannot send on {topic}: {detail}")]
    Send {
        /// The topic.
        topic: String,
        /// The transport's error.
        detail: String,
    },
    /// Receiving failed.
    #[error("cannot receive on {topic}: {detail}")]
    Receive {
        /// The topic.
        topic: String,
        /// The transport's error.
        detail: String,
    },
}

/// Sends messages of one type on one topic.
pub trait Publish<M> {
    /// Sends `message` to every current subscriber (blocking while a lossless
    /// subscriber's buffer is full) and wakes them.
    fn publish(&self, message: &M) -> Result<(), BusError>;

    /// [`Publish::publish`], and whether every current subscriber got the
    /// message: a publisher that never waits skips a subscriber whose buffer
    /// is full. Transports that never skip one return true.
    fn publish_to_all(&self, message: &M) -> Result<bool, BusError> {
        self.publish(message).map(|()| true)
    }

    /// Connects subscribers that appeared since the last send and hands them the
    /// topic's history (iceoryx2 does this only on send): call it while idle on
    /// topics with history, so start order does not matter.
    fn refresh(&self) -> Result<(), BusError>;
}

/// Receives messages of one type on one topic, in order.
pub trait Subscribe<M> {
    /// The next message if one is waiting.
    fn try_receive(&self) -> Result<Option<M>, BusError>;
    /// The next message, waiting at most `timeout` (blocking; an implementation
    /// may poll briefly first, as the iceoryx2 one does).
    fn receive_timeout(&self, timeout: Duration) -> Result<Option<M>, BusError>;
    /// Received bytes refused before they became a message (wrong version, type
    /// or length), by reason: always zero where messages cannot be malformed
    /// (shared memory carries the typed struct itself).
    fn wire_rejects(&self) -> WireRejects {
        WireRejects::default()
    }
}

/// A bus: makes publishers and subscribers for the topics of one run.
pub trait Transport {
    /// Publisher type.
    type Publisher<M: BusMessage>: Publish<M>;
    /// Subscriber type.
    type Subscriber<M: BusMessage>: Subscribe<M>;
    /// A publisher on `topic`.
    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<Self::Publisher<M>, BusError>;
    /// A subscriber on `topic`.
    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<Self::Subscriber<M>, BusError>;
    /// How many subscribers `topic` has now (to wait for peers before tick 0).
    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError>;
    /// How many publishers `topic` has now (the sim waits for the controller's
    /// command publisher, not just for any subscriber of its state).
    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError>;
    /// Whether this process was asked to stop (SIGINT/SIGTERM).
    fn termination_requested(&self) -> bool;
}
