//! Neighbour search: a uniform grid of cells and a Verlet list with a skin,
//! rebuilt when any particle has moved more than half the skin. The list is
//! "full" (each pair appears for both particles) and sorted by neighbour index,
//! so each particle gathers its forces alone and in a fixed order.

use nalgebra::Vector3;
use std::collections::HashMap;

/// The neighbours of every particle, in compressed rows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NeighbourList {
    /// Row starts: particle i's neighbours are `indices[offsets[i]..offsets[i + 1]]`.
    pub offsets: Vec<usize>,
    /// Neighbour indices, ascending within each row.
    pub indices: Vec<usize>,
    /// Positions when the list was built.
    built_at: Vec<Vector3<f64>>,
    /// Skin distance, m.
    skin: f64,
}

impl NeighbourList {
    /// Builds the list of pairs closer than `r_i + r_j + skin`.
    pub fn build(positions: &[Vector3<f64>], radii: &[f64], skin: f64) -> Self {
        let r_max = radii.iter().copied().fold(0.0, f64::max);
        let cell = (2.0 * r_max + skin).max(f64::MIN_POSITIVE);
        let key = |x: &Vector3<f64>| {
            [
                (x.x / cell).floor() as i64,
                (x.y / cell).floor() as i64,
                (x.z / cell).floor() as i64,
            ]
        };
        let mut cells: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
        for (i, x) in positions.iter().enumerate() {
            cells.entry(key(x)).or_default().push(i);
        }
        let mut offsets = Vec::with_capacity(positions.len() + 1);
        let mut indices = Vec::new();
        offsets.push(0);
        let mut row = Vec::new();
        for (i, x) in positions.iter().enumerate() {
            row.clear();
            let [cx, cy, cz] = key(x);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let Some(members) = cells.get(&[cx + dx, cy + dy, cz + dz]) else {
                            continue;
                        };
                        for &j in members {
                            let reach = radii[i] + radii[j] + skin;
                            if j != i && (positions[j] - x).norm_squared() < reach * reach {
                                row.push(j);
                            }
                        }
                    }
                }
            }
            row.sort_unstable();
            indices.extend_from_slice(&row);
            offsets.push(indices.len());
        }
        Self {
            offsets,
            indices,
            built_at: positions.to_vec(),
            skin,
        }
    }

    /// Whether some particle moved more than half the skin since the build.
    pub fn is_stale(&self, positions: &[Vector3<f64>]) -> bool {
        let limit = 0.25 * self.skin * self.skin;
        positions.len() != self.built_at.len()
            || positions
                .iter()
                .zip(&self.built_at)
                .any(|(x, x0)| (x - x0).norm_squared() > limit)
    }

    /// Rebuilds a list from its saved parts (snapshots).
    pub(crate) fn from_parts(
        offsets: Vec<usize>,
        indices: Vec<usize>,
        built_at: Vec<Vector3<f64>>,
        skin: f64,
    ) -> Self {
        Self {
            offsets,
            indices,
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

    /// Particle i's neighbours.
    pub fn row(&self, i: usize) -> &[usize] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Where the pair `(i, j)` sits in the flat arrays, if listed.
    pub fn slot(&self, i: usize, j: usize) -> Option<usize> {
        self.row(i)
            .binary_search(&j)
            .ok()
            .map(|k| self.offsets[i] + k)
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
        let list = NeighbourList::build(&positions, &radii, 5e-4);
        for i in 0..positions.len() {
            let brute: Vec<usize> = (0..positions.len())
                .filter(|&j| j != i && (positions[j] - positions[i]).norm() < 2.5e-3)
                .collect();
            assert_eq!(list.row(i), brute.as_slice(), "particle {i}");
        }
        assert!(!list.is_stale(&positions));
        let mut moved = positions.clone();
        moved[7].x += 3e-4;
        assert!(list.is_stale(&moved));
    }
}
