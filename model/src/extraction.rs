//! The grains' drag on a foot pulled up through them: `F_e = k_e · depth`
//! below the surface it touched (the extraction resistance, fitted from a DEM
//! extraction by `granhop calibrate`), for a foot that rises from rest at
//! depth `δ` with constant acceleration `a_f`: its depth is `δ − a_f t²/2`
//! until it leaves the bed at `t_x = √(2δ/a_f)`. Closed forms of the drag's
//! impulse and of its integrals, shared by the planner's lift-off and the
//! controller's feedforward.

/// The drag on a foot accelerated out of the bed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractionDrag {
    /// `k_e`, N per m of depth (0: no drag, the thesis's unidirectional ground).
    pub stiffness_n_per_m: f64,
    /// Depth `δ` of the foot at rest when the pull starts, m (≥ 0).
    pub depth_m: f64,
    /// Foot acceleration `a_f`, m/s² (> 0).
    pub accel_mps2: f64,
}

impl ExtractionDrag {
    /// When the foot leaves the bed, s from the start of the pull.
    /// (0 without drag or depth; never, for a foot not accelerated up).
    pub fn exit_time_s(&self) -> f64 {
        if self.stiffness_n_per_m == 0.0 || self.depth_m <= 0.0 {
            0.0
        } else if self.accel_mps2 > 0.0 {
            (2.0 * self.depth_m / self.accel_mps2).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// `t` within the stretch the foot is in the bed.
    fn in_bed(&self, t: f64) -> f64 {
        t.max(0.0).min(self.exit_time_s())
    }

    /// The drag force at `t`, N (≥ 0, pulling the foot down).
    pub fn force_n(&self, t: f64) -> f64 {
        if self.stiffness_n_per_m == 0.0 {
            return 0.0;
        }
        let depth = self.depth_m - 0.5 * self.accel_mps2 * t * t;
        self.stiffness_n_per_m * depth.max(0.0)
    }

    /// `w(t) = ∫₀ᵗ F_e`, N·s.
    pub fn impulse_n_s(&self, t: f64) -> f64 {
        let s = self.in_bed(t);
        self.stiffness_n_per_m * (self.depth_m * s - self.accel_mps2 * s.powi(3) / 6.0)
    }

    /// `W(t) = ∫₀ᵗ w`, N·s².
    pub fn impulse_integral_n_s2(&self, t: f64) -> f64 {
        let s = self.in_bed(t);
        let inside = self.stiffness_n_per_m
            * (self.depth_m * s * s / 2.0 - self.accel_mps2 * s.powi(4) / 24.0);
        inside + self.impulse_n_s(s) * (t - s).max(0.0)
    }

    /// `∫₀ᵗ F_e²`, N²·s.
    pub fn square_integral_n2_s(&self, t: f64) -> f64 {
        let s = self.in_bed(t);
        let (d, a) = (self.depth_m, self.accel_mps2);
        self.stiffness_n_per_m.powi(2)
            * (d * d * s - d * a * s.powi(3) / 3.0 + a * a * s.powi(5) / 20.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_forms_match_quadrature() {
        let drag = ExtractionDrag {
            stiffness_n_per_m: 400.0,
            depth_m: 0.06,
            accel_mps2: 40.0,
        };
        let t_end = 1.5 * drag.exit_time_s();
        let n = 200_000;
        let h = t_end / n as f64;
        let (mut w, mut big_w, mut sq) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let t = (k as f64 + 0.5) * h;
            let f = drag.force_n(t);
            w += f * h;
            sq += f * f * h;
            big_w += drag.impulse_n_s(t) * h;
        }
        assert!((w - drag.impulse_n_s(t_end)).abs() < 1e-6 * w, "{w}");
        assert!(
            (sq - drag.square_integral_n2_s(t_end)).abs() < 1e-6 * sq,
            "{sq}"
        );
        let exact = drag.impulse_integral_n_s2(t_end);
        assert!((big_w - exact).abs() < 1e-6 * exact, "{big_w} vs {exact}");
        assert_eq!(drag.force_n(t_end), 0.0);
    }
}
