//! Centre-of-mass arithmetic shared by the analysis and the plot: the actual CoM
//! of recorded states, its interpolation in time, the hop starts of a run and
//! the desired CoM trajectory of one hop.

use granhop_bus::{MotorCommand, Plan, RobotState, MAX_PLAN_SAMPLES};
use granhop_model::HopperParams;

/// Nanoseconds to seconds.
pub(crate) fn seconds(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

/// Sim time of a state, s.
pub(crate) fn time_s(s: &RobotState) -> f64 {
    seconds(s.sim_time_ns)
}

/// CoM height and velocity of a state: `(m_b q_b + m_f q_f) / (m_b + m_f)`.
pub(crate) fn com(s: &RobotState, p: &HopperParams) -> (f64, f64) {
    s.centre_of_mass(p)
}

/// CoM height and velocity at time `t` (s), linearly interpolated between the
/// two recorded states around it; `None` when `t` is outside the recording.
/// The states must be in time order (as recorded).
pub(crate) fn com_at(states: &[RobotState], p: &HopperParams, t: f64) -> Option<(f64, f64)> {
    let first = states.first()?;
    let last = states.last()?;
    if !(time_s(first)..=time_s(last)).contains(&t) {
        return None;
    }
    // First state at or after t; exists because t <= the last state's time.
    let i = states.partition_point(|s| time_s(s) < t);
    let after = states.get(i)?;
    let (h1, v1) = com(after, p);
    let t1 = time_s(after);
    if t1 == t || i == 0 {
        return Some((h1, v1));
    }
    let before = states.get(i - 1)?;
    let (h0, v0) = com(before, p);
    let t0 = time_s(before);
    let w = (t - t0) / (t1 - t0);
    Some((h0 + w * (h1 - h0), v0 + w * (v1 - v0)))
}

/// The hop starts of a run in order: `(hop index, sim time in s)`, as the
/// controller counted them: the first command of each hop. A hop starts at the
/// first tick at or after its touchdown (the exact touchdown lies up to one tick
/// earlier, in `RobotState::touchdown_time_ns`); touchdowns the controller did not
/// take as a new hop (a bounce in stance, the touchdown after the last hop) start
/// none.
pub(crate) fn hop_starts(commands: &[MotorCommand]) -> Vec<HopStart> {
    let mut out: Vec<HopStart> = Vec::new();
    for c in commands {
        match out.last_mut() {
            Some(last) if c.hop_index <= last.hop => last.plan_seq = c.plan_seq,
            _ => out.push(HopStart {
                hop: c.hop_index,
                start_s: seconds(c.sim_time_ns),
                plan_seq: c.plan_seq,
            }),
        }
    }
    out
}

/// Where a hop starts and the plan it follows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HopStart {
    /// Hop index, from 0.
    pub hop: u32,
    /// Sim time of its first command, s.
    pub start_s: f64,
    /// The plan its last command followed (a re-plan is taken into use a few
    /// ticks into the hop).
    pub plan_seq: u64,
}

/// The solved plan `seq` of `plans`, if there is one.
pub(crate) fn solved_plan(plans: &[Plan], seq: u64) -> Option<&Plan> {
    plans
        .iter()
        .find(|p| p.seq == seq && p.status == Plan::SOLVED)
}

/// Desired CoM height at the end of a periodic hop (back at touchdown, foot at
/// the undisturbed surface, the body the leg length above): `m_b L / (m_b + m_f)`.
pub(crate) fn desired_end_height(p: &HopperParams) -> f64 {
    p.body_mass_kg * p.leg_length_m / p.total_mass_kg()
}

/// The desired CoM trajectory of a hop starting at `t_start` (s), as
/// `(t, height, velocity)` points up to `min(hop end, t_stop)`: the plan's
/// samples over stance and lift-off, then ballistic flight from the last sample
/// (`q1 + v1 τ − g τ²/2`) to the hop end. Empty when the plan has no samples.
pub(crate) fn desired_hop(plan: &Plan, gravity: f64, t_start: f64, t_stop: f64) -> Vec<Point> {
    let n = (plan.sample_count as usize).min(MAX_PLAN_SAMPLES);
    let t_end = (t_start + plan.hop_duration_s).min(t_stop);
    let mut out = Vec::with_capacity(n + FLIGHT_POINTS + 1);
    let mut last = None;
    for (i, (&h, &v)) in plan
        .com_height_m
        .iter()
        .zip(plan.com_velocity_mps.iter())
        .take(n)
        .enumerate()
    {
        let t = t_start + i as f64 * plan.sample_period_s;
        if t > t_end {
            return out;
        }
        out.push(Point { t, h, v });
        last = Some((t, h, v));
    }
    let Some((t1, q1, v1)) = last else {
        return out;
    };
    for j in 1..=FLIGHT_POINTS {
        let t = t1 + (t_end - t1) * j as f64 / FLIGHT_POINTS as f64;
        let tau = t - t1;
        if tau <= 0.0 {
            break;
        }
        out.push(Point {
            t,
            h: q1 + v1 * tau - 0.5 * gravity * tau * tau,
            v: v1 - gravity * tau,
        });
    }
    out
}

/// Points drawn for each ballistic flight.
const FLIGHT_POINTS: usize = 200;

/// A point of a CoM trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Point {
    /// Time, s.
    pub t: f64,
    /// CoM height, m.
    pub h: f64,
    /// CoM velocity, m/s.
    pub v: f64,
}
