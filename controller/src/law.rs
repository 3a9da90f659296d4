//! The control law and its phase logic, a pure function of the messages seen.

use crate::profile::{desired_com, ForceProfile};
use granhop_bus::{control_phase, run_status, MotorCommand, Plan, PlanRequest, RobotState};
use granhop_config::{ComFeedback, ControllerMode, ControllerSection, HopRule, ReplanRule};
use granhop_model::{HopperParams, HopperState};

/// Plans kept that answer requests not yet made.
const EARLY_PLANS: usize = 4;

/// A re-plan asked for and not yet taken into use.
#[derive(Clone, Debug)]
struct PendingPlan {
    /// The request's `seq`.
    request_seq: u64,
    /// The tick (`seq` of the state) from which the answer is used.
    due_seq: u64,
    /// The answer, once it came.
    answer: Option<Box<Plan>>,
}

/// The controller's memory between ticks.
#[derive(Clone, Debug)]
pub struct Controller {
    settings: ControllerSection,
    params: HopperParams,
    tick_s: f64,
    hops: u32,
    /// The periodic hop every plan returns to: its impact velocity, m/s.
    impact_velocity_mps: f64,
    plan: Option<(Box<Plan>, ForceProfile)>,
    /// Requests sent so far (the first plan's is 0).
    requests_sent: u64,
    /// A request made at this hop's start, to be sent by the process.
    outgoing: Option<PlanRequest>,
    pending: Option<PendingPlan>,
    /// Plans that came before the request they answer (a replay, a network
    /// that reorders), newest last, at most [`EARLY_PLANS`].
    early: Vec<Box<Plan>>,
    missed_plans: u32,
    hop_index: u32,
    hop_started: bool,
    touchdowns_seen: u32,
    hop_start_ns: u64,
    safe: bool,
    /// Ground stiffness seen while the foot yielded (ground force over depth),
    /// N/m; the plan's assumption until the foot has yielded.
    stiffness_estimate: Option<f64>,
}

impl Controller {
    /// A controller for `hops` hops at impact velocity `v0` (m/s) of a robot
    /// with `params`, ticking every `tick_s`.
    pub fn new(
        settings: ControllerSection,
        params: HopperParams,
        tick_s: f64,
        hops: u32,
        v0: f64,
    ) -> Self {
        Self {
            settings,
            params,
            tick_s,
            hops,
            impact_velocity_mps: v0,
            plan: None,
            requests_sent: 1,
            outgoing: None,
            pending: None,
            early: Vec::new(),
            missed_plans: 0,
            hop_index: 0,
            hop_started: false,
            touchdowns_seen: 0,
            hop_start_ns: 0,
            safe: false,
            stiffness_estimate: None,
        }
    }

    /// The first request: the nominal touchdown (thesis Eq. 4.5).
    pub fn first_request(&self) -> PlanRequest {
        let start = self.params.touchdown_state(self.impact_velocity_mps);
        self.request(0, 0, &start, 0.0)
    }

    /// A request `seq` at `sim_time_ns` for a stance from `start`, on ground
    /// touched at `surface_height_m`, for the current hop.
    fn request(
        &self,
        seq: u64,
        sim_time_ns: u64,
        start: &HopperState,
        surface_height_m: f64,
    ) -> PlanRequest {
        PlanRequest {
            seq,
            sim_time_ns,
            impact_velocity_mps: self.impact_velocity_mps,
            body_height_m: start.body_height_m,
            foot_height_m: start.foot_height_m,
            body_velocity_mps: start.body_velocity_mps,
            foot_velocity_mps: start.foot_velocity_mps,
            surface_height_m,
            hop_index: self.hop_index,
        }
    }

    /// Takes a solved plan into use.
    pub fn set_plan(&mut self, plan: &Plan) {
        self.plan = Some((Box::new(*plan), ForceProfile::of(plan)));
    }

    /// The re-plan request made by the last [`Controller::on_state`], to be
    /// sent to the planner (once).
    pub fn take_request(&mut self) -> Option<PlanRequest> {
        self.outgoing.take()
    }

    /// Whether the state `state` is the tick at which a re-plan is due and its
    /// answer has not come: a lockstep controller waits for it before answering.
    pub fn awaits_plan(&self, state: &RobotState) -> bool {
        self.pending
            .as_ref()
            .is_some_and(|p| p.answer.is_none() && state.seq >= p.due_seq)
    }

    /// A plan from the planner (already checked by the caller): kept if it
    /// answers the pending request, to be used from its due tick.
    pub fn offer_plan(&mut self, plan: &Plan) {
        match self.pending.as_mut() {
            Some(pending) if pending.request_seq == plan.request_seq => {
                pending.answer.get_or_insert_with(|| Box::new(*plan));
            }
            _ if plan.request_seq >= self.requests_sent => {
                if self.early.len() == EARLY_PLANS {
                    self.early.remove(0);
                }
                self.early.push(Box::new(*plan));
            }
            _ => {}
        }
    }

    /// Re-plans that missed their deadline (or came back unsolved) so far.
    pub fn missed_plans(&self) -> u32 {
        self.missed_plans
    }

    /// At the due tick: the answer into use, or the previous plan kept and
    /// the miss counted.
    fn resolve_pending(&mut self, state: &RobotState) {
        let Some(pending) = self.pending.take_if(|p| state.seq >= p.due_seq) else {
            return;
        };
        match pending.answer {
            Some(plan) if plan.status == Plan::SOLVED => self.set_plan(&plan),
            _ => self.missed_plans = self.missed_plans.saturating_add(1),
        }
    }

    /// The request for a plan from `state`, the hop's first tick.
    fn request_from(&mut self, state: &RobotState) -> PlanRequest {
        let seq = self.requests_sent;
        self.requests_sent += 1;
        let answer = self
            .early
            .iter()
            .position(|p| p.request_seq == seq)
            .map(|i| self.early.remove(i));
        self.early.retain(|p| p.request_seq > seq);
        self.pending = Some(PendingPlan {
            request_seq: seq,
            due_seq: state.seq + u64::from(self.settings.plan_deadline_ticks),
            answer,
        });
        self.request(
            seq,
            state.sim_time_ns,
            &state.hopper_state(),
            state.touchdown_foot_height_m,
        )
    }

    /// Latches safe mode: zero force from now on.
    pub fn enter_safe_mode(&mut self) {
        self.safe = true;
    }

    /// The answer to state `(seq, sim_time_ns)` with no force yet, in the
    /// waiting phase, carrying the plan, hop and missed-plan counts.
    fn answer_without_force(&self, seq: u64, sim_time_ns: u64) -> MotorCommand {
        MotorCommand {
            plan_seq: self.plan.as_ref().map_or(0, |(p, _)| p.seq),
            hop_index: self.hop_index,
            missed_plans: self.missed_plans,
            ..MotorCommand::waiting(seq, sim_time_ns)
        }
    }

    /// The zero-force command of safe mode, for tick `seq`.
    pub fn safe_command(&self, seq: u64) -> MotorCommand {
        MotorCommand {
            control_phase: control_phase::SAFE,
            ..self.answer_without_force(seq, 0)
        }
    }

    /// Whether safe mode is latched.
    pub fn is_safe(&self) -> bool {
        self.safe
    }

    /// The command answering `state`. A state of a run that is over (finished or
    /// failed) latches safe mode first.
    pub fn on_state(&mut self, state: &RobotState) -> MotorCommand {
        if state.run_status != run_status::RUNNING {
            self.enter_safe_mode();
        }
        let mut command = self.answer_without_force(state.seq, state.sim_time_ns);
        if self.safe {
            command.control_phase = control_phase::SAFE;
            return command;
        }
        if self.plan.is_none() {
            return command;
        }
        self.observe_ground(state);
        let hop_starts = match self.plan.as_ref() {
            Some((plan, profile)) => self.next_hop_starts(state, plan, profile),
            None => return command,
        };
        if hop_starts && self.next_hop_allowed() {
            if self.hop_started {
                self.hop_index += 1;
                if self.settings.replan == ReplanRule::Touchdown {
                    // A pending plan for the hop just ended is of no use now.
                    if self.pending.take().is_some() {
                        self.missed_plans = self.missed_plans.saturating_add(1);
                    }
                    self.outgoing = Some(self.request_from(state));
                }
            }
            self.hop_started = true;
            // The hop's clock starts at the first tick at or after touchdown, so
            // the stance commands are exactly the plan's per-tick sequence and the
            // stance ends on a tick boundary (a tick straddling the end would mix
            // the lift-off pull into the last stance tick and lose ground impulse).
            self.hop_start_ns = state.sim_time_ns;
        }
        self.resolve_pending(state);
        self.touchdowns_seen = self.touchdowns_seen.max(state.touchdown_count);
        let Some((plan, profile)) = self.plan.as_ref().map(|(p, f)| (p.as_ref(), *f)) else {
            return command;
        };
        command.plan_seq = plan.seq;
        command.missed_plans = self.missed_plans;
        command.hop_index = self.hop_index;
        let t = self.since_hop_start(state);
        let (force, ff, fb, phase) = if t < profile.stance_end_s() {
            let ff = profile.mean(t, t + self.tick_s);
            let fb = match self.settings.mode {
                ControllerMode::Feedforward => 0.0,
                ControllerMode::FeedforwardFeedback => {
                    self.com_feedback(plan, state, t, profile.stance_end_s(), ff)
                }
            };
            (ff + fb, ff, fb, control_phase::STANCE)
        } else if t < profile.lift_off_end_s() {
            let ff = profile.mean(t, t + self.tick_s);
            (ff, ff, 0.0, control_phase::LIFT_OFF)
        } else {
            let ff = self.exit_feedforward(plan, state);
            let fb = self.leg_feedback(state);
            (ff + fb, ff, fb, control_phase::FLIGHT)
        };
        let limit = self.params.motor_force_limit_n;
        command.force_n = force.clamp(-limit, limit);
        command.feedforward_n = ff;
        command.feedback_n = fb;
        command.control_phase = phase;
        let last_hop_done =
            self.hop_index + 1 >= self.hops && t >= plan.hop_duration_s + self.tick_s;
        command.run_complete = u8::from(last_hop_done);
        command
    }

    /// While the foot yields the ground force is `k_g` times its depth below
    /// where it touched: learn `k_g` from it.
    fn observe_ground(&mut self, state: &RobotState) {
        let yielding = state.foot_velocity_mps < -self.settings.held_foot_speed_mps;
        let depth = state.touchdown_foot_height_m - state.foot_height_m;
        if yielding && depth > 1e-3 && state.ground_force_n.is_finite() {
            self.stiffness_estimate = Some(state.ground_force_n / depth);
        }
    }

    /// Whether `state` starts a hop: the first touchdown; later, a touchdown
    /// after the lift-off with the CoM not rising faster than
    /// `landing_max_com_velocity_mps` (a foot stopped in its hole while the
    /// robot still rises has not landed), or, if none came, the plan's hop
    /// duration plus `touchdown_timeout_s` (then the hop period is the plan's,
    /// as in the thesis's multi-hop runs).
    fn next_hop_starts(&self, state: &RobotState, plan: &Plan, profile: &ForceProfile) -> bool {
        let touchdown = state.touchdown_count > self.touchdowns_seen;
        if !self.hop_started {
            return touchdown;
        }
        let t = self.since_hop_start(state);
        let p = &self.params;
        let com_velocity = (p.body_mass_kg * state.body_velocity_mps
            + p.foot_mass_kg * state.foot_velocity_mps)
            / p.total_mass_kg();
        if self.settings.hop_rule == HopRule::FixedPeriod {
            // The first tick at or after the planned hop end (thesis §4.5).
            return t >= plan.hop_duration_s - 1e-9;
        }
        let landed = touchdown
            && t >= profile.lift_off_end_s()
            && com_velocity <= self.settings.landing_max_com_velocity_mps;
        landed || t >= plan.hop_duration_s + self.settings.touchdown_timeout_s
    }

    fn next_hop_allowed(&self) -> bool {
        !self.hop_started || self.hop_index + 1 < self.hops
    }

    fn since_hop_start(&self, state: &RobotState) -> f64 {
        state.sim_time_ns.saturating_sub(self.hop_start_ns) as f64 * 1e-9
    }

    /// Feedback on the CoM towards the plan while the ground holds the foot
    /// (`controller.com_feedback`: the thesis's PD of Fig. 4.5, or the law that
    /// puts the CoM's height at the hop's end on the plan's, the stance ending at
    /// `stance_end_s`);
    /// limited so that the foot does not lift off, and does not yield again
    /// because of the feedback (the ground's strength `k_g |q_f|` from the stiffness
    /// seen while yielding); where the feedforward alone exceeds that strength the
    /// feedback may only reduce the force.
    fn com_feedback(
        &self,
        plan: &Plan,
        state: &RobotState,
        t: f64,
        stance_end_s: f64,
        feedforward: f64,
    ) -> f64 {
        if state.foot_velocity_mps.abs() > self.settings.held_foot_speed_mps
            || state.foot_height_m > 0.0
        {
            return 0.0;
        }
        let p = &self.params;
        let (com, com_v) = state.centre_of_mass(p);
        let (want, want_v) = desired_com(plan, t);
        let s = &self.settings;
        let pd = match s.com_feedback {
            ComFeedback::Pd => {
                s.com_kp_n_per_m * (want - com) + s.com_kd_n_s_per_m * (want_v - com_v)
            }
            ComFeedback::HopEnd => hop_end_force(
                p.total_mass_kg(),
                want - com,
                want_v - com_v,
                (stance_end_s - t).max(self.tick_s),
                plan.hop_duration_s - stance_end_s,
            ),
        };
        let weight = p.foot_mass_kg * p.gravity_mps2;
        let stiffness = self
            .stiffness_estimate
            .unwrap_or(plan.ground_stiffness_n_per_m);
        let strength = stiffness * (plan.surface_height_m - state.foot_height_m);
        let lo = -weight - feedforward;
        let hi = (strength - weight - feedforward).max(0.0);
        if lo <= hi {
            pd.clamp(lo, hi)
        } else {
            0.0
        }
    }

    /// While the rising foot is still in the bed after the pull, the part of
    /// the grains' drag that keeps the leg at its length as the robot rises as
    /// one: `−(m_b/M) k_e · depth` (the planned exit; 0 once out, or falling).
    fn exit_feedforward(&self, plan: &Plan, state: &RobotState) -> f64 {
        let depth = plan.surface_height_m - state.foot_height_m;
        let k_e = plan.extraction_stiffness_n_per_m;
        if depth <= 0.0 || state.foot_velocity_mps <= 0.0 || k_e <= 0.0 {
            return 0.0;
        }
        let p = &self.params;
        -p.body_mass_kg / p.total_mass_kg() * k_e * depth
    }

    /// PD on leg length and foot–body velocity in flight (thesis §4.4).
    fn leg_feedback(&self, state: &RobotState) -> f64 {
        let spacing = state.body_height_m - state.foot_height_m;
        let closing = state.body_velocity_mps - state.foot_velocity_mps;
        self.settings.leg_kp_n_per_m * (self.params.leg_length_m - spacing)
            - self.settings.leg_kd_n_s_per_m * closing
    }
}

/// The constant force over the `left_s` of stance left that puts a mass
/// `mass_kg`, behind its reference by `height_m` and `velocity_mps`, onto its
/// reference height `flight_s` after the stance (in free flight):
/// `M (e + ė (T_r + T_f)) / (T_r²/2 + T_r T_f)`.
fn hop_end_force(
    mass_kg: f64,
    height_m: f64,
    velocity_mps: f64,
    left_s: f64,
    flight_s: f64,
) -> f64 {
    mass_kg * (height_m + velocity_mps * (left_s + flight_s))
        / (0.5 * left_s * left_s + left_s * flight_s)
}

#[cfg(test)]
mod tests {
    use super::hop_end_force;

    /// A CoM 1.3 mm behind its plan 60 ms before the stance's end, pushed at 1
    /// kHz with zero-order hold: on the plan's height 0.23 s later, in flight,
    /// with a push of a fraction of a newton.
    #[test]
    fn the_hop_end_law_puts_the_height_at_the_hop_end_on_the_plan() {
        let (mass, tick, flight) = (1.5, 1e-3, 0.23);
        let (mut e, mut v, mut largest) = (1.3e-3, 0.0, 0.0_f64);
        for k in 0..60 {
            let left = (60 - k) as f64 * tick;
            let force = hop_end_force(mass, e, v, left, flight);
            largest = largest.max(force.abs());
            let a = force / mass;
            // The reference minus the state: the force closes it.
            e += v * tick - 0.5 * a * tick * tick;
            v -= a * tick;
        }
        let at_hop_end = e + v * flight;
        assert!(
            at_hop_end.abs() < 1e-12,
            "height error at the hop's end {at_hop_end}"
        );
        assert!(largest < 0.3, "largest push {largest} N");
    }
}
