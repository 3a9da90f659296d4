//! The iceoryx2 shared-memory transport: one publish-subscribe service and one
//! event service (for blocking wake-ups) per topic, with the shared QoS.

use crate::slow_subscribers::SlowSubscriberWait;
use crate::transport::{BusError, BusMessage, Publish, Subscribe, Transport};
use crate::Topic;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Queue sizes of a topic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    /// Samples a late subscriber receives on connecting.
    pub history: usize,
    /// Samples each subscriber can hold; further samples are not delivered to
    /// it until it reads (or, for a bus made [`Iceoryx::waiting_for_subscribers`],
    /// the publisher waits).
    pub buffer: usize,
}

/// Publishers, subscribers and nodes a service admits (iceoryx2's defaults are small).
pub const MAX_PUBLISHERS: usize = 8;
/// See [`MAX_PUBLISHERS`].
pub const MAX_SUBSCRIBERS: usize = 16;
/// See [`MAX_PUBLISHERS`].
pub const MAX_NODES: usize = 32;

/// The one QoS definition every process uses. No publisher waits for a
/// subscriber: one whose buffer is full (a recorder that stalls) misses the
/// samples published until it reads again, and nobody else notices, so a
/// stalled reader never stops the robot. State and command buffers hold 4 s
/// of ticks at 1 kHz, so a reader that merely falls behind loses nothing (in
/// lockstep the controller holds one state at a time); a recorder's losses
/// show as gaps in the recorded `seq`. Plans and requests keep one sample of
/// history so start order does not matter.
pub fn qos(topic: Topic) -> Qos {
    match topic {
        Topic::State | Topic::Command => Qos {
            history: 0,
            buffer: 4096,
        },
        Topic::PlanRequest | Topic::Plan => Qos {
            history: 1,
            buffer: 16,
        },
    }
}

/// An iceoryx2 node for one process of one run.
pub struct Iceoryx {
    pub(crate) node: Node<ipc::Service>,
    pub(crate) run_id: String,
    pub(crate) spin: Duration,
    pub(crate) backpressure: BackpressureStrategy,
    /// Lockstep: how long a publisher waits for a full subscriber before it
    /// skips it ([`crate::slow_subscribers`]); `None`: it skips it at once.
    pub(crate) slow_subscriber_wait: Option<Duration>,
    /// Set once iceoryx2 has reported SIGINT/SIGTERM: iceoryx2 hands a signal
    /// to one check only, and every later check must still see it.
    terminated: AtomicBool,
}

impl Iceoryx {
    /// A node for the run `run_id`. SIGINT/SIGTERM are caught by iceoryx2 and
    /// reported by [`Transport::termination_requested`].
    pub fn new(run_id: &str) -> Result<Self, BusError> {
        let node = NodeBuilder::new()
            .create::<ipc::Service>()
            .map_err(|e| open_error("node", run_id, e))?;
        Ok(Self {
            node,
            run_id: run_id.to_owned(),
            spin: DEFAULT_SPIN,
            backpressure: BackpressureStrategy::DiscardData,
            slow_subscriber_wait: None,
            terminated: AtomicBool::new(false),
        })
    }

    /// Makes this bus's publishers wait while a subscriber's buffer is full
    /// instead of skipping it: for a replay, which must hand every message to
    /// a slow reader, never for a process of a run.
    pub fn waiting_for_subscribers(mut self) -> Self {
        self.backpressure = BackpressureStrategy::RetryUntilDelivered;
        self
    }

    /// Makes this bus's publishers wait up to `wait` for a subscriber whose
    /// buffer is full before they skip it, and skip a stalled one at once for
    /// a while ([`crate::slow_subscribers`]): for the processes of a lockstep
    /// run, whose clock is the sim's.
    pub fn waiting_for_slow_subscribers(mut self, wait: Duration) -> Self {
        self.slow_subscriber_wait = Some(wait);
        self
    }

    /// The backpressure handler of a new publisher, if it has one.
    pub(crate) fn slow_subscriber_handler(&self) -> Option<SlowSubscriberWait> {
        match self.backpressure {
            BackpressureStrategy::DiscardData => {
                self.slow_subscriber_wait.map(SlowSubscriberWait::new)
            }
            BackpressureStrategy::RetryUntilDelivered => None,
        }
    }

    /// Sets how long receives poll before blocking (zero: block at once).
    pub fn with_spin(mut self, spin: Duration) -> Self {
        self.spin = spin;
        self
    }

    fn name(&self, topic: Topic) -> Result<ServiceName, BusError> {
        service_name(&topic.service_name(&self.run_id))
    }

    fn pub_sub<M: BusMessage>(
        &self,
        topic: Topic,
    ) -> Result<
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, M, ()>,
        BusError,
    > {
        let q = qos(topic);
        let name = self.name(topic)?;
        retry_open(|| {
            self.node
                .service_builder(&name)
                .publish_subscribe::<M>()
                .enable_safe_overflow(false)
                .history_size(q.history)
                .subscriber_max_buffer_size(q.buffer)
                .subscriber_max_borrowed_samples(4)
                .max_publishers(MAX_PUBLISHERS)
                .max_subscribers(MAX_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
                .open_or_create()
        })
        .map_err(|e| open_error("publish-subscribe service", &topic.to_string(), e))
    }

    pub(crate) fn event(
        &self,
        name: &ServiceName,
    ) -> Result<iceoryx2::service::port_factory::event::PortFactory<ipc::Service>, BusError> {
        retry_open(|| {
            self.node
                .service_builder(name)
                .event()
                .max_notifiers(MAX_PUBLISHERS)
                .max_listeners(MAX_SUBSCRIBERS)
                .max_nodes(MAX_NODES)
                .open_or_create()
        })
        .map_err(|e| open_error("event service", name.as_str(), e))
    }
}

/// `name` as an iceoryx2 service name.
pub(crate) fn service_name(name: &str) -> Result<ServiceName, BusError> {
    name.try_into()
        .map_err(|e| open_error("service name", name, e))
}

/// Tries to open a service this many times before giving up.
const OPEN_ATTEMPTS: u32 = 20;

/// `open` again, a few milliseconds apart, while it fails: iceoryx2's
/// `open_or_create` can fail transiently while another process creates the
/// same service or cleans up dead nodes (eclipse-iceoryx/iceoryx2#108, #1578),
/// seen as `DoesNotExist` when many runs start at once.
pub(crate) fn retry_open<T, E>(mut open: impl FnMut() -> Result<T, E>) -> Result<T, E> {
    let mut attempt = 1;
    loop {
        match open() {
            Err(_) if attempt < OPEN_ATTEMPTS => {
                attempt += 1;
                std::thread::sleep(std::time::Duration::from_millis(10));
            }
            result => return result,
        }
    }
}

pub(crate) fn open_error(what: &'static str, topic: &str, e: impl std::fmt::Debug) -> BusError {
    BusError::Open {
        what,
        topic: topic.to_owned(),
        detail: format!("{e:?}"),
    }
}

/// An iceoryx2 publisher with the notifier that wakes its subscribers.
pub struct IceoryxPublisher<M: BusMessage> {
    topic: Topic,
    service: iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, M, ()>,
    publisher: Publisher<ipc::Service, M, ()>,
    notifier: Notifier<ipc::Service>,
}

impl<M: BusMessage> IceoryxPublisher<M> {
    /// Sends `message` and wakes the subscribers; returns how many got it.
    fn send(&self, message: &M) -> Result<usize, BusError> {
        let failed = |e| send_error(&self.topic.to_string(), e);
        let sample = self.publisher.loan_uninit().map_err(failed)?;
        let delivered = sample
            .write_payload(*message)
            .send()
            .map_err(|e| send_error(&self.topic.to_string(), e))?;
        self.notifier
            .notify()
            .map_err(|e| send_error(&self.topic.to_string(), e))?;
        Ok(delivered)
    }
}

impl<M: BusMessage> Publish<M> for IceoryxPublisher<M> {
    fn publish(&self, message: &M) -> Result<(), BusError> {
        self.send(message).map(|_| ())
    }

    fn publish_to_all(&self, message: &M) -> Result<bool, BusError> {
        let delivered = self.send(message)?;
        Ok(delivered >= self.service.dynamic_config().number_of_subscribers())
    }

    fn refresh(&self) -> Result<(), BusError> {
        use iceoryx2::port::update_connections::UpdateConnections;
        self.publisher
            .update_connections()
            .map_err(|e| send_error(&self.topic.to_string(), e))?;
        // Wake subscribers that may now have history waiting.
        self.notifier
            .notify()
            .map(|_| ())
            .map_err(|e| send_error(&self.topic.to_string(), e))
    }
}

/// How long a receive polls before it blocks on the listener, by default.
pub const DEFAULT_SPIN: Duration = Duration::from_micros(50);

/// An iceoryx2 subscriber with the listener it blocks on.
pub struct IceoryxSubscriber<M: BusMessage> {
    topic: Topic,
    spin: Duration,
    subscriber: Subscriber<ipc::Service, M, ()>,
    listener: Listener<ipc::Service>,
}

impl<M: BusMessage> IceoryxSubscriber<M> {
    fn receive_error(&self, e: impl std::fmt::Debug) -> BusError {
        receive_error(&self.topic.to_string(), e)
    }
}

/// A send on `topic` that iceoryx2 refused.
pub(crate) fn send_error(topic: &str, e: impl std::fmt::Debug) -> BusError {
    BusError::Send {
        topic: topic.to_owned(),
        detail: format!("{e:?}"),
    }
}

/// A receive on `topic` that iceoryx2 refused.
pub(crate) fn receive_error(topic: &str, e: impl std::fmt::Debug) -> BusError {
    BusError::Receive {
        topic: topic.to_owned(),
        detail: format!("{e:?}"),
    }
}

impl<M: BusMessage> Subscribe<M> for IceoryxSubscriber<M> {
    fn try_receive(&self) -> Result<Option<M>, BusError> {
        let sample = self
            .subscriber
            .receive()
            .map_err(|e| self.receive_error(e))?;
        Ok(sample.map(|s| *s.payload()))
    }

    fn receive_timeout(&self, timeout: Duration) -> Result<Option<M>, BusError> {
        poll_then_wait(
            self.spin,
            timeout,
            &self.listener,
            || self.try_receive(),
            |e| self.receive_error(e),
        )
    }
}

/// `try_receive` until it yields or `timeout` passes: polled for `spin` first
/// (in lockstep the answer usually comes within microseconds, and waking a
/// blocked thread costs tens of them here), then blocking on `listener`.
pub(crate) fn poll_then_wait<R>(
    spin: Duration,
    timeout: Duration,
    listener: &Listener<ipc::Service>,
    mut try_receive: impl FnMut() -> Result<Option<R>, BusError>,
    wait_error: impl Fn(ListenerWaitError) -> BusError,
) -> Result<Option<R>, BusError> {
    let start = Instant::now();
    let deadline = start + timeout;
    let spin_until = start + spin.min(timeout);
    while Instant::now() < spin_until {
        if let Some(m) = try_receive()? {
            return Ok(Some(m));
        }
        std::hint::spin_loop();
    }
    loop {
        if let Some(m) = try_receive()? {
            return Ok(Some(m));
        }
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(None);
        }
        match listener.timed_wait(|_| {}, left) {
            Ok(_) => {}
            // A signal (e.g. SIGTERM) ends the wait; the caller checks for termination.
            Err(ListenerWaitError::InterruptSignal) => return try_receive(),
            Err(e) => return Err(wait_error(e)),
        }
    }
}

impl Transport for Iceoryx {
    type Publisher<M: BusMessage> = IceoryxPublisher<M>;
    type Subscriber<M: BusMessage> = IceoryxSubscriber<M>;

    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<IceoryxPublisher<M>, BusError> {
        let service = self.pub_sub::<M>(topic)?;
        let mut builder = service
            .publisher_builder()
            .backpressure_strategy(self.backpressure)
            .max_loaned_samples(2);
        if let Some(handler) = self.slow_subscriber_handler() {
            builder = builder.set_backpressure_handler(move |info| handler.handle(info));
        }
        let publisher = builder
            .create()
            .map_err(|e| open_error("publisher", &topic.to_string(), e))?;
        let notifier = self
            .event(&self.name(topic)?)?
            .notifier_builder()
            .create()
            .map_err(|e| open_error("notifier", &topic.to_string(), e))?;
        Ok(IceoryxPublisher {
            topic,
            service,
            publisher,
            notifier,
        })
    }

    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<IceoryxSubscriber<M>, BusError> {
        let subscriber = self
            .pub_sub::<M>(topic)?
            .subscriber_builder()
            .buffer_size(qos(topic).buffer)
            .create()
            .map_err(|e| open_error("subscriber", &topic.to_string(), e))?;
        let listener = self
            .event(&self.name(topic)?)?
            .listener_builder()
            .create()
            .map_err(|e| open_error("listener", &topic.to_string(), e))?;
        Ok(IceoryxSubscriber {
            topic,
            spin: self.spin,
            subscriber,
            listener,
        })
    }

    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        Ok(self
            .pub_sub::<M>(topic)?
            .dynamic_config()
            .number_of_subscribers())
    }

    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        Ok(self
            .pub_sub::<M>(topic)?
            .dynamic_config()
            .number_of_publishers())
    }

    fn termination_requested(&self) -> bool {
        if self.terminated.load(Ordering::Relaxed) {
            return true;
        }
        let now = self.node.wait(Duration::ZERO).is_err();
        if now {
            self.terminated.store(true, Ordering::Relaxed);
        }
        now
    }
}

/// Limits iceoryx2's own log output to errors (it warns about a missing global
/// config file otherwise); `GRANHOP_ICEORYX_LOG=warn` keeps its warnings (a
/// connection it could not establish is one).
pub fn quiet_logging() {
    let warn = std::env::var("GRANHOP_ICEORYX_LOG").is_ok_and(|v| v == "warn");
    set_log_level(if warn {
        LogLevel::Warn
    } else {
        LogLevel::Error
    });
}
