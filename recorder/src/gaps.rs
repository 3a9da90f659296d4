//! Counting what a recording misses: the sim numbers its states 0, 1, 2, …
//! one per tick, so a jump in the recorded `seq` is states the recorder never
//! received (its buffer was full while it stalled: publishers do not wait for
//! it, see `granhop_bus::iceoryx::qos`).

/// The states missing from a sequence of recorded `seq`s, in file order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SeqGaps {
    last: Option<u64>,
    missing: u64,
}

impl SeqGaps {
    /// Notes the next recorded `seq`; a jump past `last + 1` counts the
    /// numbers skipped (a repeat or an earlier number counts nothing).
    pub fn note(&mut self, seq: u64) {
        if let Some(last) = self.last {
            self.missing = self
                .missing
                .saturating_add(seq.saturating_sub(last).saturating_sub(1));
        }
        self.last = Some(self.last.map_or(seq, |l| l.max(seq)));
    }

    /// Numbers skipped so far.
    pub fn missing(&self) -> u64 {
        self.missing
    }
}

#[cfg(test)]
mod tests {
    use super::SeqGaps;

    fn missing(seqs: &[u64]) -> u64 {
        let mut gaps = SeqGaps::default();
        seqs.iter().for_each(|&s| gaps.note(s));
        gaps.missing()
    }

    #[test]
    fn jumps_count_the_numbers_skipped_and_repeats_nothing() {
        assert_eq!(missing(&[]), 0);
        assert_eq!(missing(&[0, 1, 2, 3]), 0);
        assert_eq!(missing(&[0, 1, 1, 2]), 0);
        assert_eq!(missing(&[0, 1, 5, 6, 9]), 5);
        // An earlier number (a foreign publisher's) neither counts nor resets.
        assert_eq!(missing(&[0, 10, 3, 11]), 9);
    }
}
