//! A span's spheres moved by one step: each sphere's sum of pair forces, its
//! wall and intruder contacts (their springs carried in sphere order), and a
//! semi-implicit Euler update of its translation and rotation.

use super::body_springs::{BlockSprings, Rewrite};
use super::contact::{contact, ForceCouple};
use super::sizes::{OneSize, Sizes};
use super::span::Span;
use super::Wall;
use crate::intruder::Intruder;
use crate::law::{form, ContactPair, PreparedLaw};
use nalgebra::Vector3;

/// What every sphere's wall, intruder and integration work reads.
pub(super) struct Scene<'a> {
    /// The walls.
    pub walls: &'a [Wall],
    /// Whether a wall may reach each sphere while the neighbour list stands
    /// (`WallReach`): the others skip the walls.
    pub near_wall: &'a [bool],
    /// The intruders.
    pub intruders: &'a [Intruder],
    /// Their circumscribed radii, m.
    pub circumradii: &'a [f64],
    /// The contact law.
    pub law: PreparedLaw,
    /// The law of the sphere–intruder contacts.
    pub intruder_law: PreparedLaw,
    /// The radius and mass of every sphere, where all have the same.
    pub one_size: Option<OneSize>,
    /// Gravity, m/s².
    pub gravity: Vector3<f64>,
    /// Time step, s.
    pub dt: f64,
    /// How far a sphere may move from where the neighbour list was built
    /// before the list is stale, squared, m².
    pub stale_beyond_sq: f64,
}

/// What is wrong with a sphere after its move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fault {
    /// Its position or velocity is not finite.
    NonFinite,
    /// It is wholly behind this wall.
    Escaped(usize),
}

/// What moving a span's spheres gives back.
#[derive(Default)]
pub(super) struct Moved {
    /// The intruder contacts, in sphere order.
    pub touched: Vec<IntruderContact>,
    /// Whether a sphere is now further than the list allows from where the
    /// list was built.
    pub far: bool,
    /// The first faulty sphere, if any: its index and its fault.
    pub fault: Option<(usize, Fault)>,
}

impl Moved {
    /// This and then `later` (of spheres after these).
    pub fn then(&mut self, later: Moved) {
        self.touched.extend(later.touched);
        self.far |= later.far;
        self.fault = self.fault.or(later.fault);
    }
}

/// What is wrong with a sphere at `x` of velocity `v` and radius `r` among
/// `walls`, if anything.
fn fault(x: Vector3<f64>, v: Vector3<f64>, r: f64, walls: &[Wall]) -> Option<Fault> {
    if !(x.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite())) {
        return Some(Fault::NonFinite);
    }
    walls
        .iter()
        .position(|wall| (x - wall.point).dot(&wall.normal) < -r)
        .map(Fault::Escaped)
}

/// A grain's contact with an intruder: `(intruder, force on the grain, contact point)`.
pub(super) type IntruderContact = (usize, Vector3<f64>, Vector3<f64>);

/// Where a span's spheres were when the neighbour list was built, and whether
/// a wall may reach each while it stands.
#[derive(Clone, Copy)]
pub(super) struct Built<'a> {
    /// Their positions then, m.
    pub at: &'a [Vector3<f64>],
    /// Whether a wall may reach each.
    pub near_wall: &'a [bool],
}

/// Adds to each of `span`'s sums of pair forces (left zero) the sphere's wall
/// and intruder contacts, carrying their springs through `body_springs` (the
/// span's), and moves it (its size read as `sizes` says); `built` says where
/// the spheres were when the neighbour list was built, and which a wall may
/// reach. Gives back the intruder contacts, whether a sphere went further
/// from there than the list allows, and the first faulty sphere.
pub(super) fn advance(
    (mut span, sizes): (Span<'_>, impl Sizes),
    built: Built<'_>,
    scene: &Scene<'_>,
    body_springs: &mut BlockSprings,
) -> Moved {
    let n = span.position.len();
    let touched = add_bodies(
        (&mut span, sizes),
        &built.near_wall[..n],
        scene,
        body_springs,
    );
    let (mut far, mut first_fault) = (false, None);
    for (k, (at, &near_wall)) in built.at[..n].iter().zip(&built.near_wall[..n]).enumerate() {
        let ForceCouple { force, couple } = std::mem::take(&mut span.sums[k]);
        let (r, m) = (sizes.radius(&span, k), sizes.mass(&span, k));
        let inertia = 0.4 * m * r.powi(2);
        let torque = couple * -r;
        // The new velocity and centre kept as computed, not read back
        // from where they were just stored (a read of what two stores of
        // different widths wrote waits for both to reach the cache).
        let v = span.velocity[k] + (force * (1.0 / m) + scene.gravity) * scene.dt;
        span.velocity[k] = v;
        span.angular_velocity[k] += torque * (1.0 / inertia) * scene.dt;
        let x = span.position[k] + v * scene.dt;
        span.position[k] = x;
        let moved_far = (x - at).norm_squared() > scene.stale_beyond_sq;
        far |= moved_far;
        if first_fault.is_none() {
            // A sphere out of every wall's reach can be behind one only
            // if it went further than the list allows.
            let walls = if near_wall || moved_far {
                scene.walls
            } else {
                &[]
            };
            first_fault = fault(x, v, r, walls).map(|f| (span.first + k, f));
        }
    }
    Moved {
        touched,
        far,
        fault: first_fault,
    }
}

/// Adds to each of `span`'s sums of pair forces the sphere's wall contacts
/// (if `near_wall` says a wall may reach it) and intruder contacts, carrying
/// their springs through `body_springs`, in a loop of its own before the
/// move (so that the move's loop, over every sphere, is short; where the
/// scene has no intruders, a sphere no wall may reach is skipped). Gives
/// back the intruder contacts, in sphere order.
fn add_bodies(
    (span, sizes): (&mut Span<'_>, impl Sizes),
    near_wall: &[bool],
    scene: &Scene<'_>,
    body_springs: &mut BlockSprings,
) -> Vec<IntruderContact> {
    let mut touched = Vec::new();
    body_springs.rewrite(|springs| {
        for (k, &near_wall) in near_wall.iter().enumerate() {
            if !near_wall && scene.intruders.is_empty() {
                continue;
            }
            let sphere = Sphere {
                index: span.first + k,
                x: span.position[k],
                v: span.velocity[k],
                w: span.angular_velocity[k],
                r: sizes.radius(&*span, k),
                m: sizes.mass(&*span, k),
            };
            let walls = if near_wall { scene.walls } else { &[] };
            span.sums[k] = bodies_on(
                &sphere,
                (walls, scene),
                springs,
                span.sums[k],
                |body, f, point| touched.push((body, f, point)),
            );
        }
    });
    touched
}

/// A sphere's state at the start of the step.
struct Sphere {
    index: usize,
    x: Vector3<f64>,
    v: Vector3<f64>,
    w: Vector3<f64>,
    r: f64,
    m: f64,
}

/// `total` plus the forces of `walls` (the scene's, or none where no wall
/// can reach the sphere), then of the intruders, on `sphere`, carrying their
/// springs through `springs`; `touch` hears of each intruder contact. Inlined
/// into the loop over the spheres (a call per sphere spilled and reloaded the
/// sphere's state).
#[inline(always)]
fn bodies_on(
    sphere: &Sphere,
    (walls, scene): (&[Wall], &Scene<'_>),
    springs: &mut Rewrite<'_>,
    mut total: ForceCouple,
    mut touch: impl FnMut(usize, Vector3<f64>, Vector3<f64>),
) -> ForceCouple {
    let Sphere {
        index,
        x,
        v,
        w,
        r,
        m,
    } = *sphere;
    let (law, dt) = (scene.law, scene.dt);
    let a = u32::try_from(index).expect("fewer than 2^32 spheres");
    let mut add = |f: ForceCouple| {
        total.force += f.force;
        total.couple += f.couple;
    };
    // A body's number: the walls', then the intruders'.
    let number = |k: usize| u32::try_from(k).expect("fewer than 2^32 bodies");
    for (k, wall) in walls.iter().enumerate() {
        let body = number(k);
        let overlap = r - (x - wall.point).dot(&wall.normal);
        if overlap > 0.0 {
            let n = wall.normal;
            let relative = v - w.cross(&(n * r));
            let mut spring = springs.take(a, body);
            add(contact::<{ form::ANY }>(
                law,
                ContactPair::wall(r, m),
                overlap,
                n,
                relative,
                &mut spring,
                dt,
            ));
            springs.keep(a, body, spring);
        }
    }
    for (k, intruder) in scene.intruders.iter().enumerate() {
        let body = number(scene.walls.len() + k);
        if let Some(c) = intruder.contact_within(&x, r, scene.circumradii[k]) {
            let relative = v - w.cross(&(c.normal * r)) - intruder.velocity();
            let mut spring = springs.take(a, body);
            let f = contact::<{ form::ANY }>(
                scene.intruder_law,
                ContactPair::body(r, m, intruder.contact_mass_kg),
                c.overlap,
                c.normal,
                relative,
                &mut spring,
                dt,
            );
            springs.keep(a, body, spring);
            touch(k, f.force, c.point);
            add(f);
        }
    }
    total
}
