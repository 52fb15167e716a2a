//! Name resolution for `dns:///` workers: the system resolver, or a resolver whose answer a test sets.

use std::future::Future;
use std::io;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::{Arc, Mutex};

/// A resolution in progress.
pub type Resolving<'a> = Pin<Box<dyn Future<Output = io::Result<Vec<SocketAddr>>> + Send + 'a>>;

/// Turns a host name and port into every address a worker may listen on behind it.
pub trait Resolve: Send + Sync {
    /// Every address of `host` on `port` (in any order; the pool sorts and deduplicates them).
    fn resolve<'a>(&'a self, host: &'a str, port: u16) -> Resolving<'a>;
}

/// The system resolver (getaddrinfo: /etc/hosts, DNS, ...), as `tokio::net::lookup_host` calls it.
#[derive(Debug, Clone, Copy, Default)]
pub struct SystemResolver;

impl Resolve for SystemResolver {
    fn resolve<'a>(&'a self, host: &'a str, port: u16) -> Resolving<'a> {
        Box::pin(async move { Ok(tokio::net::lookup_host((host, port)).await?.collect()) })
    }
}

/// A resolver that answers every name with the addresses last given to [`ManualResolver::set`] (with their
/// own ports), or with an error after [`ManualResolver::fail`]: a stand-in for DNS whose records a test
/// changes mid-run.
#[derive(Debug, Clone, Default)]
pub struct ManualResolver {
    answer: Arc<Mutex<Option<Vec<SocketAddr>>>>,
    resolutions: Arc<std::sync::atomic::AtomicUsize>,
}

impl ManualResolver {
    /// A resolver that answers with `addrs`.
    pub fn new(addrs: Vec<SocketAddr>) -> ManualResolver {
        let r = ManualResolver::default();
        r.set(addrs);
        r
    }

    /// From now on, every name resolves to `addrs`.
    pub fn set(&self, addrs: Vec<SocketAddr>) {
        *self.answer.lock().unwrap_or_else(|e| e.into_inner()) = Some(addrs);
    }

    /// From now on, every resolution fails, as a name that stopped resolving does.
    pub fn fail(&self) {
        *self.answer.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }

    /// How many times a name has been resolved, so that a test can wait for the pool to see a change
    /// instead of sleeping for a time it hopes is long enough.
    pub fn resolutions(&self) -> usize {
        self.resolutions.load(std::sync::atomic::Ordering::SeqCst)
    }
}

impl Resolve for ManualResolver {
    fn resolve<'a>(&'a self, host: &'a str, _port: u16) -> Resolving<'a> {
        self.resolutions
            .fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let answer = self
            .answer
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        Box::pin(async move {
            answer.ok_or_else(|| {
                io::Error::new(
                    io::ErrorKind::NotFound,
                    format!("{host}: no such name (test resolver)"),
                )
            })
        })
    }
}
