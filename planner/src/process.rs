//! The planner process: answers each plan request with a plan.

use crate::plan::plan_for;
use granhop_bus::{Plan, PlanRequest, Publish, Subscribe, Topic, Transport};
use granhop_config::RunConfig;
use std::time::Duration;

/// Serves plan requests until asked to stop.
pub fn run<T: Transport>(bus: &T, cfg: &RunConfig) -> anyhow::Result<()> {
    let requests = bus.subscriber::<PlanRequest>(Topic::PlanRequest)?;
    let plans = bus.publisher::<Plan>(Topic::Plan)?;
    let mut seq = 0;
    let mut answered: Option<PlanRequest> = None;
    while !bus.termination_requested() {
        let Some(request) = requests.receive_timeout(Duration::from_millis(50))? else {
            plans.refresh()?;
            continue;
        };
        // A network transport hands its last request to late subscribers again
        // (its form of history): the same request is answered once.
        if answered == Some(request) {
            tracing::debug!(seq = request.seq, "request already answered");
            continue;
        }
        answered = Some(request);
        let v0 = request.impact_velocity_mps;
        if !(v0.is_finite() && v0 <= 0.0) {
            tracing::warn!(
                v0,
                seq = request.seq,
                "plan request refused: impact velocity must be finite and <= 0"
            );
            continue;
        }
        let started = std::time::Instant::now();
        let planned = plan_for(cfg, v0)?;
        let s = &planned.solution;
        tracing::info!(
            v0,
            status = ?s.status,
            cost = s.cost_n2_s,
            violation = s.max_violation,
            millis = started.elapsed().as_secs_f64() * 1e3,
            "planned"
        );
        plans.publish(&planned.to_message(seq, request.seq, request.sim_time_ns))?;
        seq += 1;
    }
    Ok(())
}
