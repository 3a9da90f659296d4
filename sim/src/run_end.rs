//! How a run ends, the same in both clock modes: the final state published
//! (again, while lingering, until every subscriber has it), the counters and
//! the DEM steps' stage times logged, and the process kept a while so the
//! recorder can read the last samples.

use crate::hop_world::Counters;
use granhop_bus::{failure, run_status, Publish, RobotState, Transport};
use granhop_config::Fallback;
use granhop_dem::StageTimes;
use std::time::{Duration, Instant};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Run status code.
    pub run_status: u8,
    /// Failure code.
    pub failure: u8,
    /// Ticks completed.
    pub ticks: u64,
}

/// How long the process stays after the run if nobody stops it.
const LINGER: Duration = Duration::from_secs(3);

/// How long it stays at least, even when asked to stop, so the recorder can read
/// the last samples (a publisher that exits takes unread samples with it).
const MIN_LINGER: Duration = Duration::from_millis(300);

/// The motor force of the fallback, given the force applied last.
pub(crate) fn fallback_force(fallback: Fallback, applied_n: f64) -> f64 {
    match fallback {
        Fallback::ZeroForce => 0.0,
        Fallback::Hold => applied_n,
    }
}

/// `state` with the fallback as its applied force (the motor's last word).
pub(crate) fn with_fallback(state: RobotState, fallback: Fallback) -> RobotState {
    RobotState {
        applied_force_n: fallback_force(fallback, state.applied_force_n),
        ..state
    }
}

/// Publishes `last` as the failed run's final state (tick `seq`) and lingers.
pub(crate) fn end_failed<T: Transport>(
    bus: &T,
    states: &impl Publish<RobotState>,
    last: RobotState,
    seq: u64,
    mut counters: Counters,
    code: u8,
) -> anyhow::Result<Outcome> {
    counters.run_status = run_status::FAILED;
    counters.failure = code;
    tracing::warn!(seq, reason = failure::name(code), "run failed");
    let last = counters.stamp(last, seq);
    finish(bus, seq, counters, || Ok(states.publish_to_all(&last)?))
}

/// Logs the run's counters and lingers (see [`LINGER`]). `send_last` sends the
/// run's final state, if it has one, and says whether every subscriber got it:
/// it is sent again while lingering until they all have (a recorder that fell
/// behind has a full buffer, and the final state is what tells it the run is
/// over).
pub(crate) fn finish<T: Transport>(
    bus: &T,
    ticks: u64,
    counters: Counters,
    mut send_last: impl FnMut() -> anyhow::Result<bool>,
) -> anyhow::Result<Outcome> {
    let mut delivered = send_last()?;
    let r = counters.rejects;
    tracing::info!(
        ticks,
        missed = counters.missed,
        rejected_non_finite = r.non_finite,
        rejected_out_of_range = r.out_of_range,
        rejected_stale = r.stale,
        rejected_future = r.future,
        rejected_wrong_version = r.wire.wrong_version,
        rejected_wrong_type = r.wire.wrong_type,
        rejected_wrong_length = r.wire.wrong_length,
        resent_states = counters.resent_states,
        repeated_commands = counters.repeated_commands,
        frames_published = counters.frames_published,
        tick_wall_s = counters.tick_wall_ns as f64 * 1e-9,
        "run over"
    );
    if let Some(stages) = counters.dem_stages {
        log_stages(&stages);
    }
    let start = Instant::now();
    let (at_least, at_most) = (start + MIN_LINGER, start + LINGER);
    while Instant::now() < at_most && !(Instant::now() >= at_least && bus.termination_requested()) {
        std::thread::sleep(Duration::from_millis(5));
        if !delivered {
            delivered = send_last()?;
        }
    }
    if !delivered {
        tracing::warn!("the final state did not reach every subscriber (one fell behind)");
    }
    Ok(Outcome {
        run_status: counters.run_status,
        failure: counters.failure,
        ticks,
    })
}

/// Logs where the DEM steps' wall time went: each stage's seconds and share
/// (as `granhop bench dem` splits them), and the neighbour rebuilds.
fn log_stages(stages: &StageTimes) {
    tracing::info!(
        steps = stages.steps,
        rebuilds = stages.rebuilds,
        total_s = stages.total().as_secs_f64(),
        neighbours_s = stages.neighbours.as_secs_f64(),
        neighbours_pct = stages.share_pct(stages.neighbours),
        pairs_s = stages.pairs.as_secs_f64(),
        pairs_pct = stages.share_pct(stages.pairs),
        spheres_s = stages.spheres.as_secs_f64(),
        spheres_pct = stages.share_pct(stages.spheres),
        intruders_s = stages.intruders.as_secs_f64(),
        intruders_pct = stages.share_pct(stages.intruders),
        threads_busy_pct = stages.threads_busy_pct(),
        "DEM stages"
    );
}
