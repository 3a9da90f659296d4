//! One slab's pairs: the touching ones picked out without branches, their
//! law run in SIMD lanes a batch at a time, their forces added to both
//! spheres' sums in the pairs' order.

use super::pair_batch::{Lanes, PairBatch, SlabRows};
use super::sizes::Sizes;
use super::span::Spheres;
use crate::law::PreparedLaw;
use crate::neighbours::NeighbourList;
use nalgebra::Vector3;

/// How many slots ahead of the one it tests the pair pick asks for the
/// second sphere's centre, velocities and sum (which no hardware prefetcher
/// can foresee).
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
    /// (half the listed pairs touch, a branch on it is a coin toss) straight
    /// into `batch` (the task's, kept from slab to slab), with the centres'
    /// difference and the spring the pick has read; each time it is full,
    /// and at the end, the law runs over it in SIMD lanes (`lanes`), and the
    /// forces are added in order. The second spheres' state is asked for
    /// [`PICK_AHEAD`] slots ahead of the pick (the velocities and sums of
    /// pairs apart too: which pairs touch is not known that far ahead),
    /// which changes no value.
    pub(super) fn pairs(
        self,
        (spheres, sizes): (&mut impl Spheres, impl Sizes),
        batch: &mut PairBatch,
        (lanes, law): (Lanes, PreparedLaw),
        dt: f64,
    ) {
        let Slab {
            springs,
            spring_base,
            rows: list,
        } = self;
        // Its lanes count spheres from this slab's span: none left over.
        debug_assert!(batch.is_empty(), "a batch left over from another slab");
        let slots = spring_base..spring_base + springs.len();
        let rows = SlabRows {
            owners: &list.owners()[slots.clone()],
            indices: &list.indices[slots],
            first: u32::try_from(spheres.first()).expect("fewer than 2^32 spheres"),
        };
        for k in 0..springs.len() {
            if let Some(&ahead) = rows.indices.get(k + PICK_AHEAD) {
                spheres.prefetch(rows.local(ahead));
            }
            let (a, b) = rows.spheres(k);
            let reach = sizes.radius(spheres, a) + sizes.radius(spheres, b);
            let d = spheres.position(a) - spheres.position(b);
            let near = d.norm_squared() <= reach * reach;
            // A pair apart with a spring left joins too, for the law to
            // clear it: the springs are only read here, so the cache lines
            // of the pairs apart (about half) are not written back.
            let spring = springs[k];
            let held = (spring.x != 0.0) | (spring.y != 0.0) | (spring.z != 0.0);
            if batch.offer((k, a, b), d, spring, near | held) {
                batch.run((spheres, sizes), springs, (lanes, law), dt);
            }
        }
        if !batch.is_empty() {
            batch.run((spheres, sizes), springs, (lanes, law), dt);
        }
    }
}
