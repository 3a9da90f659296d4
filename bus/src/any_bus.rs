//! One transport type for process shells that choose theirs at start-up
//! (`--transport iceoryx|zenoh`): each call goes to the chosen one.

use crate::iceoryx::{Iceoryx, IceoryxPublisher, IceoryxSubscriber};
use crate::transport::{BusError, BusMessage, Publish, Subscribe, Transport};
use crate::wire::WireRejects;
use crate::zenoh_bus::{Zenoh, ZenohPublisher, ZenohSubscriber};
use crate::Topic;
use std::time::Duration;

/// Either transport.
pub enum AnyBus {
    /// Shared memory, on this machine.
    Iceoryx(Iceoryx),
    /// Zenoh, across machines.
    Zenoh(Zenoh),
}

/// A publisher of [`AnyBus`].
pub enum AnyPublisher<M: BusMessage> {
    /// See [`AnyBus::Iceoryx`] (ports are boxed: they differ much in size).
    Iceoryx(Box<IceoryxPublisher<M>>),
    /// See [`AnyBus::Zenoh`].
    Zenoh(Box<ZenohPublisher<M>>),
}

/// A subscriber of [`AnyBus`].
pub enum AnySubscriber<M: BusMessage> {
    /// See [`AnyBus::Iceoryx`] (boxed, as the publisher).
    Iceoryx(Box<IceoryxSubscriber<M>>),
    /// See [`AnyBus::Zenoh`].
    Zenoh(ZenohSubscriber<M>),
}

impl<M: BusMessage> Publish<M> for AnyPublisher<M> {
    fn publish(&self, message: &M) -> Result<(), BusError> {
        match self {
            Self::Iceoryx(p) => p.publish(message),
            Self::Zenoh(p) => p.publish(message),
        }
    }

    fn publish_to_all(&self, message: &M) -> Result<bool, BusError> {
        match self {
            Self::Iceoryx(p) => p.publish_to_all(message),
            Self::Zenoh(p) => p.publish_to_all(message),
        }
    }

    fn refresh(&self) -> Result<(), BusError> {
        match self {
            Self::Iceoryx(p) => p.refresh(),
            Self::Zenoh(p) => p.refresh(),
        }
    }
}

impl<M: BusMessage> Subscribe<M> for AnySubscriber<M> {
    fn try_receive(&self) -> Result<Option<M>, BusError> {
        match self {
            Self::Iceoryx(s) => s.try_receive(),
            Self::Zenoh(s) => s.try_receive(),
        }
    }

    fn receive_timeout(&self, timeout: Duration) -> Result<Option<M>, BusError> {
        match self {
            Self::Iceoryx(s) => s.receive_timeout(timeout),
            Self::Zenoh(s) => s.receive_timeout(timeout),
        }
    }

    fn wire_rejects(&self) -> WireRejects {
        match self {
            Self::Iceoryx(s) => s.wire_rejects(),
            Self::Zenoh(s) => s.wire_rejects(),
        }
    }
}

impl AnyBus {
    /// On iceoryx2, publishers that wait for a full subscriber instead of
    /// skipping it ([`Iceoryx::waiting_for_subscribers`]); Zenoh is unchanged.
    pub fn waiting_for_subscribers(self) -> Self {
        match self {
            Self::Iceoryx(b) => Self::Iceoryx(b.waiting_for_subscribers()),
            zenoh => zenoh,
        }
    }

    /// On iceoryx2, publishers that wait up to `wait` for a slow subscriber
    /// ([`Iceoryx::waiting_for_slow_subscribers`]); Zenoh is unchanged.
    pub fn waiting_for_slow_subscribers(self, wait: Duration) -> Self {
        match self {
            Self::Iceoryx(b) => Self::Iceoryx(b.waiting_for_slow_subscribers(wait)),
            zenoh => zenoh,
        }
    }
}

impl Transport for AnyBus {
    type Publisher<M: BusMessage> = AnyPublisher<M>;
    type Subscriber<M: BusMessage> = AnySubscriber<M>;

    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<AnyPublisher<M>, BusError> {
        Ok(match self {
            Self::Iceoryx(b) => AnyPublisher::Iceoryx(Box::new(b.publisher(topic)?)),
            Self::Zenoh(b) => AnyPublisher::Zenoh(Box::new(b.publisher(topic)?)),
        })
    }

    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<AnySubscriber<M>, BusError> {
        Ok(match self {
            Self::Iceoryx(b) => AnySubscriber::Iceoryx(Box::new(b.subscriber(topic)?)),
            Self::Zenoh(b) => AnySubscriber::Zenoh(b.subscriber(topic)?),
        })
    }

    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        match self {
            Self::Iceoryx(b) => b.subscriber_count::<M>(topic),
            Self::Zenoh(b) => b.subscriber_count::<M>(topic),
        }
    }

    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        match self {
            Self::Iceoryx(b) => b.publisher_count::<M>(topic),
            Self::Zenoh(b) => b.publisher_count::<M>(topic),
        }
    }

    fn termination_requested(&self) -> bool {
        match self {
            Self::Iceoryx(b) => b.termination_requested(),
            Self::Zenoh(b) => b.termination_requested(),
        }
    }
}
