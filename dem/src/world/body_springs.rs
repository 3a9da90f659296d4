//! The tangential springs of the sphere–wall and sphere–intruder contacts,
//! kept only while the contact touches (a spring restarts at zero when its
//! contact opens, so nothing else needs keeping): per group of consecutive
//! spheres (the step's spans), one list sorted by sphere then body, rewritten
//! by its group at every step (two buffers, swapped, so a warm world
//! allocates nothing while its spans stay), regrouped when the spans change
//! (a rebuild, a move of the cut between the runs) and re-sorted when the
//! spheres are.

use nalgebra::Vector3;

/// One touching contact's spring. Bodies are numbered walls first, then
/// intruders.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BodySpring {
    /// The sphere.
    pub sphere: u32,
    /// The wall or intruder.
    pub body: u32,
    /// The spring, m.
    pub spring: Vector3<f64>,
}

impl BodySpring {
    fn key(&self) -> (u32, u32) {
        (self.sphere, self.body)
    }
}

/// Every touching sphere–body contact's spring, by group of spheres.
#[derive(Clone, Debug, Default)]
pub(crate) struct BodySprings {
    groups: Vec<BlockSprings>,
    /// Group starts, then the sphere count.
    starts: Vec<usize>,
}

/// One group's springs: as of the last step, and the buffer the next step
/// writes into.
#[derive(Clone, Debug, Default)]
pub(super) struct BlockSprings {
    current: Vec<BodySpring>,
    next: Vec<BodySpring>,
}

impl BodySprings {
    /// No springs, for `n` spheres.
    pub fn new(n: usize) -> Self {
        Self {
            groups: vec![BlockSprings::default()],
            starts: vec![0, n],
        }
    }

    /// The springs `entries` (sorted by sphere, then body, each key once, every
    /// sphere below `n` and every body below `bodies`), if they are so.
    pub fn from_entries(n: usize, bodies: usize, entries: Vec<BodySpring>) -> Option<Self> {
        let fits = entries.windows(2).all(|w| w[0].key() < w[1].key())
            && entries
                .iter()
                .all(|e| (e.sphere as usize) < n && (e.body as usize) < bodies);
        fits.then(|| {
            let mut springs = Self::new(n);
            springs.distribute(entries);
            springs
        })
    }

    /// All springs, by sphere then body.
    pub fn entries(&self) -> impl Iterator<Item = &BodySpring> {
        self.groups.iter().flat_map(|b| &b.current)
    }

    /// How many springs are kept.
    pub fn len(&self) -> usize {
        self.groups.iter().map(|b| b.current.len()).sum()
    }

    /// The groups of spheres `starts[g]..starts[g + 1]` (`starts` ascending
    /// from 0 to the sphere count), for the step; regrouped if they were
    /// others.
    pub(super) fn groups_mut(&mut self, starts: &[usize]) -> &mut [BlockSprings] {
        if self.starts != starts {
            let entries: Vec<BodySpring> = self.entries().copied().collect();
            self.starts = starts.to_vec();
            self.groups = vec![BlockSprings::default(); starts.len().saturating_sub(1)];
            self.distribute(entries);
        }
        &mut self.groups
    }

    /// Keeps only the springs of bodies below `bodies`.
    pub fn keep_bodies_below(&mut self, bodies: u32) {
        for group in &mut self.groups {
            group.current.retain(|e| e.body < bodies);
        }
    }

    /// Follows the spheres into their new order: the k-th becomes the
    /// `order[k]`-th of before.
    pub fn reorder(&mut self, order: &[usize]) {
        let mut new_of = vec![0u32; order.len()];
        for (k, &i) in order.iter().enumerate() {
            new_of[i] = u32::try_from(k).expect("fewer than 2^32 spheres");
        }
        let mut entries: Vec<BodySpring> = self
            .entries()
            .map(|e| BodySpring {
                sphere: new_of[e.sphere as usize],
                ..*e
            })
            .collect();
        entries.sort_unstable_by_key(BodySpring::key);
        self.distribute(entries);
    }

    /// Puts sorted `entries` into their spheres' groups.
    fn distribute(&mut self, entries: Vec<BodySpring>) {
        for group in &mut self.groups {
            group.current.clear();
        }
        for e in entries {
            let after = self.starts.partition_point(|&s| s <= e.sphere as usize);
            let group = after.saturating_sub(1).min(self.groups.len() - 1);
            self.groups[group].current.push(e);
        }
    }
}

impl BlockSprings {
    /// Runs the group's step with a [`Rewrite`] of its springs, then keeps
    /// what it wrote.
    pub fn rewrite<R>(&mut self, step: impl FnOnce(&mut Rewrite<'_>) -> R) -> R {
        self.next.clear();
        let mut rewrite = Rewrite {
            old: self.current.iter().peekable(),
            new: &mut self.next,
        };
        let result = step(&mut rewrite);
        std::mem::swap(&mut self.current, &mut self.next);
        result
    }
}

/// A group's springs being carried through a step: each touching contact
/// takes its old spring (zero if it was not touching) and keeps the new one;
/// contacts must be visited by sphere, then body.
pub(super) struct Rewrite<'a> {
    old: std::iter::Peekable<std::slice::Iter<'a, BodySpring>>,
    new: &'a mut Vec<BodySpring>,
}

impl Rewrite<'_> {
    /// The spring of `(sphere, body)` as of the last step (zero if it was not
    /// touching); springs of contacts that have opened since are dropped.
    pub fn take(&mut self, sphere: u32, body: u32) -> Vector3<f64> {
        let key = (sphere, body);
        while let Some(e) = self.old.next_if(|e| e.key() <= key) {
            if e.key() == key {
                return e.spring;
            }
        }
        Vector3::zeros()
    }

    /// Keeps the spring of the touching contact `(sphere, body)`.
    pub fn keep(&mut self, sphere: u32, body: u32, spring: Vector3<f64>) {
        self.new.push(BodySpring {
            sphere,
            body,
            spring,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regrouping_keeps_every_spring_in_its_group_and_in_order() {
        let entries: Vec<BodySpring> = (0..50u32)
            .map(|k| BodySpring {
                sphere: 2 * k,
                body: k % 3,
                spring: Vector3::new(f64::from(k), 0.0, 0.0),
            })
            .collect();
        let mut springs = BodySprings::from_entries(100, 3, entries.clone()).expect("sorted");
        for starts in [vec![0, 7, 40, 41, 100], vec![0, 100], vec![0, 0, 99, 100]] {
            let groups = springs.groups_mut(&starts);
            assert_eq!(groups.len(), starts.len() - 1);
            for (g, group) in groups.iter().enumerate() {
                let range = starts[g]..starts[g + 1];
                assert!(
                    group
                        .current
                        .iter()
                        .all(|e| range.contains(&(e.sphere as usize))),
                    "group {g} of {starts:?}"
                );
            }
            assert!(springs.entries().copied().eq(entries.iter().copied()));
        }
    }
}
