//! heredity.v1 protobuf messages and the worker gRPC service; `convert` maps them to and from `robot`/`sim` types.
