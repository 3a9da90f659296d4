//! Reading a plan back as functions of time since touchdown: the planned motor
//! force (mean over a tick, for zero-order hold) and the desired CoM.

use granhop_bus::Plan;
use granhop_model::{ExtractionDrag, Polynomial};

/// The planned force profile: the stance polynomial on `[0, T_s)`, the lift-off
/// pull on `[T_s, T_s + τ)` (its constant force and the grains' drag on the
/// rising foot), zero after.
#[derive(Clone, Copy, Debug)]
pub struct ForceProfile {
    stance: Polynomial<5>,
    stance_end_s: f64,
    lift_off_force_n: f64,
    lift_off_end_s: f64,
    drag: ExtractionDrag,
}

impl ForceProfile {
    /// The profile of `plan`.
    pub fn of(plan: &Plan) -> Self {
        Self {
            stance: Polynomial(plan.u_coefficients),
            stance_end_s: plan.stance_duration_s,
            lift_off_force_n: plan.lift_off_force_n,
            lift_off_end_s: plan.stance_duration_s + plan.lift_off_duration_s,
            drag: ExtractionDrag {
                stiffness_n_per_m: plan.extraction_stiffness_n_per_m,
                depth_m: (plan.surface_height_m - plan.terminal_foot_height_m).max(0.0),
                accel_mps2: plan.lift_off_accel_mps2,
            },
        }
    }

    /// Impulse of the profile over `[0, t]`, N·s.
    fn impulse_to(&self, t: f64) -> f64 {
        let stance = self
            .stance
            .integral_from_zero(t.clamp(0.0, self.stance_end_s));
        let pulled = (t.min(self.lift_off_end_s) - self.stance_end_s).max(0.0);
        let lift = if pulled > 0.0 {
            pulled * self.lift_off_force_n - self.drag.impulse_n_s(pulled)
        } else {
            0.0
        };
        stance + lift
    }

    /// Mean planned force over `[t0, t1]`, N.
    pub fn mean(&self, t0: f64, t1: f64) -> f64 {
        (self.impulse_to(t1) - self.impulse_to(t0)) / (t1 - t0)
    }

    /// End of the lift-off, s after touchdown.
    pub fn lift_off_end_s(&self) -> f64 {
        self.lift_off_end_s
    }

    /// End of the stance, s after touchdown.
    pub fn stance_end_s(&self) -> f64 {
        self.stance_end_s
    }
}

/// Desired CoM height and velocity at `t` s after touchdown, linearly
/// interpolated between plan samples (clamped to the sampled span).
pub fn desired_com(plan: &Plan, t: f64) -> (f64, f64) {
    let n = (plan.sample_count as usize).clamp(1, plan.com_height_m.len());
    let x = (t / plan.sample_period_s).clamp(0.0, (n - 1) as f64);
    let i = (x.floor() as usize).min(n.saturating_sub(2));
    let w = if n > 1 { x - i as f64 } else { 0.0 };
    let j = (i + 1).min(n - 1);
    let lerp = |a: &[f64]| a[i] + w * (a[j] - a[i]);
    (lerp(&plan.com_height_m), lerp(&plan.com_velocity_mps))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_mean_covers_the_switch_from_stance_to_lift_off() {
        let mut plan = Plan::zeroed();
        plan.u_coefficients = [10.0, 0.0, 0.0, 0.0, 0.0];
        plan.stance_duration_s = 0.3;
        plan.lift_off_force_n = -20.0;
        plan.lift_off_duration_s = 0.05;
        let p = ForceProfile::of(&plan);
        assert!((p.mean(0.1, 0.101) - 10.0).abs() < 1e-9);
        // Half a tick each side of T_s.
        assert!((p.mean(0.2995, 0.3005) - (-5.0)).abs() < 1e-9);
        assert!(p.mean(0.36, 0.361).abs() < 1e-12);
    }

    #[test]
    fn desired_com_interpolates_samples() {
        let mut plan = Plan::zeroed();
        plan.sample_period_s = 0.001;
        plan.sample_count = 3;
        plan.com_height_m[..3].copy_from_slice(&[0.2, 0.1, 0.0]);
        assert!((desired_com(&plan, 0.0015).0 - 0.05).abs() < 1e-12);
        assert_eq!(desired_com(&plan, 1.0).0, 0.0);
    }
}
