//! The controller process: request a plan, then answer every state with a command,
//! event-driven on state messages; safe mode when state goes stale.

use crate::law::Controller;
use anyhow::{bail, Context};
use granhop_bus::{
    run_status, MotorCommand, Plan, PlanRequest, Publish, RobotState, Subscribe, Topic, Transport,
};
use granhop_config::RunConfig;
use std::time::{Duration, Instant};

/// Runs the controller until asked to stop or the run ends.
pub fn run<T: Transport>(bus: &T, cfg: &RunConfig) -> anyhow::Result<()> {
    let states = bus.subscriber::<RobotState>(Topic::State)?;
    let plans = bus.subscriber::<Plan>(Topic::Plan)?;
    let commands = bus.publisher::<MotorCommand>(Topic::Command)?;
    let requests = bus.publisher::<PlanRequest>(Topic::PlanRequest)?;
    let tick_s = cfg.timing.control_period_s();
    let mut law = Controller::new(cfg.controller.clone(), cfg.robot, tick_s, cfg.run.hops);
    let request = PlanRequest {
        seq: 0,
        sim_time_ns: 0,
        impact_velocity_mps: cfg.hop.impact_velocity_mps,
    };
    requests.publish(&request)?;
    let plan = await_plan(
        bus,
        &plans,
        &requests,
        &request,
        cfg.timing.startup_timeout_s,
    )?;
    law.set_plan(&plan);
    let stale = Duration::from_secs_f64(cfg.controller.stale_state_timeout_s);
    let period = Duration::from_secs_f64(tick_s);
    let mut last_state = Instant::now();
    let mut last_seq = 0;
    let mut started = false;
    let mut finished = false;
    while !bus.termination_requested() {
        match states.receive_timeout(stale.min(Duration::from_millis(50)))? {
            Some(state) => {
                let received = Instant::now();
                last_state = received;
                started = true;
                last_seq = state.seq;
                if state.run_status != run_status::RUNNING {
                    law.enter_safe_mode();
                }
                let command = law.on_state(&state);
                commands.publish(&command)?;
                if command.run_complete == 1 && !finished {
                    finished = true;
                    tracing::info!(seq = state.seq, "hops complete");
                }
                if received.elapsed() > period {
                    law.late_ticks += 1;
                }
            }
            None if started && !finished && !law.is_safe() && last_state.elapsed() > stale => {
                tracing::warn!(last_seq, "state stale: safe mode (motor off)");
                law.enter_safe_mode();
                // Tell the motor driver (and the recording) at once, not only on the next state.
                commands.publish(&law.safe_command(last_seq + 1))?;
            }
            None => {}
        }
    }
    Ok(())
}

/// Waits for the plan answering `request`; a plan that is not solved is an error.
fn await_plan<T: Transport>(
    bus: &T,
    plans: &impl Subscribe<Plan>,
    requests: &impl Publish<PlanRequest>,
    request: &PlanRequest,
    timeout_s: f64,
) -> anyhow::Result<Plan> {
    let deadline = Instant::now() + Duration::from_secs_f64(timeout_s);
    while Instant::now() < deadline && !bus.termination_requested() {
        let Some(plan) = plans
            .receive_timeout(Duration::from_millis(20))
            .context("waiting for a plan")?
        else {
            // A planner that subscribed after the request gets it from history now.
            requests.refresh()?;
            continue;
        };
        if plan.request_seq != request.seq
            || plan.impact_velocity_mps != request.impact_velocity_mps
        {
            continue;
        }
        if plan.status != Plan::SOLVED {
            bail!(
                "the planner found no feasible plan for V0 = {} m/s (status {}, largest violation {:.3e}); \
                 try other planner.terminal_foot_height_m / planner.lift_off_accel_mps2 or let the planner optimise them",
                plan.impact_velocity_mps,
                plan.status,
                plan.max_violation
            );
        }
        return Ok(plan);
    }
    bail!("no plan within {timeout_s} s (is the planner running?)")
}
