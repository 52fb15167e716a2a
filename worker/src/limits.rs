//! What a worker refuses to take on: more simulations than it has slots, and messages over the size limit.

use std::convert::Infallible;
use std::sync::Arc;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, TryAcquireError};
use tonic::body::Body;
use tonic::codegen::{BoxFuture, Context, Poll, Service, http};
use tonic::server::NamedService;
use tonic::{Code, Status};

/// The most decode work one request may ask for, in the units of `robot::Genotype::decode_work` (CPPN node
/// and link evaluations): thousands of times what a paper-setup genome needs (about 4e4), and at most about
/// 0.1 s of CPU at the densest measured 1.2 ns a unit (docs/performance.md, "Bounds on one request").
pub const MAX_DECODE_WORK: u64 = 100_000_000;

/// The most simulated steps times modules one request may ask for: 50 modules for 100 s at 1/4000 s, a
/// hundred times the paper's evaluation, about two minutes of CPU.
pub const MAX_SIM_WORK: u64 = 20_000_000;

/// Default request size limit: the protocol's own.
pub const DEFAULT_MAX_MESSAGE_BYTES: usize = proto::MAX_MESSAGE_BYTES;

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

/// Wraps a tonic service so that a request the server cannot even read gets `INVALID_ARGUMENT` with a
/// message that says why: over the size limit (tonic says `OUT_OF_RANGE`), not a protobuf message of the
/// right type, no message at all, or a broken gRPC frame (tonic says `INTERNAL`, as the gRPC status-code
/// and compression guides suggest for parse and framing errors). All are the caller's mistake and retrying
/// cannot help, which `INVALID_ARGUMENT` tells a client; `INTERNAL` would read as a worker fault worth
/// retrying elsewhere.
#[derive(Debug, Clone)]
pub struct BadRequestsAreInvalid<S> {
    inner: S,
}

impl<S> BadRequestsAreInvalid<S> {
    /// Wraps `inner`.
    pub fn new(inner: S) -> Self {
        BadRequestsAreInvalid { inner }
    }
}

impl<S> NamedService for BadRequestsAreInvalid<S>
where
    S: NamedService,
{
    const NAME: &'static str = S::NAME;
}

impl<S> Service<http::Request<Body>> for BadRequestsAreInvalid<S>
where
    S: Service<http::Request<Body>, Response = http::Response<Body>, Error = Infallible>
        + NamedService,
    S::Future: Send + 'static,
{
    type Response = http::Response<Body>;
    type Error = Infallible;
    type Future = BoxFuture<Self::Response, Self::Error>;

    fn poll_ready(&mut self, cx: &mut Context<'_>) -> Poll<Result<(), Self::Error>> {
        self.inner.poll_ready(cx)
    }

    fn call(&mut self, req: http::Request<Body>) -> Self::Future {
        let path = req.uri().path().to_string();
        let fut = self.inner.call(req);
        Box::pin(async move {
            let resp = fut.await?;
            Ok(name_unknown_method(
                rewrite_unreadable(resp, package(S::NAME)),
                &path,
            ))
        })
    }
}

/// tonic answers a method the service does not have with `UNIMPLEMENTED` and no message: say which.
fn name_unknown_method(resp: http::Response<Body>, path: &str) -> http::Response<Body> {
    match Status::from_header_map(resp.headers()) {
        Some(s) if s.code() == Code::Unimplemented && s.message().is_empty() => {
            let mut out = Status::unimplemented(format!("no method {path} on this server"))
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

/// The protobuf package of a gRPC service name: `heredity.v1` of `heredity.v1.Worker`.
fn package(service: &str) -> &str {
    service.rsplit_once('.').map_or(service, |(p, _)| p)
}

/// tonic rejects an unreadable request before the handler runs, with a trailers-only response whose
/// headers carry the status: `OUT_OF_RANGE` "Error, decoded message length too large: found N bytes, the
/// limit is: M bytes", or `INTERNAL` "failed to decode Protobuf message: ...", "Missing request message.",
/// "protocol error: ..." (a frame's compression flag) or "Unexpected EOF decoding stream." (a body that ends
/// inside a frame). `package` names the messages the service expects.
fn rewrite_unreadable(resp: http::Response<Body>, package: &str) -> http::Response<Body> {
    let Some(status) = Status::from_header_map(resp.headers()) else {
        return resp;
    };
    let message = status.message();
    let rewritten = match status.code() {
        Code::OutOfRange if message.contains("decoded message length too large") => {
            let detail = message
                .split_once("too large: ")
                .map_or(message, |(_, d)| d);
            format!("request message over the size limit of this worker: {detail}")
        }
        Code::Internal if message.starts_with("failed to decode Protobuf message") => {
            format!("request is not a valid {package} message: {message}")
        }
        // A unary call whose body holds no message at all.
        Code::Internal if message == "Missing request message." => {
            "request has no message: a unary call carries exactly one".to_string()
        }
        // A frame whose compression flag is set without a grpc-encoding, or is no flag at all.
        Code::Internal if message.starts_with("protocol error: received message with") => {
            format!("request is not a well-formed gRPC message frame: {message}")
        }
        Code::Internal if message == "Unexpected EOF decoding stream." => {
            "request is not a well-formed gRPC message frame: the body ends inside a frame"
                .to_string()
        }
        _ => return resp,
    };
    tracing::warn!("rejected an unreadable request: {rewritten}");
    let mut out = Status::invalid_argument(rewritten).into_http::<Body>();
    out.headers_mut().insert(
        http::header::CONTENT_TYPE,
        http::HeaderValue::from_static("application/grpc"),
    );
    out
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

    fn rewritten(status: Status) -> Status {
        Status::from_header_map(
            rewrite_unreadable(status.into_http::<Body>(), "heredity.v1").headers(),
        )
        .unwrap()
    }

    #[test]
    fn only_unreadable_requests_are_rewritten() {
        let s = rewritten(Status::out_of_range(
            "Error, decoded message length too large: found 5000000 bytes, the limit is: 4194304 bytes",
        ));
        assert_eq!(s.code(), Code::InvalidArgument);
        assert_eq!(
            s.message(),
            "request message over the size limit of this worker: found 5000000 bytes, the limit is: 4194304 bytes"
        );
        let s = rewritten(Status::internal(
            "failed to decode Protobuf message: invalid wire type value: 7",
        ));
        assert_eq!(s.code(), Code::InvalidArgument);
        assert!(
            s.message()
                .starts_with("request is not a valid heredity.v1 message: failed to decode")
        );
        let s = rewritten(Status::internal("Missing request message."));
        assert_eq!(s.code(), Code::InvalidArgument);
        assert!(s.message().starts_with("request has no message"), "{s:?}");
        assert_eq!(
            rewritten(Status::out_of_range("something else")).code(),
            Code::OutOfRange
        );
        assert_eq!(
            rewritten(Status::internal("simulation task died")).code(),
            Code::Internal
        );
        assert_eq!(
            rewritten(Status::resource_exhausted("busy")).code(),
            Code::ResourceExhausted
        );
        for framing in [
            "protocol error: received message with compressed-flag but no grpc-encoding was specified",
            "protocol error: received message with invalid compression flag: 7 (valid flags are 0 and 1), while sending request",
            "Unexpected EOF decoding stream.",
        ] {
            let s = rewritten(Status::internal(framing));
            assert_eq!(s.code(), Code::InvalidArgument, "{framing}");
            assert!(s.message().contains("gRPC message frame"), "{s:?}");
        }
        assert_eq!(package("grpc.health.v1.Health"), "grpc.health.v1");
        let unknown = name_unknown_method(Status::unimplemented("").into_http(), "/a.B/C");
        let s = Status::from_header_map(unknown.headers()).unwrap();
        assert_eq!(s.code(), Code::Unimplemented);
        assert_eq!(s.message(), "no method /a.B/C on this server");
        let ok = http::Response::new(Body::default());
        assert!(Status::from_header_map(rewrite_unreadable(ok, "heredity.v1").headers()).is_none());
    }
}
