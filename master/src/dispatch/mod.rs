//! Where evaluations run: a pool of gRPC workers, local or remote, named by URL or found behind a DNS name,
//! serving the batches of every run in flight through a [`Dispatcher`] in the order of [`queue`].

mod local;
mod pool;
pub mod queue;
mod resolve;
mod security;
mod target;
mod workers;

pub use local::LocalWorkers;
pub use pool::{
    Batch, Connection, Dispatcher, Intake, Job, JobResult, NoAnswer, Policy, Pool, PoolStopped,
};
pub use resolve::{ManualResolver, Resolve, Resolving, SystemResolver};
pub use security::Security;
pub use target::{BadTarget, Target};
pub use workers::Workers;
