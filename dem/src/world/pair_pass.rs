//! The pair pass: every listed pair's contact force, once, block by block
//! (fixed blocks, so the result does not depend on the thread count). A block
//! streams its rows: a pair whose spheres are apart gets a zero force and its
//! spring reset; touching pairs are queued and worked out [`LANES`] at a time,
//! side by side, in a kernel compiled for the widest vector unit the CPU has
//! ([`crate::simd`]). A lane gives bitwise what the contact alone gives.

use super::forces::{blocks, contact, pieces, PairForce};
use super::Particles;
use crate::lanes::{Lanes, Real, LANES, V3};
use crate::law::{spheres_pair, ContactPair, PreparedLaw};
use crate::neighbours::NeighbourList;
use crate::simd::{self, Kernel};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;

/// Every listed pair's force into `out`, advancing its spring.
pub(super) fn pairs(
    p: &Particles,
    list: &NeighbourList,
    law: PreparedLaw,
    dt: f64,
    springs: &mut [Vector3<f64>],
    out: &mut [PairForce],
) {
    let blocks = blocks(p.len());
    let row_end = |b: &Range<usize>| list.offsets[b.end] as usize;
    let springs = pieces(springs, blocks.iter().map(row_end));
    let out = pieces(out, blocks.iter().map(row_end));
    let same_pair = same_pair(p);
    blocks
        .into_par_iter()
        .zip(springs)
        .zip(out)
        .for_each(|((rows, springs), out)| {
            simd::run(BlockPairs {
                p,
                list,
                law,
                dt,
                same_pair,
                rows,
                springs,
                out,
            })
        });
}

/// Every pair's [`ContactPair`] where all spheres are alike (one radius, one
/// mass): then no pair needs working out.
fn same_pair(p: &Particles) -> Option<ContactPair> {
    let (&r, &m) = (p.radius.first()?, p.mass.first()?);
    let alike = p.radius.iter().all(|&x| x == r) && p.mass.iter().all(|&x| x == m);
    alike.then(|| ContactPair::spheres(r, m, r, m))
}

/// One block's rows of the pair pass, and its share of the springs and forces.
struct BlockPairs<'a> {
    p: &'a Particles,
    list: &'a NeighbourList,
    law: PreparedLaw,
    dt: f64,
    /// Every pair's, where all spheres are alike.
    same_pair: Option<ContactPair>,
    rows: Range<usize>,
    springs: &'a mut [Vector3<f64>],
    out: &'a mut [PairForce],
}

impl Kernel for BlockPairs<'_> {
    #[inline(always)]
    fn run(mut self) {
        let base = self.list.offsets[self.rows.start] as usize;
        // (sphere, slot) of the touching pairs not yet worked out.
        let mut queue = [(0usize, 0usize); LANES];
        let mut queued = 0;
        let (p, list) = (self.p, self.list);
        let (position, radius) = (&p.position, &p.radius);
        for a in self.rows.clone() {
            let (x, r) = (position[a], radius[a]);
            for s in list.slots(a) {
                let b = list.indices[s] as usize;
                let touching = r + radius[b];
                // Not `<=`: a NaN distance is worked out (and caught by the fault check).
                let apart = (x - position[b]).norm_squared() > touching * touching;
                let near = !apart;
                let k = s - base;
                let out = &mut self.out[k];
                out.force = Vector3::zeros();
                out.couple = Vector3::zeros();
                // A pair apart has no spring (written without a branch).
                let spring = &mut self.springs[k];
                *spring = Vector3::from(V3::select(near, V3::from(*spring), V3::zeros()));
                queue[queued & (LANES - 1)] = (a, s);
                queued += usize::from(near);
                if queued == LANES {
                    self.lanes(&queue, LANES, base);
                    queued = 0;
                }
            }
        }
        if queued > 0 {
            self.lanes(&queue, queued, base);
        }
    }
}

impl BlockPairs<'_> {
    /// The first `len` queued pairs' forces and springs (the other lanes
    /// repeat the first pair, and are dropped).
    #[inline(always)]
    fn lanes(&mut self, queue: &[(usize, usize); LANES], len: usize, base: usize) {
        let (p, list) = (self.p, self.list);
        let pick = |l: usize| queue[if l < len { l } else { 0 }];
        let a: [usize; LANES] = std::array::from_fn(|l| pick(l).0);
        let b: [usize; LANES] = std::array::from_fn(|l| list.indices[pick(l).1] as usize);
        let mut spring = V3::<Lanes>::gather(|l| self.springs[pick(l).1 - base]);
        let (force, couple) = sphere_contact(
            self.law,
            self.dt,
            self.same_pair,
            &Sphere::gather(p, &a),
            &Sphere::gather(p, &b),
            &mut spring,
        );
        for (l, &(_, s)) in queue.iter().enumerate().take(len) {
            self.out[s - base] = PairForce {
                force: force.lane(l),
                couple: couple.lane(l),
            };
            self.springs[s - base] = spring.lane(l);
        }
    }
}

/// A sphere's state at the start of the step, over `T`.
struct Sphere<T> {
    x: V3<T>,
    v: V3<T>,
    w: V3<T>,
    r: T,
    m: T,
}

impl Sphere<Lanes> {
    /// Spheres `i[l]` in lanes `l`.
    #[inline(always)]
    fn gather(p: &Particles, i: &[usize; LANES]) -> Self {
        Self {
            x: V3::gather(|l| p.position[i[l]]),
            v: V3::gather(|l| p.velocity[i[l]]),
            w: V3::gather(|l| p.angular_velocity[i[l]]),
            r: Lanes::gather(|l| p.radius[i[l]]),
            m: Lanes::gather(|l| p.mass[i[l]]),
        }
    }
}

/// The force of sphere `b` on sphere `a` (which the list found near) and the
/// couple, advancing their spring (`same_pair`: the pair of every two spheres,
/// where all are alike); zero, the spring reset, where they do not
/// overlap.
#[inline(always)]
fn sphere_contact<T: Real>(
    law: PreparedLaw,
    dt: f64,
    same_pair: Option<ContactPair>,
    a: &Sphere<T>,
    b: &Sphere<T>,
    spring: &mut V3<T>,
) -> (V3<T>, V3<T>) {
    let zero = T::splat(0.0);
    let d = a.x - b.x;
    let distance = d.norm_squared().sqrt();
    let overlap = (a.r + b.r) - distance;
    let apart = T::or(overlap.le(zero), distance.eq(zero));
    let n = d.scale(T::splat(1.0).div(distance));
    // Written so that the pair's two sides would compute exactly negated values.
    let spin = a.w.cross(n.scale(a.r)) + b.w.cross(n.scale(b.r));
    let relative = (a.v - b.v) - spin;
    // The same numbers `spheres_pair` gives two alike spheres.
    let pair = match same_pair {
        Some(c) => ContactPair {
            radius_m: T::splat(c.radius_m),
            mass_kg: T::splat(c.mass_kg),
            sphere_radius_m: T::splat(c.sphere_radius_m),
        },
        None => spheres_pair(a.r, a.m, b.r, b.m),
    };
    let (force, couple) = contact(law, pair, overlap, n, relative, spring, dt);
    let none = V3::zeros();
    *spring = V3::select(apart, none, *spring);
    (
        V3::select(apart, none, force),
        V3::select(apart, none, couple),
    )
}

#[cfg(test)]
mod tests;
