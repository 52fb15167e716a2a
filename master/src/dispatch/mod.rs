//! Where evaluations run: a pool of gRPC workers, local or remote, named by URL or found behind a DNS name.

mod local;
mod pool;
mod resolve;
mod security;
mod target;
mod workers;

pub use local::LocalWorkers;
pub use pool::{Connection, Job, JobResult, NoAnswer, Policy, Pool};
pub use resolve::{ManualResolver, Resolve, Resolving, SystemResolver};
pub use security::Security;
pub use target::{BadTarget, Target};
pub use workers::Workers;
