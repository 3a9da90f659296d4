//! Polynomials in time, `u(t) = Σ c_i t^i`: the planned stance motor force, as the
//! planner builds it and the controller plays it back.

/// A polynomial with coefficients in increasing power, SI (t in s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Polynomial<const N: usize>(pub [f64; N]);

impl<const N: usize> Polynomial<N> {
    /// `u(t)`.
    pub fn value(&self, t: f64) -> f64 {
        self.0.iter().rev().fold(0.0, |acc, c| acc * t + c)
    }

    /// `∫_0^t u dt'`.
    pub fn integral_from_zero(&self, t: f64) -> f64 {
        self.0
            .iter()
            .enumerate()
            .rev()
            .fold(0.0, |acc, (i, c)| acc * t + c / (i + 1) as f64)
            * t
    }

    /// Mean of `u` over `[t0, t1]` (`u(t0)` when the interval is empty): what a
    /// zero-order-hold command must be to deliver the same impulse.
    pub fn mean(&self, t0: f64, t1: f64) -> f64 {
        if t1 > t0 {
            (self.integral_from_zero(t1) - self.integral_from_zero(t0)) / (t1 - t0)
        } else {
            self.value(t0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_integral_and_mean_agree_with_hand_results() {
        let p = Polynomial([1.0, 2.0, 3.0]); // 1 + 2t + 3t²
        assert_eq!(p.value(2.0), 17.0);
        assert!((p.integral_from_zero(2.0) - (2.0 + 4.0 + 8.0)).abs() < 1e-12);
        assert!((p.mean(0.0, 2.0) - 7.0).abs() < 1e-12);
        assert_eq!(p.mean(1.0, 1.0), 6.0);
    }
}
