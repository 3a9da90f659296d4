//! Exact hybrid dynamics of the monopod on the unidirectional-spring ground
//! (thesis Eq. 4.1–4.4) for a motor force held constant over a step.
//!
//! With `u` constant each phase has a closed-form solution: the body and a foot in
//! flight are ballistic, a yielding foot is a forced harmonic oscillator. Phase
//! switches (touchdown, the foot coming to rest, lift-off, renewed yielding) are
//! located analytically inside the step, so the result does not depend on how a
//! tick is divided into physics steps beyond rounding.

use crate::hopper::{GroundSpring, HopperParams, HopperState};

/// How the ground acts on the foot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum GroundPhase {
    /// No ground force: the foot is above the surface or moving up through the bed.
    Flight = 0,
    /// The foot moves down into the bed against `f_g = −k_g q_f`.
    Yielding = 1,
    /// The foot is at rest in the bed; `0 ≤ f_g ≤ −k_g q_f` holds it there.
    Static = 2,
}

impl GroundPhase {
    /// The phase of `state` under a motor force `u` (the switching conditions of
    /// thesis Fig. 4.2).
    pub fn classify(state: &HopperState, p: &HopperParams, g: &GroundSpring, u: f64) -> Self {
        let q = state.foot_height_m;
        let v = state.foot_velocity_mps;
        if q > 0.0 || v > 0.0 {
            return Self::Flight;
        }
        if v < 0.0 {
            return Self::Yielding;
        }
        let holding_force = u + p.foot_mass_kg * p.gravity_mps2;
        if holding_force < 0.0 {
            Self::Flight
        } else if holding_force > -g.stiffness_n_per_m * q {
            Self::Yielding
        } else {
            Self::Static
        }
    }
}

/// What happened during one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Ground phase at the end of the step.
    pub phase: GroundPhase,
    /// Mean ground force on the foot over the step, in N (upward positive).
    pub mean_ground_force_n: f64,
    /// Ground phase at the start of the step.
    pub initial_phase: GroundPhase,
    /// Time into the step at which the foot, in flight, met the ground and began
    /// to yield (coming down through the surface, or turning down in its hole).
    pub touchdown_offset_s: Option<f64>,
    /// Time into the step at which a yielding foot last came to rest, if it did.
    pub rest_offset_s: Option<f64>,
    /// Number of phase switches located inside the step.
    pub phase_switches: u32,
}

/// Why a step could not be completed.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum StepError {
    /// The leg reached an end stop of its stroke.
    #[error("leg stroke limit reached {at_s:.6} s into the step: q_b - q_f = {spacing_m:.6} m")]
    StrokeLimit {
        /// Time into the step at which the limit was reached.
        at_s: f64,
        /// Spacing `q_b − q_f` at that time.
        spacing_m: f64,
    },
    /// More phase switches than [`MAX_SWITCHES_PER_STEP`] in one step (a Zeno-like state).
    #[error("more than {MAX_SWITCHES_PER_STEP} phase switches in one step")]
    TooManySwitches,
    /// The state or the motor force is not finite.
    #[error("non-finite state or motor force: {0:?}, u = {1}")]
    NonFinite(HopperState, f64),
}

/// Upper bound on phase switches located inside one step.
pub const MAX_SWITCHES_PER_STEP: u32 = 16;

/// Advances `state` by `dt` seconds under the constant motor force `u` (N, `u > 0`
/// pushes body and foot apart). Pure: the result depends only on the arguments.
pub fn step(
    state: &mut HopperState,
    p: &HopperParams,
    ground: &GroundSpring,
    u: f64,
    dt: f64,
) -> Result<StepReport, StepError> {
    let mut none = Tangent::<0>::default();
    step_with_tangent(state, &mut none, &[], p, ground, u, dt).map(|(report, _)| report)
}

/// Derivatives of a state with respect to `N` parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent<const N: usize> {
    /// `∂q_b/∂θ`.
    pub body_height: [f64; N],
    /// `∂q_f/∂θ`.
    pub foot_height: [f64; N],
    /// `∂q̇_b/∂θ`.
    pub body_velocity: [f64; N],
    /// `∂q̇_f/∂θ`.
    pub foot_velocity: [f64; N],
}

impl<const N: usize> Default for Tangent<N> {
    fn default() -> Self {
        Self {
            body_height: [0.0; N],
            foot_height: [0.0; N],
            body_velocity: [0.0; N],
            foot_velocity: [0.0; N],
        }
    }
}

/// [`step`], also carrying the derivatives of the state with respect to `N`
/// parameters through the step (forward sensitivities: exact for the closed-form
/// phases, with the saltation jump at each located phase switch), given the
/// derivatives `du` of the force. Returns, with the report, the derivatives of
/// `rest_offset_s` when the foot came to rest in the step.
#[allow(clippy::too_many_arguments)]
// The index walks the parallel component arrays of one tangent.
#[allow(clippy::needless_range_loop)]
pub fn step_with_tangent<const N: usize>(
    state: &mut HopperState,
    tangent: &mut Tangent<N>,
    du: &[f64; N],
    p: &HopperParams,
    ground: &GroundSpring,
    u: f64,
    dt: f64,
) -> Result<(StepReport, Option<[f64; N]>), StepError> {
    if !state.is_finite() || !u.is_finite() {
        return Err(StepError::NonFinite(*state, u));
    }
    let mut elapsed = 0.0;
    let mut impulse = 0.0;
    let mut touchdown_offset_s = None;
    let mut rest_offset_s = None;
    let mut rest_tangent = None;
    let mut phase_switches = 0;
    let mut phase = GroundPhase::classify(state, p, ground, u);
    let initial_phase = phase;
    loop {
        let remaining = dt - elapsed;
        let segment = Segment::new(*state, phase, p, ground, u);
        let event = segment.next_event().filter(|&(t, _)| t < remaining);
        let h = event.map_or(remaining, |(t, _)| t);
        let (end, segment_impulse) = segment.advance(h);
        if let Some((at, spacing)) = segment.stroke_violation(h, &end, p) {
            return Err(StepError::StrokeLimit {
                at_s: elapsed + at,
                spacing_m: spacing,
            });
        }
        impulse += segment_impulse;
        if N > 0 {
            *tangent = segment.propagate(tangent, du, h);
        }
        *state = end;
        elapsed += h;
        let Some((_, kind)) = event else {
            break;
        };
        phase_switches += 1;
        if phase_switches > MAX_SWITCHES_PER_STEP {
            return Err(StepError::TooManySwitches);
        }
        let before = segment.foot_rate(state);
        let event_dt = (N > 0).then(|| segment.event_time_tangent(kind, state, tangent));
        Segment::snap_event(kind, state);
        let next = GroundPhase::classify(state, p, ground, u);
        if let Some(dt_e) = event_dt {
            let after = Segment::new(*state, next, p, ground, u).foot_rate(state);
            for i in 0..N {
                tangent.foot_height[i] += (before.0 - after.0) * dt_e[i];
                tangent.foot_velocity[i] += (before.1 - after.1) * dt_e[i];
            }
        }
        if phase == GroundPhase::Flight && next == GroundPhase::Yielding {
            touchdown_offset_s = Some(elapsed);
        }
        if phase == GroundPhase::Yielding && next == GroundPhase::Static {
            rest_offset_s = Some(elapsed);
            rest_tangent = event_dt;
        }
        phase = next;
    }
    let report = StepReport {
        initial_phase,
        phase: GroundPhase::classify(state, p, ground, u),
        mean_ground_force_n: if dt > 0.0 { impulse / dt } else { 0.0 },
        touchdown_offset_s,
        rest_offset_s,
        phase_switches,
    };
    Ok((report, rest_tangent))
}

/// How long until a foot in the bed comes to rest if `u` stays constant: 0 if it
/// is at rest, the analytic stopping time if it is yielding, `None` in flight.
pub fn time_to_rest(
    state: &HopperState,
    p: &HopperParams,
    ground: &GroundSpring,
    u: f64,
) -> Option<f64> {
    match GroundPhase::classify(state, p, ground, u) {
        GroundPhase::Static => Some(0.0),
        GroundPhase::Yielding => Segment::new(*state, GroundPhase::Yielding, p, ground, u)
            .next_event()
            .map(|(t, _)| t),
        GroundPhase::Flight => None,
    }
}

/// Derivatives of [`time_to_rest`] for a yielding foot, given the state's
/// tangent and the force's; `None` unless the foot is yielding.
pub fn time_to_rest_tangent<const N: usize>(
    state: &HopperState,
    tangent: &Tangent<N>,
    du: &[f64; N],
    p: &HopperParams,
    ground: &GroundSpring,
    u: f64,
) -> Option<[f64; N]> {
    if GroundPhase::classify(state, p, ground, u) != GroundPhase::Yielding {
        return None;
    }
    let seg = Segment::new(*state, GroundPhase::Yielding, p, ground, u);
    // t = (atan2(B, A) + π)/ω with A = q − P, B = v/ω, P = −(u + m_f g)/k.
    let (a, b) = (seg.cos_amp, seg.sin_amp);
    let r2 = a * a + b * b;
    let mut out = [0.0; N];
    if r2 > 0.0 {
        for (i, o) in out.iter_mut().enumerate() {
            let da = tangent.foot_height[i] + du[i] / seg.stiffness;
            let db = tangent.foot_velocity[i] / seg.omega;
            *o = (a * db - b * da) / r2 / seg.omega;
        }
    }
    Some(out)
}

/// A stretch of time with one ground phase and constant force: closed-form motion.
struct Segment {
    start: HopperState,
    phase: GroundPhase,
    body_accel: f64,
    /// Flight: foot acceleration. Yielding: unused.
    foot_accel: f64,
    /// Yielding: angular frequency, equilibrium height, cosine and sine amplitudes.
    omega: f64,
    equilibrium: f64,
    cos_amp: f64,
    sin_amp: f64,
    /// Static: the ground force holding the foot.
    holding_force: f64,
    stiffness: f64,
    /// `(m_b, m_f)`.
    masses: (f64, f64),
}

impl Segment {
    fn new(
        start: HopperState,
        phase: GroundPhase,
        p: &HopperParams,
        g: &GroundSpring,
        u: f64,
    ) -> Self {
        let k = g.stiffness_n_per_m;
        let holding_force = u + p.foot_mass_kg * p.gravity_mps2;
        let omega = (k / p.foot_mass_kg).sqrt();
        let equilibrium = if k > 0.0 { -holding_force / k } else { 0.0 };
        Self {
            start,
            phase,
            body_accel: u / p.body_mass_kg - p.gravity_mps2,
            foot_accel: -u / p.foot_mass_kg - p.gravity_mps2,
            omega,
            equilibrium,
            cos_amp: start.foot_height_m - equilibrium,
            sin_amp: if omega > 0.0 {
                start.foot_velocity_mps / omega
            } else {
                0.0
            },
            holding_force,
            stiffness: k,
            masses: (p.body_mass_kg, p.foot_mass_kg),
        }
    }

    /// State after `t` seconds and the ground impulse over them (N·s), from one
    /// evaluation of the trigonometric terms.
    fn advance(&self, t: f64) -> (HopperState, f64) {
        if self.phase != GroundPhase::Yielding {
            let impulse = if self.phase == GroundPhase::Static {
                self.holding_force * t
            } else {
                0.0
            };
            return (self.at(t), impulse);
        }
        let (sin, cos) = (self.omega * t).sin_cos();
        let s = &self.start;
        let (body_height_m, body_velocity_mps) =
            ballistic(s.body_height_m, s.body_velocity_mps, self.body_accel, t);
        let state = HopperState {
            body_height_m,
            foot_height_m: self.equilibrium + self.cos_amp * cos + self.sin_amp * sin,
            body_velocity_mps,
            foot_velocity_mps: self.omega * (-self.cos_amp * sin + self.sin_amp * cos),
        };
        let integral_q =
            self.equilibrium * t + (self.cos_amp * sin + self.sin_amp * (1.0 - cos)) / self.omega;
        (state, -self.stiffness * integral_q)
    }

    /// State after `t` seconds in this segment.
    fn at(&self, t: f64) -> HopperState {
        let s = &self.start;
        let (foot_height_m, foot_velocity_mps) = match self.phase {
            GroundPhase::Flight => {
                ballistic(s.foot_height_m, s.foot_velocity_mps, self.foot_accel, t)
            }
            GroundPhase::Yielding => {
                let (sin, cos) = (self.omega * t).sin_cos();
                (
                    self.equilibrium + self.cos_amp * cos + self.sin_amp * sin,
                    self.omega * (-self.cos_amp * sin + self.sin_amp * cos),
                )
            }
            GroundPhase::Static => (s.foot_height_m, 0.0),
        };
        let (body_height_m, body_velocity_mps) =
            ballistic(s.body_height_m, s.body_velocity_mps, self.body_accel, t);
        HopperState {
            body_height_m,
            foot_height_m,
            body_velocity_mps,
            foot_velocity_mps,
        }
    }

    /// Time until the phase must switch, if the motion calls for it.
    fn next_event(&self) -> Option<(f64, Event)> {
        let (q0, v0) = (self.start.foot_height_m, self.start.foot_velocity_mps);
        match self.phase {
            GroundPhase::Flight => {
                let a = self.foot_accel;
                if v0 > 0.0 {
                    // Rising: the apex, where the foot may come to rest in the bed.
                    (a < 0.0).then(|| (-v0 / a, Event::FootStops))
                } else if q0 > 0.0 {
                    first_surface_crossing(q0, v0, a)
                } else {
                    None
                }
            }
            GroundPhase::Yielding => {
                // v(t) = −ωR sin(ωt − θ) with θ = atan2(B, A) in (−π, 0]: first zero.
                let theta = self.sin_amp.atan2(self.cos_amp);
                let t = ((theta + std::f64::consts::PI) / self.omega).max(0.0);
                Some((t, Event::FootStops))
            }
            GroundPhase::Static => None,
        }
    }

    /// `(q̇_f, q̈_f)` of the foot at `at` in this phase.
    fn foot_rate(&self, at: &HopperState) -> (f64, f64) {
        match self.phase {
            GroundPhase::Flight => (at.foot_velocity_mps, self.foot_accel),
            GroundPhase::Yielding => (
                at.foot_velocity_mps,
                -self.omega * self.omega * (at.foot_height_m - self.equilibrium),
            ),
            GroundPhase::Static => (0.0, 0.0),
        }
    }

    /// Derivatives of the event time from the tangent at the event (`at`): the
    /// foot's velocity reaching zero, or its height reaching the surface.
    fn event_time_tangent<const N: usize>(
        &self,
        event: Event,
        at: &HopperState,
        t: &Tangent<N>,
    ) -> [f64; N] {
        let (v, a) = self.foot_rate(at);
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = match event {
                Event::FootAtSurface if v != 0.0 => -t.foot_height[i] / v,
                Event::FootStops if a != 0.0 => -t.foot_velocity[i] / a,
                _ => 0.0,
            };
        }
        out
    }

    /// The tangent after `t` seconds of this segment (start tangent `t0`, force
    /// derivatives `du`).
    // The index walks the parallel component arrays of one tangent.
    #[allow(clippy::needless_range_loop)]
    fn propagate<const N: usize>(&self, t0: &Tangent<N>, du: &[f64; N], t: f64) -> Tangent<N> {
        let mut out = *t0;
        let inv_mb = 1.0 / self.body_mass();
        for i in 0..N {
            out.body_height[i] =
                t0.body_height[i] + t * t0.body_velocity[i] + 0.5 * t * t * inv_mb * du[i];
            out.body_velocity[i] = t0.body_velocity[i] + t * inv_mb * du[i];
        }
        match self.phase {
            GroundPhase::Flight => {
                let inv_mf = 1.0 / self.foot_mass();
                for i in 0..N {
                    out.foot_height[i] =
                        t0.foot_height[i] + t * t0.foot_velocity[i] - 0.5 * t * t * inv_mf * du[i];
                    out.foot_velocity[i] = t0.foot_velocity[i] - t * inv_mf * du[i];
                }
            }
            GroundPhase::Yielding => {
                let (sin, cos) = (self.omega * t).sin_cos();
                let w = self.omega;
                let k = self.stiffness;
                for i in 0..N {
                    let (q, v) = (t0.foot_height[i], t0.foot_velocity[i]);
                    out.foot_height[i] = cos * q + sin / w * v - (1.0 - cos) / k * du[i];
                    out.foot_velocity[i] = -w * sin * q + cos * v - w * sin / k * du[i];
                }
            }
            GroundPhase::Static => {
                for i in 0..N {
                    out.foot_velocity[i] = 0.0;
                }
            }
        }
        out
    }

    fn body_mass(&self) -> f64 {
        self.masses.0
    }

    fn foot_mass(&self) -> f64 {
        self.masses.1
    }

    /// Puts exact values on the quantity that defines the event just reached.
    fn snap_event(event: Event, state: &mut HopperState) {
        match event {
            Event::FootStops => state.foot_velocity_mps = 0.0,
            Event::FootAtSurface => state.foot_height_m = 0.0,
        }
    }

    /// First time in `[0, h]` at which the spacing leaves the stroke range, with the
    /// spacing there, located by bisection (the spacing is smooth within a segment);
    /// `end` is the state at `h`.
    fn stroke_violation(&self, h: f64, end: &HopperState, p: &HopperParams) -> Option<(f64, f64)> {
        let out_of_stroke = |s: f64| s <= p.stroke_min_m || s >= p.stroke_max_m;
        if !out_of_stroke(end.spacing_m()) {
            return None;
        }
        let outside = |t: f64| out_of_stroke(self.at(t).spacing_m());
        let (mut lo, mut hi) = (0.0, h);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if outside(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((hi, self.at(hi).spacing_m()))
    }
}

/// Position and velocity after `t` seconds at constant acceleration `a`.
fn ballistic(q0: f64, v0: f64, a: f64, t: f64) -> (f64, f64) {
    (q0 + v0 * t + 0.5 * a * t * t, v0 + a * t)
}

/// First `t > 0` with `q0 + v0 t + a t²/2 = 0` for a foot above the surface
/// (`q0 > 0`) that is not rising (`v0 ≤ 0`); if it turns around above the surface
/// first, that lowest point (where `v = 0`).
fn first_surface_crossing(q0: f64, v0: f64, a: f64) -> Option<(f64, Event)> {
    let disc = v0 * v0 - 2.0 * a * q0;
    if disc < 0.0 {
        return (a > 0.0 && v0 < 0.0).then(|| (-v0 / a, Event::FootStops));
    }
    let denom = -v0 + disc.sqrt();
    (denom > 0.0).then(|| (2.0 * q0 / denom, Event::FootAtSurface))
}

/// What a located phase switch is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Event {
    /// The foot's velocity reaches zero.
    FootStops,
    /// The foot comes down to the surface.
    FootAtSurface,
}

#[cfg(test)]
mod tests;
