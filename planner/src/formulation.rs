//! The stance NLP of `docs/PLANNER.md`, in scaled variables: the decision vector,
//! the cost, and the equality and inequality constraints.
//!
//! `x[0..5]`: Bernstein control points of the stance force in units of
//! `F = (m_b + m_f) g`, `u(s) = F Σ x_i C(4,i) s^i (1−s)^(4−i)` with `s = t/T_s`
//! (well conditioned, unlike raw monomial coefficients);
//! `x[5]` (if `D` is optimised): `D / L`; next (if `a_f` is optimised): `a_f / A`.

use crate::lift_off::LiftOff;
use crate::stance::{StanceModel, StanceTrajectory, FORCE_PARAMETERS};
use granhop_config::PlannerSection;
use granhop_model::{GroundPhase, Polynomial};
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

/// Constraint values at one decision vector, scaled (≤ 0 / = 0 when met).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintValues {
    /// Foot height, body height, body velocity at `T_s` minus targets.
    pub equality: [f64; 3],
    /// Force limits, foot contact, stroke, holding headroom, lift-off force, foot at
    /// rest by `T_s` minus the rest margin.
    pub inequality: Vec<f64>,
}

/// A constraint value with NaN (which `f64::max` would pass over) as an
/// infinite violation.
fn not_a_number_violates(v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// The constraint rows with a direct dependence on the decision (see
/// [`Formulation::jacobian`]), scaled like [`ConstraintValues`].
struct ExplicitRows {
    /// All three equalities.
    equality: [f64; 3],
    /// The force limits at the polynomial samples, two rows a sample.
    samples: Vec<f64>,
    /// The holding headroom rows.
    holding: Vec<f64>,
    /// The lift-off force row.
    lift_off: f64,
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

/// Difference step for the explicit (closed-form) dependence on `x`.
const EXPLICIT_STEP: f64 = 1e-7;
/// Central-difference step of the lift-off cost's gradient (scaled variables).
const COST_GRADIENT_STEP: f64 = 1e-6;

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
        stance + self.lift_off_cost(x)
    }

    /// The lift-off part of [`Formulation::cost`]: a function of `D` and `a_f`
    /// (`x[5..]`) alone.
    fn lift_off_cost(&self, x: &[f64]) -> f64 {
        let lo = self.lift_off(&self.decode(x));
        (lo.force_n / self.force_scale).powi(2) * lo.duration_s / self.model.stance_duration_s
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

    /// Simulates the stance of `x` and evaluates every constraint.
    pub fn constraints(&self, x: &[f64]) -> (ConstraintValues, Option<StanceTrajectory>) {
        match self.model.simulate(&self.decode(x).u, None) {
            Ok(trajectory) => (self.assemble(x, &trajectory), Some(trajectory)),
            Err(_) => (self.unsimulable(), None),
        }
    }

    /// Every constraint reported violated (a stance that cannot be simulated:
    /// non-finite or Zeno).
    fn unsimulable(&self) -> ConstraintValues {
        ConstraintValues {
            equality: [1e3; 3],
            inequality: vec![1e3; self.inequality_count()],
        }
    }

    /// The constraint values and their Jacobians (a row per constraint,
    /// `dimension()` columns), from one simulation: the explicit dependence on `x` by
    /// differences with the trajectory held (cheap, closed forms), the dependence
    /// through the trajectory from its exact sensitivities.
    pub fn jacobian(&self, x: &[f64]) -> (ConstraintValues, DMatrix<f64>, DMatrix<f64>) {
        let n = self.dimension();
        let (m_eq, m_in) = (3, self.inequality_count());
        let (mut jac_eq, mut jac_in) = (DMatrix::zeros(m_eq, n), DMatrix::zeros(m_in, n));
        // The tick force rows: linear in the force points, a constant block.
        jac_in
            .view_mut((0, 0), self.tick_jacobian.shape())
            .copy_from(&self.tick_jacobian);
        let Ok(trajectory) = self
            .model
            .simulate(&self.decode(x).u, Some(&self.force_tangents))
        else {
            return (self.unsimulable(), jac_eq, jac_in);
        };
        let base = self.assemble(x, &trajectory);
        let held = self.explicit_rows(x, &trajectory);
        let (samples_at, holding_at) = (self.sample_rows_start(), self.holding_rows_start());
        let lift_off_at = holding_at + held.holding.len();
        let mut probe = x.to_vec();
        for j in 0..n {
            probe[j] = x[j] + EXPLICIT_STEP;
            let moved = self.explicit_rows(&probe, &trajectory);
            probe[j] = x[j];
            let slope = |a: f64, b: f64| (a - b) / EXPLICIT_STEP;
            for r in 0..m_eq {
                jac_eq[(r, j)] = slope(moved.equality[r], held.equality[r]);
            }
            let rows = [
                (samples_at, &moved.samples, &held.samples),
                (holding_at, &moved.holding, &held.holding),
            ];
            for (start, moved, held) in rows {
                for (r, (a, b)) in moved.iter().zip(held.iter()).enumerate() {
                    jac_in[(start + r, j)] = slope(*a, *b);
                }
            }
            jac_in[(lift_off_at, j)] = slope(moved.lift_off, held.lift_off);
        }
        let t_s = self.model.stance_duration_s;
        let samples = self.samples.len();
        let ticks = self.model.ticks();
        let end = trajectory.tangents.last().copied().unwrap_or_default();
        for j in 0..5 {
            jac_eq[(0, j)] += end.foot_height[j] / LENGTH_SCALE_M;
            jac_eq[(1, j)] += end.body_height[j] / LENGTH_SCALE_M;
            jac_eq[(2, j)] += end.body_velocity[j] / VELOCITY_SCALE_MPS;
            for (m, &s) in self.samples.iter().enumerate() {
                let t = &trajectory.tangents[self.sample_tick(s)];
                let spacing = (t.body_height[j] - t.foot_height[j]) / LENGTH_SCALE_M;
                let row = 2 * ticks + 2 * samples + 2 * m;
                jac_in[(row, j)] -= spacing;
                jac_in[(row + 1, j)] += spacing;
            }
            let rest = trajectory.rest_time_tangent.map_or(0.0, |r| r[j]);
            jac_in[(m_in - 1, j)] += rest / t_s;
        }
        (base, jac_eq, jac_in)
    }

    /// The tick whose state stands for constraint sample `s`.
    fn sample_tick(&self, s: f64) -> usize {
        let ticks = self.model.ticks();
        ((s * ticks as f64).round() as usize).min(ticks)
    }

    /// The rows that depend on `x` directly, not only through the simulated
    /// stance (held fixed here): what [`Formulation::jacobian`] differences.
    fn explicit_rows(&self, x: &[f64], trajectory: &StanceTrajectory) -> ExplicitRows {
        let d = self.decode(x);
        let lo = self.lift_off(&d);
        let p = &self.model.params;
        let f = self.force_scale;
        let limit = p.motor_force_limit_n;
        let t_s = self.model.stance_duration_s;
        let weight = p.foot_mass_kg * p.gravity_mps2;
        let lowest = (-limit).max(-weight);
        // The force limits (see `assemble`) at the samples of the polynomial,
        // between the ticks.
        let samples = self
            .samples
            .iter()
            .flat_map(|&s| {
                let u = d.u.value(s * t_s);
                [(u - limit) / f, (lowest - u) / f]
            })
            .collect();
        // Holding-force headroom during the final rest.
        let strength = self.model.ground.stiffness_n_per_m * -d.terminal_foot_height_m;
        let holding = self
            .holding_samples
            .iter()
            .map(|&s| {
                let u = d.u.value(s * t_s);
                (u + weight - (1.0 - self.settings.holding_force_margin) * strength) / f
            })
            .collect();
        let end = trajectory.terminal();
        ExplicitRows {
            equality: [
                (end.foot_height_m - d.terminal_foot_height_m) / LENGTH_SCALE_M,
                (end.body_height_m - lo.stance_end_body_height_m) / LENGTH_SCALE_M,
                (end.body_velocity_mps - lo.stance_end_body_velocity_mps) / VELOCITY_SCALE_MPS,
            ],
            samples,
            holding,
            lift_off: (-lo.force_n - limit) / f,
        }
    }

    /// Index of the first polynomial-sample force row.
    fn sample_rows_start(&self) -> usize {
        2 * self.model.ticks()
    }

    /// Index of the first holding-headroom row.
    fn holding_rows_start(&self) -> usize {
        self.sample_rows_start() + 4 * self.samples.len()
    }

    /// Every constraint of `x` on a simulated stance.
    fn assemble(&self, x: &[f64], trajectory: &StanceTrajectory) -> ConstraintValues {
        let explicit = self.explicit_rows(x, trajectory);
        let p = &self.model.params;
        let f = self.force_scale;
        let limit = p.motor_force_limit_n;
        let weight = p.foot_mass_kg * p.gravity_mps2;
        let mut inequality = Vec::with_capacity(self.inequality_count());
        // Every tick's force (what the controller sends) within the motor limit, and
        // above the motor limit or (tighter) what keeps the foot on the ground: a
        // pair of rows per tick, each linear in the force points (a row for the
        // largest and one for the smallest tick force would be the same set, but
        // with a kink wherever the extreme moves to another tick, where an SQP
        // step that the linearisation calls feasible is not).
        let lowest = (-limit).max(-weight);
        for k in 0..self.model.ticks() {
            let u = trajectory.forces_n.get(k).copied().unwrap_or(f64::NAN);
            inequality.push((u - limit) / f);
            inequality.push((lowest - u) / f);
        }
        inequality.extend(&explicit.samples);
        let (stroke_min, stroke_max) = self.stroke;
        let margin = self.settings.stroke_margin_m;
        for &s in &self.samples {
            let spacing = trajectory.states[self.sample_tick(s)].spacing_m();
            inequality.push((stroke_min + margin - spacing) / LENGTH_SCALE_M);
            inequality.push((spacing - stroke_max + margin) / LENGTH_SCALE_M);
        }
        inequality.extend(&explicit.holding);
        inequality.push(explicit.lift_off);
        // The foot at rest at T_s (q̇_f = 0), as "comes to rest no later than T_s":
        // a continuous function of x where q̇_f(T_s) has a kink.
        let rest = trajectory.rest_time_from_end_s.unwrap_or(1.0);
        inequality.push((rest + self.settings.rest_margin_s) / self.model.stance_duration_s);
        ConstraintValues {
            equality: explicit.equality,
            inequality,
        }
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
            .map(|(v, s)| not_a_number_violates((v * s).abs()))
            .fold(0.0, f64::max);
        let foot_speed = trajectory.map_or(f64::INFINITY, |t| t.terminal().foot_velocity_mps.abs());
        let ineq = values
            .inequality
            .iter()
            .zip(&self.row_scales)
            .map(|(v, scale)| not_a_number_violates(v * scale).max(0.0))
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

#[cfg(test)]
mod jacobian_tests {
    use super::*;
    use granhop_model::{GroundSpring, HopperParams};

    #[test]
    fn jacobian_matches_finite_differences_of_the_full_constraints() {
        let model = StanceModel {
            params: HopperParams::default(),
            ground: GroundSpring {
                stiffness_n_per_m: 625.0,
            },
            impact_velocity_mps: -0.5,
            stance_duration_s: 0.3,
            tick_s: 1e-3,
        };
        let f = Formulation::new(model, PlannerSection::default());
        // A pushing stance with the foot yielding, resting and yielding again.
        let x = vec![0.1, 0.4, 1.6, 2.4, 1.8, -0.6, 3.0];
        let (values, jac_eq, jac_in) = f.jacobian(&x);
        assert_eq!(values, f.constraints(&x).0);
        let n = f.dimension();
        let h = 1e-6;
        for j in 0..n {
            let (mut up, mut down) = (x.clone(), x.clone());
            up[j] += h;
            down[j] -= h;
            let (a, b) = (f.constraints(&up).0, f.constraints(&down).0);
            let rows = a
                .equality
                .iter()
                .chain(&a.inequality)
                .zip(b.equality.iter().chain(&b.inequality));
            let exact = (0..3)
                .map(|r| jac_eq[(r, j)])
                .chain((0..f.inequality_count()).map(|r| jac_in[(r, j)]));
            for (r, ((hi, lo), exact)) in rows.zip(exact).enumerate() {
                let numeric = (hi - lo) / (2.0 * h);
                assert!(
                    (numeric - exact).abs() <= 1e-5 + 1e-4 * numeric.abs(),
                    "row {r}, column {j}: finite difference {numeric}, Jacobian {exact}"
                );
            }
        }
    }
}
