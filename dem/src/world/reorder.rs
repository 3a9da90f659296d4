//! Neighbour rebuilds: the spheres re-sorted by cell (every per-sphere array
//! permuted alike), a fresh list, and each surviving contact's spring carried
//! over from the old list.

use super::{forces, DemWorld, BLOCK};
use crate::grid::Grid;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::ops::Range;

/// `items` in `order`: the k-th becomes `items[order[k]]`.
fn permute<T: Copy + Send + Sync>(items: &mut Vec<T>, order: &[usize]) {
    let sorted: Vec<T> = order.par_iter().map(|&i| items[i]).collect();
    *items = sorted;
}

impl DemWorld {
    /// Re-sorts the spheres by cell and rebuilds the list, carrying each
    /// surviving contact's spring over.
    pub(super) fn rebuild_neighbours(&mut self) {
        let p = &mut self.particles;
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let grid = Grid::new(&p.position, 2.0 * r_max + self.skin);
        let order = &grid.order;
        permute(&mut p.position, order);
        permute(&mut p.velocity, order);
        permute(&mut p.angular_velocity, order);
        permute(&mut p.radius, order);
        permute(&mut p.mass, order);
        permute(&mut self.original_ids, order);
        self.body_springs.reorder(order);
        let fresh = NeighbourList::build(&grid, &p.position, &p.radius, self.skin);
        let (old, old_springs) = (&self.neighbours, &self.pair_history);
        let carried = old.len() == order.len();
        // Filled in place, block by block, so that no task allocates.
        let mut springs = vec![Vector3::zeros(); fresh.indices.len()];
        let blocks = blocks(order.len());
        let ends = blocks.iter().map(|b| fresh.offsets[b.end] as usize);
        let pieces = forces::pieces(&mut springs, ends);
        blocks
            .into_par_iter()
            .zip(pieces)
            .for_each(|(rows, piece)| {
                let base = fresh.offsets[rows.start] as usize;
                for a in rows {
                    for s in fresh.slots(a) {
                        let (i, j) = (order[a], order[fresh.indices[s] as usize]);
                        let found = |i: usize, j: usize| {
                            carried
                                .then(|| old.slot(i, j))
                                .flatten()
                                .map(|s| old_springs[s])
                        };
                        // A spring is seen from the lower-indexed sphere: flip it if they swapped.
                        let spring = if i < j {
                            found(i, j)
                        } else {
                            found(j, i).map(|s| -s)
                        };
                        piece[s - base] = spring.unwrap_or_else(Vector3::zeros);
                    }
                }
            });
        self.pair_history = springs;
        self.neighbours = fresh;
        self.wall_reach.clear();
        self.list_stale = false;
    }
}

/// The blocks of `n` spheres.
fn blocks(n: usize) -> Vec<Range<usize>> {
    (0..n)
        .step_by(BLOCK)
        .map(|a| a..(a + BLOCK).min(n))
        .collect()
}
