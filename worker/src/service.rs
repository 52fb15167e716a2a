//! The `heredity.v1.Worker` gRPC service: stateless, every request carries all it needs.

use crate::evaluate::{self, Rejection};
use crate::limits::Gate;
use crate::metrics::{WorkerMetrics, cause};
use proto::v1;
use proto::v1::worker_server::Worker;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use tonic::{Request, Response, Status};

/// Encodings this worker can decode: every encoding `robot` defines.
pub const ENCODINGS: [robot::EncodingKind; 3] = robot::EncodingKind::ALL;

/// The worker: a gate of simulation slots, what Info reports, the switch that abandons every running
/// evaluation when a shutdown's grace period is over, and what it has done (its metrics).
#[derive(Debug, Clone)]
pub struct WorkerService {
    gate: Gate,
    cores: usize,
    abandon: Arc<AtomicBool>,
    metrics: Arc<WorkerMetrics>,
}

/// Counts an evaluation in flight for as long as it holds its slot.
struct InFlight(Arc<WorkerMetrics>);

impl InFlight {
    fn enter(m: &Arc<WorkerMetrics>) -> InFlight {
        m.in_flight.inc();
        InFlight(m.clone())
    }
}

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.in_flight.dec();
    }
}

/// Set when the evaluation's request future is dropped: the caller is gone (its deadline passed or it
/// hung up), so nobody waits for the result.
struct CallerGone(Arc<AtomicBool>);

impl Drop for CallerGone {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Relaxed);
    }
}

impl WorkerService {
    /// A worker running at most `concurrency` simulations at once on a machine with `cores` cores.
    pub fn new(concurrency: usize, cores: usize) -> WorkerService {
        WorkerService {
            gate: Gate::new(concurrency),
            cores,
            abandon: Arc::new(AtomicBool::new(false)),
            metrics: Arc::new(WorkerMetrics::new(concurrency)),
        }
    }

    /// What this worker has done, for `/metrics`.
    pub fn metrics(&self) -> Arc<WorkerMetrics> {
        self.metrics.clone()
    }

    /// The switch that stops every running evaluation at its next physics step.
    pub fn abandon_switch(&self) -> Arc<AtomicBool> {
        self.abandon.clone()
    }

    /// The simulation slots.
    #[cfg(test)]
    pub fn gate(&self) -> &Gate {
        &self.gate
    }
}

/// Which determinism the simulator in this binary offers, as the sim crate was built.
pub fn determinism() -> v1::DeterminismMode {
    match sim::DETERMINISM {
        sim::Determinism::CrossPlatform => v1::DeterminismMode::CrossPlatform,
        sim::Determinism::SameBinary => v1::DeterminismMode::SameBinary,
    }
}

/// Cores of this machine (1 if the platform cannot tell).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn invalid(e: &Rejection, id: u64) -> Status {
    tracing::warn!(id, "rejected: {e}");
    Status::invalid_argument(e.to_string())
}

#[tonic::async_trait]
impl Worker for WorkerService {
    async fn evaluate(
        &self,
        request: Request<v1::EvaluateRequest>,
    ) -> Result<Response<v1::EvaluateResponse>, Status> {
        let req = request.into_inner();
        // Converting and bounding the request is linear in the message: do it first, so that a bad
        // request is reported as such even when the worker is full. Decoding can cost far more, so it
        // waits for a slot and runs on the blocking pool, beside the simulation.
        let metrics = &self.metrics;
        let checked = evaluate::check(&req).map_err(|e| {
            metrics.failed.inc(cause::REJECTED);
            invalid(&e, req.individual_id)
        })?;
        let permit = self.gate.try_enter().map_err(|busy| {
            metrics.busy.inc();
            tracing::debug!(id = req.individual_id, "refused: {busy}");
            Status::resource_exhausted(busy.to_string())
        })?;
        let in_flight = InFlight::enter(metrics);
        let id = checked.individual_id();
        let gone = Arc::new(AtomicBool::new(false));
        let _gone_on_drop = CallerGone(gone.clone());
        let abandon = self.abandon.clone();
        let outcome = tokio::task::spawn_blocking(move || {
            // Held until the work ends; the work ends soon after its caller has gone.
            let _permit = permit;
            let guard = in_flight;
            let outcome = evaluate::decode(checked).map(|prepared| {
                tracing::trace!(id, seed = prepared.seed, "simulating");
                let stop = || gone.load(Ordering::Relaxed) || abandon.load(Ordering::Relaxed);
                evaluate::simulate(&prepared, &stop)
            });
            // Counted here, not after the await: when the caller has gone, nothing after it runs.
            let m = &guard.0;
            match &outcome {
                Ok(Some(resp)) => {
                    m.done.inc();
                    m.seconds.observe(resp.wall_seconds);
                    if resp.status == v1::EvaluationStatus::Failed as i32 {
                        m.failed.inc(cause::SIMULATION);
                    }
                }
                Ok(None) => {
                    m.failed.inc(cause::ABANDONED);
                }
                Err(_) => {
                    m.failed.inc(cause::REJECTED);
                }
            }
            outcome
        })
        .await
        .map_err(|e| {
            metrics.failed.inc(cause::INTERNAL);
            tracing::warn!(id, "simulation task died: {e}");
            Status::internal(format!("simulation task died: {e}"))
        })?;
        let resp = match outcome {
            Ok(Some(resp)) => resp,
            // Stopped: the caller is gone (nobody reads this) or the worker is shutting down.
            Ok(None) => {
                return Err(Status::unavailable(
                    "the worker is shutting down: evaluation abandoned, send it to another worker",
                ));
            }
            Err(e) => return Err(invalid(&e, id)),
        };
        Ok(Response::new(resp))
    }

    async fn info(
        &self,
        _request: Request<v1::InfoRequest>,
    ) -> Result<Response<v1::InfoResponse>, Status> {
        Ok(Response::new(v1::InfoResponse {
            version: env!("CARGO_PKG_VERSION").to_string(),
            cores: u32::try_from(self.cores).unwrap_or(u32::MAX),
            concurrency: u32::try_from(self.gate.capacity()).unwrap_or(u32::MAX),
            determinism: determinism() as i32,
            arch: std::env::consts::ARCH.to_string(),
            encodings: ENCODINGS.iter().map(|k| k.name().to_string()).collect(),
            engine: sim::ENGINE.to_string(),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn determinism_follows_the_feature_this_crate_forwards_to_sim() {
        let enhanced = determinism() == v1::DeterminismMode::CrossPlatform;
        // Feature unification can only turn sim's feature on, never off.
        if cfg!(feature = "enhanced-determinism") {
            assert!(enhanced);
        }
        assert_eq!(
            enhanced,
            sim::DETERMINISM == sim::Determinism::CrossPlatform
        );
    }

    #[tokio::test]
    async fn info_reports_the_build_and_the_slots() {
        let w = WorkerService::new(3, 8);
        let info = w
            .info(Request::new(v1::InfoRequest {}))
            .await
            .unwrap()
            .into_inner();
        assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
        assert_eq!((info.cores, info.concurrency), (8, 3));
        assert_eq!(info.arch, std::env::consts::ARCH);
        assert_eq!(info.encodings, ["tree", "lsystem", "hybrid"]);
        assert_ne!(info.determinism, v1::DeterminismMode::Unspecified as i32);
        assert_eq!(info.engine, sim::ENGINE);
    }

    /// An Evaluate request for a lone core with `settings`.
    fn core_request(settings: sim::Settings) -> v1::EvaluateRequest {
        let body = robot::body::from_json(r#"{"module":"core"}"#).unwrap();
        let genome = robot::TreeGenome::from_body(&body, &[]).unwrap();
        proto::convert::evaluate_request(&proto::convert::EvaluateJob {
            individual_id: 1,
            seed: 1,
            genotype: robot::Genotype::Tree(genome),
            decode: robot::DecodeSettings::default(),
            settings,
        })
    }

    #[tokio::test]
    async fn a_full_worker_refuses_with_resource_exhausted() {
        let w = WorkerService::new(1, 1);
        let _held = w.gate().try_enter().unwrap();
        let req = core_request(sim::Settings::default());
        let status = w.evaluate(Request::new(req.clone())).await.unwrap_err();
        assert_eq!(status.code(), tonic::Code::ResourceExhausted);
        assert!(status.message().contains("busy"), "{}", status.message());
        // A bad request is still named as bad when the worker is full.
        let mut bad = req;
        bad.sim = None;
        let status = w.evaluate(Request::new(bad)).await.unwrap_err();
        assert_eq!(status.code(), tonic::Code::InvalidArgument);
        assert_eq!(status.message(), "missing sim settings");
        // Counted: one refusal for want of a slot, one rejection, nothing done.
        let m = w.metrics();
        assert_eq!((m.busy.get(), m.failed.get(cause::REJECTED)), (1, 1));
        assert_eq!((m.done.get(), m.in_flight.get()), (0, 0));
    }

    #[tokio::test]
    async fn an_evaluation_is_counted_done_with_its_seconds_and_leaves_no_slot_in_flight() {
        let w = WorkerService::new(2, 2);
        let req = core_request(sim::Settings {
            duration: 0.5,
            ..sim::Settings::default()
        });
        let resp = w.evaluate(Request::new(req)).await.unwrap().into_inner();
        let m = w.metrics();
        assert_eq!(
            (m.done.get(), m.in_flight.get(), m.failed.total()),
            (1, 0, 0)
        );
        let h = m.seconds.snapshot();
        assert_eq!((h.count, h.sum), (1, resp.wall_seconds));
    }
}
