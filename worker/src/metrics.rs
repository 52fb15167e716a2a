//! The worker's Prometheus metrics (`worker serve --metrics ADDR`, off by default); docs/metrics.md
//! documents each. The counters are updated whether or not they are served.

use heredity_metrics::{Counter, Exposition, Gauge, Histogram, LabelledCounter, SECONDS_BUCKETS};

/// Why a request ended without a result, the values of the `cause` label.
pub mod cause {
    /// The simulation ran and failed (non-finite state, a part through the ground...): answered FAILED.
    pub const SIMULATION: &str = "simulation";
    /// The request was invalid or asked for too much work: INVALID_ARGUMENT.
    pub const REJECTED: &str = "rejected";
    /// Stopped before the end: the caller went away or the shutdown's grace period ran out.
    pub const ABANDONED: &str = "abandoned";
    /// The simulation task died: INTERNAL.
    pub const INTERNAL: &str = "internal";
    /// Every cause.
    pub const ALL: [&str; 4] = [SIMULATION, REJECTED, ABANDONED, INTERNAL];
}

/// What one worker process has done since it started.
#[derive(Debug)]
pub struct WorkerMetrics {
    /// Evaluations answered with a result (traits or a failed simulation).
    pub done: Counter,
    /// Evaluations holding a simulation slot.
    pub in_flight: Gauge,
    /// Requests that ended without traits, by cause.
    pub failed: LabelledCounter<4>,
    /// Requests refused because every slot was taken (RESOURCE_EXHAUSTED).
    pub busy: Counter,
    /// The `wall_seconds` of each evaluation answered with a result.
    pub seconds: Histogram<14>,
    slots: usize,
}

impl WorkerMetrics {
    /// Metrics of a worker with `slots` simulation slots, all at 0.
    pub fn new(slots: usize) -> WorkerMetrics {
        WorkerMetrics {
            done: Counter::new(),
            in_flight: Gauge::new(),
            failed: LabelledCounter::new("cause", cause::ALL),
            busy: Counter::new(),
            seconds: Histogram::new(SECONDS_BUCKETS),
            slots,
        }
    }

    /// The page `/metrics` serves.
    pub fn render(&self) -> String {
        let mut e = Exposition::new();
        e.counter(
            "heredity_worker_evaluations_done_total",
            "Evaluations answered with a result: traits, or a simulation that failed.",
            self.done.get(),
        );
        e.gauge(
            "heredity_worker_evaluations_in_flight",
            "Evaluations holding a simulation slot (decoding or simulating).",
            self.in_flight.get() as f64,
        );
        e.labelled_counter(
            "heredity_worker_evaluations_failed_total",
            "Requests that ended without traits, by cause: simulation (answered FAILED, also counted as done), \
             rejected (INVALID_ARGUMENT), abandoned (caller gone or shutdown), internal.",
            &self.failed,
        );
        e.counter(
            "heredity_worker_busy_total",
            "Requests refused with RESOURCE_EXHAUSTED because every simulation slot was taken.",
            self.busy.get(),
        );
        e.histogram(
            "heredity_worker_evaluation_seconds",
            "Wall-clock seconds of each evaluation answered with a result (the wall_seconds it reports).",
            &self.seconds,
        );
        e.gauge(
            "heredity_worker_slots",
            "Simulations this worker runs at once (--concurrency).",
            self.slots as f64,
        );
        e.finish()
    }
}

/// Starts the `/metrics` endpoint on `addr` and prints "metrics on ADDR" on stdout.
pub async fn serve(
    addr: &str,
    m: std::sync::Arc<WorkerMetrics>,
) -> Result<heredity_metrics::MetricsServer, heredity_metrics::MetricsError> {
    heredity_metrics::MetricsServer::announce(addr, std::sync::Arc::new(move || m.render())).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_names_every_metric_and_cause() {
        let m = WorkerMetrics::new(3);
        m.done.inc();
        m.failed.inc(cause::ABANDONED);
        m.seconds.observe(0.2);
        let page = m.render();
        for line in [
            "heredity_worker_evaluations_done_total 1",
            "heredity_worker_evaluations_in_flight 0",
            "heredity_worker_evaluations_failed_total{cause=\"simulation\"} 0",
            "heredity_worker_evaluations_failed_total{cause=\"abandoned\"} 1",
            "heredity_worker_busy_total 0",
            "heredity_worker_evaluation_seconds_bucket{le=\"0.25\"} 1",
            "heredity_worker_evaluation_seconds_count 1",
            "heredity_worker_slots 3",
        ] {
            assert!(page.lines().any(|l| l == line), "{line} missing:\n{page}");
        }
    }
}
