//! Prometheus metrics for the master and the worker: counters, gauges, one-label counters and histograms
//! on atomics (cheap enough to update always), rendered in the Prometheus text exposition format 0.0.4,
//! and a small HTTP server that answers `GET /metrics` with them. Nothing here knows what is measured:
//! `master::metrics` and the worker's `metrics` module name and document every metric (docs/metrics.md).

mod serve;
mod text;

pub use serve::{MetricsError, MetricsServer, Render};
pub use text::Exposition;

use std::sync::Mutex;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};

/// A count that only goes up.
#[derive(Debug, Default)]
pub struct Counter(AtomicU64);

impl Counter {
    /// A counter at 0.
    pub const fn new() -> Counter {
        Counter(AtomicU64::new(0))
    }

    /// Adds one.
    pub fn inc(&self) {
        self.add(1);
    }

    /// Adds `n`.
    pub fn add(&self, n: u64) {
        self.0.fetch_add(n, Ordering::Relaxed);
    }

    /// The count.
    pub fn get(&self) -> u64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// A value that goes up and down.
#[derive(Debug, Default)]
pub struct Gauge(AtomicI64);

impl Gauge {
    /// A gauge at 0.
    pub const fn new() -> Gauge {
        Gauge(AtomicI64::new(0))
    }

    /// Sets the value.
    pub fn set(&self, v: i64) {
        self.0.store(v, Ordering::Relaxed);
    }

    /// Adds one.
    pub fn inc(&self) {
        self.0.fetch_add(1, Ordering::Relaxed);
    }

    /// Subtracts one.
    pub fn dec(&self) {
        self.0.fetch_sub(1, Ordering::Relaxed);
    }

    /// Adds `n` (which may be negative).
    pub fn add(&self, n: i64) {
        self.0.fetch_add(n, Ordering::Relaxed);
    }

    /// The value.
    pub fn get(&self) -> i64 {
        self.0.load(Ordering::Relaxed)
    }
}

/// A counter per value of one label, the values fixed in advance so that each is exposed (at 0) from
/// the start: a rate over a series that appears late is wrong by its first increment.
#[derive(Debug)]
pub struct LabelledCounter<const N: usize> {
    label: &'static str,
    values: [&'static str; N],
    counts: [AtomicU64; N],
}

impl<const N: usize> LabelledCounter<N> {
    /// A counter for each of `values` of `label`, all at 0.
    pub const fn new(label: &'static str, values: [&'static str; N]) -> LabelledCounter<N> {
        LabelledCounter {
            label,
            values,
            counts: [const { AtomicU64::new(0) }; N],
        }
    }

    /// Adds one to the counter of `value`; false (and nothing counted) if `value` is not one of the
    /// values given at construction, which is a bug in the caller.
    pub fn inc(&self, value: &str) -> bool {
        match self.values.iter().position(|v| *v == value) {
            Some(i) => {
                self.counts[i].fetch_add(1, Ordering::Relaxed);
                true
            }
            None => false,
        }
    }

    /// The count of `value` (0 for a value that is not one of the label's).
    pub fn get(&self, value: &str) -> u64 {
        self.values
            .iter()
            .position(|v| *v == value)
            .map_or(0, |i| self.counts[i].load(Ordering::Relaxed))
    }

    /// The sum over every value.
    pub fn total(&self) -> u64 {
        self.counts.iter().map(|c| c.load(Ordering::Relaxed)).sum()
    }

    /// The label's name.
    pub fn label(&self) -> &'static str {
        self.label
    }

    /// (value, count) for every value, in the order given at construction.
    pub fn snapshot(&self) -> Vec<(&'static str, u64)> {
        self.values
            .iter()
            .zip(&self.counts)
            .map(|(v, c)| (*v, c.load(Ordering::Relaxed)))
            .collect()
    }
}

/// Seconds buckets for evaluation times: a short test evaluation takes milliseconds, the paper's 30 s
/// takes a fraction of a second to seconds, the longest an evaluation may ask for (600 simulated
/// seconds) minutes on a slow machine.
pub const SECONDS_BUCKETS: [f64; 14] = [
    0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 25.0, 60.0, 150.0, 600.0,
];

/// A distribution of observed values over fixed upper bounds (the `+Inf` bucket is implicit).
#[derive(Debug)]
pub struct Histogram<const N: usize> {
    bounds: [f64; N],
    // One lock for the buckets, the count and the sum, so that a scrape always sees them agree.
    state: Mutex<HistogramState<N>>,
}

/// What a histogram holds at one moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistogramState<const N: usize> {
    /// Observations per bucket (not cumulative): `buckets[i]` counts values in (bounds[i-1], bounds[i]].
    pub buckets: [u64; N],
    /// Every observation, those above the last bound included.
    pub count: u64,
    /// The sum of the observed values.
    pub sum: f64,
}

impl<const N: usize> Histogram<N> {
    /// An empty histogram with these upper bounds, which must increase.
    pub const fn new(bounds: [f64; N]) -> Histogram<N> {
        Histogram {
            bounds,
            state: Mutex::new(HistogramState {
                buckets: [0; N],
                count: 0,
                sum: 0.0,
            }),
        }
    }

    /// Records one value; a NaN counts in `+Inf` and poisons the sum, as Prometheus' own clients do.
    pub fn observe(&self, v: f64) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = self.bounds.iter().position(|b| v <= *b) {
            s.buckets[i] += 1;
        }
        s.count += 1;
        s.sum += v;
    }

    /// The upper bounds.
    pub fn bounds(&self) -> &[f64; N] {
        &self.bounds
    }

    /// The buckets, count and sum at this moment.
    pub fn snapshot(&self) -> HistogramState<N> {
        *self.state.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_and_gauges_count() {
        let c = Counter::new();
        c.inc();
        c.add(4);
        assert_eq!(c.get(), 5);
        let g = Gauge::new();
        g.inc();
        g.inc();
        g.dec();
        assert_eq!(g.get(), 1);
        g.set(-3);
        assert_eq!(g.get(), -3);
        g.add(5);
        g.add(-1);
        assert_eq!(g.get(), 1);
    }

    #[test]
    fn a_labelled_counter_counts_its_values_and_refuses_others() {
        let c = LabelledCounter::new("cause", ["a", "b"]);
        assert!(c.inc("b"));
        assert!(c.inc("b"));
        assert_eq!(c.snapshot(), [("a", 0), ("b", 2)]);
        assert_eq!((c.get("a"), c.get("b"), c.total()), (0, 2, 2));
        assert_eq!(c.get("zzz"), 0);
    }

    #[test]
    fn histogram_buckets_are_upper_inclusive_and_overflow_goes_to_inf() {
        let h = Histogram::new([1.0, 2.0]);
        for v in [0.5, 1.0, 1.5, 2.0, 7.0] {
            h.observe(v);
        }
        let s = h.snapshot();
        assert_eq!(s.buckets, [2, 2]);
        assert_eq!(s.count, 5);
        assert_eq!(s.sum, 12.0);
    }
}
