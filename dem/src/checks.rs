//! Checks that keep a DEM run honest: a scene is refused before it starts if
//! spheres overlap, sit outside the walls, have a bad radius, or an intruder
//! starts inside the bed; a run is stopped, naming the step and the sphere, as
//! soon as a sphere's state is not finite or it has passed through a wall.
//! Spheres are named by their original ids (`DemWorld::original_ids`).

use super::world::{DemWorld, Fault, StageTimes};

/// Overlap allowed between spheres, or a sphere and a wall, at the start, as a
/// fraction of the smaller diameter (settled beds overlap by about 0.2 %).
pub const INITIAL_OVERLAP_FRACTION: f64 = 0.01;

/// A scene that must not run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// A radius or mass that is not a finite positive number, or a non-finite state.
    #[error("sphere {sphere}: {what}")]
    BadSphere {
        /// Original id of the sphere.
        sphere: usize,
        /// What is wrong.
        what: String,
    },
    /// Two spheres overlap by more than [`INITIAL_OVERLAP_FRACTION`] of a diameter.
    #[error("spheres {first} and {second} overlap by {overlap_m:e} m at the start")]
    Overlapping {
        /// One sphere.
        first: usize,
        /// The other.
        second: usize,
        /// Their overlap, m.
        overlap_m: f64,
    },
    /// A sphere outside (or deep in) a wall.
    #[error("sphere {sphere} is outside wall {wall} (its centre is {distance_m:e} m from the plane, radius {radius_m:e} m)")]
    OutsideWall {
        /// The sphere.
        sphere: usize,
        /// The wall's index.
        wall: usize,
        /// Signed distance of the centre from the plane, m.
        distance_m: f64,
        /// The sphere's radius, m.
        radius_m: f64,
    },
    /// An intruder that starts in contact with the bed.
    #[error(
        "intruder {intruder} starts inside the bed: it overlaps sphere {sphere} by {overlap_m:e} m"
    )]
    IntruderInBed {
        /// The intruder's index.
        intruder: usize,
        /// A sphere it overlaps.
        sphere: usize,
        /// The overlap, m.
        overlap_m: f64,
    },
}

/// A run that went wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StepFault {
    /// A sphere's position or velocity is not finite.
    #[error("step {step}: sphere {sphere} has a non-finite state (position {position:?})")]
    NonFinite {
        /// The step that produced it.
        step: u64,
        /// The sphere.
        sphere: usize,
        /// Its position.
        position: [f64; 3],
    },
    /// A sphere passed through a wall.
    #[error("step {step}: sphere {sphere} escaped through wall {wall}")]
    Escaped {
        /// The step that produced it.
        step: u64,
        /// The sphere.
        sphere: usize,
        /// The wall.
        wall: usize,
    },
}

impl DemWorld {
    /// Refuses a scene that must not run (see [`SceneError`]); spheres are
    /// named by their original ids ([`DemWorld::original_ids`]).
    pub fn check_scene(&self) -> Result<(), SceneError> {
        let p = &self.particles;
        let id = |i: usize| self.original_ids()[i];
        for i in 0..p.len() {
            let bad = |what: String| {
                Err(SceneError::BadSphere {
                    sphere: id(i),
                    what,
                })
            };
            if !(p.radius[i].is_finite() && p.radius[i] > 0.0) {
                return bad(format!(
                    "radius {} m must be a finite number > 0",
                    p.radius[i]
                ));
            }
            if !(p.mass[i].is_finite() && p.mass[i] > 0.0) {
                return bad(format!("mass {} kg must be a finite number > 0", p.mass[i]));
            }
            let state = [p.position[i], p.velocity[i], p.angular_velocity[i]];
            if state.iter().any(|v| v.iter().any(|c| !c.is_finite())) {
                return bad("non-finite position or velocity".into());
            }
        }
        for i in 0..p.len() {
            for (w, wall) in self.walls.iter().enumerate() {
                let distance_m = (p.position[i] - wall.point).dot(&wall.normal);
                let radius_m = p.radius[i];
                if distance_m < radius_m * (1.0 - 2.0 * INITIAL_OVERLAP_FRACTION) {
                    return Err(SceneError::OutsideWall {
                        sphere: id(i),
                        wall: w,
                        distance_m,
                        radius_m,
                    });
                }
            }
            for j in self.neighbour_row(i).iter().map(|&j| j as usize) {
                let overlap_m = p.radius[i] + p.radius[j] - (p.position[i] - p.position[j]).norm();
                let allowed = INITIAL_OVERLAP_FRACTION * 2.0 * p.radius[i].min(p.radius[j]);
                if overlap_m > allowed {
                    return Err(SceneError::Overlapping {
                        first: id(i).min(id(j)),
                        second: id(i).max(id(j)),
                        overlap_m,
                    });
                }
            }
        }
        self.check_intruders()
    }

    /// Refuses intruders that start in contact with a sphere (the part of
    /// [`DemWorld::check_scene`] that applies to a settled bed, whose spheres
    /// overlap by their weight).
    pub fn check_intruders(&self) -> Result<(), SceneError> {
        let p = &self.particles;
        let id = |i: usize| self.original_ids()[i];
        for i in 0..p.len() {
            for (k, body) in self.intruders.iter().enumerate() {
                if let Some(c) = body.contact(&p.position[i], p.radius[i]) {
                    return Err(SceneError::IntruderInBed {
                        intruder: k,
                        sphere: id(i),
                        overlap_m: c.overlap,
                    });
                }
            }
        }
        Ok(())
    }

    /// [`DemWorld::step`], then stops the run if a sphere's state is not finite
    /// or a sphere has passed through a wall (naming it by its original id).
    pub fn try_step(&mut self) -> Result<(), StepFault> {
        self.step();
        self.step_fault()
    }

    /// [`DemWorld::try_step`], its stages' wall times added to `times`.
    pub fn try_step_timed(&mut self, times: &mut StageTimes) -> Result<(), StepFault> {
        self.step_timed(times);
        self.step_fault()
    }

    /// The fault the last step found, if any.
    fn step_fault(&self) -> Result<(), StepFault> {
        let step = self.steps_taken();
        // The step's move found the lowest-indexed faulty sphere, whatever the thread count.
        let fault = self.first_fault().map(|(i, fault)| {
            let sphere = self.original_ids()[i];
            match fault {
                Fault::NonFinite => {
                    let x = self.particles.position[i];
                    StepFault::NonFinite {
                        step,
                        sphere,
                        position: [x.x, x.y, x.z],
                    }
                }
                Fault::Escaped(wall) => StepFault::Escaped { step, sphere, wall },
            }
        });
        fault.map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intruder::{Intruder, Motion};
    use crate::law::ContactLaw;
    use crate::world::{Particles, Wall};
    use nalgebra::Vector3;

    const R: f64 = 3e-3;

    fn world(positions: &[[f64; 3]]) -> DemWorld {
        let mut p = Particles::default();
        for x in positions {
            p.push(Vector3::from(*x), R, 2600.0);
        }
        let law = ContactLaw::BENCH_KIT;
        let floor = Wall {
            point: Vector3::zeros(),
            normal: Vector3::z(),
        };
        DemWorld::new(
            p,
            vec![floor],
            law,
            Vector3::new(0.0, 0.0, -9.81),
            5e-5,
            1.2e-3,
        )
    }

    #[test]
    fn a_clean_scene_passes_and_bad_ones_are_named() {
        assert_eq!(
            world(&[[0.0, 0.0, R], [0.01, 0.0, R]]).check_scene(),
            Ok(())
        );
        let overlap = world(&[[0.0, 0.0, R], [0.005, 0.0, R]]).check_scene();
        assert!(
            matches!(
                overlap,
                Err(SceneError::Overlapping {
                    first: 0,
                    second: 1,
                    ..
                })
            ),
            "{overlap:?}"
        );
        let below = world(&[[0.0, 0.0, R], [0.02, 0.0, -0.01]]).check_scene();
        assert!(
            matches!(
                below,
                Err(SceneError::OutsideWall {
                    sphere: 1,
                    wall: 0,
                    ..
                })
            ),
            "{below:?}"
        );
        let mut negative = world(&[[0.0, 0.0, R]]);
        negative.particles.radius[0] = -R;
        let err = negative.check_scene().expect_err("refused").to_string();
        assert!(
            err.contains("sphere 0") && err.contains("radius -0.003"),
            "{err}"
        );
        let plate = Intruder::axis_aligned(
            Vector3::new(0.0, 0.0, R + 0.002),
            Vector3::new(0.02, 0.02, 0.005),
            Motion::Kinematic {
                velocity: Vector3::zeros(),
            },
        );
        let inside = world(&[[0.0, 0.0, R]])
            .with_intruders(vec![plate])
            .check_scene();
        assert!(
            matches!(
                inside,
                Err(SceneError::IntruderInBed {
                    intruder: 0,
                    sphere: 0,
                    ..
                })
            ),
            "{inside:?}"
        );
    }

    #[test]
    fn a_non_finite_or_escaped_sphere_stops_the_run_naming_step_and_sphere() {
        let mut w = world(&[[0.0, 0.0, R], [0.01, 0.0, 0.05]]);
        assert_eq!(w.try_step(), Ok(()));
        w.particles.velocity[1].x = f64::NAN;
        let err = w.try_step().expect_err("stopped");
        assert!(
            matches!(
                err,
                StepFault::NonFinite {
                    step: 2,
                    sphere: 1,
                    ..
                }
            ),
            "{err:?}"
        );
        // Through the floor in one step: one on it, and one far above it,
        // which no wall can reach while the list stands.
        for z in [R, 0.05] {
            let mut w = world(&[[0.0, 0.0, z]]);
            w.particles.velocity[0].z = -2.0 * z / w.dt;
            let err = w.try_step().expect_err("stopped");
            assert!(
                matches!(
                    err,
                    StepFault::Escaped {
                        step: 1,
                        sphere: 0,
                        wall: 0
                    }
                ),
                "z = {z}: {err:?}"
            );
        }
    }
}
