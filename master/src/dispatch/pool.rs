//! The worker pool: keeps each worker as busy as its Info says it can be, retries evaluations elsewhere on
//! transport errors, deadlines and retryable statuses, takes failing workers out and probes them back in.
//! Workers behind a `dns:///` name come and go with the name's addresses, re-resolved in the background:
//! a new address is probed and joins, a vanished one gets no new work (what runs on it finishes, or fails
//! and is retried elsewhere). Which worker ran what never changes a result.
//!
//! A worker that stops answering with its connection open (a stopped process, a frozen host, a link that
//! drops everything) would hold each of its evaluations until the deadline. So a worker with evaluations in
//! flight is asked for its Info every [`Policy::heartbeat`]; one that leaves a probe unanswered for
//! [`Policy::unresponsive_after`] is set aside (no new work) and each of its evaluations is sent to another
//! worker too. The first answer settles an evaluation and cancels its other attempt: results are a pure
//! function of the request, so which attempt answers never changes one. The set-aside worker is probed every
//! heartbeat and rejoins as soon as it answers. A probe is answered by the worker's async runtime, not by the
//! simulation threads, so a worker busy with a large body on a loaded machine still answers it in
//! milliseconds; how long evaluations take plays no part in telling a hung worker from a slow one.

use super::queue::{Place, Queue};
use super::resolve::Resolve;
use super::security::Security;
use super::target::Target;
use proto::v1::worker_client::WorkerClient;
use proto::v1::{EvaluateRequest, EvaluateResponse, InfoRequest, InfoResponse};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, oneshot, watch};
use tokio::task::JoinSet;
use tonic::transport::Channel;
use tonic::{Code, Status};

/// One evaluation to run.
#[derive(Debug, Clone)]
pub struct Job {
    /// Database id of the individual.
    pub individual_id: i64,
    /// Which of the individual's evaluations: its environment's index in the experiment's list (0 without
    /// a list).
    pub environment: usize,
    /// What it is expected to cost (the decoded body's modules): within a lap the largest goes first.
    pub cost: usize,
    /// The request sent to a worker.
    pub request: EvaluateRequest,
}

/// One generation's jobs of one run, handed to a pool that serves several runs at once ([`Pool::serve`]).
#[derive(Debug)]
pub struct Batch {
    /// The run's lap: the generation the jobs belong to. A job waits while a job of an earlier lap (of any
    /// run) does, so a run a generation ahead of another never takes a slot the other could use: counted
    /// from the slowest run or from 0, the order is the same.
    pub lap: u32,
    /// The run's order among the runs: ties between runs (same lap, same cost) go to the earlier.
    pub run: u64,
    /// The jobs.
    pub jobs: Vec<Job>,
    /// Where each job's result goes as it arrives; the pool drops it with the batch's last result, so the
    /// receiver ends once every job has one.
    pub results: mpsc::UnboundedSender<JobResult>,
}

/// Where runs hand their batches to a pool serving them; [`Pool::serve`] returns once every clone is
/// dropped and every batch handed in is answered.
#[derive(Debug, Clone)]
pub struct Dispatcher {
    intake: mpsc::UnboundedSender<Batch>,
}

/// The pool's end of a [`Dispatcher`].
#[derive(Debug)]
pub struct Intake {
    batches: mpsc::UnboundedReceiver<Batch>,
}

/// The pool serving a [`Dispatcher`] has stopped: nothing will answer a batch.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("the worker pool has stopped serving")]
pub struct PoolStopped;

impl Dispatcher {
    /// A dispatcher and the intake a pool serves it from.
    pub fn new() -> (Dispatcher, Intake) {
        let (intake, batches) = mpsc::unbounded_channel();
        (Dispatcher { intake }, Intake { batches })
    }

    /// Hands `jobs` of run `run` in lap `lap` to the pool; their results come on the receiver, which ends
    /// once each job has one.
    pub fn evaluate(
        &self,
        lap: u32,
        run: u64,
        jobs: Vec<Job>,
    ) -> Result<mpsc::UnboundedReceiver<JobResult>, PoolStopped> {
        let (results, rx) = mpsc::unbounded_channel();
        self.submit(Batch {
            lap,
            run,
            jobs,
            results,
        })?;
        Ok(rx)
    }

    /// Hands a batch to the pool.
    pub fn submit(&self, batch: Batch) -> Result<(), PoolStopped> {
        self.intake.send(batch).map_err(|_| PoolStopped)
    }
}

/// What became of a job.
#[derive(Debug)]
pub struct JobResult {
    /// Database id of the individual.
    pub individual_id: i64,
    /// The job's environment index.
    pub environment: usize,
    /// The worker's answer, or why no worker could give one.
    pub outcome: Result<EvaluateResponse, NoAnswer>,
    /// Attempts made, the final one included.
    pub attempts: u32,
    /// The worker that gave the final answer or error.
    pub worker: Option<String>,
}

/// Why no worker answered a job with a result.
#[derive(Debug, Clone, PartialEq)]
pub enum NoAnswer {
    /// A worker looked at the request and refused it; no other worker would do better.
    Rejected(String),
    /// Every attempt ended in a transport error or a deadline.
    GaveUp(String),
}

/// Retry, timing and admission policy.
#[derive(Debug, Clone)]
pub struct Policy {
    /// The engine identity a worker must report to take jobs: the master's own ([`sim::ENGINE`]), so that
    /// every result of an experiment comes from the same simulating code.
    pub engine: String,
    /// Deadline of one attempt: the longest any attempt may take, whatever the probes say.
    pub deadline: Duration,
    /// How long a worker with evaluations in flight may leave an Info probe unanswered before it is set
    /// aside and its evaluations go to other workers too.
    pub unresponsive_after: Duration,
    /// How often a worker with evaluations in flight is probed, and a set-aside one probed back in.
    pub heartbeat: Duration,
    /// Attempts before an evaluation is stored as failed.
    pub max_attempts: u32,
    /// How long to wait for a worker's Info when connecting.
    pub connect_timeout: Duration,
    /// How often `dns:///` names are resolved again.
    pub resolve_every: Duration,
}

/// How to reach the workers: TLS and token, and the resolver of `dns:///` names.
#[derive(Clone)]
pub struct Connection {
    /// TLS settings and the token.
    pub security: Security,
    /// Resolves `dns:///` names (the system resolver outside tests).
    pub resolver: Arc<dyn Resolve>,
}

/// The longest one resolution of a name may take before it counts as failed.
const RESOLVE_TIMEOUT: Duration = Duration::from_secs(10);

struct Worker {
    url: String,
    client: WorkerClient<Channel>,
    capacity: usize,
    in_flight: usize,
    alive: bool,
    probing: bool,
    next_probe: Instant,
    backoff: Duration,
    /// After RESOURCE_EXHAUSTED the worker is full for a moment even if our count says otherwise.
    cooldown_until: Instant,
    /// Its address is no longer behind its DNS name: no new work and no probes; what runs on it finishes.
    retired: bool,
    /// It has answered Info at least once.
    joined: bool,
    /// The DNS name it was found behind (an index into the pool's names), or none for a URL.
    name: Option<usize>,
    /// Why it did not answer or was refused when the master started, with its hint: the start-up error.
    first_failure: Option<String>,
    /// A liveness probe (Info, while evaluations are in flight) is out.
    watching: bool,
    /// When the next liveness probe is due.
    next_watch: Instant,
    /// When it was set aside for leaving a liveness probe unanswered; it is probed back in every heartbeat.
    silent_since: Option<Instant>,
}

/// A `dns:///` name of the worker list.
#[derive(Debug, Clone)]
struct DnsName {
    host: String,
    port: u16,
    tls: bool,
}

impl DnsName {
    fn url(&self, addr: SocketAddr) -> String {
        format!("{}://{addr}", if self.tls { "https" } else { "http" })
    }
}

/// The latest addresses of every DNS name, by name index.
type Addresses = Vec<Vec<SocketAddr>>;

/// Aborts the background task when the pool goes.
struct AbortOnDrop(tokio::task::JoinHandle<()>);

impl Drop for AbortOnDrop {
    fn drop(&mut self) {
        self.0.abort();
    }
}

/// A job the pool holds, and its attempts.
struct Entry {
    job: Job,
    /// The batch it came in.
    batch: u64,
    /// Where it stands in line when it waits.
    place: Place,
    /// Attempts started, those running included.
    attempts: u32,
    /// The attempts running now: (attempt id, worker, the switch that cancels it).
    running: Vec<(u64, usize, oneshot::Sender<()>)>,
    /// Waiting in the queue for a worker.
    queued: bool,
    /// A worker the next attempt should avoid: the one the last attempt failed on.
    avoid: Option<usize>,
}

/// A batch with jobs still to answer.
struct Open {
    /// Where its results go; dropped (closing the batch's channel) with its last result.
    results: mpsc::UnboundedSender<JobResult>,
    /// Its jobs without a result yet.
    undone: usize,
}

/// The work of one [`Pool::serve`]: every job without a result, in its batch, and the line they wait in.
/// A job leaves with its result; what its other attempts answer afterwards is dropped.
#[derive(Default)]
struct Work {
    entries: BTreeMap<u64, Entry>,
    queue: Queue,
    batches: BTreeMap<u64, Open>,
    next_job: u64,
    next_batch: u64,
}

impl Work {
    /// Takes a batch in: each job in line at its place.
    fn add(&mut self, batch: Batch) {
        if batch.jobs.is_empty() {
            // Nothing to answer: dropping its sender closes the channel at once.
            return;
        }
        let id = self.next_batch;
        self.next_batch += 1;
        self.batches.insert(
            id,
            Open {
                results: batch.results,
                undone: batch.jobs.len(),
            },
        );
        for job in batch.jobs {
            let j = self.next_job;
            self.next_job += 1;
            let place = Place::new(batch.lap, job.cost, batch.run, j);
            self.queue.push(place);
            self.entries.insert(
                j,
                Entry {
                    job,
                    batch: id,
                    place,
                    attempts: 0,
                    running: Vec::new(),
                    queued: true,
                    avoid: None,
                },
            );
        }
    }

    /// Puts job `j` back in line: at its place, or before every other job.
    fn requeue(&mut self, j: u64, front: bool) {
        if let Some(e) = self.entries.get_mut(&j) {
            e.queued = true;
            self.queue
                .push(if front { e.place.to_front() } else { e.place });
        }
    }

    /// Drops the jobs of every batch nobody waits for any more (its run has gone), cancelling what of
    /// them runs, so that the pool neither evaluates them nor waits for them.
    fn drop_abandoned(&mut self) {
        if !self.batches.values().any(|b| b.results.is_closed()) {
            return;
        }
        let gone: Vec<u64> = self
            .entries
            .iter()
            .filter(|(_, e)| {
                self.batches
                    .get(&e.batch)
                    .is_none_or(|b| b.results.is_closed())
            })
            .map(|(j, _)| *j)
            .collect();
        for j in gone {
            self.finish(j, None);
        }
        // A batch whose jobs were all answered before its receiver went is gone with its last job.
        self.batches.retain(|_, b| !b.results.is_closed());
    }

    /// Sends job `j`'s result (given by worker `url`, none when nobody waits for it), cancels its other
    /// attempts, and closes its batch's channel with its last result.
    fn finish(&mut self, j: u64, outcome: Option<(Result<EvaluateResponse, NoAnswer>, &str)>) {
        let Some(mut e) = self.entries.remove(&j) else {
            return;
        };
        for (_, _, cancel) in e.running.drain(..) {
            // A task that has already ended has dropped its receiver: nothing to cancel.
            let _ = cancel.send(());
        }
        let Some(open) = self.batches.get_mut(&e.batch) else {
            return;
        };
        if let Some((outcome, url)) = outcome {
            // If the receiver is gone, its run is being torn down.
            let _ = open.results.send(JobResult {
                individual_id: e.job.individual_id,
                environment: e.job.environment,
                outcome,
                attempts: e.attempts,
                worker: Some(url.to_string()),
            });
        }
        open.undone -= 1;
        if open.undone == 0 {
            self.batches.remove(&e.batch);
        }
    }
}

/// What an attempt's task hands back: worker, job index, attempt id, and the answer (`None`: cancelled,
/// another attempt settled the job).
type Attempt = (usize, u64, u64, Option<Result<EvaluateResponse, Status>>);

const MIN_BACKOFF: Duration = Duration::from_millis(250);
const MAX_BACKOFF: Duration = Duration::from_secs(10);
const FULL_COOLDOWN: Duration = Duration::from_millis(50);

/// A pool of evaluation workers.
pub struct Pool {
    workers: Vec<Worker>,
    policy: Policy,
    alive: Arc<AtomicUsize>,
    security: Security,
    names: Vec<DnsName>,
    /// The latest addresses of each name, kept current by the discovery task.
    addresses: watch::Receiver<Addresses>,
    _discovery: Option<AbortOnDrop>,
}

async fn info(
    client: &mut WorkerClient<Channel>,
    security: &Security,
    timeout: Duration,
) -> Result<InfoResponse, String> {
    match tokio::time::timeout(timeout, ask_info(client, security)).await {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(s)) => Err(describe(&s)),
        Err(_) => Err(format!("no answer within {timeout:?}")),
    }
}

/// The worker's Info, however long it takes.
async fn ask_info(
    client: &mut WorkerClient<Channel>,
    security: &Security,
) -> Result<InfoResponse, Status> {
    let mut request = tonic::Request::new(InfoRequest {});
    security.authorize(&mut request);
    client.info(request).await.map(tonic::Response::into_inner)
}

/// What a liveness probe found.
enum Liveness {
    /// The worker answered.
    Answered,
    /// No answer within the time allowed: the worker is hung, or cut off with its connection open.
    Silent,
    /// The call failed (the connection broke, the worker refused): its calls fail too, and are retried.
    Failed(Status),
}

/// Why a worker that answered Info may not take jobs: it simulates with another engine than `ours`.
fn foreign_engine(url: &str, info: &InfoResponse, ours: &str) -> Option<String> {
    if info.engine == ours {
        return None;
    }
    let theirs = if info.engine.is_empty() {
        "none (a build older than engine identities)".to_string()
    } else {
        format!("{:?}", info.engine)
    };
    Some(format!(
        "refused worker {url} reports engine {theirs}, this master {ours:?}: its results would differ from what \
         this master's build computes; run workers built from the master's source (`worker --version` prints the engine)"
    ))
}

/// A status with the parts of its source chain that its message does not already say.
fn describe(s: &Status) -> String {
    let mut m = format!("{:?}: {}", s.code(), s.message());
    let mut extra: Vec<String> = Vec::new();
    let mut src = std::error::Error::source(s);
    while let Some(e) = src {
        let t = e.to_string();
        if !m.contains(&t) && !extra.iter().any(|x| x.contains(&t)) {
            extra.push(t);
        }
        src = e.source();
    }
    if !extra.is_empty() {
        m.push_str(&format!(" ({})", extra.join(": ")));
    }
    m
}

/// What a failed first contact most likely means, for the start-up error.
fn hint(url: &str, error: &str, security: &Security) -> &'static str {
    if error.starts_with("Unauthenticated") {
        return if security.has_token() {
            "; the worker refused the token: give both sides the same one"
        } else {
            "; give the master the token with --token-file FILE or HEREDITY_TOKEN"
        };
    }
    // TLS 1.3's certificate_required alert: the worker wants a client certificate (reported as it arrives,
    // which may be before or after the handshake has failed on the master's side).
    if error.contains("CertificateRequired") {
        return CLIENT_CERT_HINT;
    }
    if error.contains("certificate") || error.contains("Certificate") {
        return "; the worker's certificate must be signed by the --ca given, be valid now, and name the host \
                (or tls_domain)";
    }
    if error.contains("Connection refused") || error.contains("no answer") {
        return "";
    }
    if url.starts_with("http://") {
        return "; if the worker serves TLS, use https:// (or dns:/// with --ca)";
    }
    if !security.has_client_cert() {
        return CLIENT_CERT_HINT;
    }
    ""
}

/// The start-up hint when a worker may want a client certificate the master did not give.
const CLIENT_CERT_HINT: &str = "; if the worker requires a client certificate (--client-ca), give --client-cert and --client-key";

/// The sorted, deduplicated addresses of `name`, or why there are none.
async fn resolve(resolver: &dyn Resolve, name: &DnsName) -> Result<Vec<SocketAddr>, String> {
    let target = format!("dns:///{}:{}", name.host, name.port);
    match tokio::time::timeout(RESOLVE_TIMEOUT, resolver.resolve(&name.host, name.port)).await {
        Err(_) => Err(format!(
            "resolving {target} took longer than {RESOLVE_TIMEOUT:?}"
        )),
        Ok(Err(e)) => Err(format!("cannot resolve {target}: {e}")),
        Ok(Ok(mut addrs)) => {
            addrs.sort();
            addrs.dedup();
            if addrs.is_empty() {
                Err(format!("{target} resolves to no address"))
            } else {
                Ok(addrs)
            }
        }
    }
}

/// Re-resolves every name every `every`, publishing a name's addresses when they change; a name that
/// stops resolving keeps its last addresses, with a warning.
async fn discover(
    resolver: Arc<dyn Resolve>,
    names: Vec<DnsName>,
    every: Duration,
    tx: watch::Sender<Addresses>,
) {
    let mut failing = vec![false; names.len()];
    loop {
        tokio::time::sleep(every).await;
        if tx.is_closed() {
            return;
        }
        for (i, name) in names.iter().enumerate() {
            match resolve(resolver.as_ref(), name).await {
                Ok(addrs) => {
                    if failing[i] {
                        tracing::info!(name = %name.host, addresses = addrs.len(), "the name resolves again");
                        failing[i] = false;
                    }
                    tx.send_if_modified(|all| {
                        let changed = all[i] != addrs;
                        if changed {
                            all[i] = addrs;
                        }
                        changed
                    });
                }
                Err(e) => {
                    if !failing[i] {
                        tracing::warn!(error = %e, "keeping the last addresses of the name");
                        failing[i] = true;
                    } else {
                        tracing::debug!(error = %e, "still not resolving");
                    }
                }
            }
        }
    }
}

impl Pool {
    /// Connects to every worker and asks its capacity. Every URL must answer, and every `dns:///` name must
    /// resolve with at least one address that answers (the others are probed until they do); otherwise the
    /// error names the worker and what went wrong.
    pub async fn connect(
        targets: &[Target],
        policy: Policy,
        connection: Connection,
    ) -> anyhow::Result<Pool> {
        anyhow::ensure!(!targets.is_empty(), "no workers to connect to");
        let security = connection.security;
        let mut names = Vec::new();
        let mut initial: Addresses = Vec::new();
        let mut candidates: Vec<(String, Option<usize>)> = Vec::new();
        for t in targets {
            match t {
                Target::Url(url) => candidates.push((url.clone(), None)),
                Target::Dns { host, port } => {
                    let name = DnsName {
                        host: host.clone(),
                        port: *port,
                        tls: t.uses_tls(security.tls()),
                    };
                    let addrs = resolve(connection.resolver.as_ref(), &name)
                        .await
                        .map_err(|e| anyhow::anyhow!("{e}"))?;
                    tracing::info!(name = %t, addresses = addrs.len(), tls = name.tls, "resolved");
                    for a in &addrs {
                        candidates.push((name.url(*a), Some(names.len())));
                    }
                    initial.push(addrs);
                    names.push(name);
                }
            }
        }
        let mut seen = std::collections::HashSet::new();
        candidates.retain(|(url, _)| seen.insert(url.clone()));
        let mut workers = Vec::with_capacity(candidates.len());
        let mut first_contact = JoinSet::new();
        for (i, (url, name)) in candidates.iter().enumerate() {
            let server_name = name.map(|n| names[n].host.as_str());
            let endpoint = security
                .endpoint(url, server_name)?
                .connect_timeout(policy.connect_timeout)
                .tcp_nodelay(true);
            // Lazy: the channel reconnects by itself when a worker comes back.
            let client = WorkerClient::new(endpoint.connect_lazy())
                .max_decoding_message_size(proto::MAX_MESSAGE_BYTES)
                .max_encoding_message_size(proto::MAX_MESSAGE_BYTES);
            let (mut c, sec, timeout) = (client.clone(), security.clone(), policy.connect_timeout);
            first_contact.spawn(async move { (i, info(&mut c, &sec, timeout).await) });
            workers.push(Worker::new(url.clone(), client, *name));
        }
        let mut answers: Vec<Option<Result<InfoResponse, String>>> = vec![None; workers.len()];
        while let Some(done) = first_contact.join_next().await {
            // A panicking Info task is a bug in this file, not input.
            let (i, r) = done.expect("Info task panicked");
            answers[i] = Some(r);
        }
        for (w, answer) in workers.iter_mut().zip(answers) {
            let answer = answer
                .unwrap_or_else(|| Err("no answer".into()))
                .map(|i| (foreign_engine(&w.url, &i, &policy.engine), i));
            match answer {
                Ok((None, i)) => w.join(&i),
                Ok((Some(e), _)) if w.name.is_none() => anyhow::bail!("{e}"),
                Ok((Some(e), _)) => {
                    tracing::warn!(worker = %w.url, error = %e, "worker behind the name refused");
                    w.first_failure = Some(e);
                }
                Err(e) if w.name.is_none() => {
                    anyhow::bail!(
                        "worker {} is unreachable: {e}{}",
                        w.url,
                        hint(&w.url, &e, &security)
                    )
                }
                Err(e) => {
                    tracing::warn!(worker = %w.url, error = %e, "worker behind the name does not answer yet");
                    w.first_failure = Some(format!("{e}{}", hint(&w.url, &e, &security)));
                }
            }
        }
        for (n, name) in names.iter().enumerate() {
            let mine = || workers.iter().filter(|w| w.name == Some(n));
            if !mine().any(|w| w.alive) {
                let (url, e) = mine()
                    .find_map(|w| w.first_failure.clone().map(|e| (w.url.clone(), e)))
                    .unwrap_or_default();
                anyhow::bail!(
                    "no worker behind dns:///{}:{} answers; {url}: {e}",
                    name.host,
                    name.port
                );
            }
        }
        let alive = Arc::new(AtomicUsize::new(workers.iter().filter(|w| w.alive).count()));
        let (tx, addresses) = watch::channel(initial);
        let discovery = (!names.is_empty()).then(|| {
            AbortOnDrop(tokio::spawn(discover(
                connection.resolver.clone(),
                names.clone(),
                policy.resolve_every,
                tx,
            )))
        });
        Ok(Pool {
            workers,
            policy,
            alive,
            security,
            names,
            addresses,
            _discovery: discovery,
        })
    }

    /// The URLs of the workers taking jobs now, for logs and tests.
    pub fn alive_urls(&self) -> Vec<String> {
        self.workers
            .iter()
            .filter(|w| w.alive)
            .map(|w| w.url.clone())
            .collect()
    }

    /// Workers currently taking jobs.
    pub fn alive(&self) -> usize {
        self.workers.iter().filter(|w| w.alive).count()
    }

    /// A live count of workers alive, for progress displays while [`Pool::run`] holds the pool.
    pub fn alive_counter(&self) -> Arc<AtomicUsize> {
        self.alive.clone()
    }

    /// Total evaluation slots of the live workers.
    pub fn capacity(&self) -> usize {
        self.workers
            .iter()
            .filter(|w| w.alive)
            .map(|w| w.capacity)
            .sum()
    }

    /// Runs every job to an outcome, sending each as it arrives: [`Pool::serve`] of one batch. Never
    /// stalls while a worker lives; waits, saying so, while none does.
    pub async fn run(&mut self, jobs: Vec<Job>, results: mpsc::UnboundedSender<JobResult>) {
        let (dispatcher, intake) = Dispatcher::new();
        // The intake is held below: a send cannot fail.
        let _ = dispatcher.submit(Batch {
            lap: 0,
            run: 0,
            jobs,
            results,
        });
        drop(dispatcher);
        self.serve(intake).await;
    }

    /// Serves the batches handed to the intake's dispatchers, from as many runs as hand them in, each job
    /// to an outcome sent as it arrives, in the order of [`super::queue`]: by lap, then the largest body.
    /// Returns once every dispatcher is dropped and every batch is answered. Jobs of a batch whose receiver
    /// has gone are dropped unanswered. Never stalls while a worker lives; waits, saying so, while none does.
    pub async fn serve(&mut self, mut intake: Intake) {
        let mut work = Work::default();
        let mut open = true;
        let mut next_attempt: u64 = 0;
        let mut attempts: JoinSet<Attempt> = JoinSet::new();
        type Probe = (usize, Result<InfoResponse, String>);
        let mut probes: JoinSet<Probe> = JoinSet::new();
        let mut watches: JoinSet<(usize, Instant, Liveness)> = JoinSet::new();
        let mut last_wait_notice: Option<Instant> = None;
        // A clone that remembers which addresses this pool has seen; put back at the end.
        let mut addresses = self.addresses.clone();
        if addresses.has_changed().unwrap_or(false) {
            let latest = addresses.borrow_and_update().clone();
            self.reconcile(&latest);
        }
        let discovering = !self.names.is_empty();

        while open || !work.batches.is_empty() || !attempts.is_empty() {
            // Every batch handed in so far takes its place before any slot is given.
            while open {
                match intake.batches.try_recv() {
                    Ok(batch) => work.add(batch),
                    Err(mpsc::error::TryRecvError::Empty) => break,
                    Err(mpsc::error::TryRecvError::Disconnected) => open = false,
                }
            }
            work.drop_abandoned();
            if !open && work.batches.is_empty() && attempts.is_empty() {
                break;
            }
            let now = Instant::now();
            while let Some(place) = work.queue.front() {
                let j = place.job;
                if !work.entries.get(&j).is_some_and(|e| e.queued) {
                    // Answered by another attempt since it was put in line.
                    work.queue.pop_front();
                    continue;
                }
                let Some(entry) = work.entries.get_mut(&j) else {
                    break;
                };
                let Some(w) = self.pick(entry.avoid, now) else {
                    break;
                };
                work.queue.pop_front();
                entry.queued = false;
                entry.attempts += 1;
                let (cancel, cancelled) = oneshot::channel();
                let id = next_attempt;
                next_attempt += 1;
                entry.running.push((id, w, cancel));
                let worker = &mut self.workers[w];
                worker.in_flight += 1;
                let mut client = worker.client.clone();
                let deadline = self.policy.deadline;
                let mut request = tonic::Request::new(entry.job.request.clone());
                request.set_timeout(deadline);
                self.security.authorize(&mut request);
                attempts.spawn(async move {
                    let call = tokio::time::timeout(deadline, client.evaluate(request));
                    // Dropping the call on a cancel resets its stream: the worker stops simulating at its
                    // next step once it hears of it.
                    let r = tokio::select! {
                        r = call => Some(match r {
                            Ok(r) => r.map(tonic::Response::into_inner),
                            Err(_) => Err(Status::deadline_exceeded(format!(
                                "no answer within the {deadline:?} deadline"
                            ))),
                        }),
                        _ = cancelled => None,
                    };
                    (w, j, id, r)
                });
            }
            for (i, w) in self.workers.iter_mut().enumerate() {
                if !w.alive && !w.retired && !w.probing && w.next_probe <= now {
                    w.probing = true;
                    let mut client = w.client.clone();
                    let timeout = self.policy.connect_timeout;
                    let security = self.security.clone();
                    probes.spawn(async move { (i, info(&mut client, &security, timeout).await) });
                }
                // Retired workers too: what still runs there must not wait for the deadline if it hangs.
                let watched = (w.alive || w.retired) && w.in_flight > 0;
                if watched && !w.watching && w.next_watch <= now {
                    w.watching = true;
                    let mut client = w.client.clone();
                    let timeout = self.policy.unresponsive_after;
                    let security = self.security.clone();
                    watches.spawn(async move {
                        let sent = Instant::now();
                        let r =
                            match tokio::time::timeout(timeout, ask_info(&mut client, &security))
                                .await
                            {
                                Ok(Ok(_)) => Liveness::Answered,
                                Ok(Err(status)) => Liveness::Failed(status),
                                Err(_) => Liveness::Silent,
                            };
                        (i, sent, r)
                    });
                }
            }
            if self.alive() == 0
                && !work.queue.is_empty()
                && last_wait_notice.is_none_or(|t| t.elapsed() > Duration::from_secs(10))
            {
                tracing::warn!(
                    pending = work.queue.len(),
                    "no worker is alive; waiting for one to come back"
                );
                last_wait_notice = Some(Instant::now());
            }
            let tick = self.next_wakeup(now);
            tokio::select! {
                batch = intake.batches.recv(), if open => match batch {
                    Some(batch) => work.add(batch),
                    None => open = false,
                },
                Some(done) = attempts.join_next() => {
                    // A panicking attempt task is a bug in this file, not input; surface it loudly.
                    let (w, j, id, r) = done.expect("evaluation task panicked");
                    self.workers[w].in_flight -= 1;
                    if let Some(e) = work.entries.get_mut(&j) {
                        e.running.retain(|(a, _, _)| *a != id);
                        if let Some(r) = r {
                            self.settle(w, j, r, &mut work);
                        }
                    }
                }
                Some(done) = probes.join_next() => {
                    let (w, r) = done.expect("probe task panicked");
                    self.probed(w, r);
                }
                Some(done) = watches.join_next() => {
                    let (w, sent, r) = done.expect("liveness probe task panicked");
                    let worker = &mut self.workers[w];
                    worker.watching = false;
                    worker.next_watch = Instant::now() + self.policy.heartbeat;
                    match r {
                        Liveness::Answered => tracing::trace!(worker = %worker.url, seconds = sent.elapsed().as_secs_f64(), "answered its liveness probe"),
                        Liveness::Silent => self.set_aside(w, &mut work),
                        Liveness::Failed(status) => {
                            let reason = format!("{}: {}", worker.url, describe(&status));
                            self.take_out(w, &reason);
                        }
                    }
                }
                Ok(()) = addresses.changed(), if discovering => {
                    let latest = addresses.borrow_and_update().clone();
                    self.reconcile(&latest);
                }
                _ = tokio::time::sleep_until(tick.into()) => {}
            }
        }
        self.addresses = addresses;
        // Probes still running are aborted with their sets: let the next run probe those workers again.
        drop(probes);
        drop(watches);
        for w in &mut self.workers {
            w.probing = false;
            w.watching = false;
        }
    }

    /// Follows the names' latest addresses: a new address becomes a worker that is probed before it takes
    /// work, a vanished one is retired, one that comes back is probed again.
    fn reconcile(&mut self, latest: &Addresses) {
        let mut wanted: Vec<(String, usize)> = Vec::new();
        for (n, addrs) in latest.iter().enumerate() {
            wanted.extend(addrs.iter().map(|a| (self.names[n].url(*a), n)));
        }
        for w in &mut self.workers {
            let listed = wanted.iter().any(|(u, _)| *u == w.url);
            if w.name.is_some() && !listed && !w.retired {
                tracing::info!(worker = %w.url, in_flight = w.in_flight, "worker left: its address is gone from the name; it gets no new work");
                if w.alive {
                    w.alive = false;
                    self.alive.fetch_sub(1, Ordering::Relaxed);
                }
                w.retired = true;
            }
        }
        for (url, n) in wanted {
            if let Some(w) = self.workers.iter_mut().find(|w| w.url == url) {
                if w.retired {
                    tracing::info!(worker = %url, "address is back behind the name; probing it");
                    w.retired = false;
                    w.backoff = MIN_BACKOFF;
                    w.next_probe = Instant::now();
                }
                continue;
            }
            let endpoint = match self.security.endpoint(&url, Some(&self.names[n].host)) {
                Ok(e) => e
                    .connect_timeout(self.policy.connect_timeout)
                    .tcp_nodelay(true),
                Err(e) => {
                    tracing::warn!(worker = %url, error = %format!("{e:#}"), "cannot use the new address");
                    continue;
                }
            };
            let client = WorkerClient::new(endpoint.connect_lazy())
                .max_decoding_message_size(proto::MAX_MESSAGE_BYTES)
                .max_encoding_message_size(proto::MAX_MESSAGE_BYTES);
            tracing::info!(worker = %url, "new address behind the name; probing it");
            self.workers.push(Worker::new(url, client, Some(n)));
        }
    }

    /// The live worker with a free slot and the most room, preferring one other than `avoid`.
    fn pick(&self, avoid: Option<usize>, now: Instant) -> Option<usize> {
        let free = |(i, w): &(usize, &Worker)| {
            w.alive && w.in_flight < w.capacity && w.cooldown_until <= now && Some(*i) != avoid
        };
        let best = |it: Vec<(usize, &Worker)>| {
            it.into_iter()
                .max_by_key(|(i, w)| (w.capacity - w.in_flight, std::cmp::Reverse(*i)))
                .map(|(i, _)| i)
        };
        let others: Vec<_> = self.workers.iter().enumerate().filter(free).collect();
        if !others.is_empty() {
            return best(others);
        }
        // Only the avoided worker has room: use it unless another live worker will free up.
        let avoid = avoid?;
        let w = &self.workers[avoid];
        let others_alive = self
            .workers
            .iter()
            .enumerate()
            .any(|(i, o)| i != avoid && o.alive);
        (w.alive && w.in_flight < w.capacity && w.cooldown_until <= now && !others_alive)
            .then_some(avoid)
    }

    fn next_wakeup(&self, now: Instant) -> Instant {
        let mut t = now + Duration::from_secs(1);
        for w in &self.workers {
            if !w.alive && !w.retired && !w.probing {
                t = t.min(w.next_probe);
            }
            if w.alive && w.cooldown_until > now {
                t = t.min(w.cooldown_until);
            }
            if (w.alive || w.retired) && w.in_flight > 0 && !w.watching {
                t = t.min(w.next_watch);
            }
        }
        t.max(now + Duration::from_millis(1))
    }

    /// What became of attempt `r` of job `j` on worker `w`: its job's result, a retry, or nothing (another
    /// attempt still runs, or another answered first).
    fn settle(&mut self, w: usize, j: u64, r: Result<EvaluateResponse, Status>, work: &mut Work) {
        if !work.entries.contains_key(&j) {
            // Answered by another attempt first; this one lost the race to its cancel.
            return;
        }
        let url = self.workers[w].url.clone();
        let status = match r {
            Ok(resp) => return work.finish(j, Some((Ok(resp), &url))),
            Err(s) => s,
        };
        match status.code() {
            // The worker looked at the request and refused it: no other worker would do better.
            Code::InvalidArgument
            | Code::FailedPrecondition
            | Code::OutOfRange
            | Code::Unimplemented => {
                let why = NoAnswer::Rejected(format!("rejected by {url}: {}", describe(&status)));
                work.finish(j, Some((Err(why), &url)));
            }
            Code::ResourceExhausted => {
                // Full, not broken: try again soon, first in line, without spending an attempt.
                self.workers[w].cooldown_until = Instant::now() + FULL_COOLDOWN;
                let Some(e) = work.entries.get_mut(&j) else {
                    return;
                };
                e.attempts -= 1;
                if !self.covered(e) {
                    work.requeue(j, true);
                }
            }
            Code::Unauthenticated | Code::PermissionDenied => {
                // This worker does not take our token (it was restarted with another one): not the
                // evaluation's fault, so no attempt is spent; the worker is out until a probe gets in.
                self.take_out(w, &format!("{url}: {}", describe(&status)));
                let Some(e) = work.entries.get_mut(&j) else {
                    return;
                };
                e.attempts -= 1;
                e.avoid = Some(w);
                if !self.covered(e) {
                    work.requeue(j, false);
                }
            }
            _ => {
                let reason = format!("{url}: {}", describe(&status));
                self.take_out(w, &reason);
                let Some(e) = work.entries.get_mut(&j) else {
                    return;
                };
                e.avoid = Some(w);
                if self.covered(e) {
                    // Another attempt runs on a live worker (or waits for one): it will answer.
                } else if e.attempts < self.policy.max_attempts {
                    tracing::debug!(individual = e.job.individual_id, %reason, "retrying elsewhere");
                    work.requeue(j, false);
                } else if !e.running.is_empty() {
                    // Out of attempts, but one still runs on a set-aside worker: it may yet answer.
                } else {
                    let attempts = e.attempts;
                    let why = NoAnswer::GaveUp(format!(
                        "gave up after {attempts} attempts; last: {reason}"
                    ));
                    work.finish(j, Some((Err(why), &url)));
                }
            }
        }
    }

    /// Whether job `e` has an attempt that can still answer: one running on a worker in the pool, or one
    /// waiting in the queue.
    fn covered(&self, e: &Entry) -> bool {
        e.queued || e.running.iter().any(|(_, w, _)| self.workers[*w].alive)
    }

    /// Worker `w` left its liveness probe unanswered: out of the pool until it answers again, and each
    /// evaluation it holds is sent to another worker too, first in line, unless it has spent its attempts.
    fn set_aside(&mut self, w: usize, work: &mut Work) {
        let now = Instant::now();
        let holds: Vec<u64> = work
            .entries
            .iter()
            .filter(|(_, e)| e.running.iter().any(|(_, on, _)| *on == w))
            .map(|(j, _)| *j)
            .collect();
        let worker = &mut self.workers[w];
        if worker.silent_since.is_none() {
            tracing::warn!(
                worker = %worker.url,
                evaluations = holds.len(),
                silent_s = self.policy.unresponsive_after.as_secs_f64(),
                "worker set aside: no answer to its Info probe; its evaluations go to other workers too"
            );
            worker.silent_since = Some(now);
        }
        if worker.alive {
            worker.alive = false;
            self.alive.fetch_sub(1, Ordering::Relaxed);
        }
        // Probed back in at once and every heartbeat, not on the backoff of a worker that refuses
        // connections: a stopped worker answers the probe it holds as soon as it runs again.
        worker.next_probe = now;
        for j in holds {
            let Some(e) = work.entries.get_mut(&j) else {
                continue;
            };
            if self.covered(e) || e.attempts >= self.policy.max_attempts {
                continue;
            }
            e.avoid = Some(w);
            // First in line: these have waited longest.
            work.requeue(j, true);
        }
    }

    fn take_out(&mut self, w: usize, reason: &str) {
        let worker = &mut self.workers[w];
        if worker.alive {
            tracing::warn!(worker = %worker.url, %reason, "worker taken out of the pool");
            worker.alive = false;
            self.alive.fetch_sub(1, Ordering::Relaxed);
            worker.backoff = MIN_BACKOFF;
            worker.next_probe = Instant::now() + worker.backoff;
        }
    }

    fn probed(&mut self, w: usize, r: Result<InfoResponse, String>) {
        let worker = &mut self.workers[w];
        worker.probing = false;
        if worker.retired || worker.alive {
            return;
        }
        let foreign = r
            .as_ref()
            .ok()
            .and_then(|info| foreign_engine(&worker.url, info, &self.policy.engine));
        if let Some(e) = foreign {
            // Kept at the longest interval: it may be redeployed with the right build.
            worker.backoff = MAX_BACKOFF;
            worker.next_probe = Instant::now() + worker.backoff;
            tracing::warn!(worker = %worker.url, error = %e, "worker refused");
            return;
        }
        match r {
            Ok(info) => {
                if let Some(since) = worker.silent_since.take() {
                    tracing::info!(
                        worker = %worker.url,
                        set_aside_s = format!("{:.1}", since.elapsed().as_secs_f64()),
                        "worker answers again: back in the pool"
                    );
                }
                if worker.joined {
                    tracing::info!(worker = %worker.url, concurrency = info.concurrency, "worker is back in the pool");
                    worker.capacity = info.concurrency.max(1) as usize;
                    worker.alive = true;
                } else {
                    worker.join(&info);
                }
                self.alive.fetch_add(1, Ordering::Relaxed);
                worker.backoff = MIN_BACKOFF;
            }
            Err(e) => {
                worker.backoff = (worker.backoff * 2).min(MAX_BACKOFF);
                let wait = if worker.silent_since.is_some() {
                    self.policy.heartbeat
                } else {
                    worker.backoff
                };
                worker.next_probe = Instant::now() + wait;
                tracing::debug!(worker = %worker.url, error = %e, "probe failed");
            }
        }
    }
}

impl Worker {
    /// A worker not yet heard from: out of the pool until it answers Info.
    fn new(url: String, client: WorkerClient<Channel>, name: Option<usize>) -> Worker {
        Worker {
            url,
            client,
            capacity: 1,
            in_flight: 0,
            alive: false,
            probing: false,
            next_probe: Instant::now(),
            backoff: MIN_BACKOFF,
            cooldown_until: Instant::now(),
            retired: false,
            joined: false,
            name,
            first_failure: None,
            watching: false,
            next_watch: Instant::now(),
            silent_since: None,
        }
    }

    /// Takes the worker in with what its Info says.
    fn join(&mut self, i: &InfoResponse) {
        tracing::info!(
            worker = %self.url,
            version = %i.version,
            concurrency = i.concurrency,
            determinism = i.determinism,
            "worker joined"
        );
        self.capacity = i.concurrency.max(1) as usize;
        self.alive = true;
        self.joined = true;
    }
}
