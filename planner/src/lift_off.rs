//! The lift-off that follows the stance (thesis §4.3.1), with the grains' drag
//! on the rising foot (beyond the thesis, whose ground lets go at once):
//!
//! 1. **Pull** (`τ`): the motor pulls the resting foot up at `a_f`, its force
//!    `−m_f (a_f + g) − F_e(t)` also carrying the drag `F_e = k_e · depth`,
//!    while the body slows, until both move together at the leg length. As
//!    the bed lets the held foot go it pushes it up too ([`Rebound`]): the
//!    foot rises ahead of `a_f t²/2` and the robot gains that impulse, so the
//!    stance ends that much slower (and lower) for the same CoM at the pull's
//!    end; the motor's pull is the same (a pull eased by the push would hold
//!    the foot in the bed, which then keeps pushing).
//! 2. **Exit** (only if the foot is still in the bed then): foot and body rise
//!    as one, the motor's `−(m_b/M) F_e` keeping the leg length, the drag
//!    slowing the whole robot, until the foot leaves the bed.
//! 3. **Flight**: ballistic, back to the undisturbed surface at `|V0|`.
//!
//! The release velocity is chosen so that the flight ends at `|V0|` after the
//! exit's loss. Closed form given `D`, `a_f`, `k_e`, the surface `s` the
//! foot touched and the bed's push; with `k_e = 0` and a rigid bed it is the
//! thesis's lift-off.

use granhop_model::{ExtractionDrag, HopperParams, HopperState, Rebound};

/// The grains the lift-off meets: their drag on the rising foot and their
/// elastic push as they let the held foot go.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Extraction {
    /// `k_e`, N per m of depth (0: none).
    pub stiffness_n_per_m: f64,
    /// Height of the surface the foot touched, m: the drag acts below it.
    pub surface_height_m: f64,
    /// The grains' force on the resting foot as the stance ends, N.
    pub held_force_n: f64,
    /// The bed's unloading compliance `1 / k_u`, m/N (0: rigid, lets go at once).
    pub unloading_compliance_m_per_n: f64,
}

impl Extraction {
    /// The bed's push on the held foot pulled up at `a_f` (m/s²).
    fn rebound(&self, a_f: f64) -> Rebound {
        Rebound {
            held_force_n: self.held_force_n,
            compliance_m_per_n: self.unloading_compliance_m_per_n,
            accel_mps2: a_f,
        }
    }
}

/// The lift-off that closes a periodic hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiftOff {
    /// Duration `τ` of the pull, s.
    pub duration_s: f64,
    /// The pull's constant motor force `−m_f (a_f + g)`, N (the drag's part
    /// comes on top: see [`LiftOff::motor_force_at`]).
    pub force_n: f64,
    /// The largest pull the motor gives (bounded by its start, where the drag
    /// is largest, taken without the bed's push), N (negative).
    pub peak_force_n: f64,
    /// Body deceleration from gravity and the constant force, m/s² (positive down).
    pub body_decel_mps2: f64,
    /// Body height `C` the stance must end at, m.
    pub stance_end_body_height_m: f64,
    /// Body velocity `E` the stance must end with, m/s.
    pub stance_end_body_velocity_mps: f64,
    /// Common velocity of foot and body at the end of the pull, m/s.
    pub release_velocity_mps: f64,
    /// Foot height at the end of the pull, m.
    pub release_foot_height_m: f64,
    /// Duration of the exit (0 when the foot is out of the bed at release), s.
    pub exit_duration_s: f64,
    /// Velocity with which the foot leaves the bed (the release velocity
    /// when it is out already), m/s.
    pub exit_velocity_mps: f64,
    /// Exit plus ballistic flight to the next touchdown, s.
    pub flight_duration_s: f64,
    /// `∫u²` over the pull and the exit, N²·s.
    pub cost_n2_s: f64,
    foot_start_m: f64,
    accel_mps2: f64,
    extraction: Extraction,
    masses: (f64, f64),
    gravity_mps2: f64,
    leg_length_m: f64,
}

/// Points of the Simpson rule for the exit's `∫u²` (even).
const EXIT_COST_INTERVALS: usize = 16;

impl LiftOff {
    /// The lift-off from a foot at rest at height `d` (m) accelerated at
    /// `a_f` (m/s², > 0) against `extraction` that makes the hop periodic for
    /// impact velocity `v0`. NaN durations when no release velocity can
    /// overcome the drag.
    pub fn new(p: &HopperParams, v0: f64, d: f64, a_f: f64, extraction: Extraction) -> Self {
        let g = p.gravity_mps2;
        let (m_b, m_f) = (p.body_mass_kg, p.foot_mass_kg);
        let total = m_b + m_f;
        let k_e = extraction.stiffness_n_per_m.max(0.0);
        let s = extraction.surface_height_m;
        let delta = (s - d).max(0.0);
        let constant = m_f * (a_f + g);
        let body_decel = g + constant / m_b;
        // Release after x = τ²: v² = a_f² x at q = d + a_f x / 2; out of the bed
        // then, v² + 2 g q = V0²; still in it (r = s − q > 0), the exit loses
        // 2 g r + κ r² (κ = k_e / M) of v² first, so a quadratic in x.
        let kappa = k_e / total;
        let free = (v0 * v0 - 2.0 * g * d) / (a_f * (a_f + g));
        let x = if kappa > 0.0 && a_f * free / 2.0 < delta {
            let qa = -kappa * a_f * a_f / 4.0;
            let qb = a_f * a_f + g * a_f + kappa * a_f * delta;
            let qc = 2.0 * g * d - kappa * delta * delta - v0 * v0;
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                -2.0 * qc / (qb + disc.sqrt())
            } else {
                f64::NAN
            }
        } else {
            free
        };
        let tau = x.sqrt();
        let drag = ExtractionDrag {
            stiffness_n_per_m: k_e,
            depth_m: delta,
            accel_mps2: a_f,
        };
        let rebound = extraction.rebound(a_f);
        let closing = a_f + body_decel;
        let release_velocity = a_f * tau;
        let release_height = d + 0.5 * a_f * tau * tau;
        // The bed's push adds to the robot's momentum: the body must end the
        // stance that much slower, and lower, for the CoM to be on the periodic
        // hop at the pull's end.
        let e = closing * tau + (drag.impulse_n_s(tau) - rebound.impulse_n_s(tau)) / m_b;
        let c = p.leg_length_m + release_height - e * tau
            + 0.5 * body_decel * tau * tau
            + (drag.impulse_integral_n_s2(tau) - rebound.impulse_integral_n_s2(tau)) / m_b;
        let r = (s - release_height).max(0.0);
        let (exit_duration, exit_velocity) = if kappa > 0.0 && r > 0.0 {
            let v_exit = (release_velocity.powi(2) - 2.0 * g * r - kappa * r * r)
                .max(0.0)
                .sqrt();
            let lambda = kappa.sqrt();
            // ∫ dr / √(κ r² + 2 g r + v_exit²) from 0 to r.
            let t =
                ((lambda * release_velocity + kappa * r + g) / (lambda * v_exit + g)).ln() / lambda;
            (t, v_exit)
        } else {
            (0.0, release_velocity)
        };
        let pull_cost = constant * constant * tau
            + 2.0 * constant * drag.impulse_n_s(tau)
            + drag.square_integral_n2_s(tau);
        let mut lift = Self {
            duration_s: tau,
            force_n: -constant,
            peak_force_n: -(constant + k_e * delta),
            body_decel_mps2: body_decel,
            stance_end_body_height_m: c,
            stance_end_body_velocity_mps: e,
            release_velocity_mps: release_velocity,
            release_foot_height_m: release_height,
            exit_duration_s: exit_duration,
            exit_velocity_mps: exit_velocity,
            flight_duration_s: exit_duration + (exit_velocity + v0.abs()) / g,
            cost_n2_s: pull_cost,
            foot_start_m: d,
            accel_mps2: a_f,
            extraction: Extraction {
                stiffness_n_per_m: k_e,
                ..extraction
            },
            masses: (m_b, m_f),
            gravity_mps2: g,
            leg_length_m: p.leg_length_m,
        };
        lift.cost_n2_s += lift.exit_cost_n2_s();
        lift
    }

    /// The drag on the foot during the pull.
    fn drag(&self) -> ExtractionDrag {
        ExtractionDrag {
            stiffness_n_per_m: self.extraction.stiffness_n_per_m,
            depth_m: (self.extraction.surface_height_m - self.foot_start_m).max(0.0),
            accel_mps2: self.accel_mps2,
        }
    }

    /// The grains' force on the resting foot as the stance ends, N.
    pub fn held_force_n(&self) -> f64 {
        self.extraction.held_force_n
    }

    /// The motor force `t` s after the stance's end, N: the pull's, then the
    /// exit's, then 0.
    pub fn motor_force_at(&self, t: f64) -> f64 {
        if t < self.duration_s {
            self.force_n - self.drag().force_n(t)
        } else if t < self.duration_s + self.exit_duration_s {
            let (m_b, m_f) = self.masses;
            let depth = self.extraction.surface_height_m - self.state_at(t).foot_height_m;
            -m_b / (m_b + m_f) * self.extraction.stiffness_n_per_m * depth.max(0.0)
        } else {
            0.0
        }
    }

    fn exit_cost_n2_s(&self) -> f64 {
        if self.exit_duration_s <= 0.0 {
            return 0.0;
        }
        let n = EXIT_COST_INTERVALS;
        let h = self.exit_duration_s / n as f64;
        let sum: f64 = (0..=n)
            .map(|i| {
                let weight = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                weight * self.motor_force_at(self.duration_s + i as f64 * h).powi(2)
            })
            .sum();
        sum * h / 3.0
    }

    /// Foot and body heights and velocities `t` seconds after the stance's
    /// end, through the pull (the foot ahead by the bed's push) and the exit
    /// (clamped to the exit's end), where they rise as one at the CoM's
    /// motion.
    pub fn state_at(&self, t: f64) -> HopperState {
        let a_f = self.accel_mps2;
        if t <= self.duration_s {
            let (drag, rebound) = (self.drag(), self.extraction.rebound(a_f));
            let m_b = self.masses.0;
            let m_f = self.masses.1;
            return HopperState {
                body_height_m: self.stance_end_body_height_m
                    + self.stance_end_body_velocity_mps * t
                    - 0.5 * self.body_decel_mps2 * t * t
                    - drag.impulse_integral_n_s2(t) / m_b,
                foot_height_m: self.foot_start_m
                    + 0.5 * a_f * t * t
                    + rebound.impulse_integral_n_s2(t) / m_f,
                body_velocity_mps: self.stance_end_body_velocity_mps
                    - self.body_decel_mps2 * t
                    - drag.impulse_n_s(t) / m_b,
                foot_velocity_mps: a_f * t + rebound.impulse_n_s(t) / m_f,
            };
        }
        let h = (t - self.duration_s).min(self.exit_duration_s);
        let (q, v) = if self.exit_duration_s > 0.0 {
            // Depth y = s − q: ÿ = κ y + g, y(0) = r, ẏ(0) = −v_release.
            let (m_b, m_f) = self.masses;
            let kappa = self.extraction.stiffness_n_per_m / (m_b + m_f);
            let lambda = kappa.sqrt();
            let g = self.gravity_mps2;
            let a = self.extraction.surface_height_m - self.release_foot_height_m + g / kappa;
            let b = -self.release_velocity_mps / lambda;
            let (sh, ch) = ((lambda * h).sinh(), (lambda * h).cosh());
            let y = -g / kappa + a * ch + b * sh;
            (
                self.extraction.surface_height_m - y,
                -lambda * (a * sh + b * ch),
            )
        } else {
            (self.release_foot_height_m, self.release_velocity_mps)
        };
        HopperState {
            body_height_m: q + self.leg_length_m,
            foot_height_m: q,
            body_velocity_mps: v,
            foot_velocity_mps: v,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_release(extraction: Extraction) {
        let p = HopperParams::default();
        let (v0, d, a_f) = (-1.0, -0.068, 44.0);
        let lo = LiftOff::new(&p, v0, d, a_f, extraction);
        let end = lo.state_at(lo.duration_s);
        // The CoM where foot and body at the leg length and the release velocity
        // would have it (with the bed's push the foot is ahead, the body behind).
        let at_length = HopperState {
            body_height_m: lo.release_foot_height_m + p.leg_length_m,
            foot_height_m: lo.release_foot_height_m,
            body_velocity_mps: lo.release_velocity_mps,
            foot_velocity_mps: lo.release_velocity_mps,
        };
        assert!((end.com_height_m(&p) - at_length.com_height_m(&p)).abs() < 1e-12);
        assert!((end.com_velocity_mps(&p) - at_length.com_velocity_mps(&p)).abs() < 1e-12);
        if extraction.unloading_compliance_m_per_n == 0.0 {
            assert!((end.spacing_m() - p.leg_length_m).abs() < 1e-12);
            assert!((end.body_velocity_mps - end.foot_velocity_mps).abs() < 1e-12);
        }
        // Out of the bed, the flight ends with the foot back at the surface at |V0|.
        let out = lo.state_at(lo.duration_s + lo.exit_duration_s);
        let v_surface_sq = out.foot_velocity_mps.powi(2) + 2.0 * 9.81 * out.foot_height_m;
        assert!((v_surface_sq - v0 * v0).abs() < 1e-9, "{v_surface_sq}");
        let t = lo.flight_duration_s - lo.exit_duration_s;
        let q = out.foot_height_m + out.foot_velocity_mps * t - 0.5 * 9.81 * t * t;
        assert!(q.abs() < 1e-9, "{q}");
    }

    #[test]
    fn release_meets_spacing_velocity_and_energy_conditions() {
        check_release(Extraction::default());
    }

    #[test]
    fn with_drag_the_exit_ends_on_the_periodic_flight() {
        check_release(Extraction {
            stiffness_n_per_m: 300.0,
            surface_height_m: 0.0,
            ..Extraction::default()
        });
    }

    #[test]
    fn with_the_beds_push_the_pull_is_unchanged_and_the_body_slower() {
        let ex = Extraction {
            stiffness_n_per_m: 300.0,
            surface_height_m: 0.0,
            held_force_n: 27.6,
            unloading_compliance_m_per_n: 5e-6,
        };
        check_release(ex);
        let p = HopperParams::default();
        let rigid = LiftOff::new(
            &p,
            -1.0,
            -0.068,
            44.0,
            Extraction {
                unloading_compliance_m_per_n: 0.0,
                ..ex
            },
        );
        let pushed = LiftOff::new(&p, -1.0, -0.068, 44.0, ex);
        let push = ex.rebound(44.0);
        let slower = rigid.stance_end_body_velocity_mps - pushed.stance_end_body_velocity_mps;
        assert!(
            (slower - push.impulse_n_s(1.0) / p.body_mass_kg).abs() < 1e-12,
            "{slower}"
        );
        assert_eq!(pushed.release_velocity_mps, rigid.release_velocity_mps);
        // The motor pulls as on a rigid bed.
        let t = 0.3 * push.release_time_s();
        assert_eq!(pushed.motor_force_at(t), rigid.motor_force_at(t));
    }

    #[test]
    fn the_exit_follows_the_drag_slowed_motion() {
        let p = HopperParams::default();
        let ex = Extraction {
            stiffness_n_per_m: 300.0,
            surface_height_m: 0.0,
            ..Extraction::default()
        };
        let lo = LiftOff::new(&p, -0.2, -0.068, 44.0, ex);
        assert!(lo.exit_duration_s > 0.0 && lo.release_foot_height_m < 0.0);
        // Integrate the rigid robot through the exit with small steps.
        let total = p.total_mass_kg();
        let (mut q, mut v) = (lo.release_foot_height_m, lo.release_velocity_mps);
        let n = 100_000;
        let h = lo.exit_duration_s / n as f64;
        for _ in 0..n {
            let a = -9.81 - 300.0 * (-q).max(0.0) / total;
            v += a * h;
            q += v * h;
        }
        let end = lo.state_at(lo.duration_s + lo.exit_duration_s);
        assert!(end.foot_height_m.abs() < 1e-9, "{}", end.foot_height_m);
        assert!((q - end.foot_height_m).abs() < 1e-5, "{q}");
        assert!((v - lo.exit_velocity_mps).abs() < 1e-4, "{v}");
    }
}
