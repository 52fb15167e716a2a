//! Where evaluations run: a pool of gRPC workers, local or remote.

mod local;
mod pool;
mod workers;

pub use local::LocalWorkers;
pub use pool::{Job, JobResult, NoAnswer, Policy, Pool};
pub use workers::Workers;
