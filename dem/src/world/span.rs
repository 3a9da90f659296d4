//! The spheres a task of the step works on: a span of consecutive spheres
//! (their state to move, their sizes, their sums of pair forces), and the
//! two spans back to back that the pairs at a boundary between two tasks'
//! runs of slabs reach (one from each task, as each gives it up).

use super::contact::ForceCouple;
use super::prefetch::prefetch;
use nalgebra::Vector3;

/// The spheres `first..first + len`: their state to move, their sizes and
/// their sums of pair forces.
pub(super) struct Span<'a> {
    /// The first sphere.
    pub first: usize,
    /// Their centres, m.
    pub position: &'a mut [Vector3<f64>],
    /// Their velocities, m/s.
    pub velocity: &'a mut [Vector3<f64>],
    /// Their angular velocities, rad/s.
    pub angular_velocity: &'a mut [Vector3<f64>],
    /// Their radii, m.
    pub radius: &'a [f64],
    /// Their masses, kg.
    pub mass: &'a [f64],
    /// Their sums of pair forces.
    pub sums: &'a mut [ForceCouple],
}

impl<'a> Span<'a> {
    /// How many spheres it holds.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// Its spheres `range` (counted from its first), as a span of their own.
    pub fn part(&mut self, range: std::ops::Range<usize>) -> Span<'_> {
        Span {
            first: self.first + range.start,
            position: &mut self.position[range.clone()],
            velocity: &mut self.velocity[range.clone()],
            angular_velocity: &mut self.angular_velocity[range.clone()],
            radius: &self.radius[range.clone()],
            mass: &self.mass[range.clone()],
            sums: &mut self.sums[range],
        }
    }

    /// Cut in two before sphere `sphere` (one of its own, or the one after
    /// its last).
    pub fn split_before(self, sphere: usize) -> (Span<'a>, Span<'a>) {
        let at = sphere - self.first;
        let (position, position_after) = self.position.split_at_mut(at);
        let (velocity, velocity_after) = self.velocity.split_at_mut(at);
        let (angular_velocity, angular_velocity_after) = self.angular_velocity.split_at_mut(at);
        let (radius, radius_after) = self.radius.split_at(at);
        let (mass, mass_after) = self.mass.split_at(at);
        let (sums, sums_after) = self.sums.split_at_mut(at);
        (
            Span {
                first: self.first,
                position,
                velocity,
                angular_velocity,
                radius,
                mass,
                sums,
            },
            Span {
                first: self.first + at,
                position: position_after,
                velocity: velocity_after,
                angular_velocity: angular_velocity_after,
                radius: radius_after,
                mass: mass_after,
                sums: sums_after,
            },
        )
    }
}

/// Spheres that a slab's pairs read and add their forces to, counted from
/// the first: a span, or two back to back.
pub(super) trait Spheres {
    /// The first sphere.
    fn first(&self) -> usize;
    /// Sphere `i`'s centre, m.
    fn position(&self, i: usize) -> Vector3<f64>;
    /// Its velocity, m/s.
    fn velocity(&self, i: usize) -> Vector3<f64>;
    /// Its angular velocity, rad/s.
    fn angular_velocity(&self, i: usize) -> Vector3<f64>;
    /// Its radius, m.
    fn radius(&self, i: usize) -> f64;
    /// Its mass, kg.
    fn mass(&self, i: usize) -> f64;
    /// Its sum of pair forces.
    fn sum_mut(&mut self, i: usize) -> &mut ForceCouple;
    /// Asks for its centre, velocities and sum (what a pair reads and adds
    /// to) to be brought into the cache.
    fn prefetch(&self, i: usize);
}

impl Spheres for Span<'_> {
    #[inline(always)]
    fn first(&self) -> usize {
        self.first
    }
    #[inline(always)]
    fn position(&self, i: usize) -> Vector3<f64> {
        self.position[i]
    }
    #[inline(always)]
    fn velocity(&self, i: usize) -> Vector3<f64> {
        self.velocity[i]
    }
    #[inline(always)]
    fn angular_velocity(&self, i: usize) -> Vector3<f64> {
        self.angular_velocity[i]
    }
    #[inline(always)]
    fn radius(&self, i: usize) -> f64 {
        self.radius[i]
    }
    #[inline(always)]
    fn mass(&self, i: usize) -> f64 {
        self.mass[i]
    }
    #[inline(always)]
    fn sum_mut(&mut self, i: usize) -> &mut ForceCouple {
        &mut self.sums[i]
    }
    #[inline(always)]
    fn prefetch(&self, i: usize) {
        prefetch(&self.position[i]);
        prefetch(&self.velocity[i]);
        prefetch(&self.angular_velocity[i]);
        prefetch(&self.sums[i]);
    }
}

/// Two spans, the second's spheres right after the first's.
pub(super) struct Joined<'a> {
    /// The first span.
    pub lower: Span<'a>,
    /// The second, starting where the first ends.
    pub upper: Span<'a>,
}

impl<'a> Joined<'a> {
    /// `lower` and then `upper`, which must start where `lower` ends.
    pub fn new(lower: Span<'a>, upper: Span<'a>) -> Self {
        assert_eq!(
            lower.first + lower.len(),
            upper.first,
            "joined spans back to back"
        );
        Self { lower, upper }
    }

    /// The span that holds sphere `i` (counted from the first), and its
    /// place there.
    fn at(&self, i: usize) -> (&Span<'a>, usize) {
        match i.checked_sub(self.lower.len()) {
            None => (&self.lower, i),
            Some(k) => (&self.upper, k),
        }
    }
}

impl Spheres for Joined<'_> {
    fn first(&self) -> usize {
        self.lower.first
    }
    fn position(&self, i: usize) -> Vector3<f64> {
        let (span, k) = self.at(i);
        span.position[k]
    }
    fn velocity(&self, i: usize) -> Vector3<f64> {
        let (span, k) = self.at(i);
        span.velocity[k]
    }
    fn angular_velocity(&self, i: usize) -> Vector3<f64> {
        let (span, k) = self.at(i);
        span.angular_velocity[k]
    }
    fn radius(&self, i: usize) -> f64 {
        let (span, k) = self.at(i);
        span.radius[k]
    }
    fn mass(&self, i: usize) -> f64 {
        let (span, k) = self.at(i);
        span.mass[k]
    }
    fn sum_mut(&mut self, i: usize) -> &mut ForceCouple {
        match i.checked_sub(self.lower.len()) {
            None => &mut self.lower.sums[i],
            Some(k) => &mut self.upper.sums[k],
        }
    }
    fn prefetch(&self, i: usize) {
        let (span, k) = self.at(i);
        span.prefetch(k);
    }
}

/// Spheres held for a test: sphere `k` of radius and mass `k`, at rest.
#[cfg(test)]
pub(super) struct TestSpheres {
    position: Vec<Vector3<f64>>,
    velocity: Vec<Vector3<f64>>,
    angular_velocity: Vec<Vector3<f64>>,
    size: Vec<f64>,
    /// Their sums of pair forces.
    pub sums: Vec<ForceCouple>,
}

#[cfg(test)]
impl TestSpheres {
    /// `n` spheres.
    pub fn new(n: usize) -> Self {
        Self {
            position: vec![Vector3::zeros(); n],
            velocity: vec![Vector3::zeros(); n],
            angular_velocity: vec![Vector3::zeros(); n],
            size: (0..n).map(|k| k as f64).collect(),
            sums: vec![ForceCouple::default(); n],
        }
    }

    /// All of them as a span, numbered from `first`.
    pub fn span(&mut self, first: usize) -> Span<'_> {
        Span {
            first,
            position: &mut self.position,
            velocity: &mut self.velocity,
            angular_velocity: &mut self.angular_velocity,
            radius: &self.size,
            mass: &self.size,
            sums: &mut self.sums,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_span_cut_in_two_and_joined_finds_each_sphere_where_the_whole_had_it() {
        let n = 7;
        for at in 0..=n {
            let mut spheres = TestSpheres::new(n);
            let (lower, upper) = spheres.span(10).split_before(10 + at);
            assert_eq!(
                (lower.first, lower.len(), upper.first, upper.len()),
                (10, at, 10 + at, n - at)
            );
            let mut joined = Joined::new(lower, upper);
            assert_eq!(joined.first(), 10);
            for i in 0..n {
                assert_eq!(joined.radius(i), i as f64, "sphere {i}, cut at {at}");
                joined.sum_mut(i).force.x = i as f64;
            }
            assert!(spheres
                .sums
                .iter()
                .enumerate()
                .all(|(i, s)| s.force.x == i as f64));
        }
    }
}
