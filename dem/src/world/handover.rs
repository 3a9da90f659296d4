//! Where a step's tasks meet: a boundary between two chunks, given a slab
//! by each, and a deferral, given a chunk's units and told when the chunk
//! after it has done its own work. In each, whichever comes second gets
//! everything the task needs and runs it, so no task ever waits for another.

use super::body_springs::BlockSprings;
use super::span::{Joined, Span};
use nalgebra::Vector3;
use std::sync::{Mutex, PoisonError};

/// A task's springs: of the slabs whose pairs it works, and the body springs
/// of each run of spheres it moves at once (a chunk's or a deferral's unit,
/// a boundary's slab), in order.
pub(super) type Input<'a> = (&'a mut [Vector3<f64>], &'a mut [BlockSprings]);

/// A boundary between two chunks: the slabs each has given it so far, and
/// its springs.
pub(super) struct Handover<'a> {
    /// Its index among the tasks.
    pub(super) task: usize,
    /// The last slab of the chunk before, once it has ended.
    pub(super) lower: Option<Span<'a>>,
    /// The first slab of the chunk after, once it has worked its pairs.
    pub(super) upper: Option<Span<'a>>,
    /// Its springs, until it runs.
    pub(super) input: Option<Input<'a>>,
}

/// A boundary given both its slabs: its index, its spheres, its springs.
pub(super) type Ready<'a> = (usize, Joined<'a>, Input<'a>);

/// Which of a boundary's two slabs a chunk gives it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Side {
    /// The chunk before's last slab.
    Lower,
    /// The chunk after's first slab.
    Upper,
}

impl<'a> Handover<'a> {
    /// Gives `slot` the slab `part` (its `side`), and hands back everything
    /// the boundary needs if it now has both; so the chunk that gives the
    /// second runs it, and neither ever waits for the other.
    pub(super) fn give(slot: &Mutex<Self>, part: Span<'a>, side: Side) -> Option<Ready<'a>> {
        let mut handover = slot.lock().unwrap_or_else(PoisonError::into_inner);
        let place = match side {
            Side::Lower => &mut handover.lower,
            Side::Upper => &mut handover.upper,
        };
        *place = Some(part);
        let (Some(_), Some(_)) = (&handover.lower, &handover.upper) else {
            return None;
        };
        let (lower, upper) = (handover.lower.take()?, handover.upper.take()?);
        let input = handover.input.take().expect("a boundary runs once");
        Some((handover.task, Joined::new(lower, upper), input))
    }
}

/// A chunk's deferral: the units the chunk has handed on, whether the chunk
/// after it, which is to move them, has done its own work, and its springs.
pub(super) struct Deferral<'a> {
    /// Its index among the tasks.
    pub(super) task: usize,
    /// The spheres of each unit, once the chunk has handed them on.
    pub(super) spans: Option<Vec<Span<'a>>>,
    /// Whether the chunk after has done its own work.
    pub(super) helper_done: bool,
    /// Its springs, until it runs.
    pub(super) input: Option<Input<'a>>,
}

/// A deferral to run: its index, its units' spheres, its springs.
pub(super) type Handed<'a> = (usize, Vec<Span<'a>>, Input<'a>);

impl<'a> Deferral<'a> {
    /// Gives `slot` the units' spheres `spans`: they are handed back if the
    /// chunk after has already done its own work (and would otherwise wait
    /// for nothing), for the chunk giving them to move itself.
    pub(super) fn hand_on(slot: &Mutex<Self>, spans: Vec<Span<'a>>) -> Option<Handed<'a>> {
        let mut deferral = slot.lock().unwrap_or_else(PoisonError::into_inner);
        deferral.spans = Some(spans);
        deferral.ready()
    }

    /// Tells `slot` that the chunk after has done its own work: it gets the
    /// units to move if they have been handed on.
    pub(super) fn helper_done(slot: &Mutex<Self>) -> Option<Handed<'a>> {
        let mut deferral = slot.lock().unwrap_or_else(PoisonError::into_inner);
        deferral.helper_done = true;
        deferral.ready()
    }

    /// Everything the deferral needs, once both have happened.
    fn ready(&mut self) -> Option<Handed<'a>> {
        if !self.helper_done {
            return None;
        }
        let spans = self.spans.take()?;
        let input = self.input.take().expect("a deferral runs once");
        Some((self.task, spans, input))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::span::{Spheres, TestSpheres};

    #[test]
    fn a_boundary_is_ready_once_it_has_both_its_slabs_given_in_either_order() {
        for order in [[Side::Lower, Side::Upper], [Side::Upper, Side::Lower]] {
            let mut spheres = TestSpheres::new(5);
            let (lower, upper) = spheres.span(20).split_before(22);
            let mut springs = [Vector3::zeros(); 3];
            let mut groups = vec![BlockSprings::default(); 2];
            let slot = Mutex::new(Handover {
                task: 7,
                lower: None,
                upper: None,
                input: Some((&mut springs[..], &mut groups[..])),
            });
            let mut parts = [Some(lower), Some(upper)];
            let mut give = |side: Side| {
                let part = parts[side as usize].take().expect("each slab given once");
                Handover::give(&slot, part, side)
            };
            assert!(give(order[0]).is_none(), "{order:?}: ready with one slab");
            let (task, joined, (springs, groups)) = give(order[1]).expect("ready with both slabs");
            assert_eq!((task, springs.len(), groups.len()), (7, 3, 2), "{order:?}");
            assert_eq!((joined.first(), joined.radius(4)), (20, 4.0), "{order:?}");
        }
    }

    #[test]
    fn a_deferral_runs_where_its_units_are_handed_on_or_the_helper_ends_whichever_is_later() {
        for helper_first in [false, true] {
            let mut spheres = TestSpheres::new(5);
            let (first, second) = spheres.span(20).split_before(21);
            let mut groups = vec![BlockSprings::default(); 2];
            let slot = Mutex::new(Deferral {
                task: 3,
                spans: None,
                helper_done: false,
                input: Some((&mut [][..], &mut groups[..])),
            });
            let context = format!("helper first: {helper_first}");
            let ready = if helper_first {
                assert!(Deferral::helper_done(&slot).is_none(), "{context}");
                Deferral::hand_on(&slot, vec![first, second])
            } else {
                assert!(
                    Deferral::hand_on(&slot, vec![first, second]).is_none(),
                    "{context}"
                );
                Deferral::helper_done(&slot)
            };
            let (task, spans, (_, groups)) = ready.expect("ready once both happened");
            let firsts: Vec<usize> = spans.iter().map(|s| s.first).collect();
            assert_eq!(
                (task, firsts, groups.len()),
                (3, vec![20, 21], 2),
                "{context}"
            );
        }
    }
}
