//! One contact's force: a pair of spheres' from their relative state, or a
//! sphere's on a wall or intruder, with the law of a form known when the
//! loop is compiled (or picked at run time), and the sums it is added to.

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

/// What the force between two spheres `a` and `b` depends on: `a`'s state
/// relative to `b`'s, and both spheres' sizes.
pub(super) struct PairState {
    /// `x_a − x_b`, m.
    pub d: Vector3<f64>,
    /// `v_a − v_b`, m/s.
    pub v: Vector3<f64>,
    /// `ω_a`, rad/s.
    pub wa: Vector3<f64>,
    /// `ω_b`, rad/s.
    pub wb: Vector3<f64>,
    /// `r_a`, m.
    pub ra: f64,
    /// `r_b`, m.
    pub rb: f64,
    /// `m_a`, kg.
    pub ma: f64,
    /// `m_b`, kg.
    pub mb: f64,
}

/// The force of sphere `b` on sphere `a`, advancing their spring, and whether
/// it counts: they overlap at a nonzero distance (else the spring is cleared
/// and the force is to be ignored), with a law of form `FORM` (see
/// [`PreparedLaw::force_as`]). Without branches, for SIMD lanes.
#[inline(always)]
pub(super) fn pair_force<const FORM: u8>(
    s: &PairState,
    law: PreparedLaw,
    spring: &mut Vector3<f64>,
    dt: f64,
) -> (ForceCouple, bool) {
    let touching = s.ra + s.rb;
    let squared = s.d.norm_squared();
    let distance = squared.sqrt();
    let overlap = touching - distance;
    let counts = (squared <= touching * touching) & (overlap > 0.0) & (distance != 0.0);
    let n = s.d * (1.0 / distance);
    // Written so that the pair's two sides would compute exactly negated values.
    let spin = s.wa.cross(&(n * s.ra)) + s.wb.cross(&(n * s.rb));
    let relative = s.v - spin;
    let pair = ContactPair::spheres(s.ra, s.ma, s.rb, s.mb);
    let f = contact::<FORM>(law, pair, overlap, n, relative, spring, dt);
    if !counts {
        *spring = Vector3::zeros();
    }
    (f, counts)
}

/// One contact's force; `n` points from the other body to this sphere,
/// `relative` is this sphere's contact-point velocity relative to the other's;
/// the law of form `FORM` (see [`PreparedLaw::force_as`]). Inlined into the
/// pair loop (a call returned the force through memory).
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
    let approach = -relative.dot(&n);
    let slip = relative + n * approach;
    // Keep the spring in the current tangent plane.
    *spring -= n * spring.dot(&n);
    let f = law.force_as::<FORM>((pair, overlap, approach, slip), spring, dt);
    ForceCouple {
        force: n * f.normal_n + f.tangential_n,
        couple: n.cross(&f.tangential_n),
    }
}
