//! Sequential quadratic programming for small smooth problems with equality and
//! inequality constraints and bounds, in the manner of Kraft's SLSQP (the method
//! of MATLAB's fmincon `sqp` and NLopt's SLSQP): a damped-BFGS model of the
//! Lagrangian's Hessian, one QP of the linearised problem a step (solved by
//! [`crate::qp`]; an elastic QP where the linearisation is inconsistent), and a
//! backtracking line search on the ℓ1 merit function with Powell's penalty
//! update. Pure Rust: no C build.
//!
//! Constraints are `h(x) = 0` and `g(x) ≤ 0`; the problem supplies values and
//! Jacobians at a point in one call (the stance problem gets both from one
//! simulation), the objective and its gradient in another.

use crate::qp::{Qp, QpError, VIOLATION_TOLERANCE};
use nalgebra::{DMatrix, DVector};

/// Constraint values and their Jacobians at one point.
#[derive(Clone, Debug)]
pub struct Linearised {
    /// `h(x)`, to be zero.
    pub equality: DVector<f64>,
    /// `g(x)`, to be ≤ 0.
    pub inequality: DVector<f64>,
    /// `∂h/∂x`, one row per constraint.
    pub equality_jacobian: DMatrix<f64>,
    /// `∂g/∂x`, one row per constraint.
    pub inequality_jacobian: DMatrix<f64>,
}

impl Linearised {
    /// The largest violation: `max(|h|, g⁺)`, infinite where a value is NaN.
    pub fn violation(&self) -> f64 {
        let values = self
            .equality
            .iter()
            .map(|h| h.abs())
            .chain(self.inequality.iter().copied());
        values.fold(
            0.0_f64,
            |m, v| if v.is_nan() { f64::INFINITY } else { m.max(v) },
        )
    }
}

/// A problem for [`minimize`].
pub trait Problem {
    /// Number of variables.
    fn dimension(&self) -> usize;
    /// Lower and upper bounds on each variable.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// The objective and its gradient.
    fn objective(&self, x: &[f64]) -> (f64, DVector<f64>);
    /// The constraints and their Jacobians.
    fn linearise(&self, x: &[f64]) -> Linearised;
}

/// Stopping rules of [`minimize`].
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    /// Largest constraint violation (in the problem's units) of an accepted point.
    pub feasibility_tolerance: f64,
    /// Converged when the QP step is below this times `max(1, |x|∞)`.
    pub step_tolerance: f64,
    /// Converged at a feasible point when the QP step's predicted decrease of
    /// the merit function, or a step below `1e3 ×` the step tolerance, changes
    /// the objective by less than this times `max(1, |f|)`.
    pub objective_tolerance: f64,
    /// Most points at which the constraints are evaluated.
    pub max_evaluations: u32,
    /// A violation above which a run whose violation no longer decreases is
    /// called locally infeasible ([`Ending::InfeasibleStall`]).
    pub stall_violation: f64,
}

/// How [`minimize`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ending {
    /// The QP step vanished at a feasible point.
    StepConverged,
    /// At a feasible point, the step would change the objective (or the merit
    /// function's model of it) by less than the tolerance.
    ObjectiveConverged,
    /// The line search found no decrease of the merit function.
    LineSearchFailed,
    /// The linearised problem had no solution, even relaxed.
    QpFailed,
    /// The evaluation limit was reached.
    EvaluationLimit,
    /// Far from feasible, the violation stopped decreasing (a locally
    /// infeasible problem).
    InfeasibleStall,
}

/// Iterations without a 1 % decrease of the violation after which a point
/// still violating by more than [`Settings::stall_violation`] ends the run.
const STALL_ITERATIONS: u32 = 30;

/// Tracks the best violation seen, for [`Ending::InfeasibleStall`].
struct InfeasibilityProgress {
    best: f64,
    since: u32,
}

impl InfeasibilityProgress {
    fn new(violation: f64) -> Self {
        Self {
            best: violation,
            since: 0,
        }
    }

    /// Records `violation`; whether the run has stalled far from feasible.
    fn stalled(&mut self, violation: f64, settings: &Settings) -> bool {
        if violation < 0.99 * self.best {
            self.best = violation;
            self.since = 0;
        } else {
            self.since += 1;
        }
        self.since >= STALL_ITERATIONS && violation > settings.stall_violation
    }
}

/// The result of [`minimize`]: its last accepted point.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The point.
    pub x: Vec<f64>,
    /// Its objective.
    pub objective: f64,
    /// Its largest constraint violation.
    pub violation: f64,
    /// Points at which the constraints were evaluated.
    pub evaluations: u32,
    /// SQP iterations (QPs solved).
    pub iterations: u32,
    /// Why it stopped.
    pub ending: Ending,
}

/// Weight of the relaxation variable of the elastic QP.
const ELASTIC_WEIGHT: f64 = 100.0;
/// Armijo fraction of the predicted merit decrease a step must achieve.
const ARMIJO: f64 = 1e-4;
/// Most step halvings (at least ×0.1 each) in one line search.
const BACKTRACKS: u32 = 8;

/// Inequality rows further below zero than this (in the problem's units) are
/// left out of a step's first QP; any the step then violates are added and
/// the QP solved again, so the step is the full QP's.
const SCREEN: f64 = 0.1;

/// The QP of the linearisation at `x`: rows `−∂g d ≥ g` (for the inequality
/// rows `selected`), `d ≥ lo − x`, `−d ≥ x − hi` (finite bounds only), and
/// `∂h d = −h`, with `elastic` adding the relaxation variable `δ ∈ [0, 1]`:
/// equality rows and violated inequality rows then hold only as
/// `h(1 − δ) + ∂h d = 0`.
fn subproblem(
    hessian: &DMatrix<f64>,
    gradient: &DVector<f64>,
    lin: &Linearised,
    x: &[f64],
    bounds: &(Vec<f64>, Vec<f64>),
    selected: &[usize],
    elastic: bool,
) -> Qp {
    let n = x.len();
    let nv = n + usize::from(elastic);
    let (lo, hi) = bounds;
    let finite_lo: Vec<usize> = (0..n).filter(|&i| lo[i].is_finite()).collect();
    let finite_hi: Vec<usize> = (0..n).filter(|&i| hi[i].is_finite()).collect();
    let m_g = selected.len();
    let rows = m_g + finite_lo.len() + finite_hi.len() + 2 * usize::from(elastic);
    let mut normals = DMatrix::zeros(rows, nv);
    let mut rhs = DVector::zeros(rows);
    for (k, &j) in selected.iter().enumerate() {
        let g = lin.inequality[j];
        for i in 0..n {
            normals[(k, i)] = -lin.inequality_jacobian[(j, i)];
        }
        rhs[k] = g;
        if elastic && g > 0.0 {
            normals[(k, n)] = g;
        }
    }
    let mut row = m_g;
    for &i in &finite_lo {
        normals[(row, i)] = 1.0;
        rhs[row] = lo[i] - x[i];
        row += 1;
    }
    for &i in &finite_hi {
        normals[(row, i)] = -1.0;
        rhs[row] = x[i] - hi[i];
        row += 1;
    }
    if elastic {
        normals[(row, n)] = 1.0;
        normals[(row + 1, n)] = -1.0;
        rhs[row + 1] = -1.0;
    }
    let m_h = lin.equality.len();
    let mut eq_normals = DMatrix::zeros(m_h, nv);
    let mut eq_rhs = DVector::zeros(m_h);
    eq_normals
        .view_mut((0, 0), (m_h, n))
        .copy_from(&lin.equality_jacobian);
    for k in 0..m_h {
        if elastic {
            eq_normals[(k, n)] = -lin.equality[k];
        }
        eq_rhs[k] = -lin.equality[k];
    }
    let mut g = DMatrix::zeros(nv, nv);
    g.view_mut((0, 0), (n, n)).copy_from(hessian);
    let mut a = DVector::zeros(nv);
    a.rows_mut(0, n).copy_from(gradient);
    if elastic {
        g[(n, n)] = ELASTIC_WEIGHT;
    }
    Qp {
        hessian: g,
        linear: a,
        equality_normals: eq_normals,
        equality_bounds: eq_rhs,
        inequality_normals: normals,
        inequality_bounds: rhs,
    }
}

/// A QP step: `d`, the multipliers `(λ, μ)` of `h` and `g` in
/// `∇f + ∂hᵀλ + ∂gᵀμ + B d = 0`, and the linearised `g + ∂g d`.
struct Step {
    d: DVector<f64>,
    lambda: DVector<f64>,
    /// The nonzero μ, by row, in row order.
    mu: Vec<(usize, f64)>,
    reached: DVector<f64>,
}

fn qp_step(
    hessian: &DMatrix<f64>,
    gradient: &DVector<f64>,
    lin: &Linearised,
    x: &[f64],
    bounds: &(Vec<f64>, Vec<f64>),
) -> Result<Step, QpError> {
    let n = x.len();
    let m_g = lin.inequality.len();
    let mut chosen: Vec<bool> = lin.inequality.iter().map(|&g| g >= -SCREEN).collect();
    let mut elastic = false;
    loop {
        let selected: Vec<usize> = (0..m_g).filter(|&j| chosen[j]).collect();
        let solved = match subproblem(hessian, gradient, lin, x, bounds, &selected, elastic).solve()
        {
            Ok(solved) => solved,
            Err(QpError::Infeasible | QpError::Cycling) if !elastic => {
                elastic = true;
                continue;
            }
            Err(e) => return Err(e),
        };
        let d = solved.x.rows(0, n).into_owned();
        let reached = &lin.inequality + &lin.inequality_jacobian * &d;
        let mut complete = true;
        for (c, &g) in chosen.iter_mut().zip(reached.iter()) {
            if !*c && g > VIOLATION_TOLERANCE {
                *c = true;
                complete = false;
            }
        }
        if !complete {
            continue;
        }
        // The QP's rows are `∂h d = −h` and `−∂g d ≥ g`: λ = −(its equality
        // multipliers), μ = its inequality multipliers.
        let lambda = -solved.equality_multipliers;
        let mu = selected
            .iter()
            .zip(solved.inequality_multipliers.iter())
            .filter(|(_, &m)| m != 0.0)
            .map(|(&j, &m)| (j, m))
            .collect();
        return Ok(Step {
            d,
            lambda,
            mu,
            reached,
        });
    }
}

/// Powell's penalty weights of the ℓ1 merit function `f + Σρ|h| + Σσg⁺`: ρ
/// for each equality, σ for the inequality rows that have been active (zero for
/// all others, most of them).
struct Penalties {
    rho: DVector<f64>,
    /// `(row, σ)`, in row order.
    sigma: Vec<(usize, f64)>,
}

impl Penalties {
    fn new(equalities: usize) -> Self {
        Self {
            rho: DVector::zeros(equalities),
            sigma: Vec::new(),
        }
    }

    /// `w ← max(|m|, (w + |m|)/2)` for each weight and its multiplier `m`.
    fn update(&mut self, step: &Step) {
        let raise = |w: f64, m: f64| m.abs().max(0.5 * (w + m.abs()));
        for (r, l) in self.rho.iter_mut().zip(step.lambda.iter()) {
            *r = raise(*r, *l);
        }
        let mut merged = Vec::with_capacity(self.sigma.len() + step.mu.len());
        let (mut old, mut new) = (self.sigma.iter().peekable(), step.mu.iter().peekable());
        loop {
            let next = match (old.peek(), new.peek()) {
                (Some(&&(i, w)), Some(&&(j, m))) if i == j => {
                    old.next();
                    new.next();
                    (i, raise(w, m))
                }
                (Some(&&(i, w)), Some(&&(j, _))) if i < j => {
                    old.next();
                    (i, raise(w, 0.0))
                }
                (Some(&&(i, w)), None) => {
                    old.next();
                    (i, raise(w, 0.0))
                }
                (_, Some(&&(j, m))) => {
                    new.next();
                    (j, raise(0.0, m))
                }
                (None, None) => break,
            };
            merged.push(next);
        }
        self.sigma = merged;
    }

    /// `Σρ|h| + Σσg⁺` at `lin`.
    fn of(&self, lin: &Linearised) -> f64 {
        let eq: f64 = lin
            .equality
            .iter()
            .zip(self.rho.iter())
            .map(|(h, r)| r * h.abs())
            .sum();
        let ineq: f64 = self
            .sigma
            .iter()
            .map(|&(j, s)| s * lin.inequality[j].max(0.0))
            .sum();
        eq + ineq
    }

    /// The merit change the linear model predicts for the step:
    /// `∇fᵀd + Σρ(|h + ∂h d| − |h|) + Σσ((g + ∂g d)⁺ − g⁺)`.
    fn predicted_change(&self, gradient: &DVector<f64>, lin: &Linearised, step: &Step) -> f64 {
        let h_new = &lin.equality + &lin.equality_jacobian * &step.d;
        let eq: f64 = (0..h_new.len())
            .map(|k| self.rho[k] * (h_new[k].abs() - lin.equality[k].abs()))
            .sum();
        let ineq: f64 = self
            .sigma
            .iter()
            .map(|&(j, s)| s * (step.reached[j].max(0.0) - lin.inequality[j].max(0.0)))
            .sum();
        gradient.dot(&step.d) + eq + ineq
    }
}

/// `∇f + ∂hᵀλ + ∂gᵀμ` (μ given by its nonzero rows).
fn lagrangian_gradient(
    gradient: &DVector<f64>,
    lin: &Linearised,
    lambda: &DVector<f64>,
    mu: &[(usize, f64)],
) -> DVector<f64> {
    let mut out = gradient + lin.equality_jacobian.tr_mul(lambda);
    for &(j, m) in mu {
        out += lin.inequality_jacobian.row(j).transpose() * m;
    }
    out
}

/// Powell's damped BFGS update of `b` with step `s` and gradient change `y`:
/// stays positive definite whatever the curvature along `s`.
fn damped_bfgs(b: &mut DMatrix<f64>, s: &DVector<f64>, y: &DVector<f64>) {
    let bs = &*b * s;
    let sbs = s.dot(&bs);
    if sbs <= f64::MIN_POSITIVE {
        return;
    }
    let sy = s.dot(y);
    let theta = if sy >= 0.2 * sbs {
        1.0
    } else {
        0.8 * sbs / (sbs - sy)
    };
    let r = y * theta + &bs * (1.0 - theta);
    let sr = s.dot(&r);
    if sr <= f64::MIN_POSITIVE {
        return;
    }
    *b += &r * r.transpose() / sr - &bs * bs.transpose() / sbs;
}

/// Minimises the problem from `start` (clamped into the bounds).
pub fn minimize<P: Problem>(problem: &P, start: &[f64], settings: &Settings) -> Outcome {
    let n = problem.dimension();
    let bounds = problem.bounds();
    let mut x: Vec<f64> = start
        .iter()
        .zip(bounds.0.iter().zip(&bounds.1))
        .map(|(&v, (&lo, &hi))| v.clamp(lo, hi))
        .collect();
    let mut lin = problem.linearise(&x);
    let mut evaluations = 1;
    let (mut f, mut gradient) = problem.objective(&x);
    let mut hessian = DMatrix::identity(n, n);
    let mut penalties = Penalties::new(lin.equality.len());
    let mut iterations = 0;
    let mut violation = lin.violation();
    let mut progress = InfeasibilityProgress::new(violation);
    let ending = loop {
        if evaluations >= settings.max_evaluations {
            break Ending::EvaluationLimit;
        }
        if progress.stalled(violation, settings) {
            break Ending::InfeasibleStall;
        }
        iterations += 1;
        let Ok(step) = qp_step(&hessian, &gradient, &lin, &x, &bounds) else {
            break Ending::QpFailed;
        };
        let (d, lambda, mu) = (&step.d, &step.lambda, &step.mu);
        let x_scale = x.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let feasible = violation <= settings.feasibility_tolerance;
        if feasible && d.amax() <= settings.step_tolerance * x_scale {
            break Ending::StepConverged;
        }
        penalties.update(&step);
        let merit = f + penalties.of(&lin);
        let predicted = penalties.predicted_change(&gradient, &lin, &step).min(0.0);
        if feasible && -predicted <= settings.objective_tolerance * f.abs().max(1.0) {
            break Ending::ObjectiveConverged;
        }
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..=BACKTRACKS {
            let trial: Vec<f64> = x.iter().zip(d.iter()).map(|(v, s)| v + alpha * s).collect();
            let trial_lin = problem.linearise(&trial);
            evaluations += 1;
            let (trial_f, trial_gradient) = problem.objective(&trial);
            let trial_merit = trial_f + penalties.of(&trial_lin);
            if trial_merit.is_finite() && trial_merit <= merit + ARMIJO * alpha * predicted {
                accepted = Some((trial, trial_lin, trial_f, trial_gradient));
                break;
            }
            if evaluations >= settings.max_evaluations {
                break;
            }
            // Minimiser of the quadratic through the merit, its predicted slope
            // and the trial, kept within [0.1, 0.5] of the step.
            let curvature = trial_merit - merit - alpha * predicted;
            let shrink = if curvature > 0.0 && trial_merit.is_finite() {
                (-predicted * alpha / (2.0 * curvature)).clamp(0.1, 0.5)
            } else {
                0.1
            };
            alpha *= shrink;
        }
        let Some((x_new, lin_new, f_new, gradient_new)) = accepted else {
            break if evaluations >= settings.max_evaluations {
                Ending::EvaluationLimit
            } else {
                Ending::LineSearchFailed
            };
        };
        let s = DVector::from_iterator(n, x_new.iter().zip(&x).map(|(a, b)| a - b));
        let y = lagrangian_gradient(&gradient_new, &lin_new, lambda, mu)
            - lagrangian_gradient(&gradient, &lin, lambda, mu);
        damped_bfgs(&mut hessian, &s, &y);
        let change = (f_new - f).abs();
        x = x_new;
        lin = lin_new;
        f = f_new;
        gradient = gradient_new;
        violation = lin.violation();
        let feasible = violation <= settings.feasibility_tolerance;
        if feasible
            && change <= settings.objective_tolerance * f.abs().max(1.0)
            && s.amax() <= 1e3 * settings.step_tolerance * x_scale
        {
            break Ending::ObjectiveConverged;
        }
    };
    Outcome {
        violation,
        x,
        objective: f,
        evaluations,
        iterations,
        ending,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hock & Schittkowski problem 71: `x1 x4 (x1 + x2 + x3) + x3` with
    /// `x1 x2 x3 x4 ≥ 25`, `Σ x_i² = 40`, `1 ≤ x ≤ 5`; optimum 17.0140173 at
    /// (1, 4.7429994, 3.8211503, 1.3794082).
    struct Hs071;

    impl Problem for Hs071 {
        fn dimension(&self) -> usize {
            4
        }
        fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
            (vec![1.0; 4], vec![5.0; 4])
        }
        fn objective(&self, x: &[f64]) -> (f64, DVector<f64>) {
            let f = x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
            let g = DVector::from_vec(vec![
                x[3] * (2.0 * x[0] + x[1] + x[2]),
                x[0] * x[3],
                x[0] * x[3] + 1.0,
                x[0] * (x[0] + x[1] + x[2]),
            ]);
            (f, g)
        }
        fn linearise(&self, x: &[f64]) -> Linearised {
            let product = x[0] * x[1] * x[2] * x[3];
            Linearised {
                equality: DVector::from_element(1, x.iter().map(|v| v * v).sum::<f64>() - 40.0),
                inequality: DVector::from_element(1, 25.0 - product),
                equality_jacobian: DMatrix::from_row_slice(
                    1,
                    4,
                    &[2.0 * x[0], 2.0 * x[1], 2.0 * x[2], 2.0 * x[3]],
                ),
                inequality_jacobian: DMatrix::from_row_slice(
                    1,
                    4,
                    &[
                        -x[1] * x[2] * x[3],
                        -x[0] * x[2] * x[3],
                        -x[0] * x[1] * x[3],
                        -x[0] * x[1] * x[2],
                    ],
                ),
            }
        }
    }

    #[test]
    fn a_nan_constraint_value_is_an_infinite_violation() {
        let mut lin = Hs071.linearise(&[1.0, 5.0, 5.0, 1.0]);
        assert!(lin.violation().is_finite());
        lin.inequality[0] = f64::NAN;
        assert_eq!(lin.violation(), f64::INFINITY);
    }

    #[test]
    fn solves_hock_schittkowski_71_from_its_standard_start() {
        let settings = Settings {
            feasibility_tolerance: 1e-12,
            step_tolerance: 1e-12,
            objective_tolerance: 1e-15,
            max_evaluations: 200,
            stall_violation: 1e-3,
        };
        let out = minimize(&Hs071, &[1.0, 5.0, 5.0, 1.0], &settings);
        assert!(
            matches!(
                out.ending,
                Ending::StepConverged | Ending::ObjectiveConverged
            ),
            "{out:?}"
        );
        assert!((out.objective - 17.014_017_3).abs() < 1e-6, "{out:?}");
        let expected = [1.0, 4.742_999_4, 3.821_150_3, 1.379_408_2];
        for (x, e) in out.x.iter().zip(expected) {
            assert!((x - e).abs() < 1e-6, "{out:?}");
        }
        assert!(out.violation <= 1e-12);
    }
}
