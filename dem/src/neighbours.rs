//! Neighbour search: a Verlet list with a skin over a flat cell grid, rebuilt
//! when any particle has moved more than half the skin. The list is a "half"
//! list: each pair appears once, in the row of its lower-indexed particle, rows
//! ascending; each particle also knows the slots of its pairs in lower rows
//! (ascending by neighbour), so it can sum its pair forces in a fixed order.

use super::grid::Grid;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Particles per task when rows are built in parallel.
const BLOCK: usize = 1024;

/// The pairs of every particle, in compressed rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourList {
    /// Row starts: particle i's neighbours with a larger index are
    /// `indices[offsets[i]..offsets[i + 1]]`; a pair's slot is its place there.
    pub offsets: Vec<u32>,
    /// Neighbour indices, ascending within each row, each larger than its row's.
    pub indices: Vec<u32>,
    /// Starts of the rows of `lower_slots`.
    lower_offsets: Vec<u32>,
    /// Particle i's pairs with smaller-indexed neighbours, as slots in their
    /// rows, ascending by neighbour: `lower_slots[lower_offsets[i]..lower_offsets[i + 1]]`.
    lower_slots: Vec<u32>,
    /// Positions when the list was built.
    built_at: Vec<Vector3<f64>>,
    /// Skin distance, m.
    skin: f64,
}

/// A count or index as `u32` (lists beyond 2³² pairs are out of scope).
fn small(k: usize) -> u32 {
    u32::try_from(k).expect("fewer than 2^32 particles and pairs")
}

/// What a neighbour search looks through.
struct Search<'a> {
    grid: &'a Grid,
    positions: &'a [Vector3<f64>],
    radii: &'a [f64],
    skin: f64,
}

impl Search<'_> {
    /// Calls `found` with each neighbour of `a` above it, by cell, then index.
    fn above(&self, a: usize, mut found: impl FnMut(usize)) {
        let (grid, positions, radii) = (self.grid, self.positions, self.radii);
        let c = grid.cell_of(grid.order[a]);
        let span = |axis: usize| c[axis].saturating_sub(1)..=(c[axis] + 1).min(grid.dims[axis] - 1);
        for cx in span(0) {
            for cy in span(1) {
                for cz in span(2) {
                    let cell = grid.flat([cx, cy, cz]);
                    let (start, end) = (grid.starts[cell], grid.starts[cell + 1]);
                    for b in start.max(a + 1)..end {
                        let reach = radii[a] + radii[b] + self.skin;
                        if (positions[b] - positions[a]).norm_squared() < reach * reach {
                            found(b);
                        }
                    }
                }
            }
        }
    }
}

impl NeighbourList {
    /// Builds the list of pairs closer than `r_i + r_j + skin`; `positions` and
    /// `radii` are in `grid.order` (the grid was made from the same spheres in
    /// their former order, with cells at least `2 r_max + skin` wide). The rows
    /// are counted, then filled in place, so that no task allocates.
    pub fn build(grid: &Grid, positions: &[Vector3<f64>], radii: &[f64], skin: f64) -> Self {
        let n = positions.len();
        let search = Search {
            grid,
            positions,
            radii,
            skin,
        };
        let mut offsets = vec![0u32; n + 1];
        offsets[1..]
            .par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(block, counts)| {
                for (k, count) in counts.iter_mut().enumerate() {
                    search.above(block * BLOCK + k, |_| *count += 1);
                }
            });
        for k in 1..offsets.len() {
            offsets[k] = small(offsets[k] as usize + offsets[k - 1] as usize);
        }
        let mut indices = vec![0u32; offsets.last().map_or(0, |&end| end as usize)];
        let mut rest = indices.as_mut_slice();
        let mut pieces = Vec::with_capacity(n.div_ceil(BLOCK));
        for from in (0..n).step_by(BLOCK) {
            let len = offsets[(from + BLOCK).min(n)] - offsets[from];
            let (piece, tail) = std::mem::take(&mut rest).split_at_mut(len as usize);
            pieces.push((from, piece));
            rest = tail;
        }
        pieces.into_par_iter().for_each(|(from, piece)| {
            let mut at = 0;
            for a in from..(from + BLOCK).min(n) {
                search.above(a, |b| {
                    piece[at] = small(b);
                    at += 1;
                });
            }
        });
        Self::from_parts(offsets, indices, positions.to_vec(), skin)
    }

    /// Whether some particle moved more than half the skin since the build.
    pub fn is_stale(&self, positions: &[Vector3<f64>]) -> bool {
        let limit = 0.25 * self.skin * self.skin;
        positions.len() != self.built_at.len()
            || positions
                .par_iter()
                .zip(&self.built_at)
                .any(|(x, x0)| (x - x0).norm_squared() > limit)
    }

    /// A list from its rows (built or saved), with the lower rows worked out.
    pub(crate) fn from_parts(
        offsets: Vec<u32>,
        indices: Vec<u32>,
        built_at: Vec<Vector3<f64>>,
        skin: f64,
    ) -> Self {
        let n = offsets.len().saturating_sub(1);
        let mut lower_offsets = vec![0u32; n + 1];
        for &j in &indices {
            lower_offsets[j as usize + 1] += 1;
        }
        for k in 1..lower_offsets.len() {
            lower_offsets[k] += lower_offsets[k - 1];
        }
        // `lower_offsets[j]` runs ahead as lower row j fills (up to the next
        // row's start), then is set back from the row before.
        let mut lower_slots = vec![0u32; indices.len()];
        for i in 0..n {
            for s in offsets[i]..offsets[i + 1] {
                let at = &mut lower_offsets[indices[s as usize] as usize];
                lower_slots[*at as usize] = s;
                *at += 1;
            }
        }
        for j in (1..=n).rev() {
            lower_offsets[j] = lower_offsets[j - 1];
        }
        lower_offsets[0] = 0;
        Self {
            offsets,
            indices,
            lower_offsets,
            lower_slots,
            built_at,
            skin,
        }
    }

    /// Positions when the list was built.
    pub(crate) fn built_positions(&self) -> &[Vector3<f64>] {
        &self.built_at
    }

    /// The skin, m.
    pub(crate) fn skin(&self) -> f64 {
        self.skin
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether it lists no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The slots of particle i's row (its pairs with larger-indexed neighbours).
    pub fn slots(&self, i: usize) -> std::ops::Range<usize> {
        self.offsets[i] as usize..self.offsets[i + 1] as usize
    }

    /// Particle i's neighbours with a larger index.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[self.slots(i)]
    }

    /// The slots of particle i's pairs with smaller-indexed neighbours.
    pub fn lower(&self, i: usize) -> &[u32] {
        let (from, to) = (self.lower_offsets[i], self.lower_offsets[i + 1]);
        &self.lower_slots[from as usize..to as usize]
    }

    /// Where the pair `(i, j)`, `i < j`, sits in the flat arrays, if listed.
    pub fn slot(&self, i: usize, j: usize) -> Option<usize> {
        let j = u32::try_from(j).ok()?;
        self.row(i)
            .binary_search(&j)
            .ok()
            .map(|k| self.offsets[i] as usize + k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_exactly_the_pairs_within_reach_in_order() {
        let positions: Vec<Vector3<f64>> = (0..60)
            .map(|k| {
                let k = k as f64;
                Vector3::new((k * 0.37).sin() * 0.02, (k * 0.91).cos() * 0.02, k * 1e-4)
            })
            .collect();
        let radii = vec![1e-3; positions.len()];
        let grid = Grid::new(&positions, 2.5e-3);
        let sorted: Vec<Vector3<f64>> = grid.order.iter().map(|&i| positions[i]).collect();
        let list = NeighbourList::build(&grid, &sorted, &radii, 5e-4);
        for i in 0..sorted.len() {
            let near = |j: usize| j != i && (sorted[j] - sorted[i]).norm() < 2.5e-3;
            let above: Vec<u32> = (i + 1..sorted.len())
                .filter(|&j| near(j))
                .map(small)
                .collect();
            assert_eq!(list.row(i), above.as_slice(), "particle {i}");
            let below: Vec<usize> = (0..i).filter(|&j| near(j)).collect();
            let slots: Vec<usize> = below
                .iter()
                .map(|&j| list.slot(j, i).expect("listed"))
                .collect();
            let lower: Vec<usize> = list.lower(i).iter().map(|&s| s as usize).collect();
            assert_eq!(lower, slots, "particle {i}");
        }
        assert!(!list.is_stale(&sorted));
        let mut moved = sorted.clone();
        moved[7].x += 3e-4;
        assert!(list.is_stale(&moved));
    }
}
