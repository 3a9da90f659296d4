//! Intruders: oriented boxes (the plate, the foot) that the spheres push on.
//! A kinematic one moves at a set velocity at fixed orientation (the thesis's
//! plate); a dynamic one moves along z only under the grains' force, gravity and
//! an external force (the monopod's foot, later).

use nalgebra::{Matrix3, Vector3};

/// How an intruder moves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At this velocity, m/s, whatever the grains do.
    Kinematic {
        /// Velocity, m/s.
        velocity: Vector3<f64>,
    },
    /// Along z only: `m z̈ = F_z(grains) + external − m g`.
    DynamicZ {
        /// Mass, kg.
        mass_kg: f64,
        /// Velocity along z, m/s.
        velocity_z: f64,
        /// External force along z for the next step, N.
        external_z_n: f64,
    },
}

/// An oriented box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intruder {
    /// Centre, m.
    pub center: Vector3<f64>,
    /// Orientation: columns are the box's axes in the world frame.
    pub rotation: Matrix3<f64>,
    /// Half the edge lengths along the box's axes, m.
    pub half_extents: Vector3<f64>,
    /// How it moves.
    pub motion: Motion,
    /// Force of the grains on it over the last step, N.
    pub force: Vector3<f64>,
    /// Torque of the grains on it about its centre over the last step, N·m.
    pub torque: Vector3<f64>,
    /// The mass its contacts pair a sphere with in the law's effective mass,
    /// `m M / (m + M)` (Chrono::Gpu pairs a sphere with a mesh's mass), kg;
    /// `None`: the sphere's own `m`, as on a wall.
    pub contact_mass_kg: Option<f64>,
}

/// Where a sphere touches a box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxContact {
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// Unit normal from the box to the sphere centre.
    pub normal: Vector3<f64>,
    /// Contact point on the box surface, m.
    pub point: Vector3<f64>,
}

impl Intruder {
    /// An axis-aligned box at rest.
    pub fn axis_aligned(center: Vector3<f64>, size: Vector3<f64>, motion: Motion) -> Self {
        Self {
            center,
            rotation: Matrix3::identity(),
            half_extents: size / 2.0,
            motion,
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            contact_mass_kg: None,
        }
    }

    /// The velocity of the box's points (no rotation: orientation is fixed).
    pub fn velocity(&self) -> Vector3<f64> {
        match self.motion {
            Motion::Kinematic { velocity } => velocity,
            Motion::DynamicZ { velocity_z, .. } => Vector3::new(0.0, 0.0, velocity_z),
        }
    }

    /// Height of the box's lowest point, m.
    pub fn lowest_z(&self) -> f64 {
        self.center.z
            - (0..3)
                .map(|k| self.rotation[(2, k)].abs() * self.half_extents[k])
                .sum::<f64>()
    }

    /// The contact of a sphere at `x` with radius `r`, if they overlap.
    pub fn contact(&self, x: &Vector3<f64>, r: f64) -> Option<BoxContact> {
        self.contact_within(x, r, self.circumradius())
    }

    /// The radius of the box's circumscribed sphere, m.
    pub fn circumradius(&self) -> f64 {
        self.half_extents.norm()
    }

    /// [`Intruder::contact`], given the box's [`Intruder::circumradius`]
    /// (worked out once for many spheres). Inlined: most spheres are beyond
    /// it, and a call for each cost more than the test.
    #[inline(always)]
    pub fn contact_within(
        &self,
        x: &Vector3<f64>,
        r: f64,
        circumradius: f64,
    ) -> Option<BoxContact> {
        // Beyond the box's circumscribed sphere: no contact (most spheres).
        let offset = x - self.center;
        let reach = r + circumradius;
        if offset.norm_squared() > reach * reach {
            return None;
        }
        self.contact_inside(offset, r)
    }

    /// The contact of a sphere within reach of the box's circumscribed
    /// sphere, at `offset` from the centre.
    fn contact_inside(&self, offset: Vector3<f64>, r: f64) -> Option<BoxContact> {
        let h = self.half_extents;
        let local = self.rotation.transpose() * offset;
        let closest = Vector3::new(
            local.x.clamp(-h.x, h.x),
            local.y.clamp(-h.y, h.y),
            local.z.clamp(-h.z, h.z),
        );
        let outside = local - closest;
        let distance = outside.norm();
        let (normal_local, depth_to_surface, surface) = if distance > 0.0 {
            (outside / distance, distance, closest)
        } else {
            // Centre inside the box: push out through the nearest face.
            let gaps = h - local.abs();
            let axis = gaps.imin();
            let mut n = Vector3::zeros();
            n[axis] = local[axis].signum();
            let mut s = local;
            s[axis] = h[axis] * n[axis];
            (n, -gaps[axis], s)
        };
        let overlap = r - depth_to_surface;
        (overlap > 0.0).then(|| BoxContact {
            overlap,
            normal: self.rotation * normal_local,
            point: self.center + self.rotation * surface,
        })
    }

    /// Moves the box over `dt` after the grains' force has been summed.
    pub fn advance(&mut self, gravity: Vector3<f64>, dt: f64) {
        match &mut self.motion {
            Motion::Kinematic { velocity } => self.center += *velocity * dt,
            Motion::DynamicZ {
                mass_kg,
                velocity_z,
                external_z_n,
            } => {
                *velocity_z += (self.force.z + *external_z_n) / *mass_kg * dt + gravity.z * dt;
                self.center.z += *velocity_z * dt;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contacts_with_faces_edges_and_from_inside() {
        let plate = Intruder::axis_aligned(
            Vector3::zeros(),
            Vector3::new(0.04, 0.02, 0.01),
            Motion::Kinematic {
                velocity: Vector3::zeros(),
            },
        );
        // Below the bottom face.
        let c = plate
            .contact(&Vector3::new(0.01, 0.0, -0.007), 0.003)
            .expect("touching");
        assert!((c.overlap - 0.001).abs() < 1e-12);
        assert!((c.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        // Off an edge: the normal points from the edge to the centre.
        let c = plate
            .contact(&Vector3::new(0.022, 0.0, -0.007), 0.003)
            .expect("touching");
        assert!((c.normal.norm() - 1.0).abs() < 1e-12 && c.normal.x > 0.0 && c.normal.z < 0.0);
        // Far away.
        assert!(plate
            .contact(&Vector3::new(0.0, 0.0, -0.02), 0.003)
            .is_none());
        // Centre inside, nearest to the bottom face.
        let c = plate
            .contact(&Vector3::new(0.0, 0.0, -0.004), 0.003)
            .expect("inside");
        assert!((c.normal - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
        assert!((c.overlap - 0.004).abs() < 1e-12);
    }
}
