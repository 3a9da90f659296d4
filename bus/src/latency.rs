//! Wall-clock pacing for real-time mode and replay: [`sleep_until`], and
//! latency histograms (how late the sim's ticks start, how long the
//! controller takes to answer) in log-spaced buckets, with percentiles from
//! the samples kept.

use std::fmt::Write;
use std::time::{Duration, Instant};

/// Sleeps to shortly before `target`, then spins to it: a sleep alone
/// overshoots by tens of microseconds.
pub fn sleep_until(target: Instant) {
    const SPIN: Duration = Duration::from_micros(200);
    let now = Instant::now();
    if target > now + SPIN {
        std::thread::sleep(target - now - SPIN);
    }
    while Instant::now() < target {
        std::hint::spin_loop();
    }
}

/// Upper bounds of the buckets, µs (the last bucket is everything above).
pub const BUCKET_BOUNDS_US: [u64; 10] = [5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000];

/// A latency sample set.
#[derive(Clone, Debug, Default)]
pub struct LatencyHistogram {
    samples_ns: Vec<u64>,
}

impl LatencyHistogram {
    /// Adds one latency.
    pub fn record(&mut self, latency: Duration) {
        self.samples_ns
            .push(u64::try_from(latency.as_nanos()).unwrap_or(u64::MAX));
    }

    /// Samples recorded.
    pub fn len(&self) -> usize {
        self.samples_ns.len()
    }

    /// Whether nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.samples_ns.is_empty()
    }

    /// Samples above `limit`.
    pub fn count_above(&self, limit: Duration) -> usize {
        let limit = limit.as_nanos();
        self.samples_ns
            .iter()
            .filter(|&&s| u128::from(s) > limit)
            .count()
    }

    /// The `q` quantile (0 … 1), µs; NaN when empty.
    pub fn quantile_us(&self, q: f64) -> f64 {
        let mut sorted = self.samples_ns.clone();
        sorted.sort_unstable();
        let Some(last) = sorted.len().checked_sub(1) else {
            return f64::NAN;
        };
        sorted[(last as f64 * q.clamp(0.0, 1.0)).round() as usize] as f64 * 1e-3
    }

    /// Counts per bucket of [`BUCKET_BOUNDS_US`] (and one for above the last).
    pub fn buckets(&self) -> [usize; BUCKET_BOUNDS_US.len() + 1] {
        let mut counts = [0; BUCKET_BOUNDS_US.len() + 1];
        for &s in &self.samples_ns {
            let slot = BUCKET_BOUNDS_US
                .iter()
                .position(|&b| s <= b * 1000)
                .unwrap_or(BUCKET_BOUNDS_US.len());
            counts[slot] += 1;
        }
        counts
    }

    /// One line: percentiles, then the buckets (`≤5µs:… ≤10µs:… >5000µs:…`).
    pub fn summary(&self) -> String {
        let mut line = format!(
            "p50={:.1}us p99={:.1}us p99.9={:.1}us max={:.1}us",
            self.quantile_us(0.5),
            self.quantile_us(0.99),
            self.quantile_us(0.999),
            self.quantile_us(1.0)
        );
        let buckets = self.buckets();
        for (bound, count) in BUCKET_BOUNDS_US.iter().zip(buckets) {
            let _ = write!(line, " le{bound}us={count}");
        }
        let _ = write!(
            line,
            " gt{}us={}",
            BUCKET_BOUNDS_US[BUCKET_BOUNDS_US.len() - 1],
            buckets[BUCKET_BOUNDS_US.len()]
        );
        line
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buckets_and_quantiles_place_each_sample() {
        let mut h = LatencyHistogram::default();
        for us in [1, 7, 7, 30, 30, 30, 900, 6000] {
            h.record(Duration::from_micros(us));
        }
        let b = h.buckets();
        assert_eq!((b[0], b[1], b[3], b[7], b[10]), (1, 2, 3, 1, 1));
        assert_eq!(h.quantile_us(0.5), 30.0);
        assert_eq!(h.quantile_us(1.0), 6000.0);
        assert_eq!(h.count_above(Duration::from_millis(1)), 1);
        assert!(h.summary().starts_with("p50=30.0us"));
    }
}
