//! The lift-off phase that follows the stance (thesis §4.3.1): a constant motor
//! force pulls the resting foot up at `a_f` while the body slows, until both move
//! together at the impact spacing; then the motor is off and the ballistic flight
//! returns the foot to the surface at `|V0|`. Closed form, given `D` and `a_f`.

use granhop_model::HopperParams;

/// The lift-off that closes a periodic hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftOff {
    /// Duration `τ` of the constant-force phase, s.
    pub duration_s: f64,
    /// Motor force during it, N (negative: pulls foot and body together).
    pub force_n: f64,
    /// Body deceleration during it, m/s² (positive down).
    pub body_decel_mps2: f64,
    /// Body height `C` the stance must end at, m.
    pub stance_end_body_height_m: f64,
    /// Body velocity `E` the stance must end with, m/s.
    pub stance_end_body_velocity_mps: f64,
    /// Common velocity of foot and body when the motor turns off, m/s.
    pub release_velocity_mps: f64,
    /// Foot height when the motor turns off, m.
    pub release_foot_height_m: f64,
    /// Ballistic time from motor off to the next touchdown, s.
    pub flight_duration_s: f64,
}

impl LiftOff {
    /// The lift-off from a foot at rest at depth `d` (m, < 0) accelerated at
    /// `a_f` (m/s², > 0) that makes the hop periodic for impact velocity `v0`.
    pub fn new(p: &HopperParams, v0: f64, d: f64, a_f: f64) -> Self {
        let g = p.gravity_mps2;
        let force_n = -p.foot_mass_kg * (a_f + g);
        let body_decel = g - force_n / p.body_mass_kg;
        // Foot: D + a_f τ²/2, v = a_f τ. Ballistic energy at release equals V0²/2
        // at the surface: (a_f τ)² + 2 g (D + a_f τ²/2) = V0².
        let tau = ((v0 * v0 - 2.0 * g * d) / (a_f * (a_f + g))).sqrt();
        let closing = a_f + body_decel;
        let release_velocity = a_f * tau;
        Self {
            duration_s: tau,
            force_n,
            body_decel_mps2: body_decel,
            stance_end_body_height_m: p.leg_length_m + d - 0.5 * closing * tau * tau,
            stance_end_body_velocity_mps: closing * tau,
            release_velocity_mps: release_velocity,
            release_foot_height_m: d + 0.5 * a_f * tau * tau,
            flight_duration_s: (release_velocity + v0.abs()) / g,
        }
    }

    /// Foot and body heights and velocities `t` seconds into the lift-off,
    /// starting from the stance's terminal state `(d, C, E)`.
    pub fn state_at(&self, d: f64, a_f: f64, t: f64) -> granhop_model::HopperState {
        granhop_model::HopperState {
            body_height_m: self.stance_end_body_height_m + self.stance_end_body_velocity_mps * t
                - 0.5 * self.body_decel_mps2 * t * t,
            foot_height_m: d + 0.5 * a_f * t * t,
            body_velocity_mps: self.stance_end_body_velocity_mps - self.body_decel_mps2 * t,
            foot_velocity_mps: a_f * t,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn release_meets_spacing_velocity_and_energy_conditions() {
        let p = HopperParams::default();
        let (v0, d, a_f) = (-1.0, -0.068, 44.0);
        let lo = LiftOff::new(&p, v0, d, a_f);
        let end = lo.state_at(d, a_f, lo.duration_s);
        assert!((end.spacing_m() - p.leg_length_m).abs() < 1e-12);
        assert!((end.body_velocity_mps - end.foot_velocity_mps).abs() < 1e-12);
        let v_surface_sq = end.foot_velocity_mps.powi(2) + 2.0 * 9.81 * end.foot_height_m;
        assert!((v_surface_sq - v0 * v0).abs() < 1e-12);
        // Flight ends with the foot back at the surface.
        let t = lo.flight_duration_s;
        let q = end.foot_height_m + end.foot_velocity_mps * t - 0.5 * 9.81 * t * t;
        assert!(q.abs() < 1e-12, "{q}");
    }
}
