//! Where evaluations run: a pool of gRPC workers, local or remote.

mod local;
mod pool;

pub use local::LocalWorkers;
pub use pool::{Job, JobResult, NoAnswer, Policy, Pool};
