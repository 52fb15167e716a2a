//! heredity.v1 protobuf messages and the worker gRPC service; [`convert`] maps them to and from domain types.

pub mod convert;

/// The largest `heredity.v1` message either side sends or accepts: 4 MiB (tonic's default), some hundred times
/// the largest genotype. Requests above it are refused, and responses are built to fit in it
/// (settings asking for more trajectory samples than fit are refused).
pub const MAX_MESSAGE_BYTES: usize = 4 * 1024 * 1024;

/// Generated `heredity.v1` messages, client and server.
pub mod v1 {
    #![allow(missing_docs, clippy::all)]
    tonic::include_proto!("heredity.v1");
}
