//! One contact's force, in the parts a batch of pairs runs in its loops (the
//! geometry; the motion, with the law's coefficients; the force and couple,
//! with the law's force as if the contact sticks, then for those that slide),
//! or whole for a sphere on a wall or intruder, with the law of a form known
//! when the loop is compiled (or picked at run time); and the sums it is
//! added to.

use crate::law::{ContactPair, PreparedLaw};
use nalgebra::Vector3;

/// A force on a sphere and the couple `n × F_t` of its contacts (the torque
/// on a sphere of radius r is `−r n × F_t`, for both spheres of a pair), of
/// one contact or summed.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct ForceCouple {
    /// The force, N.
    pub force: Vector3<f64>,
    /// The couple `n × F_t`, N.
    pub couple: Vector3<f64>,
}

/// Where two spheres meet: the unit normal from the second to the first,
/// their overlap, and whether their force counts (they overlap at a nonzero
/// distance).
pub(super) struct Geometry {
    /// The unit normal.
    pub n: Vector3<f64>,
    /// The overlap, m (negative: apart).
    pub overlap: f64,
    /// Whether the force counts.
    pub counts: bool,
}

/// The geometry of two spheres of radii `ra`, `rb` at `d = x_a − x_b`.
#[inline(always)]
pub(super) fn geometry(d: Vector3<f64>, ra: f64, rb: f64) -> Geometry {
    let touching = ra + rb;
    let squared = d.norm_squared();
    let distance = squared.sqrt();
    let overlap = touching - distance;
    Geometry {
        n: d * (1.0 / distance),
        overlap,
        counts: (squared <= touching * touching) & (overlap > 0.0) & (distance != 0.0),
    }
}

/// The velocity of a sphere's contact point relative to another's, for the
/// normal `n` from the other to it: `v` is its velocity relative to the
/// other's, each of them spinning at `ω` with radius `r`.
#[inline(always)]
pub(super) fn relative_velocity(
    v: Vector3<f64>,
    (wa, ra): (Vector3<f64>, f64),
    (wb, rb): (Vector3<f64>, f64),
    n: Vector3<f64>,
) -> Vector3<f64> {
    // Written so that the pair's two sides would compute exactly negated values.
    let spin = wa.cross(&(n * ra)) + wb.cross(&(n * rb));
    v - spin
}

/// One contact's force; `n` points from the other body to this sphere,
/// `relative` is this sphere's contact-point velocity relative to the other's;
/// the law of form `FORM` (see [`PreparedLaw::force_as`]). Inlined into the
/// loop over the spheres' wall and intruder contacts (a call returned the
/// force through memory).
#[inline(always)]
pub(super) fn contact<const FORM: u8>(
    law: PreparedLaw,
    pair: ContactPair,
    overlap: f64,
    n: Vector3<f64>,
    relative: Vector3<f64>,
    spring: &mut Vector3<f64>,
    dt: f64,
) -> ForceCouple {
    let (approach, slip) = motion(n, relative, spring);
    let f = law.force_as::<FORM>((pair, overlap, approach, slip), spring, dt);
    force_couple(n, f.normal_n, f.tangential_n)
}

/// A contact's approach speed (> 0 when closing) and slip (its relative
/// velocity `relative` in the tangent plane of normal `n`); turns `spring`
/// into that plane.
#[inline(always)]
pub(super) fn motion(
    n: Vector3<f64>,
    relative: Vector3<f64>,
    spring: &mut Vector3<f64>,
) -> (f64, Vector3<f64>) {
    let approach = -relative.dot(&n);
    let slip = relative + n * approach;
    // Keep the spring in the current tangent plane.
    *spring -= n * spring.dot(&n);
    (approach, slip)
}

/// The force and couple of a normal force `normal` along the unit normal
/// `n` and a tangential force `tangential`, N.
#[inline(always)]
pub(super) fn force_couple(n: Vector3<f64>, normal: f64, tangential: Vector3<f64>) -> ForceCouple {
    ForceCouple {
        force: n * normal + tangential,
        couple: n.cross(&tangential),
    }
}
