//! Deterministic re-execution: the recorded states are fed to the controller
//! law (the recorded one, or a modified one) and its commands compared with the
//! recorded commands bit for bit. The tool to check a changed controller
//! against a recorded hop: equality, or the first tick where they part.

use granhop_bus::wire::encode;
use granhop_bus::{MotorCommand, Plan, PlanExpectation};
use granhop_config::RunConfig;
use granhop_controller::Controller;
use granhop_recorder::RunRecord;
use std::collections::{HashMap, VecDeque};

/// The first command that differs from the recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// The tick (`seq` of the state answered).
    pub tick: u64,
    /// Sim time of that state, s.
    pub sim_time_s: f64,
    /// The first field that differs.
    pub field: String,
    /// Its recorded value.
    pub recorded: String,
    /// Its re-executed value.
    pub reexecuted: String,
}

/// What a re-execution found.
#[derive(Clone, Debug, PartialEq)]
pub struct Reexecution {
    /// States fed to the controller.
    pub states: usize,
    /// Recorded commands compared (states the recording has no answer to are
    /// fed but not compared).
    pub compared: usize,
    /// `None`: every compared command is bitwise equal.
    pub divergence: Option<Divergence>,
    /// Where a truncated recording stops giving the controller its inputs:
    /// the re-plan asked for at this state has no answer before the cut, so
    /// the states after it are not fed.
    pub inputs_end: Option<InputsEnd>,
}

/// The state of a truncated recording whose re-plan request has no recorded
/// answer: the answer was written after the cut.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputsEnd {
    /// The tick (`seq` of the state) that asked for the plan.
    pub tick: u64,
    /// The `seq` of the request left unanswered.
    pub request_seq: u64,
}

/// Why a recording cannot be re-executed.
#[derive(Debug, thiserror::Error)]
pub enum ReexecuteError {
    /// No solved plan in the recording.
    #[error("the recording has no solved plan for the controller to use")]
    NoPlan,
    /// No states.
    #[error("the recording has no robot states")]
    NoStates,
}

/// Feeds `record`'s states to a controller made from `cfg` with the
/// recording's plan, and compares its commands with the recorded ones.
///
/// Plans are checked as the controller checks them ([`Plan::check`]): a
/// recorded plan that fails is not used. In a complete recording a re-plan
/// without an answer is one the controller never got; in a truncated one the
/// answer may lie past the cut (the recorder writes each topic as it drains
/// it), so the comparison ends with the command of the state that asked.
pub fn reexecute(record: &RunRecord, cfg: &RunConfig) -> Result<Reexecution, ReexecuteError> {
    let mut record = record.clone();
    record.drop_unusable_plans(&PlanExpectation::of(
        &cfg.robot,
        cfg.timing.control_period_s(),
    ));
    let record = &record;
    let plan: &Plan = record
        .plans
        .iter()
        .find(|p| p.status == Plan::SOLVED)
        .ok_or(ReexecuteError::NoPlan)?;
    if record.states.is_empty() {
        return Err(ReexecuteError::NoStates);
    }
    let mut law = Controller::new(
        cfg.controller.clone(),
        cfg.robot,
        cfg.timing.control_period_s(),
        cfg.run.hops,
        cfg.hop.impact_velocity_mps,
    );
    law.set_plan(plan);
    // The recorded answers to each state, in the order they were recorded.
    let mut answers: HashMap<(u64, u64), VecDeque<&MotorCommand>> = HashMap::new();
    for c in &record.commands {
        answers
            .entry((c.seq, c.sim_time_ns))
            .or_default()
            .push_back(c);
    }
    let mut compared = 0;
    let mut inputs_end = None;
    for state in &record.states {
        let command = law.on_state(state);
        // A re-plan asked for here gets the recorded answer (in lockstep it
        // came before its due tick).
        if let Some(request) = law.take_request() {
            match record.plans.iter().find(|p| p.request_seq == request.seq) {
                Some(answer) => law.offer_plan(answer),
                None if !record.complete => {
                    inputs_end = Some(InputsEnd {
                        tick: state.seq,
                        request_seq: request.seq,
                    });
                }
                None => {}
            }
        }
        if let Some(recorded) = answers
            .get_mut(&(state.seq, state.sim_time_ns))
            .and_then(VecDeque::pop_front)
        {
            compared += 1;
            if encode(recorded) != encode(&command) {
                return Ok(Reexecution {
                    states: record.states.len(),
                    compared,
                    divergence: Some(first_difference(recorded, &command)),
                    inputs_end,
                });
            }
        }
        if inputs_end.is_some() {
            break;
        }
    }
    Ok(Reexecution {
        states: record.states.len(),
        compared,
        divergence: None,
        inputs_end,
    })
}

/// A command's fields in declaration order, as (name, bits, shown value).
fn fields(c: &MotorCommand) -> [(&'static str, u64, String); 11] {
    let float = |v: f64| (v.to_bits(), format!("{v:e}"));
    let int = |v: u64| (v, v.to_string());
    let all = [
        ("seq", int(c.seq)),
        ("sim_time_ns", int(c.sim_time_ns)),
        ("force_n", float(c.force_n)),
        ("feedforward_n", float(c.feedforward_n)),
        ("feedback_n", float(c.feedback_n)),
        ("plan_seq", int(c.plan_seq)),
        ("hop_index", int(c.hop_index.into())),
        ("missed_plans", int(c.missed_plans.into())),
        ("late_ticks", int(c.late_ticks.into())),
        ("control_phase", int(c.control_phase.into())),
        ("run_complete", int(c.run_complete.into())),
    ];
    all.map(|(name, (bits, shown))| (name, bits, shown))
}

/// The first field (in declaration order) whose bits differ.
fn first_difference(recorded: &MotorCommand, reexecuted: &MotorCommand) -> Divergence {
    let (a, b) = (fields(recorded), fields(reexecuted));
    let (recorded_field, reexecuted_field) = a
        .iter()
        .zip(&b)
        .find(|(x, y)| x.1 != y.1)
        // Called only for commands whose bytes differ, so some field does.
        .unwrap_or((&a[2], &b[2]));
    Divergence {
        tick: recorded.seq,
        sim_time_s: recorded.sim_time_ns as f64 * 1e-9,
        field: recorded_field.0.to_owned(),
        recorded: recorded_field.2.clone(),
        reexecuted: reexecuted_field.2.clone(),
    }
}
