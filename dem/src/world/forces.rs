//! The step's forces and motion over the neighbour list's slabs (a slab's
//! pairs reach only itself and the next), in the order of [`wavefront`]:
//! each task works a run of slabs, adding every pair's force to both its
//! spheres' sums and moving the spheres it has completed (their wall and
//! intruder contacts, a semi-implicit Euler update) while they are still in
//! the cache; then the short tasks at the runs' boundaries. Each sphere's
//! forces are added in an order that depends on the slabs alone, so the
//! result is the same for any thread count and any cut into runs.

use super::body_springs::{BlockSprings, BodySprings};
use super::contact::ForceCouple;
use super::pair_batch::{Lanes, PairScratch, SlabRows, LANES};
use super::spheres::{self, Moved, Scene, Span};
use super::wavefront::{self, Task, Work};
use super::Particles;
use crate::law::PreparedLaw;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;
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

/// The spans of `p` and `sums` over the spheres `ranges` (ascending, apart).
fn spans<'a>(
    p: &'a mut Particles,
    sums: &'a mut [ForceCouple],
    ranges: &[Range<usize>],
) -> Vec<Span<'a>> {
    // Cut at each range's ends: the pieces alternate gap, range, gap…
    let ends: Vec<usize> = ranges
        .iter()
        .flat_map(|r| [r.start, r.end])
        .chain(std::iter::once(p.len()))
        .collect();
    let cut = || ends.iter().copied();
    kept(pieces(&mut p.position, cut()))
        .zip(kept(pieces(&mut p.velocity, cut())))
        .zip(kept(pieces(&mut p.angular_velocity, cut())))
        .zip(kept(pieces(sums, cut())))
        .zip(ranges)
        .map(
            |((((position, velocity), angular_velocity), sums), range)| Span {
                first: range.start,
                position,
                velocity,
                angular_velocity,
                radius: &p.radius[range.clone()],
                mass: &p.mass[range.clone()],
                sums,
            },
        )
        .collect()
}

/// Every other one of `pieces`, from the second: the ranges between the gaps.
fn kept<T>(pieces: Vec<T>) -> impl Iterator<Item = T> {
    pieces.into_iter().skip(1).step_by(2)
}

/// What [`step`] gives back.
pub(super) struct Stepped {
    /// The intruder contacts in sphere order, whether the list is now
    /// stale, the first faulty sphere.
    pub moved: Moved,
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
/// `body_springs`) and its motion; the slabs cut into as many runs as the
/// pool has threads.
pub(super) fn step(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    state: (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    timed: bool,
) -> Stepped {
    let runs = rayon::current_num_threads();
    step_in_runs(p, list, scene, state, body_springs, (timed, runs))
}

/// [`step`] with the slabs cut into up to `runs` runs.
pub(super) fn step_in_runs(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    (springs, sums): (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    (timed, runs): (bool, usize),
) -> Stepped {
    let slabs = list.slabs();
    let count = slabs.len().saturating_sub(1);
    let mut stepped = Stepped {
        moved: Moved::default(),
        busy: Default::default(),
    };
    if count == 0 {
        return stepped;
    }
    let row_start = |s: usize| list.offsets[slabs[s]] as usize;
    // A pair and a sphere cost about the same.
    let work_before = |s: usize| (row_start(s) + slabs[s]) as u64;
    let tasks = wavefront::plan(count, &wavefront::bounds(count, runs, work_before));
    // Each task's springs (of the slabs it works the pairs of), and its units' body springs.
    let task_springs = pieces(springs, tasks.iter().map(|t| row_start(t.paired.end)));
    let unit_starts: Vec<usize> = (0..wavefront::units(count))
        .map(|u| slabs[wavefront::unit_slabs(u, count).start])
        .chain(std::iter::once(p.len()))
        .collect();
    let moves = |t: &Task| t.work.iter().filter(|w| matches!(w, Work::Move(_))).count();
    let unit_ends = tasks.iter().scan(0, |at, t| {
        *at += moves(t);
        Some(*at)
    });
    let groups = pieces(body_springs.groups_mut(&unit_starts), unit_ends);
    let mut inputs: Vec<Option<_>> = task_springs.into_iter().zip(groups).map(Some).collect();
    let law = (Lanes::detect(), scene.law);
    let mut done: Vec<Done> = Vec::new();
    for phase in [0, 1] {
        let picked: Vec<usize> = (0..tasks.len())
            .filter(|&i| tasks[i].phase == phase)
            .collect();
        let ranges: Vec<Range<usize>> = picked
            .iter()
            .map(|&i| slabs[tasks[i].slabs.start]..slabs[tasks[i].slabs.end])
            .collect();
        let work: Vec<_> = picked
            .iter()
            .zip(spans(p, sums, &ranges))
            .map(|(&i, span)| (i, span, inputs[i].take()))
            .collect();
        let run = Run {
            list,
            scene,
            law,
            timed,
            count,
        };
        done.par_extend(work.into_par_iter().map_init(
            PairScratch::new,
            |scratch, (i, span, input)| {
                let (springs, groups) = input.expect("each task runs once");
                (i, run.task(&tasks[i], span, springs, groups, scratch))
            },
        ));
    }
    // The tasks' contacts in their units' order: sphere order.
    done.sort_unstable_by_key(|(i, _)| *i);
    for (_, (moved, pairs, spheres)) in done {
        stepped.moved.then(moved);
        stepped.busy.0 += pairs;
        stepped.busy.1 += spheres;
    }
    stepped
}

/// A finished task: its index, what its moves gave, its time on pairs and on spheres.
type Done = (usize, (Moved, Duration, Duration));

/// What every task of a step reads.
#[derive(Clone, Copy)]
struct Run<'a> {
    list: &'a NeighbourList,
    scene: &'a Scene<'a>,
    law: (Lanes, PreparedLaw),
    timed: bool,
    /// The number of slabs.
    count: usize,
}

impl Run<'_> {
    /// Does `task`'s work in order over `span` (its spheres), with the
    /// springs of the slabs it works the pairs of (`springs`) and the body
    /// springs of the units it moves (`groups`, in order).
    fn task(
        &self,
        task: &Task,
        mut span: Span<'_>,
        springs: &mut [Vector3<f64>],
        groups: &mut [BlockSprings],
        scratch: &mut PairScratch,
    ) -> (Moved, Duration, Duration) {
        let slabs = self.list.slabs();
        let (mut pairs, mut spheres) = (Duration::ZERO, Duration::ZERO);
        let mut groups = groups.iter_mut();
        let mut moved = Moved::default();
        for &w in &task.work {
            match w {
                Work::Pairs(s) => {
                    let slot = |s: usize| self.list.offsets[slabs[s]] as usize;
                    let base = slot(task.paired.start);
                    let springs = &mut springs[slot(s) - base..slot(s + 1) - base];
                    busy(self.timed, &mut pairs, || {
                        Slab::new(self.list, (s, springs)).pairs(
                            &mut span,
                            scratch,
                            self.law,
                            self.scene.dt,
                        )
                    });
                }
                Work::Move(u) => {
                    let unit = wavefront::unit_slabs(u, self.count);
                    let spheres_of = slabs[unit.start]..slabs[unit.end];
                    let built_at = &self.list.built_positions()[spheres_of.clone()];
                    let local = spheres_of.start - span.first..spheres_of.end - span.first;
                    let group = groups.next().expect("a group for each unit");
                    moved.then(busy(self.timed, &mut spheres, || {
                        spheres::advance(span.part(local), built_at, self.scene, group)
                    }));
                }
            }
        }
        (moved, pairs, spheres)
    }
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
