//! Replay: a recording's messages published on the bus again, in log-time
//! order, paced by their log times (the sim time of each message; in real-time
//! mode that is the wall clock the run kept) scaled by a speed factor, so a
//! controller, a bridge or a viewer can be driven from a recording.

use crate::reader::RunRecord;
use granhop_bus::latency::sleep_until;
use granhop_bus::transport::BusMessage;
use granhop_bus::{
    BusError, MotorCommand, Plan, PlanRequest, Publish, RobotState, Topic, Transport,
};
use std::time::{Duration, Instant};

/// Which part of a recording to replay, and how fast.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayOptions {
    /// Playback speed: 1 = the recorded timing, 2 = twice as fast, 0 = as fast
    /// as the subscribers take the messages.
    pub speed: f64,
    /// Skip messages logged before this time, s.
    pub from_s: Option<f64>,
    /// Stop after messages logged at this time, s.
    pub to_s: Option<f64>,
    /// Topics to republish.
    pub topics: Vec<Topic>,
}

/// One recorded message.
#[derive(Clone, Copy, Debug)]
pub enum Recorded<'a> {
    /// A robot state.
    State(&'a RobotState),
    /// A motor command.
    Command(&'a MotorCommand),
    /// A plan request.
    PlanRequest(&'a PlanRequest),
    /// A plan.
    Plan(&'a Plan),
}

impl Recorded<'_> {
    /// The topic it was recorded on.
    pub fn topic(&self) -> Topic {
        match self {
            Recorded::State(_) => Topic::State,
            Recorded::Command(_) => Topic::Command,
            Recorded::PlanRequest(_) => Topic::PlanRequest,
            Recorded::Plan(_) => Topic::Plan,
        }
    }

    /// Its log time (the message's `sim_time_ns`), ns.
    pub fn log_time_ns(&self) -> u64 {
        match self {
            Recorded::State(m) => m.sim_time_ns,
            Recorded::Command(m) => m.sim_time_ns,
            Recorded::PlanRequest(m) => m.sim_time_ns,
            Recorded::Plan(m) => m.sim_time_ns,
        }
    }

    /// The order of messages logged at the same time: what caused what (a
    /// plan answers its request before the first state; a command answers a state).
    fn causal_rank(&self) -> u8 {
        match self {
            Recorded::PlanRequest(_) => 0,
            Recorded::Plan(_) => 1,
            Recorded::State(_) => 2,
            Recorded::Command(_) => 3,
        }
    }
}

/// The messages of `record` selected by `options`, in replay order.
pub fn timeline<'a>(record: &'a RunRecord, options: &ReplayOptions) -> Vec<Recorded<'a>> {
    let mut all: Vec<Recorded<'a>> = record
        .states
        .iter()
        .map(Recorded::State)
        .chain(record.commands.iter().map(Recorded::Command))
        .chain(record.plan_requests.iter().map(Recorded::PlanRequest))
        .chain(record.plans.iter().map(Recorded::Plan))
        .filter(|m| options.topics.contains(&m.topic()))
        .filter(|m| {
            let t = m.log_time_ns() as f64 * 1e-9;
            options.from_s.is_none_or(|from| t >= from) && options.to_s.is_none_or(|to| t <= to)
        })
        .collect();
    // Stable: messages of one topic at one time keep their recorded order.
    all.sort_by_key(|m| (m.log_time_ns(), m.causal_rank()));
    all
}

/// What a replay did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplaySummary {
    /// Messages published, per topic in [`Topic::ALL`] order.
    pub sent: [u64; 4],
    /// How late each message left against its schedule, s (0 at speed 0).
    pub lateness_s: Vec<f64>,
    /// Whether a stop request ended the replay early.
    pub stopped: bool,
}

impl ReplaySummary {
    /// All messages published.
    pub fn total(&self) -> u64 {
        self.sent.iter().sum()
    }
}

/// A publisher on `topic` if `messages` has any on it: a replayer of states
/// must not look like a command publisher (the sim waits for one before tick 0).
fn publisher_if_replayed<M: BusMessage, T: Transport>(
    bus: &T,
    messages: &[Recorded<'_>],
    topic: Topic,
) -> Result<Option<T::Publisher<M>>, BusError> {
    messages
        .iter()
        .any(|m| m.topic() == topic)
        .then(|| bus.publisher::<M>(topic))
        .transpose()
}

/// How long the replay waits between making its publishers and the first
/// message, so that subscribers polling every few milliseconds connect first.
pub const CONNECT_GRACE: Duration = Duration::from_millis(200);

/// Publishes `messages` on `bus`, paced by `speed` (see [`ReplayOptions`]);
/// `on_sent(done, total)` is called after each message.
pub fn replay<T: Transport>(
    bus: &T,
    messages: &[Recorded<'_>],
    speed: f64,
    on_sent: &mut dyn FnMut(usize, usize),
) -> Result<ReplaySummary, BusError> {
    let states = publisher_if_replayed::<RobotState, T>(bus, messages, Topic::State)?;
    let commands = publisher_if_replayed::<MotorCommand, T>(bus, messages, Topic::Command)?;
    let requests = publisher_if_replayed::<PlanRequest, T>(bus, messages, Topic::PlanRequest)?;
    let plans = publisher_if_replayed::<Plan, T>(bus, messages, Topic::Plan)?;
    let mut summary = ReplaySummary::default();
    let Some(first) = messages.first() else {
        return Ok(summary);
    };
    // Subscribers take a new publisher up on their next receive; what it sent
    // before then can be lost as they set the connection up (seen under load:
    // a whole 501-state burst at --speed 0 never arrived). Let them first.
    std::thread::sleep(CONNECT_GRACE);
    let (start, first_ns) = (Instant::now(), first.log_time_ns());
    for (i, message) in messages.iter().enumerate() {
        if i % 64 == 0 && bus.termination_requested() {
            summary.stopped = true;
            break;
        }
        if speed > 0.0 {
            let offset_s = (message.log_time_ns() - first_ns) as f64 * 1e-9 / speed;
            let target = start + Duration::from_secs_f64(offset_s);
            sleep_until(target);
            summary
                .lateness_s
                .push(Instant::now().duration_since(target).as_secs_f64());
        }
        match message {
            // Each publisher exists when its topic has messages.
            Recorded::State(m) => states.as_ref().map(|p| p.publish(m)),
            Recorded::Command(m) => commands.as_ref().map(|p| p.publish(m)),
            Recorded::PlanRequest(m) => requests.as_ref().map(|p| p.publish(m)),
            Recorded::Plan(m) => plans.as_ref().map(|p| p.publish(m)),
        }
        .transpose()?;
        let slot = Topic::ALL
            .iter()
            .position(|t| *t == message.topic())
            .unwrap_or_default();
        summary.sent[slot] += 1;
        on_sent(i + 1, messages.len());
    }
    Ok(summary)
}
