//! How the step reads the spheres' radii and masses: each sphere's own, or,
//! where every sphere has one radius and one mass (the thesis's beds), those
//! two numbers once. The step is compiled for each, so with one size the
//! pair loop reads no sizes and the law and the move work out once what
//! depends on them alone; the results are bitwise the same either way.

use super::span::Spheres;
use super::Particles;

/// Where the step finds a sphere's radius and mass.
pub(super) trait Sizes: Copy + Send + Sync {
    /// The one radius and mass of every sphere, if they are known to have one.
    fn one(self) -> Option<OneSize>;

    /// Sphere `i`'s radius among `spheres`, m.
    #[inline(always)]
    fn radius(self, spheres: &impl Spheres, i: usize) -> f64 {
        self.one()
            .map_or_else(|| spheres.radius(i), |one| one.radius)
    }

    /// Sphere `i`'s mass among `spheres`, kg.
    #[inline(always)]
    fn mass(self, spheres: &impl Spheres, i: usize) -> f64 {
        self.one().map_or_else(|| spheres.mass(i), |one| one.mass)
    }
}

/// Each sphere's radius and mass, read from the spheres.
#[derive(Clone, Copy, Debug)]
pub(super) struct EachOwn;

impl Sizes for EachOwn {
    #[inline(always)]
    fn one(self) -> Option<OneSize> {
        None
    }
}

/// The radius and mass every sphere has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct OneSize {
    /// The radius, m.
    pub radius: f64,
    /// The mass, kg.
    pub mass: f64,
}

impl OneSize {
    /// The one radius and mass of `p`'s spheres, if there are spheres and
    /// all of them have the same (to the bit).
    pub(super) fn of(p: &Particles) -> Option<Self> {
        let (&radius, &mass) = (p.radius.first()?, p.mass.first()?);
        let same =
            |values: &[f64], first: f64| values.iter().all(|x| x.to_bits() == first.to_bits());
        (same(&p.radius, radius) && same(&p.mass, mass)).then_some(Self { radius, mass })
    }
}

impl Sizes for OneSize {
    #[inline(always)]
    fn one(self) -> Option<OneSize> {
        Some(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn spheres_have_one_size_only_if_every_radius_and_mass_is_the_same() {
        let mut p = Particles::default();
        assert_eq!(OneSize::of(&p), None, "no spheres");
        for k in 0..3 {
            p.push(Vector3::new(k as f64, 0.0, 0.0), 1e-3, 2500.0);
        }
        let one = OneSize::of(&p).expect("three equal spheres");
        assert_eq!((one.radius, one.mass), (1e-3, p.mass[2]));
        let mut other_mass = p.clone();
        other_mass.mass[1] *= 1.0 + f64::EPSILON;
        assert_eq!(OneSize::of(&other_mass), None, "a mass a bit off");
        p.radius[2] = 1.1e-3;
        assert_eq!(OneSize::of(&p), None, "another radius");
    }
}
