//! Neighbour search: a Verlet list with a skin over a flat cell grid, rebuilt
//! when any particle has moved more than half the skin. The list is a "half"
//! list: each pair appears once, in the row of its lower-indexed particle, rows
//! ascending. The rows are cut into slabs, runs of consecutive particles whose
//! pairs reach no further than the next slab, so that the force pass can work
//! runs of slabs at once and add each pair's force to both particles without
//! two tasks touching one particle.

use super::grid::Grid;
use nalgebra::Vector3;
use rayon::prelude::*;

/// Particles per task when rows are built in parallel.
const BLOCK: usize = 1024;

/// The fewest particles in a slab (but the last).
const SLAB: usize = 64;

/// The pairs of every particle, in compressed rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourList {
    /// Row starts: particle i's neighbours with a larger index are
    /// `indices[offsets[i]..offsets[i + 1]]`; a pair's slot is its place there.
    pub offsets: Vec<u32>,
    /// Neighbour indices, ascending within each row, each larger than its row's.
    pub indices: Vec<u32>,
    /// Each slot's row: the lower particle of its pair.
    owners: Vec<u32>,
    /// Slab starts, then the particle count: slab s is the particles
    /// `slabs[s]..slabs[s + 1]`, and each of their neighbours lies in slab s or
    /// s + 1.
    slabs: Vec<usize>,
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

/// The slab starts of rows `offsets`/`indices` (then the row count): each
/// slab at least [`SLAB`] rows (the last may be shorter) and long enough that
/// the slab before it reaches no further.
fn slabs(offsets: &[u32], indices: &[u32]) -> Vec<usize> {
    let n = offsets.len().saturating_sub(1);
    let reach = |rows: std::ops::Range<usize>| {
        let slots = offsets[rows.start] as usize..offsets[rows.end] as usize;
        indices[slots]
            .iter()
            .map(|&j| j as usize + 1)
            .max()
            .unwrap_or(0)
    };
    let mut cuts = vec![0, SLAB.min(n)];
    while cuts[cuts.len() - 1] < n {
        let (before, last) = (cuts[cuts.len() - 2], cuts[cuts.len() - 1]);
        cuts.push((last + SLAB).max(reach(before..last)).min(n));
    }
    if n == 0 {
        cuts.pop();
    }
    cuts
}

impl NeighbourList {
    /// Builds the list of pairs closer than `r_i + r_j + skin`; `positions` and
    /// `radii` are in `grid.order` (the grid was made from the same spheres in
    /// their former order, with cells at least `2 r_max + skin` wide). Each
    /// block of rows is searched once, into its own buffer, and the buffers
    /// are then joined.
    pub fn build(grid: &Grid, positions: &[Vector3<f64>], radii: &[f64], skin: f64) -> Self {
        let n = positions.len();
        let search = Search {
            grid,
            positions,
            radii,
            skin,
        };
        // One search per block of rows: each row's count and the block's
        // neighbours, in row order (where a count pass and then a fill pass
        // searched twice).
        let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|block| {
                let rows = block * BLOCK..((block + 1) * BLOCK).min(n);
                let mut counts = Vec::with_capacity(rows.len());
                let mut found = Vec::new();
                for a in rows {
                    let before = found.len();
                    search.above(a, |b| found.push(small(b)));
                    counts.push(small(found.len() - before));
                }
                (counts, found)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        for &count in blocks.iter().flat_map(|(counts, _)| counts) {
            let end = offsets.last().map_or(0, |&at| at as usize);
            offsets.push(small(end + count as usize));
        }
        let mut indices = Vec::with_capacity(offsets[n] as usize);
        for (_, found) in blocks {
            indices.extend(found);
        }
        Self::from_parts(offsets, indices, positions.to_vec(), skin)
    }

    /// Whether some particle moved more than half the skin since the build.
    pub fn is_stale(&self, positions: &[Vector3<f64>]) -> bool {
        let limit = self.stale_beyond_sq();
        positions.len() != self.built_at.len()
            || positions
                .par_iter()
                .zip(&self.built_at)
                .any(|(x, x0)| (x - x0).norm_squared() > limit)
    }

    /// A list from its rows (built or saved), with its slabs worked out.
    pub(crate) fn from_parts(
        offsets: Vec<u32>,
        indices: Vec<u32>,
        built_at: Vec<Vector3<f64>>,
        skin: f64,
    ) -> Self {
        let slabs = slabs(&offsets, &indices);
        let mut owners = Vec::with_capacity(indices.len());
        for (a, row) in offsets.windows(2).enumerate() {
            owners.resize(row[1] as usize, small(a));
        }
        Self {
            offsets,
            indices,
            owners,
            slabs,
            built_at,
            skin,
        }
    }

    /// Positions when the list was built.
    pub(crate) fn built_positions(&self) -> &[Vector3<f64>] {
        &self.built_at
    }

    /// How far a particle may move from where the list was built before
    /// the list is stale (half the skin), squared, m².
    pub(crate) fn stale_beyond_sq(&self) -> f64 {
        0.25 * self.skin * self.skin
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

    /// Each slot's row (the lower particle of its pair), as
    /// [`NeighbourList::indices`] holds the other.
    pub fn owners(&self) -> &[u32] {
        &self.owners
    }

    /// Slab starts, then the particle count: every neighbour of a particle in
    /// slab s (`slabs()[s]..slabs()[s + 1]`) lies in slab s or s + 1.
    pub fn slabs(&self) -> &[usize] {
        &self.slabs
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

    /// `n` spheres of radius 1 mm scattered along a curve rising `rise` m a
    /// sphere, sorted by `grid`'s cells (cells 2.5 mm wide), and their list
    /// with a 0.5 mm skin.
    fn scattered(n: usize, rise: f64) -> (Vec<Vector3<f64>>, NeighbourList) {
        let positions: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let k = k as f64;
                Vector3::new((k * 0.37).sin() * 0.02, (k * 0.91).cos() * 0.02, k * rise)
            })
            .collect();
        let radii = vec![1e-3; n];
        let grid = Grid::new(&positions, 2.5e-3);
        let sorted: Vec<Vector3<f64>> = grid.order.iter().map(|&i| positions[i]).collect();
        let list = NeighbourList::build(&grid, &sorted, &radii, 5e-4);
        (sorted, list)
    }

    /// Each row of `list` over `sorted` is exactly the particles above its
    /// own within reach, in order, each at its slot.
    fn assert_lists_exactly(sorted: &[Vector3<f64>], list: &NeighbourList) {
        assert_eq!(list.offsets.len(), sorted.len() + 1);
        assert_eq!(list.offsets.first(), Some(&0));
        for i in 0..sorted.len() {
            let near = |j: usize| j != i && (sorted[j] - sorted[i]).norm() < 2.5e-3;
            let above: Vec<u32> = (i + 1..sorted.len())
                .filter(|&j| near(j))
                .map(small)
                .collect();
            assert_eq!(list.row(i), above.as_slice(), "particle {i}");
            for (k, &j) in above.iter().enumerate() {
                let slot = list.offsets[i] as usize + k;
                assert_eq!(list.slot(i, j as usize), Some(slot), "particle {i}");
                assert_eq!(list.owners()[slot], small(i), "particle {i}");
            }
        }
        assert_eq!(list.owners().len(), list.indices.len());
    }

    #[test]
    fn lists_exactly_the_pairs_within_reach_in_order() {
        let (sorted, list) = scattered(60, 1e-4);
        assert_lists_exactly(&sorted, &list);
        assert!(!list.is_stale(&sorted));
        let mut moved = sorted.clone();
        moved[7].x += 3e-4;
        assert!(list.is_stale(&moved));
    }

    #[test]
    fn rows_searched_in_several_blocks_join_in_order() {
        let (sorted, list) = scattered(3 * BLOCK + 17, 2e-6);
        assert!(
            list.indices.len() > sorted.len(),
            "{} pairs",
            list.indices.len()
        );
        assert_lists_exactly(&sorted, &list);
    }

    /// Every pair of a particle in slab s ends in slab s or s + 1.
    fn assert_slabs_hold(list: &NeighbourList) {
        let slabs = list.slabs();
        assert_eq!(slabs.first(), Some(&0));
        assert_eq!(slabs.last(), Some(&list.len()));
        for (s, w) in slabs.windows(2).enumerate() {
            assert!(w[0] < w[1], "slab {s} empty: {slabs:?}");
            if s + 2 < slabs.len() {
                assert!(w[1] - w[0] >= SLAB, "slab {s} short: {slabs:?}");
            }
            let end = slabs[(s + 2).min(slabs.len() - 1)];
            for a in w[0]..w[1] {
                assert!(
                    list.row(a).iter().all(|&b| (b as usize) < end),
                    "particle {a}"
                );
            }
        }
    }

    #[test]
    fn slabs_of_a_bed_hold_every_pair_within_the_next_slab() {
        let positions: Vec<Vector3<f64>> = (0..3000)
            .map(|k| {
                let (a, b, c) = (k % 10, (k / 10) % 10, k / 100);
                let jitter = 2e-4 * (k as f64 * 1.7).sin();
                Vector3::new(c as f64 * 2e-3 + jitter, a as f64 * 2e-3, b as f64 * 2e-3)
            })
            .collect();
        let radii = vec![1e-3; positions.len()];
        let grid = Grid::new(&positions, 2.5e-3);
        let sorted: Vec<Vector3<f64>> = grid.order.iter().map(|&i| positions[i]).collect();
        let list = NeighbourList::build(&grid, &sorted, &radii, 5e-4);
        assert!(list.slabs().len() > 10, "{:?}", list.slabs());
        assert_slabs_hold(&list);
    }

    #[test]
    fn a_pair_reaching_far_widens_the_next_slab_and_no_list_is_left_unslabbed() {
        let n = 500;
        // Particle 3 reaches particle 400; the others their next neighbour.
        let mut offsets = vec![0u32];
        let mut indices = Vec::new();
        for a in 0..n {
            if a + 1 < n {
                indices.push(small(a + 1));
            }
            if a == 3 {
                indices.push(400);
            }
            offsets.push(small(indices.len()));
        }
        let list = NeighbourList::from_parts(offsets, indices, vec![Vector3::zeros(); n], 1e-4);
        assert_eq!(&list.slabs()[..3], &[0, SLAB, 401]);
        assert_slabs_hold(&list);
        for n in 0..3 {
            let list = NeighbourList::from_parts(
                vec![0; n + 1],
                Vec::new(),
                vec![Vector3::zeros(); n],
                1e-4,
            );
            let expected = if n == 0 { vec![0] } else { vec![0, n] };
            assert_eq!(list.slabs(), expected.as_slice());
        }
    }
}
