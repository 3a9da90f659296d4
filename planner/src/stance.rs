//! The planner's model of the stance: the hybrid hopper of `granhop_model` driven
//! by the zero-order-hold commands the controller will send, i.e. at each control
//! tick the mean of the planned polynomial over that tick. So the plan describes
//! exactly what a controller at the configured rate does on the assumed ground.

use granhop_model::{
    GroundPhase, GroundSpring, HopperParams, HopperState, Polynomial, StepError, Tangent,
};

/// Number of force parameters sensitivities are carried for (the stance polynomial).
pub const FORCE_PARAMETERS: usize = 5;

/// Where a stance starts: the robot's state at the hop's first tick and the
/// height at which its foot met the ground (both from the undisturbed surface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StanceStart {
    /// Body and foot heights and velocities, m and m/s.
    pub state: HopperState,
    /// Height of the ground where the foot touched it, m: the spring
    /// `f_g = −k_g (q_f − s)` acts below it.
    pub surface_height_m: f64,
}

impl StanceStart {
    /// The thesis's touchdown (Eq. 4.5): the foot at the undisturbed surface,
    /// the body the leg length above, both at `v0`.
    pub fn nominal(params: &HopperParams, v0: f64) -> Self {
        Self {
            state: params.touchdown_state(v0),
            surface_height_m: 0.0,
        }
    }

    /// The state in the ground's frame (heights from the touched surface).
    fn in_ground_frame(&self) -> HopperState {
        self.shifted(&self.state, -self.surface_height_m)
    }

    /// `state` with both heights moved by `dz`.
    fn shifted(&self, state: &HopperState, dz: f64) -> HopperState {
        HopperState {
            body_height_m: state.body_height_m + dz,
            foot_height_m: state.foot_height_m + dz,
            ..*state
        }
    }
}

/// Everything fixed about one stance problem.
#[derive(Clone, Copy, Debug)]
pub struct StanceModel {
    /// The robot.
    pub params: HopperParams,
    /// The ground the planner assumes.
    pub ground: GroundSpring,
    /// Impact velocity `V0` of the periodic hop the plan returns to, m/s: the
    /// next touchdown is planned at the undisturbed surface at this speed.
    pub impact_velocity_mps: f64,
    /// Where this stance starts.
    pub start: StanceStart,
    /// The grains' drag on the foot pulled up at lift-off, N per m of depth.
    pub extraction_stiffness_n_per_m: f64,
    /// The bed's unloading compliance `1 / k_u` under the held foot, m/N
    /// (0: rigid, the thesis's ground that lets go at once).
    pub unloading_compliance_m_per_n: f64,
    /// Stance duration `T_s`, s.
    pub stance_duration_s: f64,
    /// Control period, s (`T_s` is a whole multiple of it).
    pub tick_s: f64,
}

/// The simulated stance at each tick boundary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StanceTrajectory {
    /// States at t = 0, Δ, …, T_s (ticks + 1 entries).
    pub states: Vec<HopperState>,
    /// Ground phase during each tick (at its end).
    pub phases: Vec<GroundPhase>,
    /// Zero-order-hold force of each tick, N.
    pub forces_n: Vec<f64>,
    /// When the foot comes to rest for good, relative to `T_s`, s: ≤ 0 if it is
    /// at rest at `T_s` (the time it stopped), > 0 if still yielding (the time it
    /// would take under the last force). Continuous across the two cases;
    /// `None` if the foot is in flight at `T_s`.
    pub rest_time_from_end_s: Option<f64>,
    /// With sensitivities: `∂state/∂θ` at each entry of `states`.
    pub tangents: Vec<Tangent<FORCE_PARAMETERS>>,
    /// With sensitivities: `∂(rest_time_from_end_s)/∂θ`.
    pub rest_time_tangent: Option<[f64; FORCE_PARAMETERS]>,
}

impl StanceTrajectory {
    /// The state at `T_s`.
    pub fn terminal(&self) -> HopperState {
        self.states.last().copied().unwrap_or_default()
    }
}

impl StanceModel {
    /// Number of control ticks in the stance.
    pub fn ticks(&self) -> usize {
        (self.stance_duration_s / self.tick_s).round() as usize
    }

    /// Simulates the stance under `u` (SI coefficients, t from the hop's first
    /// tick; states from the undisturbed surface). With
    /// `force_tangents` (for each tick, `∂ū_k/∂θ`), also the state's and the rest
    /// time's sensitivities to the parameters `θ`.
    pub fn simulate(
        &self,
        u: &Polynomial<5>,
        force_tangents: Option<&[[f64; FORCE_PARAMETERS]]>,
    ) -> Result<StanceTrajectory, StepError> {
        let n = self.ticks();
        // Stepped in the ground's frame, recorded from the undisturbed surface.
        let start = &self.start;
        let mut state = start.in_ground_frame();
        let recorded = |s: &HopperState| start.shifted(s, start.surface_height_m);
        let mut tangent = Tangent::default();
        let mut out = StanceTrajectory {
            states: Vec::with_capacity(n + 1),
            phases: Vec::with_capacity(n),
            forces_n: Vec::with_capacity(n),
            rest_time_from_end_s: None,
            tangents: Vec::new(),
            rest_time_tangent: None,
        };
        out.states.push(recorded(&state));
        let zero = [0.0; FORCE_PARAMETERS];
        if force_tangents.is_some() {
            out.tangents.reserve(n + 1);
            out.tangents.push(tangent);
        }
        let (mut rest_time, mut rest_tangent) = (0.0, zero);
        let (mut force, mut force_tangent) = (0.0, zero);
        for k in 0..n {
            let t0 = k as f64 * self.tick_s;
            force = u.mean(t0, t0 + self.tick_s);
            let report = match force_tangents {
                Some(dus) => {
                    force_tangent = dus.get(k).copied().unwrap_or(zero);
                    let (report, dr) = granhop_model::step_with_tangent(
                        &mut state,
                        &mut tangent,
                        &force_tangent,
                        &self.params,
                        &self.ground,
                        force,
                        self.tick_s,
                    )?;
                    out.tangents.push(tangent);
                    if let Some(dr) = dr {
                        rest_tangent = dr;
                    }
                    report
                }
                None => {
                    granhop_model::step(&mut state, &self.params, &self.ground, force, self.tick_s)?
                }
            };
            if let Some(offset) = report.rest_offset_s {
                rest_time = t0 + offset;
            }
            out.states.push(recorded(&state));
            out.phases.push(report.phase);
            out.forces_n.push(force);
        }
        let end = self.stance_duration_s;
        let at_rest = out.phases.last() == Some(&GroundPhase::Static);
        out.rest_time_from_end_s = if at_rest {
            Some(rest_time - end)
        } else {
            granhop_model::time_to_rest(&state, &self.params, &self.ground, force)
        };
        if force_tangents.is_some() {
            out.rest_time_tangent = if at_rest {
                Some(rest_tangent)
            } else {
                granhop_model::time_to_rest_tangent(
                    &state,
                    &tangent,
                    &force_tangent,
                    &self.params,
                    &self.ground,
                    force,
                )
            };
        }
        Ok(out)
    }
}
