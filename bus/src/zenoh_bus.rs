//! The Zenoh transport, for peers on other machines: each message travels as
//! its byte form ([`crate::wire`]) on the key `granhop/<run-id>/<topic>`, and is
//! decoded and checked on receipt; bytes that are not a message of the topic's
//! type are counted by reason and dropped. Everything is sent reliably (Zenoh's
//! default) with blocking congestion control: lossless, as on shared memory. Each
//! publisher and subscriber declares a liveliness token
//! (`granhop-publishers|granhop-subscribers/<run-id>/<topic>/<id>`): that is how
//! ports are counted, and how a publisher of a history topic sees late joiners
//! to hand its last message to.

use crate::iceoryx::qos;
use crate::transport::{BusError, BusMessage, Publish, Subscribe, Transport};
use crate::wire::{self, WireRejects};
use crate::Topic;
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError, TryRecvError};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::time::Duration;
use zenoh::liveliness::LivelinessToken;
use zenoh::qos::CongestionControl;
use zenoh::{Config, Session, Wait};

/// How long a subscriber count waits for the liveliness replies.
const COUNT_TIMEOUT: Duration = Duration::from_secs(1);

/// A Zenoh session for one process of one run.
#[derive(Clone)]
pub struct Zenoh {
    pub(crate) session: Session,
    pub(crate) run_id: String,
    tokens: Arc<AtomicU64>,
}

impl Zenoh {
    /// Opens a session with `config` for the run `run_id`. SIGINT/SIGTERM are
    /// caught and reported by [`Transport::termination_requested`].
    pub fn open(run_id: &str, config: Config) -> Result<Self, BusError> {
        check_key_chunk(run_id)?;
        let session = zenoh::open(config).wait().map_err(|e| {
            BusError::Config(format!(
                "cannot open the zenoh session of run {run_id}: {e}"
            ))
        })?;
        termination_flag();
        Ok(Self {
            session,
            run_id: run_id.to_owned(),
            tokens: Arc::new(AtomicU64::new(0)),
        })
    }

    /// The session's Zenoh id (names it in logs and access-control rules).
    pub fn zid(&self) -> String {
        self.session.zid().to_string()
    }

    fn key(&self, topic: Topic) -> String {
        topic.service_name(&self.run_id)
    }

    fn liveliness_key(&self, role: Role, leaf: &str) -> String {
        format!("{}/{}/{leaf}", role.prefix(), self.run_id)
    }

    /// A liveliness token announcing a port of `role` on the topic `leaf`.
    pub(crate) fn announce(&self, role: Role, leaf: &str) -> Result<LivelinessToken, BusError> {
        let n = self.tokens.fetch_add(1, Ordering::SeqCst);
        let key = format!("{}/{}-{n}", self.liveliness_key(role, leaf), self.zid());
        self.session
            .liveliness()
            .declare_token(key)
            .wait()
            .map_err(|e| open_error("zenoh liveliness token", leaf, e))
    }

    /// Ports of `role` on the topic `leaf` that are alive now, anywhere.
    pub(crate) fn count(&self, role: Role, leaf: &str) -> Result<usize, BusError> {
        let key = format!("{}/**", self.liveliness_key(role, leaf));
        let replies = self
            .session
            .liveliness()
            .get(&key)
            .timeout(COUNT_TIMEOUT)
            .wait()
            .map_err(|e| open_error("liveliness query", leaf, e))?;
        let mut count = 0;
        while let Ok(reply) = replies.recv() {
            count += usize::from(reply.result().is_ok());
        }
        Ok(count)
    }
}

/// Which kind of port a liveliness token announces.
#[derive(Clone, Copy)]
pub(crate) enum Role {
    Publisher,
    Subscriber,
}

impl Role {
    fn prefix(self) -> &'static str {
        match self {
            Role::Publisher => "granhop-publishers",
            Role::Subscriber => "granhop-subscribers",
        }
    }
}

/// A run id must be one plain key-expression chunk: no `/`, wildcards or `$`.
fn check_key_chunk(run_id: &str) -> Result<(), BusError> {
    let bad = run_id.is_empty()
        || run_id
            .chars()
            .any(|c| matches!(c, '/' | '*' | '$' | '?' | '#') || c.is_whitespace());
    if bad {
        return Err(BusError::Config(format!(
            "run id {run_id:?}: must be non-empty, without '/', '*', '$', '?', '#' or spaces \
             (it is a chunk of the zenoh keys)"
        )));
    }
    Ok(())
}

/// The process's stop flag, set by SIGINT/SIGTERM (installed once).
fn termination_flag() -> &'static AtomicBool {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // Another handler may own the signals already (then it reports them).
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst)) {
            tracing::debug!(error = %e, "no signal handler of our own");
        }
        flag
    })
}

pub(crate) fn open_error(what: &'static str, topic: &str, e: impl std::fmt::Display) -> BusError {
    BusError::Open {
        what,
        topic: topic.to_owned(),
        detail: e.to_string(),
    }
}

/// A Zenoh publisher. On a topic with history it keeps its last message and
/// sends it again when new subscribers have appeared ([`Publish::refresh`]).
pub struct ZenohPublisher<M: BusMessage> {
    topic: Topic,
    bus: Zenoh,
    publisher: zenoh::pubsub::Publisher<'static>,
    last: Mutex<Option<Vec<u8>>>,
    subscribers_at_last_send: AtomicUsize,
    _token: LivelinessToken,
    _message: PhantomData<M>,
}

impl<M: BusMessage> ZenohPublisher<M> {
    fn put(&self, bytes: Vec<u8>) -> Result<(), BusError> {
        self.publisher
            .put(bytes)
            .wait()
            .map_err(|e| BusError::Send {
                topic: self.topic.to_string(),
                detail: e.to_string(),
            })
    }

    fn keeps_history(&self) -> bool {
        qos(self.topic).history > 0
    }
}

impl<M: BusMessage> Publish<M> for ZenohPublisher<M> {
    fn publish(&self, message: &M) -> Result<(), BusError> {
        let bytes = wire::encode(message);
        if self.keeps_history() {
            let seen = self.bus.count(Role::Subscriber, self.topic.leaf())?;
            self.subscribers_at_last_send.store(seen, Ordering::SeqCst);
            *self.last.lock().unwrap_or_else(PoisonError::into_inner) = Some(bytes.clone());
        }
        self.put(bytes)
    }

    fn refresh(&self) -> Result<(), BusError> {
        if !self.keeps_history() {
            return Ok(());
        }
        let last = self
            .last
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone();
        let Some(bytes) = last else {
            return Ok(());
        };
        let seen = self.bus.count(Role::Subscriber, self.topic.leaf())?;
        if seen > self.subscribers_at_last_send.swap(seen, Ordering::SeqCst) {
            self.put(bytes)?;
        }
        Ok(())
    }
}

/// A Zenoh subscriber: samples are decoded on arrival into an unbounded queue
/// (nothing is dropped), refusals counted by reason.
pub struct ZenohSubscriber<M: BusMessage> {
    topic: Topic,
    queue: Receiver<M>,
    rejects: Arc<Mutex<WireRejects>>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _token: LivelinessToken,
}

impl<M: BusMessage> Subscribe<M> for ZenohSubscriber<M> {
    fn try_receive(&self) -> Result<Option<M>, BusError> {
        match self.queue.try_recv() {
            Ok(m) => Ok(Some(m)),
            Err(TryRecvError::Empty) => Ok(None),
            Err(TryRecvError::Disconnected) => Err(self.closed()),
        }
    }

    fn receive_timeout(&self, timeout: Duration) -> Result<Option<M>, BusError> {
        match self.queue.recv_timeout(timeout) {
            Ok(m) => Ok(Some(m)),
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) => Err(self.closed()),
        }
    }

    fn wire_rejects(&self) -> WireRejects {
        *self.rejects.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl<M: BusMessage> ZenohSubscriber<M> {
    fn closed(&self) -> BusError {
        BusError::Receive {
            topic: self.topic.to_string(),
            detail: "the zenoh session closed".into(),
        }
    }
}

impl Transport for Zenoh {
    type Publisher<M: BusMessage> = ZenohPublisher<M>;
    type Subscriber<M: BusMessage> = ZenohSubscriber<M>;

    fn publisher<M: BusMessage>(&self, topic: Topic) -> Result<ZenohPublisher<M>, BusError> {
        let publisher = self
            .session
            .declare_publisher(self.key(topic))
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| open_error("zenoh publisher", &topic.to_string(), e))?;
        Ok(ZenohPublisher {
            topic,
            bus: self.clone(),
            publisher,
            last: Mutex::new(None),
            subscribers_at_last_send: AtomicUsize::new(0),
            _token: self.announce(Role::Publisher, topic.leaf())?,
            _message: PhantomData,
        })
    }

    fn subscriber<M: BusMessage>(&self, topic: Topic) -> Result<ZenohSubscriber<M>, BusError> {
        let (sender, queue) = channel();
        let rejects = Arc::new(Mutex::new(WireRejects::default()));
        let counted = rejects.clone();
        let key = self.key(topic);
        let subscriber = self
            .session
            .declare_subscriber(&key)
            .callback(move |sample| {
                match wire::decode::<M>(&sample.payload().to_bytes()) {
                    // A receiver that is gone has nobody left to tell.
                    Ok(message) => drop(sender.send(message)),
                    Err(e) => {
                        tracing::debug!(key = %sample.key_expr(), error = %e, "refused bytes");
                        counted
                            .lock()
                            .unwrap_or_else(PoisonError::into_inner)
                            .count(e);
                    }
                }
            })
            .wait()
            .map_err(|e| open_error("zenoh subscriber", &topic.to_string(), e))?;
        Ok(ZenohSubscriber {
            topic,
            queue,
            rejects,
            _subscriber: subscriber,
            _token: self.announce(Role::Subscriber, topic.leaf())?,
        })
    }

    fn subscriber_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        self.count(Role::Subscriber, topic.leaf())
    }

    fn publisher_count<M: BusMessage>(&self, topic: Topic) -> Result<usize, BusError> {
        self.count(Role::Publisher, topic.leaf())
    }

    fn termination_requested(&self) -> bool {
        termination_flag().load(Ordering::SeqCst)
    }
}
