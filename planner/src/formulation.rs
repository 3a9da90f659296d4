//! The stance NLP of `docs/PLANNER.md`, in scaled variables: the decision vector,
//! the cost, and the equality and inequality constraints.
//!
//! `x[0..5]`: Bernstein control points of the stance force in units of
//! `F = (m_b + m_f) g`, `u(s) = F Σ x_i C(4,i) s^i (1−s)^(4−i)` with `s = t/T_s`
//! (well conditioned, unlike raw monomial coefficients);
//! `x[5]` (if `D` is optimised): `D / L`; next (if `a_f` is optimised): `a_f / A`.

use crate::lift_off::LiftOff;
use crate::stance::{StanceModel, StanceTrajectory};
use granhop_config::PlannerSection;
use granhop_model::{GroundPhase, Polynomial};

/// Length scale `L` of the constraints, m.
pub const LENGTH_SCALE_M: f64 = 0.1;
/// Velocity scale of the constraints, m/s.
pub const VELOCITY_SCALE_MPS: f64 = 1.0;
/// Acceleration scale `A` of `a_f`, m/s².
pub const ACCEL_SCALE_MPS2: f64 = 50.0;

/// `C(n, k)` as a float.
fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// A decoded decision vector, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    /// Stance force, t in s from touchdown.
    pub u: Polynomial<5>,
    /// Terminal foot height `D`, m.
    pub terminal_foot_height_m: f64,
    /// Lift-off foot acceleration `a_f`, m/s².
    pub lift_off_accel_mps2: f64,
}

/// Constraint values at one decision vector, scaled (≤ 0 / = 0 when met).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintValues {
    /// Foot height, body height, body velocity at `T_s` minus targets.
    pub equality: [f64; 3],
    /// Force limits, foot contact, stroke, holding headroom, lift-off force, foot at
    /// rest by `T_s` minus the rest margin.
    pub inequality: Vec<f64>,
}

/// The NLP for one stance problem.
#[derive(Clone, Debug)]
pub struct Formulation {
    /// The stance model (stroke limits disabled: they are constraints here).
    pub model: StanceModel,
    /// Planner settings.
    pub settings: PlannerSection,
    force_scale: f64,
    /// The real stroke limits `(min, max)`, m.
    stroke: (f64, f64),
    samples: Vec<f64>,
    /// `∫_0^1 B_i(s) B_j(s) ds` of the Bernstein basis.
    gram: [[f64; 5]; 5],
}

impl Formulation {
    /// The problem for `model` with `settings`.
    pub fn new(mut model: StanceModel, settings: PlannerSection) -> Self {
        let stroke = (model.params.stroke_min_m, model.params.stroke_max_m);
        model.params.stroke_min_m = f64::NEG_INFINITY;
        model.params.stroke_max_m = f64::INFINITY;
        let n = settings.constraint_samples.max(2) as usize;
        let samples = (0..n).map(|j| j as f64 / (n - 1) as f64).collect();
        let mut gram = [[0.0; 5]; 5];
        for (i, row) in gram.iter_mut().enumerate() {
            for (j, g) in row.iter_mut().enumerate() {
                *g = binomial(4, i) * binomial(4, j) / (9.0 * binomial(8, i + j));
            }
        }
        Self {
            force_scale: model.params.total_mass_kg() * model.params.gravity_mps2,
            stroke,
            model,
            settings,
            samples,
            gram,
        }
    }

    /// Number of decision variables.
    pub fn dimension(&self) -> usize {
        5 + usize::from(self.settings.optimise_terminal_foot_height)
            + usize::from(self.settings.optimise_lift_off_accel)
    }

    /// Number of inequality constraints.
    pub fn inequality_count(&self) -> usize {
        6 * self.samples.len() + 2
    }

    /// Force scale `F`, N.
    pub fn force_scale(&self) -> f64 {
        self.force_scale
    }

    /// The SI decision for `x`.
    pub fn decode(&self, x: &[f64]) -> Decision {
        let t_s = self.model.stance_duration_s;
        let mut coefficients = [0.0; 5];
        for (j, c) in coefficients.iter_mut().enumerate() {
            // Coefficient of s^j: Σ_{i≤j} x_i C(4,i) C(4−i, j−i) (−1)^(j−i).
            let in_s: f64 = (0..=j)
                .map(|i| {
                    let sign = if (j - i) % 2 == 0 { 1.0 } else { -1.0 };
                    sign * x[i] * binomial(4, i) * binomial(4 - i, j - i)
                })
                .sum();
            *c = self.force_scale * in_s / t_s.powi(j as i32);
        }
        let mut next = 5;
        let mut take = |optimised: bool, fixed: f64, scale: f64| {
            if optimised {
                next += 1;
                x[next - 1] * scale
            } else {
                fixed
            }
        };
        let s = &self.settings;
        let d = take(
            s.optimise_terminal_foot_height,
            s.terminal_foot_height_m,
            LENGTH_SCALE_M,
        );
        let a_f = take(
            s.optimise_lift_off_accel,
            s.lift_off_accel_mps2,
            ACCEL_SCALE_MPS2,
        );
        Decision {
            u: Polynomial(coefficients),
            terminal_foot_height_m: d,
            lift_off_accel_mps2: a_f,
        }
    }

    /// The scaled vector for a decision (inverse of [`Formulation::decode`]).
    pub fn encode(&self, d: &Decision) -> Vec<f64> {
        let t_s = self.model.stance_duration_s;
        let monomial: Vec<f64> = (0..5)
            .map(|j| d.u.0[j] * t_s.powi(j as i32) / self.force_scale)
            .collect();
        // Bernstein point i = Σ_{j≤i} C(i,j)/C(4,j) · (coefficient of s^j).
        let mut x: Vec<f64> = (0..5)
            .map(|i| {
                (0..=i)
                    .map(|j| binomial(i, j) / binomial(4, j) * monomial[j])
                    .sum()
            })
            .collect();
        if self.settings.optimise_terminal_foot_height {
            x.push(d.terminal_foot_height_m / LENGTH_SCALE_M);
        }
        if self.settings.optimise_lift_off_accel {
            x.push(d.lift_off_accel_mps2 / ACCEL_SCALE_MPS2);
        }
        x
    }

    /// Lower and upper bounds on `x`.
    pub fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = vec![-1e3; 5];
        let mut hi = vec![1e3; 5];
        let s = &self.settings;
        if s.optimise_terminal_foot_height {
            lo.push(s.terminal_foot_height_bounds_m[0] / LENGTH_SCALE_M);
            hi.push(s.terminal_foot_height_bounds_m[1] / LENGTH_SCALE_M);
        }
        if s.optimise_lift_off_accel {
            lo.push(s.lift_off_accel_bounds_mps2[0] / ACCEL_SCALE_MPS2);
            hi.push(s.lift_off_accel_bounds_mps2[1] / ACCEL_SCALE_MPS2);
        }
        (lo, hi)
    }

    /// The lift-off a decision implies.
    pub fn lift_off(&self, d: &Decision) -> LiftOff {
        LiftOff::new(
            &self.model.params,
            self.model.impact_velocity_mps,
            d.terminal_foot_height_m,
            d.lift_off_accel_mps2,
        )
    }

    /// Scaled cost `(∫_0^{T_s} u² dt + u_lo² τ) / (F² T_s)`.
    pub fn cost(&self, x: &[f64]) -> f64 {
        let mut stance = 0.0;
        for i in 0..5 {
            for j in 0..5 {
                stance += x[i] * x[j] * self.gram[i][j];
            }
        }
        let lo = self.lift_off(&self.decode(x));
        stance
            + (lo.force_n / self.force_scale).powi(2) * lo.duration_s / self.model.stance_duration_s
    }

    /// The cost in SI, N²·s.
    pub fn cost_si(&self, x: &[f64]) -> f64 {
        self.cost(x) * self.force_scale.powi(2) * self.model.stance_duration_s
    }

    /// Simulates the stance of `x` and evaluates every constraint.
    pub fn constraints(&self, x: &[f64]) -> (ConstraintValues, Option<StanceTrajectory>) {
        let d = self.decode(x);
        let lo = self.lift_off(&d);
        let p = &self.model.params;
        let f = self.force_scale;
        let limit = p.motor_force_limit_n;
        let t_s = self.model.stance_duration_s;
        let mut inequality = Vec::with_capacity(self.inequality_count());
        for &s in &self.samples {
            let u = d.u.value(s * t_s);
            inequality.push((u - limit) / f);
            inequality.push((-limit - u) / f);
            inequality.push(-(u + p.foot_mass_kg * p.gravity_mps2) / f);
        }
        let Ok(trajectory) = self.model.simulate(&d.u) else {
            // Unsimulable (non-finite or Zeno): report every constraint as violated.
            let values = ConstraintValues {
                equality: [1e3; 3],
                inequality: vec![1e3; self.inequality_count()],
            };
            return (values, None);
        };
        let ticks = self.model.ticks();
        let (stroke_min, stroke_max) = self.stroke;
        for &s in &self.samples {
            let k = ((s * ticks as f64).round() as usize).min(ticks);
            let spacing = trajectory.states[k].spacing_m();
            inequality
                .push((stroke_min + self.settings.stroke_margin_m - spacing) / LENGTH_SCALE_M);
            inequality
                .push((spacing - stroke_max + self.settings.stroke_margin_m) / LENGTH_SCALE_M);
        }
        // Holding-force headroom during the final rest (zero where not in it).
        let strength = self.model.ground.stiffness_n_per_m * -d.terminal_foot_height_m;
        let rest_from = 1.0 - self.settings.rest_margin_s / t_s;
        for &s in &self.samples {
            let u = d.u.value(s * t_s);
            let excess = u + p.foot_mass_kg * p.gravity_mps2
                - (1.0 - self.settings.holding_force_margin) * strength;
            inequality.push(if s >= rest_from { excess / f } else { -1.0 });
        }
        inequality.push((-lo.force_n - limit) / f);
        // The foot at rest at T_s (q̇_f = 0), as "comes to rest no later than T_s":
        // a continuous function of x where q̇_f(T_s) has a kink.
        let rest = trajectory.rest_time_from_end_s.unwrap_or(1.0);
        inequality.push((rest + self.settings.rest_margin_s) / t_s);
        let end = trajectory.terminal();
        let equality = [
            (end.foot_height_m - d.terminal_foot_height_m) / LENGTH_SCALE_M,
            (end.body_height_m - lo.stance_end_body_height_m) / LENGTH_SCALE_M,
            (end.body_velocity_mps - lo.stance_end_body_velocity_mps) / VELOCITY_SCALE_MPS,
        ];
        (
            ConstraintValues {
                equality,
                inequality,
            },
            Some(trajectory),
        )
    }

    /// Largest violation in SI units (m, m/s, N) of `values`, and whether the
    /// foot left the ground during the stance of `trajectory`.
    pub fn violation_si(
        &self,
        values: &ConstraintValues,
        trajectory: Option<&StanceTrajectory>,
    ) -> f64 {
        let eq_scales = [LENGTH_SCALE_M, LENGTH_SCALE_M, VELOCITY_SCALE_MPS];
        let eq = values
            .equality
            .iter()
            .zip(eq_scales)
            .map(|(v, s)| (v * s).abs())
            .fold(0.0, f64::max);
        let foot_speed = trajectory.map_or(f64::INFINITY, |t| t.terminal().foot_velocity_mps.abs());
        let n = self.samples.len();
        let ineq = values
            .inequality
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let scale = if i < 3 * n || (5 * n..=6 * n).contains(&i) {
                    self.force_scale
                } else if i == 6 * n + 1 {
                    self.model.stance_duration_s
                } else {
                    LENGTH_SCALE_M
                };
                (v * scale).max(0.0)
            })
            .fold(0.0, f64::max);
        let flight = trajectory.map_or(f64::INFINITY, |t| {
            if t.phases.contains(&GroundPhase::Flight) {
                f64::INFINITY
            } else {
                0.0
            }
        });
        eq.max(ineq).max(flight).max(foot_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granhop_model::{GroundSpring, HopperParams};

    #[test]
    fn bernstein_encoding_round_trips_and_cost_matches_the_integral() {
        let model = StanceModel {
            params: HopperParams::default(),
            ground: GroundSpring {
                stiffness_n_per_m: 625.0,
            },
            impact_velocity_mps: -0.2,
            stance_duration_s: 0.3,
            tick_s: 1e-3,
        };
        let settings = PlannerSection {
            optimise_lift_off_accel: false,
            ..Default::default()
        };
        let f = Formulation::new(model, settings);
        let x = vec![0.3, -1.2, 2.5, 0.7, 1.1, -0.6];
        let back = f.encode(&f.decode(&x));
        for (a, b) in x.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12, "{x:?} vs {back:?}");
        }
        // Stance part of the cost equals a quadrature of u².
        let d = f.decode(&x);
        let n = 20000;
        let h = 0.3 / n as f64;
        let quad: f64 = (0..n)
            .map(|k| d.u.value((k as f64 + 0.5) * h).powi(2) * h)
            .sum();
        let lo = f.lift_off(&d);
        let stance_cost = f.cost_si(&x) - lo.force_n.powi(2) * lo.duration_s;
        assert!(
            (quad - stance_cost).abs() < 1e-6 * quad,
            "{quad} vs {stance_cost}"
        );
    }
}
