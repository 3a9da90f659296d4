//! The hop analysis (thesis Eq. 4.11): for each complete hop, the desired and
//! the actual CoM height and velocity at the hop's planned end.

use super::com::{com_at, desired_end_height, hop_starts, seconds, solved_plan};
use super::error::ReportError;
use granhop_bus::{failure, run_status, Plan, PlanExpectation};
use granhop_config::RunConfig;
use granhop_model::HopperParams;
use granhop_recorder::{read_run, RunRecord};
use serde::Serialize;
use std::path::Path;

/// Controller mode when the recorded config does not set `controller.mode`.
pub const DEFAULT_CONTROLLER_MODE: &str = "ff+fb";

/// One complete hop: desired against actual CoM at the hop's end.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopRow {
    /// Hop index, from 0, as the controller counted hops.
    pub hop: u32,
    /// Impact velocity V0 of the plan, m/s.
    pub v0_mps: f64,
    /// Controller mode, `"ff"` or `"ff+fb"`.
    pub controller: String,
    /// Sim time the hop starts: the first tick at or after its touchdown, s.
    pub start_s: f64,
    /// Sim time of the hop's planned end (start + hop duration), s.
    pub end_s: f64,
    /// Desired CoM height at the end, `m_b q_b0 / (m_b + m_f)`, m.
    pub desired_com_height_m: f64,
    /// Recorded CoM height at the end (interpolated in time), m.
    pub actual_com_height_m: f64,
    /// Desired CoM velocity at the end (the plan's V0), m/s.
    pub desired_com_velocity_mps: f64,
    /// Recorded CoM velocity at the end (interpolated in time), m/s.
    pub actual_com_velocity_mps: f64,
    /// Height error η = (actual − desired) / desired × 100, %.
    pub height_error_pct: f64,
    /// Velocity error (actual − desired) / |desired| × 100, %; `None` when the
    /// desired velocity is zero.
    pub velocity_error_pct: Option<f64>,
    /// Height error actual − desired, m.
    pub height_error_m: f64,
    /// Velocity error actual − desired, m/s.
    pub velocity_error_mps: f64,
}

/// Messages recorded per topic.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct MessageCounts {
    /// Robot states.
    pub states: usize,
    /// Motor commands.
    pub commands: usize,
    /// Plan requests.
    pub plan_requests: usize,
    /// Plans.
    pub plans: usize,
}

/// The plan the hops are measured against.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlanSummary {
    /// Plan number.
    pub seq: u64,
    /// Impact velocity V0, m/s.
    pub v0_mps: f64,
    /// Ground stiffness k_g the plan assumes, N/m.
    pub ground_stiffness_n_per_m: f64,
    /// Stance duration, s.
    pub stance_duration_s: f64,
    /// Lift-off duration, s.
    pub lift_off_duration_s: f64,
    /// Touchdown to next touchdown, s.
    pub hop_duration_s: f64,
    /// Cost ∫u² over stance and lift-off, N² s.
    pub cost_n2_s: f64,
    /// Largest constraint violation.
    pub max_violation: f64,
    /// Solver status (`"solved"`).
    pub status: String,
}

/// Everything the report says about a run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunAnalysis {
    /// `"finished"`, `"failed"`, `"running"` (the recording stopped while the
    /// run went on) or `"empty"` (no states).
    pub status: String,
    /// Failure reason of the last state (`"none"` unless failed).
    pub failure: String,
    /// Whether the recording file was complete (has its footer).
    pub recording_complete: bool,
    /// Ticks recorded (= states).
    pub ticks: usize,
    /// Messages per topic.
    pub messages: MessageCounts,
    /// Commands that missed their deadline, from the last state.
    pub missed_commands: u32,
    /// Commands refused by validation, from the last state.
    pub rejected_commands: u32,
    /// Controller mode from the recorded config.
    pub controller: String,
    /// The first hop's plan (with re-planning each hop has its own: see
    /// `plan_seq` of the commands; `hops` measures each against its own).
    pub plan: PlanSummary,
    /// Re-plans that missed their deadline, from the last command (the
    /// previous plan was kept).
    pub missed_plans: u32,
    /// Complete hops, in order.
    pub hops: Vec<HopRow>,
    /// Hops whose planned end lies after the last state (not in `hops`).
    pub incomplete_hops: usize,
    /// Largest |η| over the hops, %; `None` without hops.
    pub max_abs_height_error_pct: Option<f64>,
    /// States the recording misses (gaps in their `seq`: the recorder fell
    /// behind the sim, whose publishers do not wait for it).
    pub missing_states: u64,
    /// Recorded solved plans that fail the controller's check (non-finite,
    /// out of range, made for another robot): left out of the analysis.
    pub refused_plans: usize,
}

/// Analyses a recorded run against its last solved plan (see [`RunAnalysis`]).
///
/// Hop k starts at t_k, the time of the controller's first command of hop k
/// (its hop clock: the first tick at or after the touchdown; the exact
/// touchdown, `touchdown_time_ns`, lies up to one tick earlier), and ends at
/// t_k + the plan's hop duration; a hop that ends after the last state is
/// counted in `incomplete_hops` and skipped.
pub fn analyse(record: &RunRecord, params: &HopperParams) -> Result<RunAnalysis, ReportError> {
    let first_plan = first_solved_plan(record)?;
    let controller = controller_mode(record)?;
    let desired_h = desired_end_height(params);
    let mut hops = Vec::new();
    let mut incomplete_hops = 0;
    for start in hop_starts(&record.commands) {
        let (hop, start_s) = (start.hop, start.start_s);
        let plan = solved_plan(&record.plans, start.plan_seq).unwrap_or(first_plan);
        let desired_v = plan.impact_velocity_mps;
        let end_s = start_s + plan.hop_duration_s;
        let Some((actual_h, actual_v)) = com_at(&record.states, params, end_s) else {
            incomplete_hops += 1;
            continue;
        };
        hops.push(HopRow {
            hop,
            v0_mps: plan.impact_velocity_mps,
            controller: controller.clone(),
            start_s,
            end_s,
            desired_com_height_m: desired_h,
            actual_com_height_m: actual_h,
            desired_com_velocity_mps: desired_v,
            actual_com_velocity_mps: actual_v,
            height_error_pct: (actual_h - desired_h) / desired_h * 100.0,
            velocity_error_pct: (desired_v != 0.0)
                .then(|| (actual_v - desired_v) / desired_v.abs() * 100.0),
            height_error_m: actual_h - desired_h,
            velocity_error_mps: actual_v - desired_v,
        });
    }
    let max_abs_height_error_pct = hops
        .iter()
        .map(|h| h.height_error_pct.abs())
        .reduce(f64::max);
    let last = record.states.last();
    let (status, failure_name) = run_outcome(record);
    Ok(RunAnalysis {
        status,
        failure: failure_name,
        recording_complete: record.complete,
        ticks: record.states.len(),
        messages: MessageCounts {
            states: record.states.len(),
            commands: record.commands.len(),
            plan_requests: record.plan_requests.len(),
            plans: record.plans.len(),
        },
        missed_commands: last.map_or(0, |s| s.missed_commands),
        rejected_commands: last.map_or(0, |s| s.rejected_commands),
        controller,
        missed_plans: record.commands.last().map_or(0, |c| c.missed_plans),
        plan: PlanSummary {
            seq: first_plan.seq,
            v0_mps: first_plan.impact_velocity_mps,
            ground_stiffness_n_per_m: first_plan.ground_stiffness_n_per_m,
            stance_duration_s: first_plan.stance_duration_s,
            lift_off_duration_s: first_plan.lift_off_duration_s,
            hop_duration_s: first_plan.hop_duration_s,
            cost_n2_s: first_plan.cost_n2_s,
            max_violation: first_plan.max_violation,
            status: "solved".to_owned(),
        },
        hops,
        incomplete_hops,
        max_abs_height_error_pct,
        missing_states: record.missing_states(),
        refused_plans: 0,
    })
}

/// Reads the recording at `path` and analyses it under its run config `cfg`;
/// errors name the file. Recorded plans are checked as the controller checks
/// them ([`granhop_bus::Plan::check`]): one that fails is left out and counted
/// in [`RunAnalysis::refused_plans`].
pub fn analyse_file(path: &Path, cfg: &RunConfig) -> Result<(RunRecord, RunAnalysis), ReportError> {
    let mut record = read_run(path)?;
    let refused = record.drop_unusable_plans(&PlanExpectation::of(
        &cfg.robot,
        cfg.timing.control_period_s(),
    ));
    for (seq, fault) in &refused {
        tracing::warn!("{}: recorded plan {seq} refused: {fault}", path.display());
    }
    match analyse(&record, &cfg.robot) {
        Ok(mut analysis) => {
            analysis.refused_plans = refused.len();
            Ok((record, analysis))
        }
        Err(ReportError::NoSolvedPlan { plans, .. }) => Err(ReportError::NoSolvedPlan {
            file: path.display().to_string(),
            plans,
        }),
        Err(e) => Err(e),
    }
}

/// The controller mode of the recorded run: `controller.mode` of the TOML in
/// `metadata["config"]`, or [`DEFAULT_CONTROLLER_MODE`] when it is not set.
pub fn controller_mode(record: &RunRecord) -> Result<String, ReportError> {
    let Some(text) = record.metadata.get("config") else {
        return Ok(DEFAULT_CONTROLLER_MODE.to_owned());
    };
    let config: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| ReportError::Config(e.to_string()))?;
    let Some(mode) = config.get("controller").and_then(|c| c.get("mode")) else {
        return Ok(DEFAULT_CONTROLLER_MODE.to_owned());
    };
    match mode.as_str() {
        Some(m @ ("ff" | "ff+fb")) => Ok(m.to_owned()),
        _ => Err(ReportError::Config(format!(
            "controller.mode is {mode}, expected \"ff\" or \"ff+fb\""
        ))),
    }
}

/// Run status and failure name: finished when the last command reports the
/// run complete, else from the last state.
fn run_outcome(record: &RunRecord) -> (String, String) {
    let Some(last) = record.states.last() else {
        return ("empty".to_owned(), failure::name(failure::NONE).to_owned());
    };
    let failure_name = failure::name(last.failure).to_owned();
    let complete = record.commands.last().is_some_and(|c| c.run_complete == 1);
    let status = if complete || last.run_status == run_status::FINISHED {
        "finished"
    } else if last.run_status == run_status::FAILED {
        "failed"
    } else {
        "running"
    };
    (status.to_owned(), failure_name)
}

/// The first hop's plan: the solved plan the first command follows, else the
/// first solved plan of the recording (every hop's, without re-planning).
/// Without one, the error names the run (its id, when the metadata has one).
pub(crate) fn first_solved_plan(record: &RunRecord) -> Result<&Plan, ReportError> {
    let followed = record
        .commands
        .first()
        .and_then(|c| solved_plan(&record.plans, c.plan_seq));
    followed
        .or_else(|| record.plans.iter().find(|p| p.status == Plan::SOLVED))
        .ok_or_else(|| ReportError::NoSolvedPlan {
            file: record
                .metadata
                .get("run_id")
                .map_or_else(|| "the recording".to_owned(), |id| format!("run {id}")),
            plans: record.plans.len(),
        })
}

/// Seconds of the last recorded state (0 without states).
pub(crate) fn last_time_s(record: &RunRecord) -> f64 {
    record.states.last().map_or(0.0, |s| seconds(s.sim_time_ns))
}
