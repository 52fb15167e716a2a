//! `worker serve`: bind, announce the address, serve the worker and health services, stop gracefully.

use crate::auth::{self, RequireToken};
use crate::cli::{SecurityArgs, ServeArgs};
use crate::limits::BadRequestsAreInvalid;
use crate::service::{self, WorkerService};
use anyhow::{Context, Result, anyhow};
use proto::v1::worker_server::WorkerServer;
use std::io::Write;
use std::net::{SocketAddr, ToSocketAddrs};
use tonic::service::interceptor::InterceptedService;
use tonic::transport::server::TcpIncoming;
use tonic::transport::{Certificate, Identity, Server, ServerTlsConfig};
use tonic_health::server::HealthReporter;

/// Serves until SIGTERM or ctrl-c, then lets in-flight evaluations finish within the grace period (and
/// abandons those still running after it) before returning.
pub async fn serve(args: &ServeArgs) -> Result<()> {
    let cores = service::cores();
    let concurrency = args.concurrency.map_or(cores, |n| n.get());
    let addr = resolve(&args.listen)?;
    // Everything that can refuse to start is checked before the port is taken.
    let token = auth::load_token(args.security.token_file.as_deref())?;
    let tls = tls_config(&args.security)?;
    check_exposure(addr, tls.is_some(), token.is_some(), args.security.insecure)?;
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
    println!("{}{local}", crate::local::LISTENING);
    std::io::stdout()
        .flush()
        .context("cannot write to stdout")?;
    tracing::info!(
        %local,
        cores,
        concurrency,
        determinism = sim::DETERMINISM.describe(),
        engine = sim::ENGINE,
        max_message_bytes = args.max_message_bytes,
        tls = tls.is_some(),
        mutual_tls = args.security.client_ca.is_some(),
        token = token.is_some(),
        "worker {} serving",
        env!("CARGO_PKG_VERSION")
    );

    let mut server = Server::builder();
    if let Some(tls) = tls {
        server = server
            .tls_config(tls)
            .context("cannot serve TLS with --tls-cert and --tls-key")?;
    }
    // The token is checked before the request is read; health stays open for probes.
    let worker = InterceptedService::new(
        BadRequestsAreInvalid::new(worker),
        RequireToken::new(token.as_ref()),
    );
    server
        .add_service(BadRequestsAreInvalid::new(health))
        .add_service(worker)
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

/// How long a client may take over its TLS handshake before the connection is dropped.
const TLS_HANDSHAKE_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(10);

/// The TLS settings of `--tls-cert`, `--tls-key` and `--client-ca`, with the files read and checked.
fn tls_config(s: &SecurityArgs) -> Result<Option<ServerTlsConfig>> {
    let (Some(cert), Some(key)) = (&s.tls_cert, &s.tls_key) else {
        return Ok(None);
    };
    let cert = read_pem(cert, "--tls-cert", "CERTIFICATE")?;
    let key = read_private_pem(key, "--tls-key", "PRIVATE KEY")?;
    let mut tls = ServerTlsConfig::new()
        .identity(Identity::from_pem(cert, key))
        .timeout(TLS_HANDSHAKE_TIMEOUT);
    if let Some(ca) = &s.client_ca {
        tls = tls.client_ca_root(Certificate::from_pem(read_pem(
            ca,
            "--client-ca",
            "CERTIFICATE",
        )?));
    }
    Ok(Some(tls))
}

/// The bytes of a PEM file that holds at least one block whose label ends in `label`.
pub(crate) fn read_pem(path: &std::path::Path, flag: &str, label: &str) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{flag} {}: cannot read it", path.display()))?;
    holds_pem(path, flag, label, bytes)
}

/// [`read_pem`] for a private key: refused if users other than its owner may read it
/// ([`crate::secret::read_secret`]).
pub(crate) fn read_private_pem(path: &std::path::Path, flag: &str, label: &str) -> Result<Vec<u8>> {
    let bytes = crate::secret::read_secret(path, flag)?;
    holds_pem(path, flag, label, bytes)
}

/// `bytes` of the file `path` if they hold at least one PEM block whose label ends in `label`.
fn holds_pem(path: &std::path::Path, flag: &str, label: &str, bytes: Vec<u8>) -> Result<Vec<u8>> {
    let text = String::from_utf8_lossy(&bytes);
    let found = text
        .lines()
        .any(|l| l.starts_with("-----BEGIN ") && l.trim_end().ends_with(&format!("{label}-----")));
    if !found {
        anyhow::bail!("{flag} {}: holds no PEM {label}", path.display());
    }
    Ok(bytes)
}

/// Refuses to serve a non-loopback address to anyone who can reach it: without TLS and without a token,
/// every host on the network may use (and load) this worker, and read what it sends.
fn check_exposure(addr: SocketAddr, tls: bool, token: bool, insecure: bool) -> Result<()> {
    if addr.ip().is_loopback() {
        return Ok(());
    }
    match (tls, token, insecure) {
        (false, false, false) => anyhow::bail!(
            "refusing to listen on {addr} without TLS or a token: anyone who can reach it could use this \
             worker. Give --tls-cert and --tls-key, a token (--token-file FILE or {}), or --insecure on a \
             trusted network",
            crate::env::TOKEN
        ),
        (false, false, true) => {
            tracing::warn!(%addr, "--insecure: serving plaintext without a token; keep this network trusted")
        }
        (false, true, _) => tracing::warn!(
            %addr,
            "serving the token over plaintext: anyone who can watch the network can read it; add TLS"
        ),
        // TLS: encrypted; who may call is the token's or the client CA's business.
        (true, _, _) => {}
    }
    Ok(())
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

    #[test]
    fn only_loopback_may_go_without_tls_or_a_token() {
        let lo: SocketAddr = "127.0.0.1:50051".parse().unwrap();
        let any: SocketAddr = "0.0.0.0:50051".parse().unwrap();
        let lan: SocketAddr = "[fd00::5]:50051".parse().unwrap();
        assert!(check_exposure(lo, false, false, false).is_ok());
        for a in [any, lan] {
            let e = check_exposure(a, false, false, false)
                .unwrap_err()
                .to_string();
            assert!(e.contains("--insecure") && e.contains("--tls-cert"), "{e}");
            assert!(check_exposure(a, false, false, true).is_ok());
            assert!(check_exposure(a, true, false, false).is_ok());
            assert!(check_exposure(a, false, true, false).is_ok());
        }
    }

    #[test]
    fn pem_files_are_checked_for_what_they_hold() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("x.pem");
        std::fs::write(&f, "not pem").unwrap();
        let e = read_pem(&f, "--tls-cert", "CERTIFICATE")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--tls-cert") && e.contains("x.pem") && e.contains("no PEM"),
            "{e}"
        );
        std::fs::write(
            &f,
            "-----BEGIN PRIVATE KEY-----\nAA\n-----END PRIVATE KEY-----\n",
        )
        .unwrap();
        assert!(read_pem(&f, "--tls-key", "PRIVATE KEY").is_ok());
        let e = read_pem(&dir.path().join("none"), "--client-ca", "CERTIFICATE").unwrap_err();
        assert!(format!("{e:#}").contains("cannot read"), "{e:#}");
    }
}
