//! heredity.v1 protobuf messages and the worker gRPC service; [`convert`] maps them to and from domain types.

pub mod convert;

/// Generated `heredity.v1` messages, client and server.
pub mod v1 {
    #![allow(missing_docs, clippy::all)]
    tonic::include_proto!("heredity.v1");
}
