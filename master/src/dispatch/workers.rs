//! The workers of one master invocation: the configured remote ones, or local worker processes.

use super::{Connection, LocalWorkers, Policy, Pool, Security, SystemResolver, Target};
use crate::config::Dispatch;
use anyhow::Context;
use std::sync::Arc;
use std::time::Duration;

/// How often a worker with evaluations in flight is asked for its Info (and a set-aside one probed back
/// in): a hung worker is found within this plus `dispatch.unresponsive_after`.
const HEARTBEAT: Duration = Duration::from_secs(1);

/// A connected pool, with the local worker processes behind it when the master started them.
pub struct Workers {
    /// The pool jobs are dispatched to.
    pub pool: Pool,
    local: Option<LocalWorkers>,
}

impl Workers {
    /// Connects to `dispatch.workers`, or starts `dispatch.local_workers` local worker processes (0 = one per
    /// core) when none is given; the local ones run this executable's hidden `local-worker` command.
    pub async fn start(dispatch: &Dispatch) -> anyhow::Result<Workers> {
        let policy = Policy {
            engine: sim::ENGINE.to_string(),
            deadline: Duration::from_secs_f64(dispatch.deadline),
            unresponsive_after: Duration::from_secs_f64(dispatch.unresponsive_after),
            heartbeat: HEARTBEAT,
            max_attempts: dispatch.max_attempts,
            connect_timeout: Duration::from_secs(5),
            resolve_every: Duration::from_secs_f64(dispatch.resolve_every),
        };
        let mut local = None;
        let (targets, security) = if dispatch.workers.is_empty() {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let n = match dispatch.local_workers {
                0 => cores,
                n => n as usize,
            };
            let exe = std::env::current_exe().context("cannot find the master executable")?;
            let args = ["local-worker".to_string()];
            let started = LocalWorkers::start(n, exe, &args, 1).await?;
            tracing::info!(workers = n, "started local workers");
            let urls = started.urls().iter().cloned().map(Target::Url).collect();
            local = Some(started);
            // On loopback, started by this master: plaintext, and no token (they were started without one).
            (urls, Security::none())
        } else {
            let targets = dispatch
                .workers
                .iter()
                .map(|w| Target::parse(w).context("dispatch.workers"))
                .collect::<anyhow::Result<Vec<_>>>()?;
            (targets, Security::from_dispatch(dispatch)?)
        };
        let connection = Connection {
            security,
            resolver: Arc::new(SystemResolver),
        };
        let pool = Pool::connect(&targets, policy, connection).await?;
        Ok(Workers { pool, local })
    }

    /// Stops the local worker processes, if any.
    pub async fn stop(self) {
        if let Some(l) = self.local {
            l.stop().await;
        }
    }
}
