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
use super::contact::ForceCouple;
use super::pair_batch::{Lanes, PairScratch, SlabRows, LANES};
use super::spheres::{self, IntruderContact, Scene, Span};
use super::Particles;
use crate::law::PreparedLaw;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::time::{Duration, Instant};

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
    let law = (Lanes::detect(), scene.law);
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
        .map_init(PairScratch::new, |scratch, (springs, mut span)| {
            let mut pairs = Duration::ZERO;
            busy(timed, &mut pairs, || {
                Slab::new(list, springs).pairs(&mut span, scratch, law, scene.dt)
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
        .map_init(
            PairScratch::new,
            |scratch, ((springs, mut span), body_springs)| {
                let (mut pairs, mut spheres) = (Duration::ZERO, Duration::ZERO);
                if let Some(springs) = springs {
                    busy(timed, &mut pairs, || {
                        Slab::new(list, springs).pairs(&mut span, scratch, law, scene.dt)
                    });
                }
                let touched = busy(timed, &mut spheres, || {
                    spheres::advance(span, scene, body_springs)
                });
                (touched, pairs, spheres)
            },
        )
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
    /// span holds every sphere they reach). The touching ones, and those
    /// apart whose spring is to be cleared, are picked out without branches
    /// (half the listed pairs touch, a branch on it is a coin toss); their
    /// law then runs [`LANES`] at a time in SIMD lanes (`lanes`), and their
    /// forces are added in order. `scratch` is the task's, kept from slab
    /// to slab.
    fn pairs(
        self,
        span: &mut Span<'_>,
        scratch: &mut PairScratch,
        (lanes, law): (Lanes, PreparedLaw),
        dt: f64,
    ) {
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
        let PairScratch { picked, batch } = scratch;
        // Grown to the longest slab, never cleared: the first `count` are written first.
        if picked.len() < springs.len() {
            picked.resize(springs.len(), 0);
        }
        let mut count = 0;
        for (k, spring) in springs.iter().enumerate() {
            let (a, b) = rows.spheres(k);
            let reach = span.radius[a] + span.radius[b];
            let near = (span.position[a] - span.position[b]).norm_squared() <= reach * reach;
            // A pair apart with a spring left joins too, for the law to
            // clear it: the springs are only read here, so the cache lines
            // of the pairs apart (about half) are not written back.
            let held = (spring.x != 0.0) | (spring.y != 0.0) | (spring.z != 0.0);
            picked[count] = k as u32;
            count += usize::from(near | held);
        }
        for chunk in picked[..count].chunks(LANES) {
            batch.gather(span, rows, chunk, springs);
            batch.work(lanes, law, dt);
            batch.scatter(springs, span.sums);
        }
    }
}

#[cfg(test)]
mod tests;
