//! Which spheres a wall can reach before the neighbour list is next rebuilt,
//! so that the rest skip the walls: a sphere moves at most half the skin from
//! where the list was built while the list stands, so one that was then
//! further than its radius plus the skin from every wall's plane touches none
//! of them and cannot be behind one unless it has just moved further than the
//! list allows (which the fault check then looks at in full). Skipping a wall
//! that does not touch adds nothing, so the forces are bitwise those of
//! checking every wall. The margin is twice what a contact needs (half the
//! skin), so rounding never matters; it is scaled by the length of the
//! wall's normal and taken on the radius's magnitude, so that it holds for
//! any wall and sphere the step takes (not only those `check_scene` passes).

use super::Wall;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Spheres per task when the reach is worked out in parallel.
const BLOCK: usize = 4096;

/// For each sphere, whether a wall may reach it while the list stands, and
/// the walls these flags are for.
#[derive(Clone, Debug, Default)]
pub(crate) struct WallReach {
    /// The walls the flags are for.
    walls: Vec<Wall>,
    /// Whether each sphere is within its radius plus the skin of a wall's plane
    /// (where the list was built); empty when not worked out.
    near: Vec<bool>,
}

impl WallReach {
    /// Each sphere's flag, worked out anew if the walls changed or the flags
    /// were cleared: the spheres of radii `radius` as they were at the list's
    /// build (`built_at`), with the list's skin `skin`.
    pub(crate) fn near_wall(
        &mut self,
        walls: &[Wall],
        built_at: &[Vector3<f64>],
        radius: &[f64],
        skin: f64,
    ) -> &[bool] {
        if self.walls != walls || self.near.len() != built_at.len() {
            self.walls = walls.to_vec();
            self.near = built_at
                .par_iter()
                .zip(radius)
                .with_min_len(BLOCK)
                .map(|(x, &r)| reaches(walls, x, r.abs(), skin))
                .collect();
        }
        &self.near
    }

    /// Forgets the flags (the list was rebuilt or replaced, or the spheres
    /// changed from outside).
    pub(crate) fn clear(&mut self) {
        self.near.clear();
    }
}

/// Whether some wall's plane is closer than `r` plus `skin` to `x` (or `x`
/// is behind it), distances measured as the contact measures them (along
/// the wall's normal, as given).
fn reaches(walls: &[Wall], x: &Vector3<f64>, r: f64, skin: f64) -> bool {
    walls
        .iter()
        .any(|wall| (x - wall.point).dot(&wall.normal) < r + skin * wall.normal.norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn floor() -> Wall {
        Wall {
            point: Vector3::zeros(),
            normal: Vector3::z(),
        }
    }

    #[test]
    fn a_sphere_within_its_radius_and_the_skin_of_a_wall_is_near_and_one_beyond_is_not() {
        let mut reach = WallReach::default();
        let built = [
            Vector3::new(0.0, 0.0, 0.0039),
            Vector3::new(0.0, 0.0, 0.0041),
            Vector3::new(0.0, 0.0, -0.01),
        ];
        let flags = reach.near_wall(&[floor()], &built, &[0.003; 3], 0.001);
        assert_eq!(flags, [true, false, true]);
    }

    #[test]
    fn the_flags_are_worked_out_again_when_the_walls_change_or_after_a_clear() {
        let mut reach = WallReach::default();
        let built = [Vector3::new(0.0, 0.0, 0.01)];
        assert_eq!(
            reach.near_wall(&[floor()], &built, &[0.003], 0.001),
            [false]
        );
        let raised = Wall {
            point: Vector3::new(0.0, 0.0, 0.008),
            ..floor()
        };
        assert_eq!(reach.near_wall(&[raised], &built, &[0.003], 0.001), [true]);
        reach.clear();
        let moved = [Vector3::new(0.0, 0.0, 0.02)];
        assert_eq!(reach.near_wall(&[raised], &moved, &[0.003], 0.001), [false]);
    }
}
