//! The recorder process: subscribe to every topic, write each message to the
//! run's MCAP file as it arrives, and stop once the run has ended (or the
//! process is asked to stop), after draining what is still queued.

use crate::com::com_message;
use crate::gaps::SeqGaps;
use crate::layout::TopicCounts;
use crate::live::{LiveAddress, LiveView};
use crate::mcap_writer::{RunInfo, RunWriter};
use crate::scene::scene_messages;
use anyhow::Context;
use granhop_bus::wire::{same_message, Wire};
use granhop_bus::{
    run_status, FrameTransport, MotorCommand, Plan, PlanRequest, RobotState, Schema, Subscribe,
    SubscribeFrame, Topic, Transport,
};
use granhop_config::RunConfig;
use granhop_model::HopperParams;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// How long the loop blocks on the state topic when nothing is pending.
const IDLE_WAIT: Duration = Duration::from_millis(5);

/// How long the recorder keeps recording after SIGINT/SIGTERM while no state
/// has ended the run: the sim, told at the same moment, publishes its final
/// state within this time, and the file then holds it.
const TERMINATION_GRACE: Duration = Duration::from_millis(500);

/// At most one warning about missed states per this interval (the total is in
/// each, and in the log line that ends the recording).
const GAP_WARNING_INTERVAL: Duration = Duration::from_secs(1);

/// Most messages taken from one topic per pass, so that a flood on one topic
/// does not hold off the stop checks.
const PASS_LIMIT: usize = 256;

/// Why the recorder stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// A state reported the run over (`run_status` and `failure` of that state).
    RunEnded {
        /// [`RobotState::run_status`] of the final state.
        run_status: u8,
        /// [`RobotState::failure`] of the final state.
        failure: u8,
    },
    /// The process was asked to stop (SIGINT/SIGTERM).
    Terminated,
}

/// What a recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordSummary {
    /// The file written.
    pub path: PathBuf,
    /// Messages written per topic.
    pub counts: TopicCounts,
    /// Particle frames written (each as a point cloud, cubes and transforms).
    pub frames: u64,
    /// Why recording stopped.
    pub stop: StopReason,
}

struct Subscribers<T: Transport + FrameTransport> {
    state: T::Subscriber<RobotState>,
    command: T::Subscriber<MotorCommand>,
    plan_request: T::Subscriber<PlanRequest>,
    plan: T::Subscriber<Plan>,
    frames: Option<T::FrameSubscriber>,
}

/// The writer, the live view if one is served, the robot (for the CoM),
/// what has been seen of the run's end, and the last state and command
/// written, so that a lockstep resend (a copy, bit for bit, of the message
/// just before it on its topic) is written once.
struct Recording {
    writer: RunWriter,
    params: HopperParams,
    live: Option<LiveView>,
    ended: Option<StopReason>,
    last_state: Option<RobotState>,
    last_command: Option<MotorCommand>,
    repeats: u64,
    state_gaps: SeqGaps,
    /// When the last warning about missed states was logged.
    last_gap_warning: Option<Instant>,
}

impl Recording {
    /// Writes `message` and sends it to the live view.
    fn write<M: Schema>(&mut self, topic: Topic, message: &M) -> anyhow::Result<()> {
        let record = self.writer.json_record(topic, message)?;
        self.writer.write_json(topic, &record)?;
        if let Some(live) = &self.live {
            live.send(topic, record.sim_time_ns, &record.data);
        }
        Ok(())
    }

    fn state(&mut self, state: &RobotState) -> anyhow::Result<()> {
        if is_copy(&mut self.last_state, state, &mut self.repeats) {
            return Ok(());
        }
        let missing = self.state_gaps.missing();
        self.state_gaps.note(state.seq);
        let quiet = self
            .last_gap_warning
            .is_some_and(|at| at.elapsed() < GAP_WARNING_INTERVAL);
        if self.state_gaps.missing() > missing && !quiet {
            self.last_gap_warning = Some(Instant::now());
            tracing::warn!(
                seq = state.seq,
                missing_so_far = self.state_gaps.missing(),
                "states missed: the recorder fell behind the sim"
            );
        }
        self.write(Topic::State, state)?;
        let com = com_message(state, &self.params);
        self.writer.write_com(state.sim_time_ns, &com)?;
        if let Some(live) = &self.live {
            live.send_com(state.sim_time_ns, &com);
        }
        if state.run_status != run_status::RUNNING && self.ended.is_none() {
            self.ended = Some(StopReason::RunEnded {
                run_status: state.run_status,
                failure: state.failure,
            });
        }
        Ok(())
    }

    fn command(&mut self, command: &MotorCommand) -> anyhow::Result<()> {
        if is_copy(&mut self.last_command, command, &mut self.repeats) {
            return Ok(());
        }
        self.write(Topic::Command, command)?;
        if command.run_complete == 1 && self.ended.is_none() {
            // The controller's last command: the sim ends the run without another state.
            self.ended = Some(StopReason::RunEnded {
                run_status: run_status::FINISHED,
                failure: granhop_bus::failure::NONE,
            });
        }
        Ok(())
    }

    /// Writes up to `limit` messages waiting on `subscriber`; returns how many.
    fn take<M: Schema>(
        &mut self,
        topic: Topic,
        subscriber: &impl Subscribe<M>,
        limit: usize,
    ) -> anyhow::Result<usize> {
        let mut taken = 0;
        while taken < limit {
            let Some(message) = subscriber.try_receive()? else {
                break;
            };
            self.write(topic, &message)?;
            taken += 1;
        }
        Ok(taken)
    }

    /// Writes up to `limit` waiting frames as scenes; returns how many.
    fn take_frames(
        &mut self,
        subscriber: &impl SubscribeFrame,
        limit: usize,
    ) -> anyhow::Result<usize> {
        let mut taken = 0;
        while taken < limit {
            // The spheres are read where they lie, straight into the scene's bytes.
            let Some(scene) = subscriber.receive_frame(Duration::ZERO, scene_messages)? else {
                break;
            };
            self.writer.write_scene(&scene)?;
            if let Some(live) = &self.live {
                live.send_scene(&scene);
            }
            taken += 1;
        }
        Ok(taken)
    }

    /// One pass over every topic; returns the messages written.
    fn pass<T: Transport + FrameTransport>(
        &mut self,
        subs: &Subscribers<T>,
        limit: usize,
    ) -> anyhow::Result<usize> {
        let mut taken = 0;
        while taken < limit {
            let Some(state) = subs.state.try_receive()? else {
                break;
            };
            self.state(&state)?;
            taken += 1;
        }
        let mut commands = 0;
        while commands < limit {
            let Some(command) = subs.command.try_receive()? else {
                break;
            };
            self.command(&command)?;
            commands += 1;
        }
        taken += commands;
        taken += self.take(Topic::PlanRequest, &subs.plan_request, limit)?;
        taken += self.take(Topic::Plan, &subs.plan, limit)?;
        if let Some(frames) = &subs.frames {
            taken += self.take_frames(frames, limit)?;
        }
        Ok(taken)
    }

    /// Records until a state ends the run (returns its reason), `until` passes
    /// (returns `None`), or, with `stop_on_termination`, SIGINT/SIGTERM
    /// arrives (returns [`StopReason::Terminated`]).
    fn follow<T: Transport + FrameTransport>(
        &mut self,
        bus: &T,
        subs: &Subscribers<T>,
        until: Option<Instant>,
        stop_on_termination: bool,
    ) -> anyhow::Result<Option<StopReason>> {
        loop {
            let taken = self.pass(subs, PASS_LIMIT)?;
            if let Some(ended) = self.ended {
                return Ok(Some(ended));
            }
            if stop_on_termination && bus.termination_requested() {
                return Ok(Some(StopReason::Terminated));
            }
            if until.is_some_and(|t| Instant::now() >= t) {
                return Ok(None);
            }
            if taken == 0 {
                if let Some(state) = subs.state.receive_timeout(IDLE_WAIT)? {
                    self.state(&state)?;
                }
            }
            self.writer.flush_if_due()?;
        }
    }

    /// Passes until every subscriber is empty.
    fn drain<T: Transport + FrameTransport>(
        &mut self,
        subs: &Subscribers<T>,
    ) -> anyhow::Result<()> {
        while self.pass(subs, usize::MAX)? > 0 {}
        Ok(())
    }
}

/// Whether `message` is a copy, bit for bit, of `last` (a lockstep resend),
/// counted in `repeats`; `last` becomes `message`.
fn is_copy<M: Wire + Copy>(last: &mut Option<M>, message: &M, repeats: &mut u64) -> bool {
    let copy = last
        .replace(*message)
        .is_some_and(|l| same_message(&l, message));
    *repeats += u64::from(copy);
    copy
}

/// Records the run `run_id` from `bus` into `out` until a state with
/// `run_status != RUNNING` or a command with `run_complete == 1` has been written or termination is requested, then
/// drains every topic and finishes the file.
///
/// The subscribers are created first (transports without history deliver only
/// what is published after subscribing). `config_text` is the resolved
/// configuration as TOML, stored in the file's `granhop` metadata with the seed,
/// the version and the run id. The file is written in place, its chunks flushed
/// every `recorder.flush_interval_s`, so a killed recorder leaves a readable
/// file (see [`crate::reader::read_run`]).
///
/// With `frames.rate_hz` > 0 it records the particle frames as Foxglove
/// scenes ([`crate::scene`]); with `live`, it also serves everything it
/// records over the Foxglove WebSocket protocol there.
pub fn run<T: Transport + FrameTransport>(
    bus: &T,
    cfg: &RunConfig,
    config_text: &str,
    run_id: &str,
    out: &Path,
    live: Option<&LiveAddress>,
) -> anyhow::Result<RecordSummary> {
    let frames = cfg.frames.enabled();
    let subs = Subscribers::<T> {
        state: bus.subscriber(Topic::State)?,
        command: bus.subscriber(Topic::Command)?,
        plan_request: bus.subscriber(Topic::PlanRequest)?,
        plan: bus.subscriber(Topic::Plan)?,
        frames: frames.then(|| bus.frame_subscriber()).transpose()?,
    };
    let flush_interval =
        Duration::try_from_secs_f64(cfg.recorder.flush_interval_s).with_context(|| {
            format!(
                "recorder.flush_interval_s = {} is not a duration",
                cfg.recorder.flush_interval_s
            )
        })?;
    let info = RunInfo {
        run_id,
        seed: cfg.run.seed,
        config_toml: config_text,
    };
    // The live view first: if it cannot listen, no recording is begun.
    let live = live
        .map(|address| LiveView::start(address, run_id, frames))
        .transpose()?;
    let mut writer = RunWriter::create(out, &info, flush_interval)?;
    if frames {
        writer.add_scene_channels()?;
    }
    if let Some(view) = &live {
        tracing::info!(port = view.port(), "live view: Foxglove WebSocket");
    }
    let mut rec = Recording {
        writer,
        params: cfg.robot,
        live,
        ended: None,
        last_state: None,
        last_command: None,
        repeats: 0,
        state_gaps: SeqGaps::default(),
        last_gap_warning: None,
    };
    tracing::info!(path = %out.display(), run_id, "recording");

    let stop = rec
        .follow(bus, &subs, None, true)?
        .unwrap_or(StopReason::Terminated);
    if stop == StopReason::Terminated {
        // Told to stop: the sim's final state is usually a few ms behind.
        let grace = Instant::now() + TERMINATION_GRACE;
        if let Some(StopReason::RunEnded { run_status, .. }) =
            rec.follow(bus, &subs, Some(grace), false)?
        {
            tracing::info!(run_status, "terminated; the sim's final state recorded");
        }
    }
    rec.drain(&subs)?;
    let frames = rec.writer.frames_written();
    let counts = rec.writer.finish()?;
    tracing::info!(
        path = %out.display(),
        states = counts.state,
        commands = counts.command,
        plan_requests = counts.plan_request,
        plans = counts.plan,
        frames,
        repeats_skipped = rec.repeats,
        missed_states = rec.state_gaps.missing(),
        ?stop,
        "recording finished"
    );
    Ok(RecordSummary {
        path: out.to_owned(),
        counts,
        frames,
        stop,
    })
}
