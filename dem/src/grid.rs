//! A flat grid of cells over the spheres' bounding box, filled by a counting
//! sort: the order it gives (x slowest, then y, then z) is the order the world
//! keeps its spheres in between neighbour rebuilds, so that neighbours in
//! space are neighbours in memory.

use nalgebra::Vector3;

/// At most this many cells per sphere (the cell grows if the box is sparse).
const CELLS_PER_SPHERE: usize = 4;

/// The spheres binned into cells at least `reach` wide.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Cells along x, y, z.
    pub dims: [usize; 3],
    /// `order[k]`: the sphere that comes k-th, in cell order (stable within a cell).
    pub order: Vec<usize>,
    /// Cell c holds the spheres `order[starts[c]..starts[c + 1]]`.
    pub starts: Vec<usize>,
    /// Each sphere's cell coordinates, in the sphere's original place.
    cells: Vec<[usize; 3]>,
}

impl Grid {
    /// Bins `positions` into cells no narrower than `reach` (> 0). Non-finite
    /// coordinates land in the first cell of their axis.
    pub fn new(positions: &[Vector3<f64>], reach: f64) -> Self {
        let finite = |c: f64| c.is_finite();
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        for x in positions {
            for a in 0..3 {
                if finite(x[a]) {
                    lo[a] = lo[a].min(x[a]);
                    hi[a] = hi[a].max(x[a]);
                }
            }
        }
        let extent = (hi - lo).map(|e| if e.is_finite() { e } else { 0.0 });
        let budget = (CELLS_PER_SPHERE * positions.len()).max(1) as f64;
        let mut cell = reach.max(f64::MIN_POSITIVE);
        let count = |cell: f64| extent.map(|e| (e / cell).floor() + 1.0);
        while count(cell).product() > budget {
            cell *= 1.25;
        }
        let n = count(cell);
        let dims = [n.x as usize, n.y as usize, n.z as usize];
        let cells: Vec<[usize; 3]> = positions
            .iter()
            .map(|x| {
                let at = |a: usize| (((x[a] - lo[a]) / cell).floor() as usize).min(dims[a] - 1);
                [at(0), at(1), at(2)]
            })
            .collect();
        let mut starts = vec![0; dims[0] * dims[1] * dims[2] + 1];
        let flat = |c: &[usize; 3]| (c[0] * dims[1] + c[1]) * dims[2] + c[2];
        for c in &cells {
            starts[flat(c) + 1] += 1;
        }
        for k in 1..starts.len() {
            starts[k] += starts[k - 1];
        }
        let mut next = starts.clone();
        let mut order = vec![0; positions.len()];
        for (i, c) in cells.iter().enumerate() {
            let slot = &mut next[flat(c)];
            order[*slot] = i;
            *slot += 1;
        }
        Self {
            dims,
            order,
            starts,
            cells,
        }
    }

    /// The cell coordinates of sphere `i` (its original place).
    pub fn cell_of(&self, i: usize) -> [usize; 3] {
        self.cells[i]
    }

    /// The flat index of cell `c`.
    pub fn flat(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }
}
