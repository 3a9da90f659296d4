//! The bed's elastic push on the held foot as the leg starts to pull it up
//! (beyond the thesis, whose ground lets go at once). At the stance's end the
//! grains hold the resting foot with `F_h = u + m_f g`, compressed elastically
//! by `c_u F_h` (`c_u`: the unloading compliance `1 / k_u` that `granhop
//! calibrate` measures as the load comes off). As the foot rises from rest
//! with constant acceleration `a_f` the bed gives that back,
//! `F_r = F_h − rise / c_u = F_h (1 − t²/t_c²)`, and lets go at
//! `t_c = √(2 c_u F_h / a_f)`. Closed forms of its impulse and of its
//! integral, for the planner's lift-off and the calibration's fit.

/// The bed's push on a held foot accelerated up out of its rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Rebound {
    /// `F_h`, the grains' force on the foot at rest, N (≤ 0: none).
    pub held_force_n: f64,
    /// `c_u = 1 / k_u`, m per N (0: a rigid bed that lets go at once).
    pub compliance_m_per_n: f64,
    /// Foot acceleration `a_f`, m/s² (> 0).
    pub accel_mps2: f64,
}

impl Rebound {
    /// When the bed lets go of the foot, s from the start of the pull (0 for a
    /// rigid bed or no held force; never, for a foot not accelerated up).
    pub fn release_time_s(&self) -> f64 {
        if self.held_force_n <= 0.0 || self.compliance_m_per_n <= 0.0 {
            0.0
        } else if self.accel_mps2 > 0.0 {
            (2.0 * self.compliance_m_per_n * self.held_force_n / self.accel_mps2).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// `t` within the push, and `1/t_c²` (0 without a push).
    fn within(&self, t: f64) -> (f64, f64) {
        let t_c = self.release_time_s();
        if t_c > 0.0 {
            (t.max(0.0).min(t_c), 1.0 / (t_c * t_c))
        } else {
            (0.0, 0.0)
        }
    }

    /// `j(t) = ∫₀ᵗ F_r`, N·s.
    pub fn impulse_n_s(&self, t: f64) -> f64 {
        let (s, inv) = self.within(t);
        self.held_force_n.max(0.0) * (s - inv * s.powi(3) / 3.0)
    }

    /// `J(t) = ∫₀ᵗ j`, N·s².
    pub fn impulse_integral_n_s2(&self, t: f64) -> f64 {
        let (s, inv) = self.within(t);
        let inside = self.held_force_n.max(0.0) * (s * s / 2.0 - inv * s.powi(4) / 12.0);
        inside + self.impulse_n_s(s) * (t - s).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The push at `t`, N: `F_h (1 − t²/t_c²)` while the bed touches the foot.
    fn force_n(r: &Rebound, t: f64) -> f64 {
        let t_c = r.release_time_s();
        if t_c > 0.0 && (0.0..t_c).contains(&t) {
            r.held_force_n * (1.0 - t * t / (t_c * t_c))
        } else {
            0.0
        }
    }

    #[test]
    fn closed_forms_match_quadrature() {
        let rebound = Rebound {
            held_force_n: 27.6,
            compliance_m_per_n: 5e-6,
            accel_mps2: 110.0,
        };
        let t_c = rebound.release_time_s();
        assert!((0.5 * 110.0 * t_c * t_c - 5e-6 * 27.6).abs() < 1e-15);
        let t_end = 1.5 * t_c;
        let n = 200_000;
        let h = t_end / n as f64;
        let (mut j, mut big_j) = (0.0, 0.0);
        for k in 0..n {
            let t = (k as f64 + 0.5) * h;
            let f = force_n(&rebound, t);
            j += f * h;
            big_j += rebound.impulse_n_s(t) * h;
        }
        let close = |a: f64, b: f64| (a - b).abs() < 1e-6 * b.abs();
        assert!(close(j, rebound.impulse_n_s(t_end)), "{j}");
        assert!(
            close(big_j, rebound.impulse_integral_n_s2(t_end)),
            "{big_j}"
        );
        assert_eq!(force_n(&rebound, t_end), 0.0);
    }

    #[test]
    fn a_rigid_bed_or_no_load_pushes_nothing() {
        for (force, compliance) in [(27.6, 0.0), (0.0, 5e-6), (-3.0, 5e-6)] {
            let r = Rebound {
                held_force_n: force,
                compliance_m_per_n: compliance,
                accel_mps2: 110.0,
            };
            assert_eq!(r.release_time_s(), 0.0);
            assert_eq!(r.impulse_n_s(0.01), 0.0);
            assert_eq!(r.impulse_integral_n_s2(0.01), 0.0);
            assert_eq!(force_n(&r, 0.0), 0.0);
        }
    }
}
