//! `worker serve`: bind, announce the address, serve the worker and health services, stop gracefully.

use crate::cli::ServeArgs;
use crate::limits::BadRequestsAreInvalid;
use crate::service::{self, WorkerService};
use anyhow::{Context, Result, anyhow};
use proto::v1::worker_server::WorkerServer;
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs};
use tonic::transport::Server;
use tonic::transport::server::TcpIncoming;
use tonic_health::server::HealthReporter;

/// Serves until SIGTERM or ctrl-c, then lets in-flight evaluations finish within the grace period (and
/// abandons those still running after it) before returning.
pub async fn serve(args: &ServeArgs) -> Result<()> {
    let cores = service::cores();
    let concurrency = args.concurrency.map_or(cores, |n| n.get());
    let addr = resolve(&args.listen)?;
    // TCP_NODELAY: without it small unary replies wait for Nagle, ~0.75 ms instead of ~0.2 ms a call.
    let incoming = TcpIncoming::bind(addr)
        .with_context(|| format!("cannot listen on {addr}"))?
        .with_nodelay(Some(true));
    let local = incoming
        .local_addr()
        .context("cannot read the bound address")?;

    let (reporter, health) = tonic_health::server::health_reporter();
    reporter.set_serving::<WorkerServer<WorkerService>>().await;
    let service = WorkerService::new(concurrency, cores);
    let abandon = service.abandon_switch();
    // Serves until this function returns; printed before "listening on", which readers wait for.
    let _metrics = match &args.metrics {
        Some(addr) => Some(crate::metrics::serve(addr, service.metrics()).await?),
        None => None,
    };
    let worker = WorkerServer::new(service).max_decoding_message_size(args.max_message_bytes);
    let grace = std::time::Duration::from_secs_f64(args.grace_seconds);
    let exit_with_parent = args.exit_with_parent;
    let stopping = async move {
        shutdown(reporter, exit_with_parent).await;
        tracing::info!(
            grace_s = grace.as_secs_f64(),
            "stopping: in-flight evaluations may finish within the grace period"
        );
        tokio::spawn(async move {
            tokio::time::sleep(grace).await;
            tracing::warn!("grace period over: abandoning the evaluations still running");
            abandon.store(true, std::sync::atomic::Ordering::Relaxed);
        });
    };

    // Tests and the master read this line to learn the port when listening on port 0.
    println!("listening on {local}");
    std::io::stdout()
        .flush()
        .context("cannot write to stdout")?;
    tracing::info!(
        %local,
        cores,
        concurrency,
        determinism = sim::DETERMINISM.describe(),
        max_message_bytes = args.max_message_bytes,
        "worker {} serving",
        env!("CARGO_PKG_VERSION")
    );

    Server::builder()
        .add_service(health)
        .add_service(BadRequestsAreInvalid::new(worker))
        .serve_with_incoming_shutdown(incoming, stopping)
        .await
        .context("server failed")?;
    tracing::info!("stopped");
    Ok(())
}

/// `host:port` to a socket address (the first one a host name resolves to).
fn resolve(listen: &str) -> Result<SocketAddr> {
    listen
        .to_socket_addrs()
        .with_context(|| format!("--listen {listen:?} is not an address like 0.0.0.0:50051"))?
        .next()
        .ok_or_else(|| anyhow!("--listen {listen:?} resolves to no address"))
}

/// Resolves on SIGTERM or ctrl-c; from then on health reports NOT_SERVING and no new connection is
/// accepted, while requests already running finish.
async fn shutdown(reporter: HealthReporter, exit_with_parent: bool) {
    let orphaned = async {
        if !exit_with_parent {
            return std::future::pending::<()>().await;
        }
        use tokio::io::AsyncReadExt;
        let mut stdin = tokio::io::stdin();
        let mut buf = [0u8; 64];
        // Anything read is ignored; end of file (or an error) means the parent is gone.
        while let Ok(n) = stdin.read(&mut buf).await {
            if n == 0 {
                break;
            }
        }
    };
    let ctrl_c = async {
        if let Err(e) = tokio::signal::ctrl_c().await {
            tracing::warn!("cannot listen for ctrl-c: {e}");
            std::future::pending::<()>().await;
        }
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(e) => {
                tracing::warn!("cannot listen for SIGTERM: {e}");
                std::future::pending::<()>().await;
            }
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        () = ctrl_c => tracing::info!("ctrl-c: finishing in-flight evaluations"),
        () = term => tracing::info!("SIGTERM: finishing in-flight evaluations"),
        () = orphaned => tracing::info!("parent gone (stdin closed): finishing in-flight evaluations"),
    }
    reporter
        .set_not_serving::<WorkerServer<WorkerService>>()
        .await;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listen_addresses_resolve_or_say_why_not() {
        assert_eq!(
            resolve("127.0.0.1:0").unwrap(),
            "127.0.0.1:0".parse::<SocketAddr>().unwrap()
        );
        let err = resolve("no-port").unwrap_err().to_string();
        assert!(err.contains("\"no-port\""), "{err}");
    }
}
