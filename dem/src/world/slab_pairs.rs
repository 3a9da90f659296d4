//! One slab's pairs: the touching ones picked out without branches, their
//! law run in SIMD lanes a batch at a time, their forces added to both
//! spheres' sums in the pairs' order.

use super::pair_batch::{Lanes, PairScratch, SlabRows, LANES};
use super::sizes::Sizes;
use super::span::Spheres;
use crate::law::PreparedLaw;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;

/// How many slots ahead of the one it tests the pair pick asks for the
/// second sphere's centre (which no hardware prefetcher can foresee).
const PICK_AHEAD: usize = 16;

/// One slab's pairs (the list's, from slot `spring_base`) and their springs.
pub(super) struct Slab<'a> {
    springs: &'a mut [Vector3<f64>],
    spring_base: usize,
    rows: &'a NeighbourList,
}

impl<'a> Slab<'a> {
    /// Slab `s` of `list`, with its springs `springs`.
    pub(super) fn new(
        list: &'a NeighbourList,
        (s, springs): (usize, &'a mut [Vector3<f64>]),
    ) -> Self {
        Self {
            springs,
            spring_base: list.offsets[list.slabs()[s]] as usize,
            rows: list,
        }
    }

    /// The slab's pairs, in order, their forces added to the sums of
    /// `spheres` (a span, or a boundary's two, holding every sphere they
    /// reach; their sizes read as `sizes` says). The touching ones, and those
    /// apart whose spring is to be cleared, are picked out without branches
    /// (half the listed pairs touch, a branch on it is a coin toss); their
    /// law then runs [`LANES`] at a time in SIMD lanes (`lanes`), and their
    /// forces are added in order. The second spheres' state is asked for
    /// ahead of its use (their centres [`PICK_AHEAD`] slots ahead of the
    /// pick, the rest a batch ahead of the gather), which changes no value.
    /// `scratch` is the task's, kept from slab to slab.
    pub(super) fn pairs(
        self,
        (spheres, sizes): (&mut impl Spheres, impl Sizes),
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
            first: u32::try_from(spheres.first()).expect("fewer than 2^32 spheres"),
        };
        let PairScratch { picked, batch } = scratch;
        // Grown to the longest slab, never cleared: the first `count` are written first.
        if picked.len() < springs.len() {
            picked.resize(springs.len(), 0);
        }
        let mut count = 0;
        for (k, spring) in springs.iter().enumerate() {
            if let Some(&ahead) = rows.indices.get(k + PICK_AHEAD) {
                spheres.prefetch_position(rows.local(ahead));
            }
            let (a, b) = rows.spheres(k);
            let reach = sizes.radius(spheres, a) + sizes.radius(spheres, b);
            let near = (spheres.position(a) - spheres.position(b)).norm_squared() <= reach * reach;
            // A pair apart with a spring left joins too, for the law to
            // clear it: the springs are only read here, so the cache lines
            // of the pairs apart (about half) are not written back.
            let held = (spring.x != 0.0) | (spring.y != 0.0) | (spring.z != 0.0);
            picked[count] = k as u32;
            count += usize::from(near | held);
        }
        let picked = &picked[..count];
        for (n, chunk) in picked.chunks(LANES).enumerate() {
            // The next batch's second spheres, asked for while this one works.
            for &slot in picked.iter().skip((n + 1) * LANES).take(LANES) {
                spheres.prefetch(rows.spheres(slot as usize).1);
            }
            batch.gather((spheres, sizes), rows, chunk, springs);
            batch.work(lanes, (law, sizes), dt);
            batch.scatter(springs, spheres);
        }
    }
}
