//! Local worker processes on loopback: the embedded default when no remote worker is given.

use anyhow::{Context, bail};
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};

/// Worker processes owned by this master; they are killed when this value is dropped, and exit on their own
/// when the master dies (their stdin closes).
pub struct LocalWorkers {
    children: Vec<Child>,
    urls: Vec<String>,
}

impl LocalWorkers {
    /// Starts `count` workers by running `program` with `args` (which must lead to the worker's command line,
    /// as `local-worker` does in the master) and the worker's own serve arguments, each with `concurrency`
    /// simulation slots.
    pub async fn start(
        count: usize,
        program: PathBuf,
        args: &[String],
        concurrency: usize,
    ) -> anyhow::Result<LocalWorkers> {
        let mut workers = LocalWorkers {
            children: Vec::new(),
            urls: Vec::new(),
        };
        for i in 0..count {
            let mut command = Command::new(&program);
            command
                .args(args)
                .args(worker::local::serve_args(concurrency));
            // TLS, a token and a metrics address in the environment are for remote workers; these are
            // plaintext on loopback, and would all try to bind one metrics port.
            for name in worker::local::remote_only_env() {
                command.env_remove(name);
            }
            let mut child = command
                .stdin(Stdio::piped())
                .stdout(Stdio::piped())
                .stderr(Stdio::inherit())
                .kill_on_drop(true)
                .spawn()
                .with_context(|| format!("cannot start local worker {}", program.display()))?;
            let stdout = child.stdout.take().context("local worker has no stdout")?;
            let mut lines = BufReader::new(stdout).lines();
            let addr = tokio::time::timeout(Duration::from_secs(30), async {
                while let Some(line) = lines.next_line().await? {
                    if let Some(addr) = worker::local::announced_address(&line) {
                        return Ok::<_, std::io::Error>(Some(addr.to_string()));
                    }
                }
                Ok(None)
            })
            .await;
            let addr = match addr {
                Ok(Ok(Some(a))) => a,
                Ok(Ok(None)) => bail!("local worker {i} exited before it listened"),
                Ok(Err(e)) => bail!("local worker {i}: {e}"),
                Err(_) => bail!("local worker {i} did not start listening within 30 s"),
            };
            // Keep draining stdout so the worker never blocks on a full pipe.
            tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
            tracing::debug!(worker = i, %addr, "local worker started");
            workers.urls.push(format!("http://{addr}"));
            workers.children.push(child);
        }
        Ok(workers)
    }

    /// URLs of the started workers.
    pub fn urls(&self) -> &[String] {
        &self.urls
    }

    /// Stops every worker.
    pub async fn stop(mut self) {
        for c in &mut self.children {
            let _ = c.start_kill();
        }
        for c in &mut self.children {
            let _ = c.wait().await;
        }
    }
}
