//! `granhop bridge`: forwards chosen topics between this machine's iceoryx2
//! bus and Zenoh, one thread per topic and direction, so the sim can run here
//! and the controller (or a viewer) elsewhere. Bytes from the network that are
//! not a message of their topic's type are refused, counted and never
//! forwarded; commands that are well formed but wrong (NaN, out of range,
//! stale) pass to the sim, whose gate refuses and counts them.

use crate::transport_args::ZenohArgs;
use anyhow::{bail, Context};
use granhop_bus::bridge::{forward, Forwarded};
use granhop_bus::iceoryx::Iceoryx;
use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Topic, Transport};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// `granhop bridge`'s arguments.
#[derive(clap::Args, Debug)]
pub struct BridgeArgs {
    /// Run id whose topics are bridged.
    #[arg(long)]
    pub run_id: String,
    /// Topics forwarded from iceoryx2 to Zenoh (comma-separated).
    #[arg(long, default_value = "state")]
    pub to_zenoh: String,
    /// Topics forwarded from Zenoh to iceoryx2 (comma-separated).
    #[arg(long, default_value = "command")]
    pub from_zenoh: String,
    /// The Zenoh session.
    #[command(flatten)]
    pub zenoh: ZenohArgs,
}

impl BridgeArgs {
    /// Runs the bridge until SIGINT/SIGTERM.
    pub fn run(self) -> anyhow::Result<()> {
        let spec = BridgeSpec {
            run_id: self.run_id,
            to_zenoh: parse_topics(&self.to_zenoh)?,
            from_zenoh: parse_topics(&self.from_zenoh)?,
        };
        run(&spec, &self.zenoh)
    }
}

/// Which topics go which way.
#[derive(Clone, Debug)]
pub struct BridgeSpec {
    /// The run whose topics are bridged.
    pub run_id: String,
    /// Topics forwarded from iceoryx2 to Zenoh.
    pub to_zenoh: Vec<Topic>,
    /// Topics forwarded from Zenoh to iceoryx2.
    pub from_zenoh: Vec<Topic>,
}

/// Parses a comma-separated list of topic names (`state,command,…`).
pub fn parse_topics(list: &str) -> anyhow::Result<Vec<Topic>> {
    list.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|name| {
            Topic::from_leaf(name.trim()).with_context(|| {
                let known: Vec<_> = Topic::ALL.iter().map(|t| t.leaf()).collect();
                format!("unknown topic {name:?} (topics: {})", known.join(", "))
            })
        })
        .collect()
}

/// Least time between two log lines about refused bytes on one topic.
const REJECT_LOG_INTERVAL: Duration = Duration::from_secs(1);

/// Runs the bridge until SIGINT/SIGTERM; logs what each forwarder did.
pub fn run(spec: &BridgeSpec, zenoh: &ZenohArgs) -> anyhow::Result<()> {
    if let Some(t) = spec.to_zenoh.iter().find(|t| spec.from_zenoh.contains(t)) {
        bail!("topic {t} is bridged both ways: it would loop");
    }
    if spec.to_zenoh.is_empty() && spec.from_zenoh.is_empty() {
        bail!("no topics to bridge (give --to-zenoh and/or --from-zenoh)");
    }
    let session = zenoh.open(&spec.run_id)?;
    // One stop flag for all forwarders: whichever signal handler owns SIGTERM
    // (iceoryx2's or ours), the first forwarder to see the request tells the rest.
    let stopping = Arc::new(AtomicBool::new(false));
    tracing::info!(zid = %session.zid(), run_id = %spec.run_id, "bridge up");
    let directions = spec
        .to_zenoh
        .iter()
        .map(|t| (*t, true))
        .chain(spec.from_zenoh.iter().map(|t| (*t, false)));
    let workers: Vec<_> = directions
        .map(|(topic, outward)| {
            let session = session.clone();
            let run_id = spec.run_id.clone();
            let stopping = stopping.clone();
            let worker = std::thread::spawn(move || -> anyhow::Result<Forwarded> {
                let local = Iceoryx::new(&run_id)?;
                let stop = || {
                    if local.termination_requested() || session.termination_requested() {
                        stopping.store(true, Ordering::SeqCst);
                    }
                    stopping.load(Ordering::SeqCst)
                };
                Ok(if outward {
                    forward_topic(topic, &local, &session, &stop)?
                } else {
                    forward_topic(topic, &session, &local, &stop)?
                })
            });
            (topic, outward, worker)
        })
        .collect();
    let mut failed = None;
    for (topic, outward, worker) in workers {
        let way = if outward { "to zenoh" } else { "from zenoh" };
        match worker.join() {
            Ok(Ok(done)) => tracing::info!(
                %topic,
                way,
                messages = done.messages,
                rejected_wrong_version = done.rejects.wrong_version,
                rejected_wrong_type = done.rejects.wrong_type,
                rejected_wrong_length = done.rejects.wrong_length,
                "forwarded"
            ),
            Ok(Err(e)) => failed = Some(e.context(format!("forwarding {topic} {way}"))),
            Err(_) => failed = Some(anyhow::anyhow!("the {topic} forwarder panicked")),
        }
    }
    failed.map_or(Ok(()), Err)
}

/// [`forward`] with the topic's message type, logging refused bytes as they come.
fn forward_topic<S: Transport, D: Transport>(
    topic: Topic,
    source: &S,
    destination: &D,
    stop: &dyn Fn() -> bool,
) -> anyhow::Result<Forwarded> {
    let mut logged = Forwarded::default();
    let mut last_log = Instant::now() - REJECT_LOG_INTERVAL;
    let mut on_progress = |done: Forwarded| {
        if done.rejects != logged.rejects && last_log.elapsed() >= REJECT_LOG_INTERVAL {
            tracing::warn!(
                %topic,
                wrong_version = done.rejects.wrong_version,
                wrong_type = done.rejects.wrong_type,
                wrong_length = done.rejects.wrong_length,
                "refused bytes that are not a {topic} message"
            );
            logged = done;
            last_log = Instant::now();
        }
    };
    let done = match topic {
        Topic::State => {
            forward::<RobotState, _, _>(topic, source, destination, stop, &mut on_progress)
        }
        Topic::Command => {
            forward::<MotorCommand, _, _>(topic, source, destination, stop, &mut on_progress)
        }
        Topic::PlanRequest => {
            forward::<PlanRequest, _, _>(topic, source, destination, stop, &mut on_progress)
        }
        Topic::Plan => forward::<Plan, _, _>(topic, source, destination, stop, &mut on_progress),
    }?;
    Ok(done)
}
