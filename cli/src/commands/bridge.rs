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
use granhop_bus::zenoh_bus::Zenoh;
use granhop_bus::{MotorCommand, Plan, PlanRequest, RobotState, Topic, Transport};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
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

/// How long the forwarders have to end once a stop is requested: a
/// forwarder blocked in a send (Zenoh blocks a publisher while a peer does
/// not read) would otherwise keep the bridge from stopping at all.
const STOP_GRACE: Duration = Duration::from_secs(3);

/// How often the bridge looks whether its forwarders have ended.
const STOP_POLL: Duration = Duration::from_millis(20);

/// Runs the bridge until SIGINT/SIGTERM; logs what each forwarder did.
pub fn run(spec: &BridgeSpec, zenoh: &ZenohArgs) -> anyhow::Result<()> {
    if let Some(t) = spec.to_zenoh.iter().find(|t| spec.from_zenoh.contains(t)) {
        bail!("topic {t} is bridged both ways: it would loop");
    }
    if spec.to_zenoh.is_empty() && spec.from_zenoh.is_empty() {
        bail!("no topics to bridge (give --to-zenoh and/or --from-zenoh)");
    }
    let session = zenoh.open(&spec.run_id)?;
    // One stop flag for the forwarders and the bridge: whichever signal
    // handler owns SIGTERM (iceoryx2's or ours), the first to see the
    // request tells the rest.
    let stopping = Arc::new(AtomicBool::new(false));
    let local = Iceoryx::new(&spec.run_id)?;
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
                let stop = || stop_requested((&local, &session), &stopping);
                Ok(if outward {
                    forward_topic(topic, &local, &session, &stop)?
                } else {
                    forward_topic(topic, &session, &local, &stop)?
                })
            });
            (topic, outward, worker)
        })
        .collect();
    let handles = workers.iter().map(|(_, _, worker)| worker);
    let stop = || stop_requested((&local, &session), &stopping);
    let stuck = wait_for_workers(handles, stop, STOP_GRACE)
        .err()
        .unwrap_or_default();
    let (mut failed, mut hung) = (None, Vec::new());
    for (k, (topic, outward, worker)) in workers.into_iter().enumerate() {
        let way = if outward { "to zenoh" } else { "from zenoh" };
        if stuck.contains(&k) {
            // Its thread ends with the process.
            hung.push(format!("{topic} {way}"));
            continue;
        }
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
    if !hung.is_empty() {
        let also = failed.map_or(String::new(), |e| format!("; and {e:#}"));
        bail!(
            "forwarding {} did not stop within {} s of the stop request{also}",
            hung.join(", "),
            STOP_GRACE.as_secs()
        );
    }
    failed.map_or(Ok(()), Err)
}

/// Whether a stop was requested: a signal seen by either bus now, or by
/// whoever set `stopping` (which a signal seen here sets).
fn stop_requested((local, session): (&Iceoryx, &Zenoh), stopping: &AtomicBool) -> bool {
    if local.termination_requested() || session.termination_requested() {
        stopping.store(true, Ordering::SeqCst);
    }
    stopping.load(Ordering::SeqCst)
}

/// Waits until every one of `workers` has ended, or, once `stop_requested()`,
/// at most `grace` longer: the indices of those still running then.
fn wait_for_workers<'a, T: 'a>(
    workers: impl Iterator<Item = &'a JoinHandle<T>> + Clone,
    stop_requested: impl Fn() -> bool,
    grace: Duration,
) -> Result<(), Vec<usize>> {
    let mut give_up = None;
    loop {
        let running: Vec<usize> = workers
            .clone()
            .enumerate()
            .filter(|(_, w)| !w.is_finished())
            .map(|(k, _)| k)
            .collect();
        if running.is_empty() {
            return Ok(());
        }
        if give_up.is_none() && stop_requested() {
            give_up = Some(Instant::now() + grace);
        }
        if give_up.is_some_and(|at| Instant::now() >= at) {
            return Err(running);
        }
        std::thread::sleep(STOP_POLL);
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::mpsc;

    #[test]
    fn a_forwarder_that_never_ends_is_given_up_after_the_grace_once_a_stop_is_asked() {
        let (never, blocked) = mpsc::channel::<()>();
        let workers = [
            std::thread::spawn(|| ()),
            // Blocked as a send to a peer that never reads would be.
            std::thread::spawn(move || {
                let _ = blocked.recv();
            }),
            std::thread::spawn(|| ()),
        ];
        // The two that end have ended before the wait begins.
        while !(workers[0].is_finished() && workers[2].is_finished()) {
            std::thread::sleep(Duration::from_millis(1));
        }
        let asked = AtomicBool::new(false);
        let stop_requested = || asked.swap(true, Ordering::SeqCst);
        let stuck = wait_for_workers(workers.iter(), stop_requested, Duration::from_millis(50));
        assert_eq!(stuck, Err(vec![1]));
        drop(never);
        for worker in workers {
            worker.join().expect("worker");
        }
    }

    #[test]
    fn forwarders_that_end_are_waited_for_without_a_stop_request() {
        let workers = [std::thread::spawn(|| std::thread::sleep(STOP_POLL * 3))];
        assert_eq!(
            wait_for_workers(workers.iter(), || false, Duration::ZERO),
            Ok(())
        );
        assert!(workers.iter().all(JoinHandle::is_finished));
    }
}
