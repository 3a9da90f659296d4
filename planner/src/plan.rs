//! From a configuration to a solved plan, and from a plan to the bus message and
//! the JSON report of `granhop plan --json`.

use crate::formulation::{Decision, Formulation};
use crate::solve::{solve, PlanStatus, Solution};
use crate::stance::{StanceModel, StanceStart};
use granhop_bus::{Plan, PlanRequest, MAX_PLAN_SAMPLES};
use granhop_config::{ConfigError, RunConfig};
use granhop_model::HopperState;
use serde::Serialize;

/// A solved (or infeasible) stance problem with the problem it solved.
#[derive(Clone, Debug)]
pub struct Planned {
    /// The NLP.
    pub formulation: Formulation,
    /// Its solution.
    pub solution: Solution,
}

/// Plans the thesis's periodic hop with impact velocity `v0` from the nominal
/// touchdown (Eq. 4.5) for the robot, ground and planner settings of `cfg`.
pub fn plan_for(cfg: &RunConfig, v0: f64) -> Result<Planned, ConfigError> {
    plan_from(cfg, v0, StanceStart::nominal(&cfg.robot, v0), None)
}

/// Plans a hop from `start` back to the periodic hop of impact velocity `v0`,
/// the solver's first start `warm_start` when given (the previous hop's plan).
pub fn plan_from(
    cfg: &RunConfig,
    v0: f64,
    start: StanceStart,
    warm_start: Option<&Decision>,
) -> Result<Planned, ConfigError> {
    let model = StanceModel {
        params: cfg.robot,
        ground: cfg.planner_ground()?,
        impact_velocity_mps: v0,
        start,
        extraction_stiffness_n_per_m: cfg.planner_extraction_stiffness()?,
        unloading_compliance_m_per_n: cfg.planner_unloading_compliance()?,
        stance_duration_s: cfg.planner.stance_duration_s,
        tick_s: cfg.timing.control_period_s(),
    };
    let formulation = Formulation::new(model, cfg.planner.clone());
    let solution = solve(&formulation, warm_start);
    Ok(Planned {
        formulation,
        solution,
    })
}

/// The stance start a request describes.
pub fn request_start(request: &PlanRequest) -> StanceStart {
    StanceStart {
        state: HopperState {
            body_height_m: request.body_height_m,
            foot_height_m: request.foot_height_m,
            body_velocity_mps: request.body_velocity_mps,
            foot_velocity_mps: request.foot_velocity_mps,
        },
        surface_height_m: request.surface_height_m,
    }
}

/// The plan as `granhop plan --json` prints it (SI throughout).
#[derive(Clone, Debug, Serialize)]
pub struct PlanReport {
    /// `solved` or `infeasible`.
    pub status: PlanStatus,
    /// Solver's last message.
    pub solver_message: String,
    /// `u(t) = Σ c_i t^i`, N, t in s from touchdown.
    pub u_coefficients: [f64; 5],
    /// Stance duration `T_s`, s.
    pub t_s: f64,
    /// Lift-off motor force, N.
    pub lift_off_force_n: f64,
    /// Lift-off duration, s.
    pub lift_off_duration_s: f64,
    /// Touchdown to next touchdown, s.
    pub hop_duration_s: f64,
    /// Ground stiffness assumed, N/m.
    pub k_g: f64,
    /// Body mass, kg.
    pub m_b: f64,
    /// Foot mass, kg.
    pub m_f: f64,
    /// Impact velocity, m/s.
    pub v0: f64,
    /// Body height at touchdown, m.
    pub q_b0: f64,
    /// Terminal foot height `D`, m.
    pub terminal_foot_height_m: f64,
    /// Terminal body height `C`, m.
    pub terminal_body_height_m: f64,
    /// Terminal body velocity `E`, m/s.
    pub terminal_body_velocity_mps: f64,
    /// Lift-off foot acceleration `a_f`, m/s².
    pub lift_off_accel_mps2: f64,
    /// `∫u²` over stance and lift-off, N²·s.
    pub cost_n2_s: f64,
    /// Largest constraint violation (m, m/s, N).
    pub max_violation: f64,
    /// Whether `D` and `a_f` were decision variables.
    pub optimised: [bool; 2],
    /// Objective/constraint evaluations.
    pub evaluations: u32,
    /// Starts tried.
    pub starts: u32,
}

impl Planned {
    /// The JSON report.
    pub fn report(&self) -> PlanReport {
        let s = &self.solution;
        let m = &self.formulation.model;
        PlanReport {
            status: s.status,
            solver_message: s.solver_message.clone(),
            u_coefficients: s.decision.u.0,
            t_s: m.stance_duration_s,
            lift_off_force_n: s.lift_off.force_n,
            lift_off_duration_s: s.lift_off.duration_s,
            hop_duration_s: self.hop_duration_s(),
            k_g: m.ground.stiffness_n_per_m,
            m_b: m.params.body_mass_kg,
            m_f: m.params.foot_mass_kg,
            v0: m.impact_velocity_mps,
            q_b0: m.params.leg_length_m,
            terminal_foot_height_m: s.decision.terminal_foot_height_m,
            terminal_body_height_m: s.lift_off.stance_end_body_height_m,
            terminal_body_velocity_mps: s.lift_off.stance_end_body_velocity_mps,
            lift_off_accel_mps2: s.decision.lift_off_accel_mps2,
            cost_n2_s: s.cost_n2_s,
            max_violation: s.max_violation,
            optimised: [
                self.formulation.settings.optimise_terminal_foot_height,
                self.formulation.settings.optimise_lift_off_accel,
            ],
            evaluations: s.evaluations,
            starts: s.starts,
        }
    }

    /// Touchdown to the next touchdown, s.
    pub fn hop_duration_s(&self) -> f64 {
        let lo = &self.solution.lift_off;
        self.formulation.model.stance_duration_s + lo.duration_s + lo.flight_duration_s
    }

    /// The plan message, with desired samples at the control period over stance
    /// and lift-off (lift-off samples beyond [`MAX_PLAN_SAMPLES`] are dropped;
    /// the stance always fits, as the config is validated for it).
    pub fn to_message(&self, seq: u64, request_seq: u64, sim_time_ns: u64) -> Plan {
        let s = &self.solution;
        let m = &self.formulation.model;
        let p = &m.params;
        let mut plan = Plan::zeroed();
        plan.seq = seq;
        plan.request_seq = request_seq;
        plan.sim_time_ns = sim_time_ns;
        plan.status = match s.status {
            PlanStatus::Solved => Plan::SOLVED,
            PlanStatus::Infeasible => Plan::INFEASIBLE,
        };
        plan.u_coefficients = s.decision.u.0;
        plan.stance_duration_s = m.stance_duration_s;
        plan.lift_off_force_n = s.lift_off.force_n;
        plan.lift_off_duration_s = s.lift_off.duration_s;
        plan.hop_duration_s = self.hop_duration_s();
        plan.cost_n2_s = s.cost_n2_s;
        plan.max_violation = s.max_violation;
        plan.terminal_foot_height_m = s.decision.terminal_foot_height_m;
        plan.terminal_body_height_m = s.lift_off.stance_end_body_height_m;
        plan.terminal_body_velocity_mps = s.lift_off.stance_end_body_velocity_mps;
        plan.lift_off_accel_mps2 = s.decision.lift_off_accel_mps2;
        plan.ground_stiffness_n_per_m = m.ground.stiffness_n_per_m;
        plan.body_mass_kg = p.body_mass_kg;
        plan.foot_mass_kg = p.foot_mass_kg;
        plan.impact_velocity_mps = m.impact_velocity_mps;
        let start = &m.start;
        plan.touchdown_body_height_m = start.state.body_height_m;
        plan.touchdown_foot_height_m = start.state.foot_height_m;
        plan.touchdown_body_velocity_mps = start.state.body_velocity_mps;
        plan.touchdown_foot_velocity_mps = start.state.foot_velocity_mps;
        plan.surface_height_m = start.surface_height_m;
        plan.extraction_stiffness_n_per_m = m.extraction_stiffness_n_per_m;
        plan.held_force_n = s.lift_off.held_force_n();
        plan.unloading_compliance_m_per_n = m.unloading_compliance_m_per_n;
        plan.sample_period_s = m.tick_s;
        let stance_ticks = s.stance.forces_n.len();
        let lift = &s.lift_off;
        let lift_ticks = ((lift.duration_s + lift.exit_duration_s) / m.tick_s).ceil() as usize;
        let count = (s.stance.states.len() + lift_ticks).min(MAX_PLAN_SAMPLES);
        for i in 0..count {
            let t = i as f64 * m.tick_s;
            let state = match s.stance.states.get(i) {
                Some(state) => *state,
                None => s.lift_off.state_at(t - m.stance_duration_s),
            };
            plan.com_height_m[i] = state.com_height_m(p);
            plan.com_velocity_mps[i] = state.com_velocity_mps(p);
            plan.body_height_m[i] = state.body_height_m;
            plan.foot_height_m[i] = state.foot_height_m;
            plan.motor_force_n[i] = match s.stance.forces_n.get(i) {
                Some(f) => *f,
                None => {
                    // Simpson's mean over the tick.
                    let start = (i - stance_ticks) as f64 * m.tick_s;
                    let at = |f: f64| lift.motor_force_at(start + f * m.tick_s);
                    (at(0.0) + 4.0 * at(0.5) + at(1.0)) / 6.0
                }
            };
        }
        plan.sample_count = count as u32;
        plan
    }
}

#[cfg(test)]
mod tests;
