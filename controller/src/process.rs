//! The controller process: request a plan, then answer every state with a command,
//! event-driven on state messages; in real time, safe mode when state goes stale.

use crate::law::Controller;
use anyhow::{bail, Context};
use granhop_bus::latency::LatencyHistogram;
use granhop_bus::resend::ResendClock;
use granhop_bus::wire::same_message;
use granhop_bus::{
    MotorCommand, Plan, PlanExpectation, PlanRequest, Publish, RobotState, Subscribe, Topic,
    Transport,
};
use granhop_config::{ClockMode, RunConfig};
use std::time::{Duration, Instant};

/// Runs the controller until asked to stop or the run ends.
pub fn run<T: Transport>(bus: &T, cfg: &RunConfig) -> anyhow::Result<()> {
    let states = bus.subscriber::<RobotState>(Topic::State)?;
    let plans = bus.subscriber::<Plan>(Topic::Plan)?;
    let commands = bus.publisher::<MotorCommand>(Topic::Command)?;
    let requests = bus.publisher::<PlanRequest>(Topic::PlanRequest)?;
    let tick_s = cfg.timing.control_period_s();
    let mut law = Controller::new(
        cfg.controller.clone(),
        cfg.robot,
        tick_s,
        cfg.run.hops,
        cfg.hop.impact_velocity_mps,
    );
    let request = law.first_request();
    requests.publish(&request)?;
    let plan = await_plan(bus, &plans, &requests, &request, cfg)?;
    law.set_plan(&plan);
    let stale = Duration::from_secs_f64(cfg.controller.stale_state_timeout_s);
    let period = Duration::from_secs_f64(tick_s);
    let mut last_state = Instant::now();
    let mut last_seq = 0;
    let mut started = false;
    let mut finished = false;
    let mut late_ticks = 0u32;
    let mut latency = LatencyHistogram::default();
    // The state answered last and its answer: a lockstep sim sends a state
    // again when no answer came (one may have been lost on a link that went
    // down), and gets the same answer without the law running twice.
    let mut answered: Option<(RobotState, MotorCommand)> = None;
    let mut repeats = 0u64;
    // Only in real-time mode do the commands carry the late ticks: in lockstep
    // the payloads must not depend on wall time.
    let realtime = cfg.timing.mode == ClockMode::RealTime;
    let mut waiting_noted = false;
    // Lockstep: the longest wall time a due re-plan is waited for (then the
    // previous plan is kept, and the run is no longer reproducible).
    let plan_wait = Duration::from_secs_f64(cfg.timing.tick_deadline_s / 2.0);
    // The re-plan request sent last, to be sent again while its plan is awaited.
    let mut last_request: Option<PlanRequest> = None;
    while !bus.termination_requested() {
        match states.receive_timeout(stale.min(Duration::from_millis(50)))? {
            Some(state) => {
                let received = Instant::now();
                last_state = received;
                started = true;
                waiting_noted = false;
                if let Some((_, command)) = answered.filter(|(last, _)| same_message(last, &state))
                {
                    repeats += 1;
                    commands.publish(&command)?;
                    continue;
                }
                last_seq = state.seq;
                take_plans(&plans, &mut law, cfg, None)?;
                if !realtime && law.awaits_plan(&state) {
                    let waiting = (&state, plan_wait);
                    await_due_plan((&plans, &requests), &mut law, cfg, waiting, &last_request)?;
                    if law.awaits_plan(&state) {
                        tracing::warn!(
                            seq = state.seq,
                            "re-plan not answered within {plan_wait:?}: the previous plan is kept"
                        );
                    }
                }
                let mut command = law.on_state(&state);
                if realtime {
                    command.late_ticks = late_ticks;
                }
                commands.publish(&command)?;
                if let Some(request) = law.take_request() {
                    requests.publish(&request)?;
                    last_request = Some(request);
                }
                answered = Some((state, command));
                let sent = Instant::now();
                latency.record(sent - received);
                if command.run_complete == 1 && !finished {
                    finished = true;
                    tracing::info!(seq = state.seq, "hops complete");
                }
                if sent > received + period {
                    late_ticks = late_ticks.saturating_add(1);
                }
            }
            None if started
                && !finished
                && !law.is_safe()
                && Instant::now() > last_state + stale =>
            {
                if realtime {
                    tracing::warn!(last_seq, "state stale: safe mode (motor off)");
                    law.enter_safe_mode();
                    // From now on every state, a repeated one too, gets the safe answer.
                    answered = None;
                    // Tell the motor driver (and the recording) at once, not only on the next state.
                    commands.publish(&law.safe_command(last_seq + 1))?;
                } else if !waiting_noted {
                    // In lockstep no time passes in the world while no state
                    // comes (a paused sim, a slow DEM tick): the controller waits.
                    tracing::warn!(last_seq, "no state for {stale:?}; lockstep: waiting for it");
                    waiting_noted = true;
                }
            }
            None => {}
        }
    }
    tracing::info!(
        missed_plans = law.missed_plans(),
        late_ticks,
        answers = latency.len(),
        repeated_states = repeats,
        latency = %latency.summary(),
        "tick latency, state received to command sent (late: longer than the control period)"
    );
    Ok(())
}

/// Offers the plans that have come to the law, each checked first (an unusable
/// one is logged and dropped: the law counts the re-plan as missed at its due
/// tick). With `wait`, blocks until the plan due at that state has come or the
/// wall time is up.
fn take_plans(
    plans: &impl Subscribe<Plan>,
    law: &mut Controller,
    cfg: &RunConfig,
    wait: Option<(&RobotState, Duration)>,
) -> anyhow::Result<()> {
    let deadline = wait.map(|(state, limit)| (state, Instant::now() + limit));
    loop {
        let plan = match deadline {
            Some((state, until)) if law.awaits_plan(state) => {
                let left = until.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Ok(());
                }
                plans.receive_timeout(left.min(Duration::from_millis(20)))?
            }
            _ => match plans.try_receive()? {
                Some(plan) => Some(plan),
                None => return Ok(()),
            },
        };
        let Some(plan) = plan else { continue };
        if plan.status == Plan::SOLVED {
            if let Err(e) = check_plan(&plan, cfg) {
                tracing::warn!(seq = plan.seq, "re-plan refused: {e}");
                continue;
            }
        } else {
            tracing::warn!(seq = plan.seq, status = plan.status, "re-plan not solved");
        }
        law.offer_plan(&plan);
    }
}

/// Lockstep: waits up to `limit` for the re-plan due at `state`, sending its
/// request `request` again after `timing.state_resend_s`, then after twice as
/// long, and so on up to 1 s between copies (a [`ResendClock`], as the sim's
/// states are sent again): a request lost on a link that
/// went down (Zenoh is reliable only while a link holds) costs a resend, not
/// the plan. The planner answers a copy again; the controller keeps the first
/// answer to a request and drops the others.
fn await_due_plan(
    (plans, requests): (&impl Subscribe<Plan>, &impl Publish<PlanRequest>),
    law: &mut Controller,
    cfg: &RunConfig,
    (state, limit): (&RobotState, Duration),
    request: &Option<PlanRequest>,
) -> anyhow::Result<()> {
    let now = Instant::now();
    let until = now + limit;
    let mut resend = ResendClock::new(Duration::from_secs_f64(cfg.timing.state_resend_s), now);
    loop {
        let slice = resend
            .next()
            .min(until)
            .saturating_duration_since(Instant::now());
        take_plans(plans, law, cfg, Some((state, slice)))?;
        let now = Instant::now();
        if !law.awaits_plan(state) || now >= until {
            return Ok(());
        }
        if let Some(request) = request.as_ref().filter(|_| resend.due(now)) {
            tracing::info!(
                seq = request.seq,
                "re-plan not answered yet: request sent again"
            );
            requests.publish(request)?;
        }
    }
}

/// Waits for the plan answering `request`; a plan that is not solved is an error.
fn await_plan<T: Transport>(
    bus: &T,
    plans: &impl Subscribe<Plan>,
    requests: &impl Publish<PlanRequest>,
    request: &PlanRequest,
    cfg: &RunConfig,
) -> anyhow::Result<Plan> {
    let timeout_s = cfg.timing.startup_timeout_s;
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
        if plan.request_seq != request.seq {
            continue;
        }
        if plan.status == Plan::REFUSED {
            bail!(
                "the planner refused the request for V0 = {} m/s",
                request.impact_velocity_mps
            );
        }
        if plan.impact_velocity_mps != request.impact_velocity_mps {
            bail!(
                "the plan answers V0 = {} m/s, the request was for {} m/s",
                plan.impact_velocity_mps,
                request.impact_velocity_mps
            );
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
        check_plan(&plan, cfg).context("the plan received is unusable")?;
        return Ok(plan);
    }
    bail!("no plan within {timeout_s} s (is the planner running?)")
}

/// A plan from the bus is untrusted: the one check every reader of plans
/// runs ([`Plan::check`]), against this robot and control rate.
fn check_plan(plan: &Plan, cfg: &RunConfig) -> Result<(), granhop_bus::PlanFault> {
    plan.check(&PlanExpectation::of(
        &cfg.robot,
        cfg.timing.control_period_s(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_bus::in_process::InProcess;
    use granhop_planner::{plan_for, plan_from, request_start};
    use granhop_sim::{HopWorld, RftWorld};

    /// A controller law on the RFT world, driven until it asks for a re-plan:
    /// the law, its request, and the state at which the plan is due.
    fn law_awaiting_a_plan(cfg: &RunConfig) -> (Controller, PlanRequest, RobotState) {
        let v0 = cfg.hop.impact_velocity_mps;
        let tick_s = cfg.timing.control_period_s();
        let mut law = Controller::new(cfg.controller.clone(), cfg.robot, tick_s, cfg.run.hops, v0);
        law.set_plan(&plan_for(cfg, v0).expect("plan").to_message(0, 0, 0));
        let mut world = RftWorld::new(cfg).expect("world");
        for seq in 0..5000u64 {
            let mut state = HopWorld::robot_state(&world);
            state.seq = seq;
            let command = law.on_state(&state);
            if let Some(request) = law.take_request() {
                state.seq += u64::from(cfg.controller.plan_deadline_ticks);
                return (law, request, state);
            }
            HopWorld::tick(&mut world, command.force_n).expect("tick");
        }
        panic!("no re-plan asked for in 5000 ticks");
    }

    /// A lockstep controller whose re-plan request was lost (it is not sent
    /// here at all) sends it again while it waits at the plan's due tick, and
    /// takes the plan that answers the copy.
    #[test]
    fn a_lockstep_controller_sends_a_lost_request_again_and_takes_its_plan() {
        let mut cfg = RunConfig::default();
        // More than one hop: the second is re-planned at its touchdown.
        cfg.run.hops = 2;
        let (mut law, request, due) = law_awaiting_a_plan(&cfg);
        assert!(law.awaits_plan(&due));
        let bus = InProcess::default();
        let plans = bus.subscriber::<Plan>(Topic::Plan).expect("plans");
        let requests = bus
            .publisher::<PlanRequest>(Topic::PlanRequest)
            .expect("requests");
        // The planner's side: answers the first request it hears.
        let (planner_bus, planner_cfg) = (bus.clone(), cfg.clone());
        let planner = std::thread::spawn(move || {
            let heard = planner_bus
                .subscriber::<PlanRequest>(Topic::PlanRequest)
                .expect("requests");
            let answers = planner_bus.publisher::<Plan>(Topic::Plan).expect("plans");
            let copy = heard
                .receive_timeout(Duration::from_secs(10))
                .expect("bus")
                .expect("a copy of the request within 10 s");
            let v0 = planner_cfg.hop.impact_velocity_mps;
            let planned = plan_from(&planner_cfg, v0, request_start(&copy), None).expect("plan");
            let plan = planned.to_message(1, copy.seq, copy.sim_time_ns);
            answers.publish(&plan).expect("plan");
            copy
        });
        assert!(
            bus.await_subscriber(Topic::PlanRequest, Duration::from_secs(10)),
            "the planner never subscribed"
        );
        let waiting = (&due, Duration::from_secs(10));
        await_due_plan((&plans, &requests), &mut law, &cfg, waiting, &Some(request)).expect("bus");
        let copy = planner.join().expect("the planner's side");
        assert!(same_message(&copy, &request), "{copy:?} for {request:?}");
        assert!(
            !law.awaits_plan(&due),
            "the plan answering the copy was not taken"
        );
        // The due tick runs on it.
        let command = law.on_state(&due);
        assert_eq!((command.plan_seq, law.missed_plans()), (1, 0));
    }
}
