//! The step's two parallel passes: each listed pair's contact force, once,
//! added to both its spheres' sums, then each sphere's wall and intruder
//! contacts and its semi-implicit Euler update. The pair pass works the
//! neighbour list's slabs, every other one at once (a slab's pairs reach only
//! itself and the next), each slab's rows in order; the sphere pass works
//! fixed blocks. Slabs and blocks depend on the spheres, not on the threads,
//! so each sphere's forces are added in the same order, and the result is
//! the same, for any thread count.

use super::body_springs::{BlockSprings, BodySprings, Rewrite};
use super::pair_batch::{Lanes, PairBatch, SlabRows, LANES};
use super::{Particles, Wall, BLOCK};
use crate::intruder::Intruder;
use crate::law::{ContactPair, PreparedLaw};
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;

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

/// What every sphere's wall, intruder and integration work reads.
pub(super) struct Scene<'a> {
    /// The walls.
    pub walls: &'a [Wall],
    /// The intruders.
    pub intruders: &'a [Intruder],
    /// The contact law.
    pub law: PreparedLaw,
    /// The law of the sphere–intruder contacts.
    pub intruder_law: PreparedLaw,
    /// Gravity, m/s².
    pub gravity: Vector3<f64>,
    /// Time step, s.
    pub dt: f64,
}

/// A grain's contact with an intruder: `(intruder, force on the grain, contact point)`.
type IntruderContact = (usize, Vector3<f64>, Vector3<f64>);

/// The blocks of `n` spheres.
pub(super) fn blocks(n: usize) -> Vec<Range<usize>> {
    (0..n)
        .step_by(BLOCK)
        .map(|a| a..(a + BLOCK).min(n))
        .collect()
}

/// `items` cut into consecutive pieces ending at `ends` (ascending, the last `items.len()`).
pub(super) fn pieces<T>(mut items: &mut [T], ends: impl Iterator<Item = usize>) -> Vec<&mut [T]> {
    let mut at = 0;
    ends.map(|end| {
        let (head, tail) = std::mem::take(&mut items).split_at_mut(end - at);
        items = tail;
        at = end;
        head
    })
    .collect()
}

/// Every listed pair's force, advancing its spring, added to its spheres'
/// entries of `sums` (zero on entry): the even slabs at once, then the odd.
pub(super) fn pairs(
    p: &Particles,
    list: &NeighbourList,
    law: PreparedLaw,
    dt: f64,
    springs: &mut [Vector3<f64>],
    sums: &mut [ForceCouple],
) {
    let slabs = list.slabs();
    let count = slabs.len().saturating_sub(1);
    let row_start = |s: usize| list.offsets[slabs[s]] as usize;
    // Each slab's springs, with its index, the even slabs' apart from the odd.
    let lanes = Lanes::detect();
    let (even, odd): (Vec<_>, Vec<_>) = pieces(springs, (1..=count).map(row_start))
        .into_iter()
        .enumerate()
        .partition(|(s, _)| s % 2 == 0);
    for (parity, springs) in [even, odd].into_iter().enumerate() {
        // Slab s, with the spheres its pairs reach: `slabs[s]..slabs[s + 2]`.
        let reach_end = |s: usize| slabs[(s + 2).min(count)] - slabs[parity];
        let Some(from) = slabs.get(parity).copied() else {
            return;
        };
        let reached = pieces(
            &mut sums[from..],
            springs.iter().map(|&(s, _)| reach_end(s)),
        );
        let work: Vec<_> = springs.into_iter().zip(reached).collect();
        work.into_par_iter().for_each(|((s, springs), reached)| {
            let slab = Slab {
                springs,
                spring_base: row_start(s),
                reached,
                first: slabs[s],
            };
            slab.pairs(p, list, (lanes, law), dt);
        });
    }
}

/// One slab's share of the pair pass: its rows' springs (the first at
/// `spring_base` in the list) and the sums of the spheres its pairs reach
/// (the first `first`).
struct Slab<'a> {
    springs: &'a mut [Vector3<f64>],
    spring_base: usize,
    reached: &'a mut [ForceCouple],
    first: usize,
}

impl Slab<'_> {
    /// The slab's pairs, in order. The touching ones are picked out
    /// without branches (half the listed pairs touch, a branch on it is a
    /// coin toss), the springs of the others cleared; their law then runs
    /// [`LANES`] at a time in SIMD lanes (`lanes`), and their forces are
    /// added in order.
    fn pairs(
        self,
        p: &Particles,
        list: &NeighbourList,
        (lanes, law): (Lanes, PreparedLaw),
        dt: f64,
    ) {
        let Slab {
            springs,
            spring_base,
            reached,
            first,
        } = self;
        let slots = spring_base..spring_base + springs.len();
        let rows = SlabRows {
            owners: &list.owners()[slots.clone()],
            indices: &list.indices[slots],
            first: u32::try_from(first).expect("fewer than 2^32 spheres"),
        };
        debug_assert!(rows.owners.first().is_none_or(|&a| a as usize >= first));
        let mut touching = vec![0u32; springs.len()];
        let mut count = 0;
        for (k, spring) in springs.iter_mut().enumerate() {
            let (a, b) = (rows.owners[k] as usize, rows.indices[k] as usize);
            let reach = p.radius[a] + p.radius[b];
            let near = (p.position[a] - p.position[b]).norm_squared() <= reach * reach;
            // Cleared by a product, not a branch: a zero's sign changes
            // nothing it is later added to or multiplied into.
            *spring *= f64::from(u8::from(near));
            touching[count] = k as u32;
            count += usize::from(near);
        }
        let mut batch = PairBatch::new();
        for chunk in touching[..count].chunks(LANES) {
            batch.gather(p, rows, chunk, springs);
            batch.work(lanes, law, dt);
            batch.scatter(springs, reached);
        }
    }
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
/// and the force is to be ignored). Without branches, for SIMD lanes.
#[inline(always)]
pub(super) fn pair_force(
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
    let f = contact(law, pair, overlap, n, relative, spring, dt);
    if !counts {
        *spring = Vector3::zeros();
    }
    (f, counts)
}

/// One contact's force; `n` points from the other body to this sphere,
/// `relative` is this sphere's contact-point velocity relative to the other's.
/// Inlined into the pair loop (a call returned the force through memory).
#[inline(always)]
fn contact(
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
    let f = law.force(pair, overlap, approach, slip, spring, dt);
    ForceCouple {
        force: n * f.normal_n + f.tangential_n,
        couple: n.cross(&f.tangential_n),
    }
}

/// One block's share of the spheres' mutable state.
struct Block<'a> {
    rows: Range<usize>,
    position: &'a mut [Vector3<f64>],
    velocity: &'a mut [Vector3<f64>],
    angular_velocity: &'a mut [Vector3<f64>],
    sums: &'a mut [ForceCouple],
    body_springs: &'a mut BlockSprings,
}

/// Adds to each sphere's sum of its pair forces (`sums`, from [`pairs`],
/// left zero) its wall and intruder contacts and moves it; returns the
/// intruder contacts in sphere order.
pub(super) fn advance(
    p: &mut Particles,
    sums: &mut [ForceCouple],
    scene: &Scene<'_>,
    body_springs: &mut BodySprings,
) -> Vec<IntruderContact> {
    let blocks = blocks(p.len());
    let ends = || blocks.iter().map(|b| b.end);
    let work: Vec<Block<'_>> = pieces(&mut p.position, ends())
        .into_iter()
        .zip(pieces(&mut p.velocity, ends()))
        .zip(pieces(&mut p.angular_velocity, ends()))
        .zip(pieces(sums, ends()))
        .zip(body_springs.blocks_mut())
        .zip(&blocks)
        .map(
            |(((((position, velocity), angular_velocity), sums), body_springs), rows)| Block {
                rows: rows.clone(),
                position,
                velocity,
                angular_velocity,
                sums,
                body_springs,
            },
        )
        .collect();
    let (radius, mass) = (&p.radius, &p.mass);
    let per_block: Vec<Vec<IntruderContact>> = work
        .into_par_iter()
        .map(|block| {
            let mut touched = Vec::new();
            let start = block.rows.start;
            block.body_springs.rewrite(|springs| {
                for a in block.rows {
                    let k = a - start;
                    let total = std::mem::take(&mut block.sums[k]);
                    let sphere = Sphere {
                        index: a,
                        x: block.position[k],
                        v: block.velocity[k],
                        w: block.angular_velocity[k],
                        r: radius[a],
                        m: mass[a],
                    };
                    let ForceCouple { force, couple } =
                        bodies_on(&sphere, scene, springs, total, |body, f, point| {
                            touched.push((body, f, point))
                        });
                    let inertia = 0.4 * sphere.m * sphere.r.powi(2);
                    let torque = couple * -sphere.r;
                    block.velocity[k] += (force * (1.0 / sphere.m) + scene.gravity) * scene.dt;
                    block.angular_velocity[k] += torque * (1.0 / inertia) * scene.dt;
                    let v = block.velocity[k];
                    block.position[k] += v * scene.dt;
                }
            });
            touched
        })
        .collect();
    per_block.into_iter().flatten().collect()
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

/// `total` plus the forces of the walls, then of the intruders, on `sphere`,
/// carrying their springs through `springs`; `touch` hears of each intruder
/// contact. Inlined into the per-sphere loop (a call per sphere spilled and
/// reloaded the sphere's state).
#[inline(always)]
fn bodies_on(
    sphere: &Sphere,
    scene: &Scene<'_>,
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
    let mut body = 0u32;
    for wall in scene.walls {
        let overlap = r - (x - wall.point).dot(&wall.normal);
        if overlap > 0.0 {
            let n = wall.normal;
            let relative = v - w.cross(&(n * r));
            let mut spring = springs.take(a, body);
            add(contact(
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
        body += 1;
    }
    for (k, intruder) in scene.intruders.iter().enumerate() {
        if let Some(c) = intruder.contact(&x, r) {
            let relative = v - w.cross(&(c.normal * r)) - intruder.velocity();
            let mut spring = springs.take(a, body);
            let f = contact(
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
        body += 1;
    }
    total
}

#[cfg(test)]
mod tests;
