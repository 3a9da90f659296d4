//! The time-step check: a step must resolve the fastest contact the
//! scene can have (the Hertz collision at its highest expected speed, at least
//! [`STEPS_PER_COLLISION`] steps) and stay below one Rayleigh time.

use super::law::ContactLaw;

/// Fewest steps a collision at the highest expected speed may take.
pub const STEPS_PER_COLLISION: f64 = 5.0;

/// A time step too large for the contact stiffness.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error(
    "dt = {dt_s:e} s is too large for this contact law: the largest safe dt is {largest_safe_s:.3e} s \
     (Rayleigh time {rayleigh_s:.3e} s; Hertz collision {collision_s:.3e} s at {speed_mps:.3} m/s, \
     which must take at least {STEPS_PER_COLLISION} steps)"
)]
pub struct TimeStepError {
    /// The step asked for, s.
    pub dt_s: f64,
    /// The largest step that passes, s.
    pub largest_safe_s: f64,
    /// Rayleigh time, s.
    pub rayleigh_s: f64,
    /// Hertz collision time at the speed, s.
    pub collision_s: f64,
    /// Highest expected impact speed, m/s.
    pub speed_mps: f64,
}

/// Rayleigh time and Hertz collision time (two equal spheres of radius
/// `radius_m`, density `density`, at relative speed `speed_mps`), in s.
pub fn contact_times(law: &ContactLaw, radius_m: f64, density: f64, speed_mps: f64) -> (f64, f64) {
    let mass = 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3) * density;
    let (m_star, r_star) = (mass / 2.0, radius_m / 2.0);
    // Hertz force 4/3 E* √R* δ^(3/2): E* of the law (Chrono's K_n δ √(δ/R) maps to it).
    let (e_star, shear, nu) = match *law {
        ContactLaw::Material {
            youngs_modulus_pa,
            poisson_ratio,
            ..
        } => (
            youngs_modulus_pa / (2.0 * (1.0 - poisson_ratio * poisson_ratio)),
            youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio)),
            poisson_ratio,
        ),
        ContactLaw::Chrono {
            normal_stiffness_n_per_m,
            ..
        } => {
            // K_n δ^(3/2) / √r = 4/3 E* √R* δ^(3/2), r = 2 R* for equal spheres.
            let e_star = 0.75 * normal_stiffness_n_per_m / ((2.0 * r_star).sqrt() * r_star.sqrt());
            // A Poisson ratio of 0.25 stands in for the shear modulus Chrono does not have.
            (e_star, e_star * 2.0 * (1.0 - 0.0625) / 2.5, 0.25)
        }
    };
    let rayleigh =
        std::f64::consts::PI * radius_m * (density / shear).sqrt() / (0.1631 * nu + 0.8766);
    let collision = 2.8683 * (m_star * m_star / (r_star * e_star * e_star * speed_mps)).powf(0.2);
    (rayleigh, collision)
}

/// Refuses `dt_s` if it is too large for `law` with these spheres up to
/// `max_speed_mps`.
pub fn check(
    law: &ContactLaw,
    radius_m: f64,
    density: f64,
    max_speed_mps: f64,
    dt_s: f64,
) -> Result<(), TimeStepError> {
    let (rayleigh_s, collision_s) = contact_times(law, radius_m, density, max_speed_mps);
    let largest_safe_s = rayleigh_s.min(collision_s / STEPS_PER_COLLISION);
    if dt_s.is_finite() && dt_s > 0.0 && dt_s <= largest_safe_s {
        Ok(())
    } else {
        Err(TimeStepError {
            dt_s,
            largest_safe_s,
            rayleigh_s,
            collision_s,
            speed_mps: max_speed_mps,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kit() -> ContactLaw {
        ContactLaw::BENCH_KIT
    }

    #[test]
    fn bench_kit_times_match_its_readme() {
        // The bench kit's figures: T_R = 8.28e-5 s; a 1 m/s collision takes 5
        // steps of 5e-5 s.
        let (rayleigh, collision) = contact_times(&kit(), 3e-3, 2600.0, 1.0);
        assert!((rayleigh - 8.28e-5).abs() < 0.01e-5, "{rayleigh}");
        assert!((collision / 5e-5 - 5.0).abs() < 0.1, "{collision}");
        assert!(check(&kit(), 3e-3, 2600.0, 1.0, 5e-5).is_ok());
    }

    #[test]
    fn too_large_a_step_is_refused_with_the_largest_safe_one() {
        let err = check(&kit(), 3e-3, 2600.0, 4.0, 5e-5)
            .expect_err("4 m/s collisions are too fast for 5e-5 s");
        assert!(err.largest_safe_s < 5e-5);
        assert!(check(&kit(), 3e-3, 2600.0, 4.0, err.largest_safe_s).is_ok());
        assert!(err.to_string().contains("largest safe dt"), "{err}");
        assert!(check(&kit(), 3e-3, 2600.0, 1.0, f64::NAN).is_err());
    }
}
