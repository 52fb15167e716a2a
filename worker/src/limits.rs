//! What a worker refuses to take on: more simulations than it has slots, and messages over the size limit.

use std::convert::Infallible;
use std::sync::Arc;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, TryAcquireError};
use tonic::body::Body;
use tonic::codegen::{BoxFuture, Context, Poll, Service, http};
use tonic::server::NamedService;
use tonic::{Code, Status};

/// Default request size limit: 4 MiB, tonic's own default, some hundred times the largest genotype.
pub const DEFAULT_MAX_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// Simulation slots. Entering never waits: a full worker says so at once, so that the master can send the
/// work elsewhere instead of queueing it here without bound.
#[derive(Debug, Clone)]
pub struct Gate {
    slots: Arc<Semaphore>,
    capacity: usize,
}

/// Every slot is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "all {capacity} simulation slots of this worker are busy; retry later or on another worker"
)]
pub struct Busy {
    /// Slots of the worker.
    pub capacity: usize,
}

impl Gate {
    /// A gate with `capacity` slots (at least one).
    pub fn new(capacity: usize) -> Gate {
        let capacity = capacity.max(1);
        Gate {
            slots: Arc::new(Semaphore::new(capacity)),
            capacity,
        }
    }

    /// Number of slots.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Slots in use now.
    #[cfg(test)]
    pub fn in_use(&self) -> usize {
        self.capacity - self.slots.available_permits()
    }

    /// Takes a slot, held until the permit is dropped; the permit is owned, so it can move into the
    /// blocking task and stay taken while the simulation runs even if the caller gives up waiting.
    pub fn try_enter(&self) -> Result<OwnedSemaphorePermit, Busy> {
        self.slots.clone().try_acquire_owned().map_err(|e| match e {
            TryAcquireError::NoPermits | TryAcquireError::Closed => Busy {
                capacity: self.capacity,
            },
        })
    }
}

/// Wraps a tonic service so that a request over the decode size limit gets `INVALID_ARGUMENT` (the
/// request is bad, retrying it cannot help) instead of tonic's `OUT_OF_RANGE`, with a message that says so.
#[derive(Debug, Clone)]
pub struct OversizeIsInvalid<S> {
    inner: S,
}

impl<S> OversizeIsInvalid<S> {
    /// Wraps `inner`.
    pub fn new(inner: S) -> Self {
        OversizeIsInvalid { inner }
    }
}

impl<S> NamedService for OversizeIsInvalid<S>
where
    S: NamedService,
{
    const NAME: &'static str = S::NAME;
}

impl<S> Service<http::Request<Body>> for OversizeIsInvalid<S>
where
    S: Service<http::Request<Body>, Response = http::Response<Body>, Error = Infallible>,
    S::Future: Send + 'static,
{
    type Response = http::Response<Body>;
    type Error = Infallible;
    type Future = BoxFuture<Self::Response, Self::Error>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: http::Request<Body>) -> Self::Future {
        let fut = self.inner.call(req);
        Box::pin(async move {
            let resp = fut.await?;
            Ok(rewrite_oversize(resp))
        })
    }
}

/// tonic rejects an oversize request before the handler runs, with a trailers-only response whose
/// headers carry `OUT_OF_RANGE` and "decoded message length too large: found N bytes, the limit is: M".
fn rewrite_oversize(resp: http::Response<Body>) -> http::Response<Body> {
    match Status::from_header_map(resp.headers()) {
        Some(s)
            if s.code() == Code::OutOfRange
                && s.message().contains("decoded message length too large") =>
        {
            let detail = s
                .message()
                .split_once("too large: ")
                .map_or(s.message(), |(_, d)| d);
            tracing::warn!("rejected an oversize request: {detail}");
            let mut out = Status::invalid_argument(format!(
                "request message over the size limit of this worker: {detail}"
            ))
            .into_http::<Body>();
            out.headers_mut().insert(
                http::header::CONTENT_TYPE,
                http::HeaderValue::from_static("application/grpc"),
            );
            out
        }
        _ => resp,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_gate_refuses_instead_of_waiting_and_frees_slots_on_drop() {
        let gate = Gate::new(2);
        let a = gate.try_enter().unwrap();
        let b = gate.try_enter().unwrap();
        assert_eq!(gate.in_use(), 2);
        let busy = gate.try_enter().unwrap_err();
        assert_eq!(busy, Busy { capacity: 2 });
        assert!(busy.to_string().contains("all 2 simulation slots"));
        drop(a);
        assert_eq!(gate.in_use(), 1);
        let _c = gate.try_enter().unwrap();
        drop(b);
        assert_eq!(gate.in_use(), 1);
    }

    #[test]
    fn a_gate_has_at_least_one_slot() {
        assert_eq!(Gate::new(0).capacity(), 1);
    }

    #[test]
    fn only_the_oversize_status_is_rewritten() {
        let oversize = Status::out_of_range(
            "Error, decoded message length too large: found 5000000 bytes, the limit is: 4194304 bytes",
        )
        .into_http::<Body>();
        let s = Status::from_header_map(rewrite_oversize(oversize).headers()).unwrap();
        assert_eq!(s.code(), Code::InvalidArgument);
        assert_eq!(
            s.message(),
            "request message over the size limit of this worker: found 5000000 bytes, the limit is: 4194304 bytes"
        );
        let other = Status::out_of_range("something else").into_http::<Body>();
        let s = Status::from_header_map(rewrite_oversize(other).headers()).unwrap();
        assert_eq!(s.code(), Code::OutOfRange);
        let ok = http::Response::new(Body::default());
        assert!(Status::from_header_map(rewrite_oversize(ok).headers()).is_none());
    }
}
