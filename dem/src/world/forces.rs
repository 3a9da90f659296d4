//! The step's forces and motion, in two parallel phases over the neighbour
//! list's slabs (a slab's pairs reach only itself and the next). First the
//! even slabs at once, each working its pairs in order and adding every
//! pair's force to both its spheres' sums; then the odd slabs at once, each
//! working its pairs and then moving the spheres it completed (its own and
//! the next slab's: their pairs are all done then) while they are still in
//! the cache, with their wall and intruder contacts and a semi-implicit Euler
//! update; the first slab moves alongside. Slabs depend on the spheres, not
//! on the threads, so each sphere's forces are added in the same order, and
//! the result is the same, for any thread count.

use super::body_springs::BodySprings;
use super::pair_batch::{Lanes, PairBatch, SlabRows, SphereStates, LANES};
use super::spheres;
use super::{Particles, Wall, BLOCK};
use crate::intruder::Intruder;
use crate::law::{ContactPair, PreparedLaw};
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;
use std::time::{Duration, Instant};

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
pub(super) type IntruderContact = (usize, Vector3<f64>, Vector3<f64>);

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

/// The spheres `first..first + len` of a phase's task: their state to move,
/// their sizes and their sums of pair forces.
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

/// `p` and `sums` cut into spans ending at `ends` (ascending, the last `p.len()`).
fn spans<'a>(p: &'a mut Particles, sums: &'a mut [ForceCouple], ends: &[usize]) -> Vec<Span<'a>> {
    let cut = || ends.iter().copied();
    let mut starts = std::iter::once(0).chain(cut());
    pieces(&mut p.position, cut())
        .into_iter()
        .zip(pieces(&mut p.velocity, cut()))
        .zip(pieces(&mut p.angular_velocity, cut()))
        .zip(pieces(sums, cut()))
        .map(|(((position, velocity), angular_velocity), sums)| {
            let first = starts.next().unwrap_or(0);
            let len = position.len();
            Span {
                first,
                position,
                velocity,
                angular_velocity,
                radius: &p.radius[first..first + len],
                mass: &p.mass[first..first + len],
                sums,
            }
        })
        .collect()
}

/// What [`step`] gives back.
pub(super) struct Stepped {
    /// The intruder contacts, in sphere order.
    pub on_intruders: Vec<IntruderContact>,
    /// With `timed`, the time the tasks spent on pairs and on moving the
    /// spheres, summed over the tasks (zero without).
    pub busy: (Duration, Duration),
}

/// Runs `work`, and adds its time to `busy` if `timed`.
fn busy<R>(timed: bool, busy: &mut Duration, work: impl FnOnce() -> R) -> R {
    let start = timed.then(Instant::now);
    let result = work();
    if let Some(start) = start {
        *busy += start.elapsed();
    }
    result
}

/// One step of every sphere: every listed pair's force, advancing its spring
/// (`springs`), added to both its spheres' `sums` (zero on entry, left zero),
/// then each sphere's wall and intruder contacts (their springs in
/// `body_springs`) and its motion.
pub(super) fn step(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    (springs, sums): (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    timed: bool,
) -> Stepped {
    let slabs = list.slabs();
    let count = slabs.len().saturating_sub(1);
    if count == 0 {
        return Stepped {
            on_intruders: Vec::new(),
            busy: Default::default(),
        };
    }
    let lanes = (Lanes::detect(), scene.law);
    let row_start = |s: usize| list.offsets[slabs[s]] as usize;
    // Each slab's springs, with its index, the even slabs' apart from the odd.
    let (even, odd): (Vec<_>, Vec<_>) = pieces(springs, (1..=count).map(row_start))
        .into_iter()
        .enumerate()
        .partition(|(s, _)| s % 2 == 0);
    // Slab s reaches the spheres `slabs[s]..span_end(s)`.
    let span_end = |s: usize| slabs[(s + 2).min(count)];
    let ends: Vec<usize> = even.iter().map(|&(s, _)| span_end(s)).collect();
    let work: Vec<_> = even.into_iter().zip(spans(p, sums, &ends)).collect();
    let even_busy: Duration = work
        .into_par_iter()
        .map(|(springs, mut span)| {
            let mut pairs = Duration::ZERO;
            busy(timed, &mut pairs, || {
                Slab::new(list, springs).pairs(&mut span, lanes, scene.dt)
            });
            pairs
        })
        .sum();
    // The first slab, then each odd one with the next.
    let ends: Vec<usize> = std::iter::once(slabs[1])
        .chain(odd.iter().map(|&(s, _)| span_end(s)))
        .collect();
    let starts: Vec<usize> = std::iter::once(0).chain(ends.iter().copied()).collect();
    let odd = std::iter::once(None).chain(odd.into_iter().map(Some));
    let work: Vec<_> = odd
        .zip(spans(p, sums, &ends))
        .zip(body_springs.groups_mut(&starts))
        .collect();
    let per_span: Vec<_> = work
        .into_par_iter()
        .map(|((springs, mut span), body_springs)| {
            let (mut pairs, mut spheres) = (Duration::ZERO, Duration::ZERO);
            if let Some(springs) = springs {
                busy(timed, &mut pairs, || {
                    Slab::new(list, springs).pairs(&mut span, lanes, scene.dt)
                });
            }
            let touched = busy(timed, &mut spheres, || {
                spheres::advance(span, scene, body_springs)
            });
            (touched, pairs, spheres)
        })
        .collect();
    let mut stepped = Stepped {
        on_intruders: Vec::new(),
        busy: (even_busy, Duration::ZERO),
    };
    for (touched, pairs, spheres) in per_span {
        stepped.on_intruders.extend(touched);
        stepped.busy.0 += pairs;
        stepped.busy.1 += spheres;
    }
    stepped
}

/// One slab's pairs (the list's, from slot `spring_base`) and their springs.
struct Slab<'a> {
    springs: &'a mut [Vector3<f64>],
    spring_base: usize,
    rows: &'a NeighbourList,
}

impl<'a> Slab<'a> {
    /// Slab `s` of `list`, with its springs `springs`.
    fn new(list: &'a NeighbourList, (s, springs): (usize, &'a mut [Vector3<f64>])) -> Self {
        Self {
            springs,
            spring_base: list.offsets[list.slabs()[s]] as usize,
            rows: list,
        }
    }

    /// The slab's pairs, in order, their forces added to `span`'s sums (the
    /// span holds every sphere they reach). The touching ones are picked out
    /// without branches (half the listed pairs touch, a branch on it is a
    /// coin toss), the springs of the others cleared; their law then runs
    /// [`LANES`] at a time in SIMD lanes (`lanes`), and their forces are
    /// added in order.
    fn pairs(self, span: &mut Span<'_>, (lanes, law): (Lanes, PreparedLaw), dt: f64) {
        let Slab {
            springs,
            spring_base,
            rows: list,
        } = self;
        let slots = spring_base..spring_base + springs.len();
        let rows = SlabRows {
            owners: &list.owners()[slots.clone()],
            indices: &list.indices[slots],
            first: u32::try_from(span.first).expect("fewer than 2^32 spheres"),
        };
        let states = SphereStates {
            position: span.position,
            velocity: span.velocity,
            angular_velocity: span.angular_velocity,
            radius: span.radius,
            mass: span.mass,
        };
        let mut touching = vec![0u32; springs.len()];
        let mut count = 0;
        for (k, spring) in springs.iter_mut().enumerate() {
            let (a, b) = rows.spheres(k);
            let reach = states.radius[a] + states.radius[b];
            let near = (states.position[a] - states.position[b]).norm_squared() <= reach * reach;
            // Cleared by a product, not a branch: a zero's sign changes
            // nothing it is later added to or multiplied into.
            *spring *= f64::from(u8::from(near));
            touching[count] = k as u32;
            count += usize::from(near);
        }
        let mut batch = PairBatch::new();
        for chunk in touching[..count].chunks(LANES) {
            batch.gather(&states, rows, chunk, springs);
            batch.work(lanes, law, dt);
            batch.scatter(springs, span.sums);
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

#[cfg(test)]
mod tests;
