//! The order of a step's work over the neighbour list's slabs (a slab's
//! pairs reach only itself and the next), cut into runs of slabs ("chunks"),
//! one task each. A chunk works its slabs as a wavefront: the first slab's
//! pairs, then for each odd slab `o` the pairs of `o + 1`, then of `o`, then
//! moves the spheres of `o` and `o + 1`, which are then complete. So each
//! sphere's slabs are worked while they are still in the cache, once a step,
//! where a pass over the even slabs, then one over the odd, each read them
//! from memory. The last
//! odd slab of a chunk reaches the next chunk's first, so it is left to a
//! short task at the boundary between them: the first piece of work of a
//! chunk after the first (its first slab's pairs) is the last to touch that
//! slab, and its last
//! slab is the chunk's own until it ends, so the boundary can run as soon as
//! the chunk before it has ended and the chunk after it has done its first
//! piece, beside whatever else the latter still has to do (its slabs then
//! are others).
//!
//! Cuts fall at even slabs only (a boundary's unit is an odd slab and the
//! even one after it), so one chunk's share of the work could move only by
//! two slabs at a time: on a bed of 28 slabs, one run did a tenth more than
//! the other. A chunk may therefore leave the moves of its first units, whose
//! spheres it completes early, to the chunk after it, which does them once
//! its own work is done (a deferral; the chunk that hands its units on does
//! them itself if the other has already finished): a share can then move by
//! one unit's spheres.
//!
//! Every order made here gives each sphere's pair forces in the same order
//! (for a sphere in an even slab `e`: `e`'s pairs, then `e − 1`'s; in an odd
//! slab `o`: `o − 1`'s, then `o`'s) and moves it by the same unit, so the
//! results are the same, bit for bit, for any cut into chunks, and the same
//! as working all even slabs, then all odd ones.

use std::ops::Range;

/// One piece of a task's work.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Work {
    /// Slab `s`'s pairs.
    Pairs(usize),
    /// Moving the spheres of a unit: unit 0 is slab 0, unit `u ≥ 1` the
    /// slabs `2u − 1` and `2u` (the last has one slab if the count is even).
    Move(usize),
    /// Handing the spheres of a unit, their pairs all worked, to the task
    /// that moves them later (see [`Kind::Deferred`]).
    Defer(usize),
}

impl Work {
    /// The unit it moves, if it is a move.
    pub(super) fn moved(self) -> Option<usize> {
        match self {
            Work::Move(u) => Some(u),
            Work::Pairs(_) | Work::Defer(_) => None,
        }
    }

    /// The slab whose pairs it works, if it works pairs.
    #[cfg(test)]
    fn paired(self) -> Option<usize> {
        match self {
            Work::Pairs(s) => Some(s),
            Work::Move(_) | Work::Defer(_) => None,
        }
    }

    /// The unit it hands on, if it is a deferral.
    #[cfg(test)]
    fn deferred(self) -> Option<usize> {
        match self {
            Work::Defer(u) => Some(u),
            Work::Pairs(_) | Work::Move(_) => None,
        }
    }
}

/// The slabs of move unit `u`, of `count` slabs.
pub(super) fn unit_slabs(u: usize, count: usize) -> Range<usize> {
    if u == 0 {
        0..1.min(count)
    } else {
        2 * u - 1..(2 * u + 1).min(count)
    }
}

/// What a task is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    /// A run of slabs, worked as a wavefront.
    Chunk,
    /// The boundary between two chunks: its slabs are the chunk before's
    /// last and the chunk after's first.
    Boundary,
    /// The moves of a chunk's first units, which the chunk hands on
    /// ([`Work::Defer`]) for the chunk after it to do once that has done its
    /// own work: a chunk's share of the work can so be cut finer than the
    /// two slabs between one even cut and the next.
    Deferred,
}

/// A task's spheres (those of its slabs) and its work, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Task {
    /// The slabs whose spheres it reads and moves.
    pub slabs: Range<usize>,
    /// The slabs whose pairs it works (in plan order, the tasks' runs of
    /// them follow one another from slab 0).
    pub paired: Range<usize>,
    /// Its work, in order.
    pub work: Vec<Work>,
    /// What it is.
    pub kind: Kind,
}

/// Where a step's slabs are cut into chunks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) struct Cuts {
    /// 0, then even cuts at least 2 apart, then the slab count (which may
    /// be 1 past the last cut).
    pub bounds: Vec<usize>,
    /// For each chunk but the last, how many of the units it moves itself
    /// (its first ones, [`own_units`]) it leaves to the chunk after it.
    pub deferred: Vec<usize>,
}

/// The move units a chunk of the slabs `a..b` (of `count`) moves itself: all
/// but the one its boundary before it moves (with slab `a`) and the one its
/// boundary after it moves (with slab `b − 1`).
pub(super) fn own_units(count: usize, a: usize, b: usize) -> Range<usize> {
    let first = if a == 0 { 0 } else { a / 2 + 1 };
    let end = if b == count { 1 + count / 2 } else { b / 2 };
    first..end.max(first)
}

/// The tasks of a step over `count` slabs cut as `cuts` says, in the order
/// of the units they move: the first chunk's deferred moves, the first
/// chunk, the boundary after it, the next chunk's deferred moves, the next
/// chunk…
pub(super) fn plan(count: usize, cuts: &Cuts) -> Vec<Task> {
    let bounds = &cuts.bounds;
    debug_assert!(
        bounds.first() == Some(&0)
            && bounds.last() == Some(&count)
            && bounds[1..bounds.len() - 1].iter().all(|&b| b % 2 == 0)
            && bounds.windows(2).all(|w| w[1] > w[0])
            && bounds.windows(2).rev().skip(1).all(|w| w[1] >= w[0] + 2)
            && cuts.deferred.len() + 2 == bounds.len(),
        "cuts {cuts:?} of {count} slabs"
    );
    let mut tasks = Vec::new();
    for (i, chunk) in bounds.windows(2).enumerate() {
        let (a, b) = (chunk[0], chunk[1]);
        if i > 0 {
            // The boundary at `a`: the odd slab before it, then its unit.
            tasks.push(Task {
                slabs: a - 1..(a + 1).min(count),
                paired: a - 1..a,
                work: vec![Work::Pairs(a - 1), Work::Move(a / 2)],
                kind: Kind::Boundary,
            });
        }
        let last = b == count;
        let mut work = vec![Work::Pairs(a)];
        if a == 0 {
            work.push(Work::Move(0));
        }
        // Each odd slab but one reaching the next chunk.
        for o in (a + 1..b).step_by(2).filter(|&o| last || o + 1 < b) {
            if o + 1 < count {
                work.push(Work::Pairs(o + 1));
            }
            work.extend([Work::Pairs(o), Work::Move(o.div_ceil(2))]);
        }
        let own = own_units(count, a, b);
        let deferred = cuts.deferred.get(i).copied().unwrap_or(0);
        debug_assert!(
            deferred <= own.len(),
            "cuts {cuts:?}: chunk {i} defers too many"
        );
        let left = own.start..own.start + deferred.min(own.len());
        if !left.is_empty() {
            for w in &mut work {
                if let Work::Move(u) = *w {
                    if left.contains(&u) {
                        *w = Work::Defer(u);
                    }
                }
            }
            tasks.push(Task {
                slabs: unit_slabs(left.start, count).start..unit_slabs(left.end - 1, count).end,
                paired: a..a,
                work: left.map(Work::Move).collect(),
                kind: Kind::Deferred,
            });
        }
        tasks.push(Task {
            slabs: a..b,
            // All but the odd slab the boundary after it works.
            paired: a..if last { b } else { b - 1 },
            work,
            kind: Kind::Chunk,
        });
    }
    tasks
}

/// The work of a step's slabs, as the cuts weigh it: a listed pair and a
/// sphere's move count about the same (the balance learns the rest).
pub(super) struct Load<'a> {
    /// The pairs of the slabs before slab `s` (ascending, for `s` up to the count).
    pub pairs_before: &'a dyn Fn(usize) -> u64,
    /// Their spheres.
    pub spheres_before: &'a dyn Fn(usize) -> u64,
}

impl Load<'_> {
    /// The spheres of the slabs `slabs`.
    fn spheres(&self, slabs: Range<usize>) -> u64 {
        (self.spheres_before)(slabs.end) - (self.spheres_before)(slabs.start)
    }

    /// The work of `task`, of a plan over `count` slabs.
    pub fn of(&self, task: &Task, count: usize) -> u64 {
        task.work
            .iter()
            .map(|&w| match w {
                Work::Pairs(s) => (self.pairs_before)(s + 1) - (self.pairs_before)(s),
                Work::Move(u) => self.spheres(unit_slabs(u, count)),
                Work::Defer(_) => 0,
            })
            .sum()
    }
}

/// How fast a step's runs go, as the balance has learned it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Pace {
    /// Each run's speed, in estimated work a second (only the ratios count).
    pub speeds: Vec<f64>,
    /// What a deferred sphere's move costs the run that does it, in
    /// estimated work (a move of its own counts 1; a deferred one mostly
    /// more, its spheres last worked by another thread).
    pub deferred_cost: f64,
}

/// Cuts for `count` slabs into as many chunks as `pace` has runs, the work
/// weighed by `load`. Each cut in turn is the even slab, and the units the
/// chunk before it leaves to the chunk after, for which the chunk before
/// it (its boundary after it worked by it, as it mostly is, and the
/// deferral from the chunk before it by it) and the chunks after it (as if
/// they shared their work in proportion to their speeds, the deferral at
/// its cost) end soonest, leaving the chunk before two slabs and one slab
/// after it (a cut none fits is left out, so there may be fewer chunks).
/// A tie cuts at the first, so the cut is the same each time.
pub(super) fn cuts(count: usize, pace: &Pace, load: &Load<'_>) -> Cuts {
    let total = (load.pairs_before)(count) + (load.spheres_before)(count);
    let mut cuts = Cuts {
        bounds: vec![0],
        deferred: Vec::new(),
    };
    // Where the chunk being cut starts, and the work it was left.
    let (mut start, mut received) = (0, 0.0);
    for (k, &speed) in pace
        .speeds
        .iter()
        .enumerate()
        .take(pace.speeds.len().saturating_sub(1))
    {
        let later: f64 = pace.speeds[k + 1..].iter().sum();
        let a = *cuts.bounds.last().unwrap_or(&0);
        // (when it ends, cut, units deferred, their spheres)
        let mut best: Option<(f64, usize, usize, u64)> = None;
        for e in (a + 2..count).step_by(2) {
            // Up to the boundary at `e`: its pairs and both its slabs' spheres.
            let through = (load.pairs_before)(e) + (load.spheres_before)(e + 1);
            let own = own_units(count, a, e);
            let first = unit_slabs(own.start, count).start;
            for deferred in 0..=own.len() {
                let left = match deferred {
                    0 => 0,
                    d => load.spheres(first..unit_slabs(own.start + d - 1, count).end),
                };
                let mine = (through - start - left) as f64 + received;
                let theirs = (total - through) as f64 + pace.deferred_cost * left as f64;
                let ends = (mine / speed).max(theirs / later);
                if best.is_none_or(|(soonest, ..)| ends < soonest) {
                    best = Some((ends, e, deferred, left));
                }
            }
        }
        let Some((_, e, deferred, left)) = best else {
            break;
        };
        cuts.bounds.push(e);
        cuts.deferred.push(deferred);
        start = (load.pairs_before)(e) + (load.spheres_before)(e + 1);
        received = pace.deferred_cost * left as f64;
    }
    cuts.bounds.push(count);
    cuts
}

/// Every cut of `count` slabs into chunks [`plan`] accepts, each chunk
/// but the last deferring none, one or all of its own units.
#[cfg(test)]
pub(super) fn every_cuts(count: usize) -> Vec<Cuts> {
    let inner: Vec<usize> = (2..count).step_by(2).collect();
    let mut all = Vec::new();
    for mask in 0..1u32 << inner.len() {
        let mut bounds = vec![0];
        bounds.extend(
            inner
                .iter()
                .enumerate()
                .filter(|(k, _)| mask & (1 << k) != 0)
                .map(|(_, &s)| s),
        );
        bounds.push(count);
        let mut options = vec![Vec::new()];
        for w in bounds.windows(2).take(bounds.len() - 2) {
            let own = own_units(count, w[0], w[1]).len();
            let mut choices = vec![0, 1.min(own), own];
            choices.dedup();
            options = options
                .iter()
                .flat_map(|d: &Vec<usize>| {
                    choices.iter().map(move |&c| [d.clone(), vec![c]].concat())
                })
                .collect();
        }
        all.extend(options.into_iter().map(|deferred| Cuts {
            bounds: bounds.clone(),
            deferred,
        }));
    }
    all
}

#[cfg(test)]
mod tests {
    use super::*;

    /// How many move units `count` slabs make.
    fn units(count: usize) -> usize {
        if count == 0 {
            0
        } else {
            1 + count / 2
        }
    }

    /// The slabs a piece of work reaches.
    fn reached(w: Work, count: usize) -> Range<usize> {
        match w {
            Work::Pairs(s) => s..(s + 2).min(count),
            Work::Move(u) | Work::Defer(u) => unit_slabs(u, count),
        }
    }

    #[test]
    fn every_cut_adds_each_spheres_forces_in_one_order_and_moves_it_once_after_them() {
        let mut deferrals = 0;
        for count in 1..=11 {
            for cuts in every_cuts(count) {
                let tasks = plan(count, &cuts);
                let context = format!("{count} slabs, cuts {cuts:?}");
                // The chunks may run in any order, and each boundary beside
                // the chunk after it once that has done its first piece, and
                // each deferral once its chunk has handed its units on:
                // apart from their slabs (below), so as if after all chunks.
                let of = |kind: Kind| tasks.iter().filter(move |t| t.kind == kind);
                let mut order: Vec<&Task> = of(Kind::Chunk).collect();
                order.extend(tasks.iter().filter(|t| t.kind != Kind::Chunk));
                // Whose pairs reach each slab, in the order they must come.
                let want = |t: usize| match t {
                    0 => vec![0],
                    t if t % 2 == 0 => vec![t, t - 1],
                    t => vec![t - 1, t],
                };
                let mut seen: Vec<Vec<usize>> = vec![Vec::new(); count];
                let mut moved = vec![0; count];
                let mut handed = vec![false; count];
                let mut paired = vec![0; count];
                for task in &order {
                    for &w in &task.work {
                        for t in reached(w, count) {
                            assert!(task.slabs.contains(&t), "{context}: {task:?}");
                            // Only a deferral moves what was handed on.
                            let deferred = task.kind == Kind::Deferred;
                            assert_eq!(handed[t], deferred, "{context}: slab {t} in {task:?}");
                        }
                        match w {
                            Work::Pairs(s) => {
                                paired[s] += 1;
                                for t in reached(w, count) {
                                    assert_eq!(
                                        moved[t], 0,
                                        "{context}: slab {t} paired after moving"
                                    );
                                    seen[t].push(s);
                                }
                            }
                            Work::Move(_) | Work::Defer(_) => {
                                for t in reached(w, count) {
                                    assert_eq!(seen[t], want(t), "{context}: slab {t} moved early");
                                    if matches!(w, Work::Move(_)) {
                                        moved[t] += 1;
                                    }
                                    if matches!(w, Work::Defer(_)) {
                                        handed[t] = true;
                                    }
                                }
                            }
                        }
                    }
                }
                assert!(paired.iter().all(|&n| n == 1), "{context}: {paired:?}");
                let mut next = 0;
                for task in &tasks {
                    assert_eq!(task.paired.start, next, "{context}: {task:?}");
                    next = task.paired.end;
                    let mut works: Vec<usize> =
                        task.work.iter().filter_map(|w| w.paired()).collect();
                    works.sort_unstable();
                    assert_eq!(works, task.paired.clone().collect::<Vec<_>>(), "{context}");
                }
                assert_eq!(next, count, "{context}");
                assert!(moved.iter().all(|&n| n == 1), "{context}: {moved:?}");
                // Units in order, so the intruder contacts come in sphere order.
                let moved_units: Vec<usize> = tasks
                    .iter()
                    .flat_map(|t| &t.work)
                    .filter_map(|w| w.moved())
                    .collect();
                assert_eq!(
                    moved_units,
                    (0..units(count)).collect::<Vec<_>>(),
                    "{context}"
                );
                // The chunks' spheres apart, and each boundary's the last
                // slab of the chunk before and the first of the chunk after,
                // which that chunk's work after its first piece never reaches.
                let chunks: Vec<&Task> = of(Kind::Chunk).collect();
                assert!(
                    chunks
                        .windows(2)
                        .all(|w| w[0].slabs.end <= w[1].slabs.start),
                    "{context}"
                );
                for (k, boundary) in of(Kind::Boundary).enumerate() {
                    let (before, after) = (chunks[k], chunks[k + 1]);
                    let a = after.slabs.start;
                    assert_eq!(boundary.slabs, a - 1..a + 1, "{context}: {boundary:?}");
                    assert_eq!(before.slabs.end, a, "{context}: {before:?}");
                    assert_eq!(after.work[0], Work::Pairs(a), "{context}: {after:?}");
                    for &w in &after.work[1..] {
                        let reached = reached(w, count);
                        assert!(reached.start > a, "{context}: {after:?} reaches slab {a}");
                    }
                }
                // Each deferral right before its chunk, which hands it its
                // first units, in order, at the front of what it still holds.
                for (i, task) in tasks.iter().enumerate() {
                    if task.kind != Kind::Deferred {
                        continue;
                    }
                    deferrals += 1;
                    let chunk = &tasks[i + 1];
                    assert_eq!(chunk.kind, Kind::Chunk, "{context}");
                    let handed: Vec<usize> =
                        chunk.work.iter().filter_map(|w| w.deferred()).collect();
                    let moves: Vec<Work> = handed.iter().map(|&u| Work::Move(u)).collect();
                    assert_eq!(task.work, moves, "{context}");
                    let a = chunk.slabs.start;
                    let front = if a == 0 { 0 } else { a + 1 };
                    assert_eq!(task.slabs.start, front, "{context}: {task:?}");
                }
            }
        }
        assert!(deferrals > 100, "{deferrals} deferrals");
    }

    /// A load of `pair` pairs and `sphere` spheres a slab.
    fn flat(pair: u64, sphere: u64) -> (impl Fn(usize) -> u64, impl Fn(usize) -> u64) {
        (move |s| pair * s as u64, move |s| sphere * s as u64)
    }

    /// Runs of `speeds`, a deferred move costing `deferred_cost`.
    fn pace(speeds: &[f64], deferred_cost: f64) -> Pace {
        Pace {
            speeds: speeds.to_vec(),
            deferred_cost,
        }
    }

    #[test]
    fn cuts_end_the_runs_soonest_and_never_leave_an_empty_chunk() {
        let (pairs, spheres) = flat(10, 10);
        let load = Load {
            pairs_before: &pairs,
            spheres_before: &spheres,
        };
        let cut = |count, pace: Pace| {
            let cuts = cuts(count, &pace, &load);
            (cuts.bounds, cuts.deferred)
        };
        assert_eq!(cut(10, pace(&[1.0], 1.0)), (vec![0, 10], vec![]));
        // Half of 200 each: the boundary at 6 with the chunk's first two
        // units (slabs 0–2) left to the next, 60 pairs + 70 spheres − 30.
        assert_eq!(cut(10, pace(&[1.0, 1.0], 1.0)), (vec![0, 6, 10], vec![2]));
        // A deferred move at twice the cost: 90 and 110 without one is the
        // soonest (deferring 30 would leave the second 130).
        assert_eq!(cut(10, pace(&[1.0, 1.0], 2.0)), (vec![0, 4, 10], vec![0]));
        // The second run three times as fast: 50 and 150.
        assert_eq!(cut(10, pace(&[1.0, 3.0], 2.0)), (vec![0, 2, 10], vec![0]));
        // The one cut of 3 slabs leaves the first chunk 50 of 60: its first
        // slab's move goes to the next.
        assert_eq!(cut(3, pace(&[1.0; 4], 1.0)), (vec![0, 2, 3], vec![1]));
        assert_eq!(cut(1, pace(&[1.0; 2], 1.0)), (vec![0, 1], vec![]));
        for count in 1..20 {
            for chunks in 1..8 {
                let even = vec![1.0; chunks];
                let growing: Vec<f64> = (1..=chunks).map(|k| k as f64).collect();
                for (speeds, cost) in [(even, 1.0), (growing, 2.0)] {
                    let Cuts {
                        bounds: b,
                        deferred,
                    } = cuts(count, &pace(&speeds, cost), &load);
                    assert!(b.windows(2).all(|w| w[1] > w[0]), "{b:?}");
                    assert!(b[1..b.len() - 1].iter().all(|&s| s % 2 == 0), "{b:?}");
                    assert!(
                        b.windows(2).take(b.len() - 2).all(|w| w[1] >= w[0] + 2),
                        "{b:?}"
                    );
                    assert!(b.len() <= chunks + 1, "{b:?}");
                    assert_eq!(deferred.len() + 2, b.len(), "{b:?} {deferred:?}");
                    for (w, &d) in b.windows(2).zip(&deferred) {
                        assert!(
                            d <= own_units(count, w[0], w[1]).len(),
                            "{b:?} {deferred:?}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn a_task_weighs_the_pairs_it_works_and_the_spheres_it_moves() {
        let (pairs, spheres) = flat(3, 1);
        let load = Load {
            pairs_before: &pairs,
            spheres_before: &spheres,
        };
        let count = 10;
        let cuts = Cuts {
            bounds: vec![0, 6, count],
            deferred: vec![2],
        };
        let tasks = plan(count, &cuts);
        let weights: Vec<(Kind, u64)> = tasks.iter().map(|t| (t.kind, load.of(t, count))).collect();
        // Slabs 0–2 moved by the deferral; slabs 0–4's pairs and 3–4 moved
        // by the first chunk; the boundary slab 5's pairs and 5–6 moved.
        assert_eq!(
            weights,
            vec![
                (Kind::Deferred, 3),
                (Kind::Chunk, 15 + 2),
                (Kind::Boundary, 3 + 2),
                (Kind::Chunk, 12 + 3),
            ]
        );
        let sum: u64 = weights.iter().map(|(_, w)| w).sum();
        assert_eq!(sum, pairs(count) + spheres(count));
    }
}
