//! The ℓ1 merit function of the line search and its penalty weights.

use super::step::Step;
use super::Linearised;
use nalgebra::DVector;

/// Powell's penalty weights of the ℓ1 merit function `f + Σρ|h| + Σσg⁺`: ρ
/// for each equality, σ for the inequality rows that have been active (zero for
/// all others, most of them).
pub(super) struct Penalties {
    rho: DVector<f64>,
    /// `(row, σ)`, in row order.
    sigma: Vec<(usize, f64)>,
}

impl Penalties {
    pub(super) fn new(equalities: usize) -> Self {
        Self {
            rho: DVector::zeros(equalities),
            sigma: Vec::new(),
        }
    }

    /// `w ← max(|m|, (w + |m|)/2)` for each weight and its multiplier `m`.
    pub(super) fn update(&mut self, step: &Step) {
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
    pub(super) fn of(&self, lin: &Linearised) -> f64 {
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
    pub(super) fn predicted_change(
        &self,
        gradient: &DVector<f64>,
        lin: &Linearised,
        step: &Step,
    ) -> f64 {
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
