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
}

/// The slabs of move unit `u`, of `count` slabs.
pub(super) fn unit_slabs(u: usize, count: usize) -> Range<usize> {
    if u == 0 {
        0..1.min(count)
    } else {
        2 * u - 1..(2 * u + 1).min(count)
    }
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
    /// Whether it is a boundary between two chunks, whose slabs are the
    /// chunk before's last and the chunk after's first.
    pub boundary: bool,
}

/// The tasks of a step over `count` slabs cut into chunks at `bounds` (0,
/// then even cuts at least 2 apart, then `count`, which may be 1 past the
/// last cut), in the order of the units they move: the first chunk, the
/// boundary after it, the next chunk…
pub(super) fn plan(count: usize, bounds: &[usize]) -> Vec<Task> {
    debug_assert!(
        bounds.first() == Some(&0)
            && bounds.last() == Some(&count)
            && bounds[1..bounds.len() - 1].iter().all(|&b| b % 2 == 0)
            && bounds.windows(2).all(|w| w[1] > w[0])
            && bounds.windows(2).rev().skip(1).all(|w| w[1] >= w[0] + 2),
        "bounds {bounds:?} of {count} slabs"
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
                boundary: true,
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
        tasks.push(Task {
            slabs: a..b,
            // All but the odd slab the boundary after it works.
            paired: a..if last { b } else { b - 1 },
            work,
            boundary: false,
        });
    }
    tasks
}

/// Cuts for `count` slabs into chunks at `aims` (each cut's share of the
/// work before it, ascending), `work(s)` being the work before slab `s`
/// (ascending): each cut the even slab nearest its aim that leaves the
/// chunk before it two slabs and one slab after it (a cut none fits is
/// left out, so there may be fewer chunks); bounds for [`plan`].
pub(super) fn bounds(count: usize, aims: &[f64], work: impl Fn(usize) -> u64) -> Vec<usize> {
    let total = work(count) as f64;
    let mut cuts = vec![0];
    for aim in aims {
        let aim = total * aim;
        let previous = *cuts.last().unwrap_or(&0);
        let off = |s: &usize| (work(*s) as f64 - aim).abs();
        // The first of the nearest, so that a tie cuts the same way each time.
        let cut = (previous + 2..count)
            .step_by(2)
            .min_by(|a, b| off(a).total_cmp(&off(b)));
        if let Some(cut) = cut {
            cuts.push(cut);
        }
    }
    cuts.push(count);
    cuts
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

    /// Every cut of `count` slabs into chunks [`plan`] accepts.
    fn every_bounds(count: usize) -> Vec<Vec<usize>> {
        let inner: Vec<usize> = (2..count).step_by(2).collect();
        (0..1u32 << inner.len())
            .map(|mask| {
                let mut b = vec![0];
                b.extend(
                    inner
                        .iter()
                        .enumerate()
                        .filter(|(k, _)| mask & (1 << k) != 0)
                        .map(|(_, &s)| s),
                );
                b.push(count);
                b
            })
            .collect()
    }

    #[test]
    fn every_cut_adds_each_spheres_forces_in_one_order_and_moves_it_once_after_them() {
        for count in 1..=11 {
            for bounds in every_bounds(count) {
                let tasks = plan(count, &bounds);
                let context = format!("{count} slabs, bounds {bounds:?}");
                // The chunks may run in any order, and each boundary beside
                // the chunk after it once that has done its first piece:
                // apart from its slabs (below), so as if after all chunks.
                let mut order: Vec<&Task> = tasks.iter().filter(|t| !t.boundary).collect();
                order.extend(tasks.iter().filter(|t| t.boundary));
                // Whose pairs reach each slab, in the order they must come.
                let want = |t: usize| match t {
                    0 => vec![0],
                    t if t % 2 == 0 => vec![t, t - 1],
                    t => vec![t - 1, t],
                };
                let mut seen: Vec<Vec<usize>> = vec![Vec::new(); count];
                let mut moved = vec![0; count];
                let mut paired = vec![0; count];
                for task in &order {
                    for &w in &task.work {
                        match w {
                            Work::Pairs(s) => {
                                paired[s] += 1;
                                for t in s..(s + 2).min(count) {
                                    assert!(task.slabs.contains(&t), "{context}: {task:?}");
                                    assert_eq!(
                                        moved[t], 0,
                                        "{context}: slab {t} paired after moving"
                                    );
                                    seen[t].push(s);
                                }
                            }
                            Work::Move(u) => {
                                for t in unit_slabs(u, count) {
                                    assert!(task.slabs.contains(&t), "{context}: {task:?}");
                                    assert_eq!(seen[t], want(t), "{context}: slab {t} moved early");
                                    moved[t] += 1;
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
                    let mut works: Vec<usize> = task
                        .work
                        .iter()
                        .filter_map(|w| match w {
                            Work::Pairs(s) => Some(*s),
                            Work::Move(_) => None,
                        })
                        .collect();
                    works.sort_unstable();
                    assert_eq!(works, task.paired.clone().collect::<Vec<_>>(), "{context}");
                }
                assert_eq!(next, count, "{context}");
                assert!(moved.iter().all(|&n| n == 1), "{context}: {moved:?}");
                // Units in order, so the intruder contacts come in sphere order.
                let moved_units: Vec<usize> = tasks
                    .iter()
                    .flat_map(|t| &t.work)
                    .filter_map(|w| match w {
                        Work::Move(u) => Some(*u),
                        Work::Pairs(_) => None,
                    })
                    .collect();
                assert_eq!(
                    moved_units,
                    (0..units(count)).collect::<Vec<_>>(),
                    "{context}"
                );
                // The chunks' spheres apart, and each boundary's the last
                // slab of the chunk before and the first of the chunk after,
                // which that chunk's work after its first piece never reaches.
                let chunks: Vec<&Task> = tasks.iter().filter(|t| !t.boundary).collect();
                assert!(
                    chunks
                        .windows(2)
                        .all(|w| w[0].slabs.end <= w[1].slabs.start),
                    "{context}"
                );
                for (k, boundary) in tasks.iter().filter(|t| t.boundary).enumerate() {
                    let (before, after) = (chunks[k], chunks[k + 1]);
                    let a = after.slabs.start;
                    assert_eq!(boundary.slabs, a - 1..a + 1, "{context}: {boundary:?}");
                    assert_eq!(before.slabs.end, a, "{context}: {before:?}");
                    assert_eq!(after.work[0], Work::Pairs(a), "{context}: {after:?}");
                    for &w in &after.work[1..] {
                        let reached = match w {
                            Work::Pairs(s) => s..s + 2,
                            Work::Move(u) => unit_slabs(u, count),
                        };
                        assert!(reached.start > a, "{context}: {after:?} reaches slab {a}");
                    }
                }
            }
        }
    }

    #[test]
    fn bounds_cut_even_slabs_nearest_their_aims_and_never_an_empty_chunk() {
        let even = |s: usize| 10 * s as u64;
        assert_eq!(bounds(10, &[], even), vec![0, 10]);
        assert_eq!(bounds(10, &[0.5], even), vec![0, 4, 10]);
        assert_eq!(bounds(10, &[0.6], even), vec![0, 6, 10]);
        assert_eq!(bounds(10, &[0.25, 0.5, 0.75], even), vec![0, 2, 4, 8, 10]);
        assert_eq!(bounds(3, &[0.25, 0.5, 0.75], even), vec![0, 2, 3]);
        assert_eq!(bounds(1, &[0.5], even), vec![0, 1]);
        // Work growing along the slabs: half of it is past the middle slab;
        // a slow first run (a tenth of the work) gets fewer slabs still.
        let steep = |s: usize| (s * s) as u64;
        assert_eq!(bounds(20, &[0.5], steep), vec![0, 14, 20]);
        assert_eq!(bounds(20, &[0.1], steep), vec![0, 6, 20]);
        for count in 1..20 {
            for chunks in 1..8 {
                let aims: Vec<f64> = (1..chunks).map(|i| i as f64 / chunks as f64).collect();
                for aims in [aims.clone(), aims.iter().map(|a| a * a).collect()] {
                    let b = bounds(count, &aims, even);
                    assert!(b.windows(2).all(|w| w[1] > w[0]), "{b:?}");
                    assert!(b[1..b.len() - 1].iter().all(|&s| s % 2 == 0), "{b:?}");
                    assert!(
                        b.windows(2).take(b.len() - 2).all(|w| w[1] >= w[0] + 2),
                        "{b:?}"
                    );
                    assert!(b.len() <= chunks + 1, "{b:?}");
                }
            }
        }
    }
}
