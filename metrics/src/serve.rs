//! The `/metrics` HTTP endpoint: HTTP/1.1 on tokio through hyper (already in the tree through tonic),
//! read-only, without authentication: expose it only where the scraper runs.

use http_body_util::Full;
use hyper::body::{Bytes, Incoming};
use hyper::header::{ALLOW, CONTENT_TYPE, HeaderValue};
use hyper::{Method, Request, Response, StatusCode};
use hyper_util::rt::{TokioIo, TokioTimer};
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;
use tokio::net::TcpListener;
use tokio::sync::Semaphore;
use tokio::task::JoinHandle;

/// Renders the metrics page at each scrape.
pub type Render = Arc<dyn Fn() -> String + Send + Sync>;

/// The content type of the text exposition format.
const CONTENT: &str = "text/plain; version=0.0.4; charset=utf-8";
/// Connections served at once; more wait in the kernel's backlog. A scraper needs one.
const MAX_CONNECTIONS: usize = 32;
/// A client that has not sent its request head by then is dropped.
const HEADER_TIMEOUT: Duration = Duration::from_secs(10);

/// Why the endpoint could not start.
#[derive(Debug, thiserror::Error)]
pub enum MetricsError {
    /// The address does not resolve.
    #[error("--metrics {addr:?} is not an address like 0.0.0.0:9090")]
    Resolve {
        /// The address as given.
        addr: String,
        /// Why.
        source: std::io::Error,
    },
    /// The address resolves to nothing.
    #[error("--metrics {addr:?} resolves to no address")]
    NoAddress {
        /// The address as given.
        addr: String,
    },
    /// Stdout is closed, so the address cannot be told.
    #[error("cannot write the metrics address to stdout")]
    Announce {
        /// Why.
        source: std::io::Error,
    },
    /// The port is taken or not ours to bind.
    #[error("cannot listen on {addr} for metrics")]
    Bind {
        /// The address bound.
        addr: SocketAddr,
        /// Why.
        source: std::io::Error,
    },
}

/// A running `/metrics` endpoint; it stops when dropped.
#[derive(Debug)]
pub struct MetricsServer {
    addr: SocketAddr,
    task: JoinHandle<()>,
}

impl MetricsServer {
    /// Binds `addr` (`host:port`; port 0 picks a free one) and serves `render`'s page at `/metrics`.
    pub async fn start(addr: &str, render: Render) -> Result<MetricsServer, MetricsError> {
        let resolved = tokio::net::lookup_host(addr)
            .await
            .map_err(|source| MetricsError::Resolve {
                addr: addr.to_string(),
                source,
            })?
            .next()
            .ok_or_else(|| MetricsError::NoAddress {
                addr: addr.to_string(),
            })?;
        let listener = TcpListener::bind(resolved)
            .await
            .map_err(|source| MetricsError::Bind {
                addr: resolved,
                source,
            })?;
        let bound = listener.local_addr().map_err(|source| MetricsError::Bind {
            addr: resolved,
            source,
        })?;
        let task = tokio::spawn(accept(listener, render));
        Ok(MetricsServer { addr: bound, task })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// [`MetricsServer::start`], then prints "metrics on ADDR" on stdout (how scripts and tests learn the
    /// port when 0 was asked for) and logs the URL.
    pub async fn announce(addr: &str, render: Render) -> Result<MetricsServer, MetricsError> {
        use std::io::Write;
        let server = MetricsServer::start(addr, render).await?;
        let local = server.local_addr();
        println!("metrics on {local}");
        std::io::stdout()
            .flush()
            .map_err(|source| MetricsError::Announce { source })?;
        tracing::info!(%local, "serving metrics at http://{local}/metrics");
        Ok(server)
    }
}

impl Drop for MetricsServer {
    fn drop(&mut self) {
        self.task.abort();
    }
}

async fn accept(listener: TcpListener, render: Render) {
    let slots = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    loop {
        // Wait for a free slot before accepting, so a flood of connections queues in the kernel
        // instead of growing this process.
        let Ok(permit) = slots.clone().acquire_owned().await else {
            return;
        };
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                // Out of file descriptors and the like: wait a little instead of spinning.
                tracing::warn!("metrics endpoint cannot accept a connection: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        let render = render.clone();
        tokio::spawn(async move {
            let _permit = permit;
            let service = hyper::service::service_fn(move |req| {
                let render = render.clone();
                async move { Ok::<_, std::convert::Infallible>(answer(&req, &render)) }
            });
            let served = hyper::server::conn::http1::Builder::new()
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_TIMEOUT)
                .serve_connection(TokioIo::new(stream), service)
                .await;
            if let Err(e) = served {
                tracing::debug!("metrics connection ended: {e}");
            }
        });
    }
}

/// `GET /metrics` (and `HEAD`) get the page; other paths 404, other methods 405.
fn answer(req: &Request<Incoming>, render: &Render) -> Response<Full<Bytes>> {
    let text = |status, body: &'static str| {
        let mut r = Response::new(Full::new(Bytes::from_static(body.as_bytes())));
        *r.status_mut() = status;
        r
    };
    if req.uri().path() != "/metrics" {
        return text(
            StatusCode::NOT_FOUND,
            "not found: the metrics are at /metrics\n",
        );
    }
    if req.method() != Method::GET && req.method() != Method::HEAD {
        let mut r = text(StatusCode::METHOD_NOT_ALLOWED, "use GET\n");
        r.headers_mut()
            .insert(ALLOW, HeaderValue::from_static("GET, HEAD"));
        return r;
    }
    // hyper leaves the body out of a HEAD answer and keeps its length.
    let mut r = Response::new(Full::new(Bytes::from(render())));
    r.headers_mut()
        .insert(CONTENT_TYPE, HeaderValue::from_static(CONTENT));
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};

    async fn get(addr: SocketAddr, request: &str) -> String {
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        s.write_all(request.as_bytes()).await.unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).await.unwrap();
        out
    }

    #[tokio::test]
    async fn the_page_is_served_at_metrics_and_nothing_else_is() {
        let n = Arc::new(std::sync::atomic::AtomicU64::new(0));
        let counted = n.clone();
        let render: Render = Arc::new(move || {
            let k = counted.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            format!("scrapes_total {k}\n")
        });
        let server = MetricsServer::start("127.0.0.1:0", render).await.unwrap();
        let addr = server.local_addr();
        let close = "Host: x\r\nConnection: close\r\n\r\n";

        let ok = get(addr, &format!("GET /metrics HTTP/1.1\r\n{close}")).await;
        assert!(ok.starts_with("HTTP/1.1 200 OK\r\n"), "{ok}");
        assert!(
            ok.contains("content-type: text/plain; version=0.0.4"),
            "{ok}"
        );
        assert!(ok.ends_with("\r\n\r\nscrapes_total 0\n"), "{ok}");
        // Rendered afresh at each scrape; a query string is ignored.
        let again = get(addr, &format!("GET /metrics?x=1 HTTP/1.1\r\n{close}")).await;
        assert!(again.ends_with("scrapes_total 1\n"), "{again}");

        let missing = get(addr, &format!("GET / HTTP/1.1\r\n{close}")).await;
        assert!(missing.starts_with("HTTP/1.1 404"), "{missing}");
        let post = get(addr, &format!("POST /metrics HTTP/1.1\r\n{close}")).await;
        assert!(post.starts_with("HTTP/1.1 405"), "{post}");
        assert!(post.contains("allow: GET, HEAD"), "{post}");
        let garbage = get(addr, "\x00\x01 not http at all\r\n\r\n").await;
        assert!(
            garbage.is_empty() || garbage.starts_with("HTTP/1.1 400"),
            "{garbage}"
        );
        // Still serving after all that.
        let ok = get(addr, &format!("GET /metrics HTTP/1.1\r\n{close}")).await;
        assert!(ok.starts_with("HTTP/1.1 200 OK\r\n"), "{ok}");
    }

    #[tokio::test]
    async fn a_bad_or_taken_address_is_an_error_naming_it() {
        let render: Render = Arc::new(String::new);
        let err = MetricsServer::start("no-port", render.clone())
            .await
            .unwrap_err()
            .to_string();
        assert!(err.contains("\"no-port\""), "{err}");
        let held = MetricsServer::start("127.0.0.1:0", render.clone())
            .await
            .unwrap();
        let taken = held.local_addr().to_string();
        let err = MetricsServer::start(&taken, render)
            .await
            .unwrap_err()
            .to_string();
        assert!(err.contains(&taken), "{err}");
    }
}
