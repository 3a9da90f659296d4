//! The step's forces and motion over the neighbour list's slabs (a slab's
//! pairs reach only itself and the next), in the order of [`wavefront`]:
//! each task works a run of slabs, adding every pair's force to both its
//! spheres' sums and moving the spheres it has completed (their wall and
//! intruder contacts, a semi-implicit Euler update) while they are still in
//! the cache. Each boundary between two runs is worked in the same parallel
//! region, by whichever run hands it its second slab, and each deferral (the
//! moves a run leaves to the run after it) by whichever of the two comes to
//! it second. Each sphere's forces are added in an order that depends on the
//! slabs alone, and a move changes its own sphere alone, so the result is
//! the same for any thread count, any cut into runs, and whichever run works
//! a boundary or a deferral.

use super::balance::{Balance, RunDone};
use super::body_springs::{BlockSprings, BodySprings};
use super::contact::ForceCouple;
use super::handover::{Deferral, Handed, Handover, Input, Ready, Side};
use super::pair_batch::{Lanes, PairBatch};
use super::sizes::{EachOwn, Sizes};
use super::slab_pairs::Slab;
use super::span::{Joined, Span, Spheres};
use super::spheres::{self, Built, Moved, Scene};
use super::wavefront::{self, Kind, Load, Task, Work};
use super::Particles;
use crate::law::PreparedLaw;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;
use std::sync::Mutex;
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

/// Calls `f` with the work of `list`'s slabs as the cuts weigh it.
pub(super) fn with_load<R>(list: &NeighbourList, f: impl FnOnce(&Load<'_>) -> R) -> R {
    let slabs = list.slabs();
    let pairs_before = |s: usize| u64::from(list.offsets[slabs[s]]);
    let spheres_before = |s: usize| slabs[s] as u64;
    f(&Load {
        pairs_before: &pairs_before,
        spheres_before: &spheres_before,
    })
}

/// What [`step`] gives back.
#[derive(Default)]
pub(super) struct Stepped {
    /// The intruder contacts in sphere order, whether the list is now
    /// stale, the first faulty sphere.
    pub moved: Moved,
    /// With `timed`, the time the tasks spent on pairs and on moving the
    /// spheres, summed over the tasks (zero without).
    pub busy: (Duration, Duration),
}

/// Runs `work`, and adds its time to `busy` if `timed`.
fn time<R>(timed: bool, busy: &mut Duration, work: impl FnOnce() -> R) -> R {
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
/// pool has threads, where `balance`'s pace says they end soonest (it learns
/// from the step); the
/// step compiled for spheres of one size where the scene says they have it.
pub(super) fn step(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    state: (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    (timed, balance): (bool, &mut Balance),
) -> Stepped {
    let runs = rayon::current_num_threads();
    step_in_runs(p, list, scene, state, body_springs, (timed, runs, balance))
}

/// [`step`] with the slabs cut into up to `runs` runs.
pub(super) fn step_in_runs(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    state: (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    runs: (bool, usize, &mut Balance),
) -> Stepped {
    match scene.one_size {
        Some(one) => step_sized(p, list, scene, state, body_springs, runs, one),
        None => step_sized(p, list, scene, state, body_springs, runs, EachOwn),
    }
}

/// [`step_in_runs`] with the spheres' sizes read as `sizes` says.
fn step_sized(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    (springs, sums): (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    (timed, runs, balance): (bool, usize, &mut Balance),
    sizes: impl Sizes,
) -> Stepped {
    let count = list.slabs().len().saturating_sub(1);
    if count == 0 {
        return Stepped::default();
    }
    with_load(list, |load| {
        let cuts = wavefront::cuts(count, &balance.pace(runs), load);
        let tasks = wavefront::plan(count, &cuts);
        let (stepped, done) = step_tasks(
            p,
            list,
            scene,
            (springs, sums),
            body_springs,
            (timed, &tasks, load),
            sizes,
        );
        balance.learn(runs, &done);
        stepped
    })
}

/// The step's tasks `tasks` (each weighed by `load`): what they gave, and
/// what each run of the parallel region (a chunk and whatever it ran beside
/// it) did.
fn step_tasks(
    p: &mut Particles,
    list: &NeighbourList,
    scene: &Scene<'_>,
    (springs, sums): (&mut [Vector3<f64>], &mut [ForceCouple]),
    body_springs: &mut BodySprings,
    (timed, tasks, load): (bool, &[Task], &Load<'_>),
    sizes: impl Sizes,
) -> (Stepped, Vec<RunDone>) {
    let slabs = list.slabs();
    let count = slabs.len() - 1;
    let mut stepped = Stepped::default();
    let row_start = |s: usize| list.offsets[slabs[s]] as usize;
    // Each task's pair springs: of the slabs it works the pairs of.
    let task_springs = pieces(springs, tasks.iter().map(|t| row_start(t.paired.end)));
    // The body springs in a group for each run of spheres moved at once: a
    // chunk's or a deferral's unit, or one of a boundary's two slabs (each
    // from its own span).
    let group_starts_by_task: Vec<Vec<usize>> = tasks
        .iter()
        .map(|t| {
            let units = t
                .work
                .iter()
                .filter_map(|w| w.moved())
                .map(|u| wavefront::unit_slabs(u, count));
            if t.kind == Kind::Boundary {
                units.flatten().map(|s| slabs[s]).collect()
            } else {
                units.map(|unit| slabs[unit.start]).collect()
            }
        })
        .collect();
    let group_starts: Vec<usize> = group_starts_by_task
        .iter()
        .flatten()
        .copied()
        .chain([p.len()])
        .collect();
    let group_ends = group_starts_by_task.iter().scan(0, |at, starts| {
        *at += starts.len();
        Some(*at)
    });
    let groups = pieces(body_springs.groups_mut(&group_starts), group_ends);
    let mut inputs: Vec<Option<Input<'_>>> =
        task_springs.into_iter().zip(groups).map(Some).collect();
    let chunks: Vec<usize> = (0..tasks.len())
        .filter(|&i| tasks[i].kind == Kind::Chunk)
        .collect();
    let ranges: Vec<Range<usize>> = chunks
        .iter()
        .map(|&i| slabs[tasks[i].slabs.start]..slabs[tasks[i].slabs.end])
        .collect();
    let handovers: Vec<Mutex<Handover<'_>>> = (0..tasks.len())
        .filter(|&i| tasks[i].kind == Kind::Boundary)
        .map(|i| {
            Mutex::new(Handover {
                task: i,
                lower: None,
                upper: None,
                input: inputs[i].take(),
            })
        })
        .collect();
    // Chunk k's deferral, if it has one: the task right before it.
    let deferrals: Vec<Option<Mutex<Deferral<'_>>>> = chunks
        .iter()
        .map(|&i| {
            let d = i
                .checked_sub(1)
                .filter(|&d| tasks[d].kind == Kind::Deferred)?;
            Some(Mutex::new(Deferral {
                task: d,
                spans: None,
                helper_done: false,
                input: inputs[d].take(),
            }))
        })
        .collect();
    let work: Vec<_> = chunks
        .iter()
        .zip(spans(p, sums, &ranges))
        .enumerate()
        .map(|(k, (&i, span))| (k, i, span, inputs[i].take()))
        .collect();
    let run = Run {
        list,
        scene,
        law: (Lanes::detect(), scene.law),
        sizes,
        timed,
        count,
        tasks,
        handovers: &handovers,
        deferrals: &deferrals,
    };
    let started = Instant::now();
    let by_chunk: Vec<(Vec<Done>, Option<Helped>, Duration)> = work
        .into_par_iter()
        .map_init(PairBatch::new, |batch, (k, i, span, input)| {
            let input = input.expect("each chunk runs once");
            let (done, helped) = run.chunk(k, i, span, input, batch);
            (done, helped, started.elapsed())
        })
        .collect();
    let runs_done: Vec<RunDone> = by_chunk
        .iter()
        .map(|(done, helped, took)| {
            let helped_task = helped.map(|(i, _)| i);
            RunDone {
                work: done
                    .iter()
                    .filter(|(i, _)| Some(*i) != helped_task)
                    .map(|(i, _)| load.of(&tasks[*i], count))
                    .sum(),
                took: *took,
                helped: helped.map(|(i, time)| (load.of(&tasks[i], count), time)),
            }
        })
        .collect();
    let mut done: Vec<Done> = by_chunk.into_iter().flat_map(|(done, ..)| done).collect();
    // The tasks' contacts in their units' order: sphere order.
    done.sort_unstable_by_key(|(i, _)| *i);
    debug_assert_eq!(done.len(), tasks.len(), "every task ran once");
    for (_, (moved, pairs, spheres)) in done {
        stepped.moved.then(moved);
        stepped.busy.0 += pairs;
        stepped.busy.1 += spheres;
    }
    (stepped, runs_done)
}

/// A finished task: its index, what its moves gave, its time on pairs and on spheres.
type Done = (usize, (Moved, Duration, Duration));

/// A deferral a chunk ran for the chunk before it: its index, and how long it took.
type Helped = (usize, Duration);

/// What every task of a step reads, and the boundaries' and deferrals'
/// hand-overs.
#[derive(Clone, Copy)]
struct Run<'a, 'b, S> {
    list: &'a NeighbourList,
    scene: &'a Scene<'a>,
    law: (Lanes, PreparedLaw),
    /// Where the spheres' sizes are read.
    sizes: S,
    timed: bool,
    /// The number of slabs.
    count: usize,
    /// The step's plan.
    tasks: &'a [Task],
    /// The boundaries between the chunks, in order.
    handovers: &'a [Mutex<Handover<'b>>],
    /// Each chunk's deferral, if it has one.
    deferrals: &'a [Option<Mutex<Deferral<'b>>>],
}

/// The time a task spent on pairs and on spheres.
#[derive(Default)]
struct Busy {
    /// On its slabs' pairs.
    pairs: Duration,
    /// On moving its spheres.
    spheres: Duration,
}

impl<'b, S: Sizes> Run<'_, 'b, S> {
    /// Does the `k`-th chunk's work (task `i`) in order over `span` (its
    /// spheres), with `input` its springs; gives its first slab to the
    /// boundary before it after its first piece of work, the units it defers
    /// to its deferral once it has completed them, its last slab to the
    /// boundary after it at its end, and then tells the deferral of the
    /// chunk before it that its own work is done; and runs each boundary it
    /// gives the second slab of, and each deferral that is ready when it
    /// gives to it. Gives back the tasks it ran, and the deferral it ran for
    /// the chunk before, with its time.
    fn chunk(
        &self,
        k: usize,
        i: usize,
        mut span: Span<'b>,
        (springs, groups): Input<'_>,
        batch: &mut PairBatch,
    ) -> (Vec<Done>, Option<Helped>) {
        let task = &self.tasks[i];
        let slabs = self.list.slabs();
        let mut done = Vec::new();
        let give = |done: &mut Vec<Done>, part, boundary: usize, side, batch: &mut PairBatch| {
            if let Some(ready) = Handover::give(&self.handovers[boundary], part, side) {
                done.push(self.boundary(ready, batch));
            }
        };
        let mut groups = groups.iter_mut();
        let (mut busy, mut moved) = (Busy::default(), Moved::default());
        let mut deferring = task
            .work
            .iter()
            .filter(|w| matches!(w, Work::Defer(_)))
            .count();
        let mut handed = Vec::with_capacity(deferring);
        for (n, &w) in task.work.iter().enumerate() {
            match w {
                Work::Pairs(s) => self.pairs(s, task, &mut span, springs, batch, &mut busy),
                Work::Move(u) => {
                    let unit = wavefront::unit_slabs(u, self.count);
                    let local = slabs[unit.start] - span.first..slabs[unit.end] - span.first;
                    let group = groups.next().expect("a group for each unit");
                    moved.then(self.move_slabs(unit, span.part(local), group, &mut busy));
                }
                Work::Defer(u) => {
                    // The units deferred are the first the chunk still holds.
                    let unit = wavefront::unit_slabs(u, self.count);
                    debug_assert_eq!(span.first, slabs[unit.start], "deferred from the front");
                    let (front, rest) = span.split_before(slabs[unit.end]);
                    span = rest;
                    handed.push(front);
                    deferring -= 1;
                    if deferring == 0 {
                        let deferral = self.deferrals[k]
                            .as_ref()
                            .expect("a deferral to hand on to");
                        let spans = std::mem::take(&mut handed);
                        if let Some(ready) = Deferral::hand_on(deferral, spans) {
                            done.push(self.deferred(ready));
                        }
                    }
                }
            }
            if n == 0 && k > 0 {
                let (first, rest) = span.split_before(slabs[task.slabs.start + 1]);
                span = rest;
                give(&mut done, first, k - 1, Side::Upper, batch);
            }
        }
        if k < self.handovers.len() {
            let (_, last) = span.split_before(slabs[task.slabs.end - 1]);
            give(&mut done, last, k, Side::Lower, batch);
        }
        done.push((i, (moved, busy.pairs, busy.spheres)));
        let before = k.checked_sub(1).and_then(|b| self.deferrals[b].as_ref());
        let helped = before.and_then(Deferral::helper_done).map(|ready| {
            let started = Instant::now();
            let deferred = self.deferred(ready);
            let helped = (deferred.0, started.elapsed());
            done.push(deferred);
            helped
        });
        (done, helped)
    }

    /// A boundary's work: the pairs of the chunk before's last slab over its
    /// spheres (that slab's and the next's), then the move of both slabs.
    fn boundary(
        &self,
        (i, mut spheres, (springs, groups)): Ready<'_>,
        batch: &mut PairBatch,
    ) -> Done {
        let task = &self.tasks[i];
        let mut busy = Busy::default();
        let mut moved = Moved::default();
        let s = task.paired.start;
        debug_assert_eq!(
            task.work,
            [Work::Pairs(s), Work::Move(task.slabs.end / 2)],
            "a boundary pairs its first slab and moves both"
        );
        self.pairs(s, task, &mut spheres, springs, batch, &mut busy);
        let Joined { lower, upper } = &mut spheres;
        for (t, (part, group)) in [lower, upper]
            .into_iter()
            .zip(groups.iter_mut())
            .enumerate()
        {
            let slab = task.slabs.start + t;
            moved.then(self.move_slabs(slab..slab + 1, part.part(0..part.len()), group, &mut busy));
        }
        (i, (moved, busy.pairs, busy.spheres))
    }

    /// A deferral's work: moving each unit's spheres, in order.
    fn deferred(&self, (i, spans, (_, groups)): Handed<'_>) -> Done {
        let task = &self.tasks[i];
        let mut busy = Busy::default();
        let mut moved = Moved::default();
        debug_assert_eq!(
            (task.work.len(), groups.len()),
            (spans.len(), spans.len()),
            "a span and a group for each unit"
        );
        for ((&w, span), group) in task.work.iter().zip(spans).zip(groups.iter_mut()) {
            if let Work::Move(u) = w {
                let unit = wavefront::unit_slabs(u, self.count);
                moved.then(self.move_slabs(unit, span, group, &mut busy));
            }
        }
        (i, (moved, busy.pairs, busy.spheres))
    }

    /// Moves the spheres of the slabs `run` (`span`) with `group` their body springs.
    fn move_slabs(
        &self,
        run: Range<usize>,
        span: Span<'_>,
        group: &mut BlockSprings,
        busy: &mut Busy,
    ) -> Moved {
        let ids = self.list.slabs()[run.start]..self.list.slabs()[run.end];
        let built = Built {
            at: &self.list.built_positions()[ids.clone()],
            near_wall: &self.scene.near_wall[ids],
        };
        time(self.timed, &mut busy.spheres, || {
            spheres::advance((span, self.sizes), built, self.scene, group)
        })
    }

    /// Slab `s`'s pairs over `spheres`, with `springs` those of the slabs
    /// `task` works the pairs of.
    fn pairs(
        &self,
        s: usize,
        task: &Task,
        spheres: &mut impl Spheres,
        springs: &mut [Vector3<f64>],
        batch: &mut PairBatch,
        busy: &mut Busy,
    ) {
        let slot = |s: usize| self.list.offsets[self.list.slabs()[s]] as usize;
        let base = slot(task.paired.start);
        let springs = &mut springs[slot(s) - base..slot(s + 1) - base];
        time(self.timed, &mut busy.pairs, || {
            let slab = Slab::new(self.list, (s, springs));
            slab.pairs((spheres, self.sizes), batch, self.law, self.scene.dt)
        });
    }
}

#[cfg(test)]
mod tests;
