//! The master's Prometheus metrics (`master run|resume|study --metrics ADDR`, off by default);
//! docs/metrics.md documents each. One set per process, like the database writes it counts: the run loop
//! updates them whether or not they are served, at the moments the database changes.

use heredity_metrics::{
    Counter, Exposition, Gauge, Histogram, LabelledCounter, MetricsServer, SECONDS_BUCKETS,
};
use lineage::EvalRecord;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// What this master process has done since it started.
#[derive(Debug)]
pub struct MasterMetrics {
    /// Evaluation results written to the database (with traits or a failure).
    pub done: Counter,
    /// Evaluations handed to the pool and not answered yet, over every run in flight.
    pub in_flight: Gauge,
    /// Runs in flight: started and not finished.
    pub runs_in_flight: Gauge,
    /// Results written as failures, by failure code.
    pub failed: LabelledCounter<5>,
    /// Attempts beyond the first of the results written.
    pub retried: Counter,
    /// The worker-reported wall seconds of the results written that have one.
    pub seconds: Histogram<14>,
    /// The generation handed to the pool last (or the one being evaluated, with one run in flight).
    pub generation: Gauge,
    /// The run of that generation.
    pub run: Gauge,
    /// Generations evaluated to their end.
    pub generations_done: Counter,
    /// Individuals written to the database (every generation bred).
    pub individuals_stored: Counter,
    alive: Mutex<Option<Arc<AtomicUsize>>>,
}

/// The failure codes' names, in `FailureCode::ALL`'s order.
const CAUSES: [&str; 5] = [
    "simulation",
    "rejected",
    "invalid_response",
    "gave_up",
    "other",
];

static METRICS: MasterMetrics = MasterMetrics::new();

impl Default for MasterMetrics {
    fn default() -> MasterMetrics {
        MasterMetrics::new()
    }
}

/// This process's metrics.
pub fn get() -> &'static MasterMetrics {
    &METRICS
}

impl MasterMetrics {
    /// Every metric at 0.
    pub const fn new() -> MasterMetrics {
        MasterMetrics {
            done: Counter::new(),
            in_flight: Gauge::new(),
            runs_in_flight: Gauge::new(),
            failed: LabelledCounter::new(
                "cause",
                // FailureCode::name is not const; the test below keeps these equal to FailureCode::ALL's names.
                CAUSES,
            ),
            retried: Counter::new(),
            seconds: Histogram::new(SECONDS_BUCKETS),
            generation: Gauge::new(),
            run: Gauge::new(),
            generations_done: Counter::new(),
            individuals_stored: Counter::new(),
            alive: Mutex::new(None),
        }
    }

    /// Counts a batch of results once it is committed to the database: an individual's result once, its
    /// retries and worker seconds per evaluation (one in each environment of a list).
    pub fn stored(&self, batch: &[EvalRecord]) {
        for r in batch {
            self.done.inc();
            if let Err(f) = &r.outcome {
                self.failed.inc(f.code.name());
            }
            let evaluations: Vec<(u32, Option<f64>)> = if r.environments.is_empty() {
                vec![(r.attempts, r.wall_seconds)]
            } else {
                r.environments
                    .iter()
                    .map(|e| (e.attempts, e.wall_seconds))
                    .collect()
            };
            for (attempts, wall) in evaluations {
                self.retried.add(u64::from(attempts.saturating_sub(1)));
                if let Some(s) = wall {
                    self.seconds.observe(s);
                }
            }
        }
    }

    /// Reads the pool's live count of workers alive at each scrape.
    pub fn watch_workers(&self, alive: Arc<AtomicUsize>) {
        *self.alive.lock().unwrap_or_else(|e| e.into_inner()) = Some(alive);
    }

    /// The page `/metrics` serves.
    pub fn render(&self) -> String {
        let alive = self
            .alive
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .map_or(0, |a| a.load(Ordering::Relaxed));
        let mut e = Exposition::new();
        e.counter(
            "heredity_master_evaluations_done_total",
            "Evaluation results written to the database by this process, with traits or a failure.",
            self.done.get(),
        );
        e.gauge(
            "heredity_master_evaluations_in_flight",
            "Evaluations handed to the worker pool and not answered yet, over every run in flight.",
            self.in_flight.get() as f64,
        );
        e.gauge(
            "heredity_master_runs_in_flight",
            "Runs started and not finished, each with a generation being evaluated or bred.",
            self.runs_in_flight.get() as f64,
        );
        e.labelled_counter(
            "heredity_master_evaluations_failed_total",
            "Results written as failures, by failure code (the failure_code column).",
            &self.failed,
        );
        e.counter(
            "heredity_master_evaluations_retried_total",
            "Attempts beyond the first of the results written (the sum of attempts - 1).",
            self.retried.get(),
        );
        e.histogram(
            "heredity_master_evaluation_seconds",
            "Worker wall-clock seconds of each result written that has one (the wall_seconds column).",
            &self.seconds,
        );
        e.gauge(
            "heredity_master_workers_alive",
            "Workers in the pool taking jobs (0 before the pool is connected).",
            alive as f64,
        );
        e.gauge(
            "heredity_master_generation",
            "The generation handed to the worker pool last (with one run in flight, the one being evaluated).",
            self.generation.get() as f64,
        );
        e.gauge(
            "heredity_master_run",
            "The run of heredity_master_generation.",
            self.run.get() as f64,
        );
        e.counter(
            "heredity_master_generations_done_total",
            "Generations evaluated to their end by this process.",
            self.generations_done.get(),
        );
        e.counter(
            "heredity_master_individuals_stored_total",
            "Individuals written to the database by this process (every generation bred).",
            self.individuals_stored.get(),
        );
        e.finish()
    }
}

/// Starts the `/metrics` endpoint on `addr` and prints "metrics on ADDR" on stdout.
pub async fn serve(addr: &str) -> Result<MetricsServer, heredity_metrics::MetricsError> {
    MetricsServer::announce(addr, Arc::new(|| get().render())).await
}

#[cfg(test)]
mod tests {
    use super::*;
    use lineage::{Failure, FailureCode};

    #[test]
    fn the_causes_are_the_failure_codes() {
        assert_eq!(CAUSES, FailureCode::ALL.map(FailureCode::name));
    }

    #[test]
    fn stored_results_are_counted_as_the_database_holds_them() {
        let m = MasterMetrics::new();
        let record = |attempts, outcome, wall| EvalRecord {
            id: 1,
            outcome,
            fitness: None,
            attempts,
            worker: None,
            wall_seconds: wall,
            environments: Vec::new(),
        };
        m.stored(&[
            record(
                1,
                Err(Failure {
                    code: FailureCode::Simulation,
                    message: "x".into(),
                }),
                Some(0.5),
            ),
            record(
                3,
                Err(Failure {
                    code: FailureCode::GaveUp,
                    message: "x".into(),
                }),
                None,
            ),
        ]);
        assert_eq!(m.done.get(), 2);
        assert_eq!(m.retried.get(), 2);
        assert_eq!(
            (m.failed.get("gave_up"), m.failed.get("simulation")),
            (1, 1)
        );
        assert_eq!(m.seconds.snapshot().count, 1);
        let page = m.render();
        assert!(
            page.contains("# TYPE heredity_master_evaluation_seconds histogram"),
            "{page}"
        );
        m.runs_in_flight.set(3);
        assert!(
            m.render().contains("heredity_master_runs_in_flight 3"),
            "{}",
            m.render()
        );
    }
}
