//! The stance NLP of `docs/PLANNER.md`, in scaled variables: the decision vector,
//! the cost, and the equality and inequality constraints.
//!
//! `x[0..5]`: Bernstein control points of the stance force in units of
//! `F = (m_b + m_f) g`, `u(s) = F Σ x_i C(4,i) s^i (1−s)^(4−i)` with `s = t/T_s`
//! (well conditioned, unlike raw monomial coefficients);
//! `x[5]` (if `D` is optimised): `D / L`; next (if `a_f` is optimised): `a_f / A`.

mod constraints;
#[cfg(test)]
mod tests;

pub use constraints::ConstraintValues;

use crate::lift_off::{Extraction, LiftOff};
use crate::stance::{StanceModel, FORCE_PARAMETERS};
use granhop_config::PlannerSection;
use granhop_model::Polynomial;
use nalgebra::DMatrix;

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
    /// `∂ū_k/∂x_i`: the tick means of each (scaled) basis polynomial.
    force_tangents: Vec<[f64; FORCE_PARAMETERS]>,
    /// Samples inside the final rest, where the holding headroom applies.
    holding_samples: Vec<f64>,
    /// The Jacobian of the tick force rows (two a tick) in the force points.
    tick_jacobian: DMatrix<f64>,
    /// SI scale of each inequality row (N, m or s), in row order: each tick's
    /// force against the upper and the lower limit; the same per polynomial sample;
    /// per sample stroke min and max;
    /// per final-rest sample holding headroom; lift-off force; rest time.
    row_scales: Vec<f64>,
}

/// The lowest terminal foot height the bed allows, m (none: no bed depth given).
pub fn depth_floor_m(settings: &PlannerSection) -> Option<f64> {
    settings
        .bed_depth_m
        .map(|depth| -(depth - settings.bed_floor_margin_m))
}

/// Central-difference step of the lift-off cost's gradient (scaled variables).
const COST_GRADIENT_STEP: f64 = 1e-6;

impl Formulation {
    /// The problem for `model` with `settings`. A bed depth bounds `D` from
    /// below (`bed_floor_margin_m` above the floor).
    pub fn new(mut model: StanceModel, mut settings: PlannerSection) -> Self {
        if let Some(floor) = depth_floor_m(&settings) {
            let bounds = &mut settings.terminal_foot_height_bounds_m;
            bounds[0] = bounds[0].max(floor);
            // A bed too shallow for the bounds pins D at its floor.
            bounds[1] = bounds[1].max(bounds[0]);
            if settings.optimise_terminal_foot_height {
                settings.terminal_foot_height_m =
                    settings.terminal_foot_height_m.clamp(bounds[0], bounds[1]);
            }
        }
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
        let mut f = Self {
            force_scale: model.params.total_mass_kg() * model.params.gravity_mps2,
            stroke,
            model,
            settings,
            samples,
            gram,
            force_tangents: Vec::new(),
            holding_samples: Vec::new(),
            tick_jacobian: DMatrix::zeros(0, 0),
            row_scales: Vec::new(),
        };
        let rest_from = 1.0 - f.settings.rest_margin_s / f.model.stance_duration_s;
        f.holding_samples = f
            .samples
            .iter()
            .copied()
            .filter(|&s| s >= rest_from)
            .collect();
        let (force, n) = (f.force_scale, f.samples.len());
        f.row_scales = [
            vec![force; 2 * f.model.ticks() + 2 * n],
            vec![LENGTH_SCALE_M; 2 * n],
            vec![force; f.holding_samples.len() + 1],
            vec![f.model.stance_duration_s],
        ]
        .concat();
        let basis: Vec<Polynomial<5>> = (0..FORCE_PARAMETERS)
            .map(|i| {
                let mut unit = vec![0.0; f.dimension()];
                unit[i] = 1.0;
                f.decode(&unit).u
            })
            .collect();
        let tick = f.model.tick_s;
        f.force_tangents = (0..f.model.ticks())
            .map(|k| {
                let t0 = k as f64 * tick;
                std::array::from_fn(|i| basis[i].mean(t0, t0 + tick))
            })
            .collect();
        f.tick_jacobian = DMatrix::from_fn(2 * f.force_tangents.len(), FORCE_PARAMETERS, |r, j| {
            let sign = if r % 2 == 0 { 1.0 } else { -1.0 };
            sign * f.force_tangents[r / 2][j] / f.force_scale
        });
        f
    }

    /// Number of decision variables.
    pub fn dimension(&self) -> usize {
        5 + usize::from(self.settings.optimise_terminal_foot_height)
            + usize::from(self.settings.optimise_lift_off_accel)
    }

    /// Number of inequality constraints.
    pub fn inequality_count(&self) -> usize {
        self.row_scales.len()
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

    /// The lift-off a decision implies. The grains hold the resting foot at
    /// the stance's end with the last tick's force plus the foot's weight.
    pub fn lift_off(&self, d: &Decision) -> LiftOff {
        let t_s = self.model.stance_duration_s;
        let p = &self.model.params;
        let held = d.u.mean(t_s - self.model.tick_s, t_s) + p.foot_mass_kg * p.gravity_mps2;
        LiftOff::new(
            &self.model.params,
            self.model.impact_velocity_mps,
            d.terminal_foot_height_m,
            d.lift_off_accel_mps2,
            Extraction {
                stiffness_n_per_m: self.model.extraction_stiffness_n_per_m,
                surface_height_m: self.model.start.surface_height_m,
                held_force_n: held,
                unloading_compliance_m_per_n: self.model.unloading_compliance_m_per_n,
            },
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
        stance + self.lift_off_cost(x)
    }

    /// The lift-off part of [`Formulation::cost`]: a function of `D` and `a_f`
    /// (`x[5..]`) alone.
    fn lift_off_cost(&self, x: &[f64]) -> f64 {
        let lo = self.lift_off(&self.decode(x));
        lo.cost_n2_s / (self.force_scale.powi(2) * self.model.stance_duration_s)
    }

    /// The lift-off cost at `x` with `x[i] += step`.
    fn lift_off_cost_moved(&self, x: &[f64], i: usize, step: f64) -> f64 {
        let mut probe = x.to_vec();
        probe[i] += step;
        self.lift_off_cost(&probe)
    }

    /// The gradient of [`Formulation::cost`]: `2 G x` for the force points
    /// (exact), central differences of the lift-off cost for `D` and `a_f`.
    pub fn cost_gradient(&self, x: &[f64]) -> Vec<f64> {
        let h = COST_GRADIENT_STEP;
        (0..x.len())
            .map(|i| {
                if i < 5 {
                    2.0 * (0..5).map(|j| self.gram[i][j] * x[j]).sum::<f64>()
                } else {
                    (self.lift_off_cost_moved(x, i, h) - self.lift_off_cost_moved(x, i, -h))
                        / (2.0 * h)
                }
            })
            .collect()
    }

    /// The cost in SI, N²·s.
    pub fn cost_si(&self, x: &[f64]) -> f64 {
        self.cost(x) * self.force_scale.powi(2) * self.model.stance_duration_s
    }
}
