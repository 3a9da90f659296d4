//! Neighbour rebuilds: the spheres re-sorted by cell (every per-sphere array
//! permuted alike), a fresh list, and each surviving contact's spring carried
//! over from the old list.

use super::DemWorld;
use crate::dem::grid::Grid;
use crate::dem::neighbours::NeighbourList;
use nalgebra::Vector3;
use rayon::prelude::*;

/// `items` in `order`: the k-th becomes `items[order[k]]`.
fn permute<T: Copy + Send + Sync>(items: &mut Vec<T>, order: &[usize]) {
    let sorted: Vec<T> = order.par_iter().map(|&i| items[i]).collect();
    *items = sorted;
}

impl DemWorld {
    /// Re-sorts the spheres by cell and rebuilds the list, carrying each
    /// surviving contact's spring over.
    pub(super) fn rebuild_neighbours(&mut self) {
        // The scratch is sized again at the next step; free it while both lists live.
        self.pair_forces = Vec::new();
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
        let bodies = self.walls.len() + self.intruders.len();
        let body_springs = &self.wall_history;
        self.wall_history = order
            .iter()
            .flat_map(|&i| body_springs[i * bodies..(i + 1) * bodies].iter().copied())
            .collect();
        let fresh = NeighbourList::build(&grid, &p.position, &p.radius, self.skin);
        let (old, old_springs) = (&self.neighbours, &self.pair_history);
        let carried = old.len() == order.len();
        self.pair_history = (0..order.len())
            .into_par_iter()
            .flat_map_iter(|a| {
                fresh.row(a).iter().map(move |&b| {
                    let (i, j) = (order[a], order[b as usize]);
                    let found = |i: usize, j: usize| {
                        carried
                            .then(|| old.slot(i, j))
                            .flatten()
                            .map(|s| old_springs[s])
                    };
                    // A spring is seen from the lower-indexed sphere: flip it if they swapped.
                    if i < j {
                        found(i, j)
                    } else {
                        found(j, i).map(|s| -s)
                    }
                    .unwrap_or_else(Vector3::zeros)
                })
            })
            .collect();
        self.neighbours = fresh;
    }
}
