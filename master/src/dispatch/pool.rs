//! The worker pool: keeps each worker as busy as its Info says it can be, retries evaluations elsewhere on
//! transport errors, deadlines and retryable statuses, takes failing workers out and probes them back in.

use proto::v1::worker_client::WorkerClient;
use proto::v1::{EvaluateRequest, EvaluateResponse, InfoRequest};
use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tokio::task::JoinSet;
use tonic::transport::{Channel, Endpoint};
use tonic::{Code, Status};

/// One evaluation to run.
#[derive(Debug, Clone)]
pub struct Job {
    /// Database id of the individual.
    pub individual_id: i64,
    /// The request sent to a worker.
    pub request: EvaluateRequest,
}

/// What became of a job.
#[derive(Debug)]
pub struct JobResult {
    /// Database id of the individual.
    pub individual_id: i64,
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

/// Retry and timing policy.
#[derive(Debug, Clone)]
pub struct Policy {
    /// Deadline of one attempt.
    pub deadline: Duration,
    /// Attempts before an evaluation is stored as failed.
    pub max_attempts: u32,
    /// How long to wait for a worker's Info when connecting.
    pub connect_timeout: Duration,
}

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
}

struct Pending {
    job: Job,
    attempts: u32,
    avoid: Option<usize>,
}

const MIN_BACKOFF: Duration = Duration::from_millis(250);
const MAX_BACKOFF: Duration = Duration::from_secs(10);
const FULL_COOLDOWN: Duration = Duration::from_millis(50);

/// A pool of evaluation workers.
pub struct Pool {
    workers: Vec<Worker>,
    policy: Policy,
    alive: Arc<AtomicUsize>,
}

async fn info(
    client: &mut WorkerClient<Channel>,
    timeout: Duration,
) -> Result<proto::v1::InfoResponse, String> {
    match tokio::time::timeout(timeout, client.info(InfoRequest {})).await {
        Ok(Ok(r)) => Ok(r.into_inner()),
        Ok(Err(s)) => Err(describe(&s)),
        Err(_) => Err(format!("no answer within {timeout:?}")),
    }
}

fn describe(s: &Status) -> String {
    let mut m = format!("{:?}: {}", s.code(), s.message());
    if let Some(src) = std::error::Error::source(s) {
        m.push_str(&format!(" ({src})"));
    }
    m
}

impl Pool {
    /// Connects to every worker and asks its capacity; an unreachable worker is an error naming its URL.
    pub async fn connect(urls: &[String], policy: Policy) -> anyhow::Result<Pool> {
        anyhow::ensure!(!urls.is_empty(), "no workers to connect to");
        let mut workers = Vec::with_capacity(urls.len());
        for url in urls {
            let endpoint = Endpoint::from_shared(url.clone())
                .map_err(|e| anyhow::anyhow!("worker address {url:?} is not a valid URL: {e}"))?
                .connect_timeout(policy.connect_timeout)
                .tcp_nodelay(true);
            // Lazy: the channel reconnects by itself when a worker comes back.
            let mut client = WorkerClient::new(endpoint.connect_lazy())
                .max_decoding_message_size(proto::MAX_MESSAGE_BYTES)
                .max_encoding_message_size(proto::MAX_MESSAGE_BYTES);
            let i = info(&mut client, policy.connect_timeout)
                .await
                .map_err(|e| anyhow::anyhow!("worker {url} is unreachable: {e}"))?;
            tracing::info!(
                worker = %url,
                version = %i.version,
                concurrency = i.concurrency,
                determinism = i.determinism,
                "worker joined"
            );
            workers.push(Worker {
                url: url.clone(),
                client,
                capacity: i.concurrency.max(1) as usize,
                in_flight: 0,
                alive: true,
                probing: false,
                next_probe: Instant::now(),
                backoff: MIN_BACKOFF,
                cooldown_until: Instant::now(),
            });
        }
        let alive = Arc::new(AtomicUsize::new(workers.len()));
        Ok(Pool {
            workers,
            policy,
            alive,
        })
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

    /// Runs every job to an outcome, sending each as it arrives. Never stalls while a worker lives;
    /// waits, saying so, while none does.
    pub async fn run(&mut self, jobs: Vec<Job>, results: mpsc::UnboundedSender<JobResult>) {
        let mut queue: VecDeque<Pending> = jobs
            .into_iter()
            .map(|job| Pending {
                job,
                attempts: 0,
                avoid: None,
            })
            .collect();
        type Attempt = (usize, Pending, Result<EvaluateResponse, Status>);
        let mut attempts: JoinSet<Attempt> = JoinSet::new();
        type Probe = (usize, Result<u32, String>);
        let mut probes: JoinSet<Probe> = JoinSet::new();
        let mut last_wait_notice: Option<Instant> = None;

        while !queue.is_empty() || !attempts.is_empty() {
            let now = Instant::now();
            while let Some(w) = queue.front().and_then(|p| self.pick(p.avoid, now)) {
                let Some(mut p) = queue.pop_front() else {
                    break;
                };
                let worker = &mut self.workers[w];
                worker.in_flight += 1;
                let mut client = worker.client.clone();
                let deadline = self.policy.deadline;
                let mut request = tonic::Request::new(p.job.request.clone());
                request.set_timeout(deadline);
                p.attempts += 1;
                attempts.spawn(async move {
                    let r = match tokio::time::timeout(deadline, client.evaluate(request)).await {
                        Ok(r) => r.map(tonic::Response::into_inner),
                        Err(_) => Err(Status::deadline_exceeded(format!(
                            "no answer within the {deadline:?} deadline"
                        ))),
                    };
                    (w, p, r)
                });
            }
            for (i, w) in self.workers.iter_mut().enumerate() {
                if !w.alive && !w.probing && w.next_probe <= now {
                    w.probing = true;
                    let mut client = w.client.clone();
                    let timeout = self.policy.connect_timeout;
                    probes.spawn(async move {
                        (i, info(&mut client, timeout).await.map(|r| r.concurrency))
                    });
                }
            }
            if self.alive() == 0
                && !queue.is_empty()
                && last_wait_notice.is_none_or(|t| t.elapsed() > Duration::from_secs(10))
            {
                tracing::warn!(
                    pending = queue.len(),
                    "no worker is alive; waiting for one to come back"
                );
                last_wait_notice = Some(Instant::now());
            }
            let tick = self.next_wakeup(now);
            tokio::select! {
                Some(done) = attempts.join_next() => {
                    // A panicking attempt task is a bug in this file, not input; surface it loudly.
                    let (w, p, r) = done.expect("evaluation task panicked");
                    self.workers[w].in_flight -= 1;
                    self.settle(w, p, r, &mut queue, &results);
                }
                Some(done) = probes.join_next() => {
                    let (w, r) = done.expect("probe task panicked");
                    self.probed(w, r);
                }
                _ = tokio::time::sleep_until(tick.into()) => {}
            }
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
            if !w.alive && !w.probing {
                t = t.min(w.next_probe);
            }
            if w.alive && w.cooldown_until > now {
                t = t.min(w.cooldown_until);
            }
        }
        t.max(now + Duration::from_millis(1))
    }

    fn settle(
        &mut self,
        w: usize,
        mut p: Pending,
        r: Result<EvaluateResponse, Status>,
        queue: &mut VecDeque<Pending>,
        results: &mpsc::UnboundedSender<JobResult>,
    ) {
        let url = self.workers[w].url.clone();
        let send = |outcome, attempts| {
            // The receiver lives as long as the run; if it is gone, the run is being torn down.
            let _ = results.send(JobResult {
                individual_id: p.job.individual_id,
                outcome,
                attempts,
                worker: Some(url.clone()),
            });
        };
        let status = match r {
            Ok(resp) => return send(Ok(resp), p.attempts),
            Err(s) => s,
        };
        match status.code() {
            // The worker looked at the request and refused it: no other worker would do better.
            Code::InvalidArgument
            | Code::FailedPrecondition
            | Code::OutOfRange
            | Code::Unimplemented => {
                send(
                    Err(NoAnswer::Rejected(format!(
                        "rejected by {url}: {}",
                        describe(&status)
                    ))),
                    p.attempts,
                );
            }
            Code::ResourceExhausted => {
                // Full, not broken: try again soon, without spending an attempt.
                p.attempts -= 1;
                self.workers[w].cooldown_until = Instant::now() + FULL_COOLDOWN;
                queue.push_front(p);
            }
            _ => {
                let reason = format!("{url}: {}", describe(&status));
                self.take_out(w, &reason);
                if p.attempts >= self.policy.max_attempts {
                    send(
                        Err(NoAnswer::GaveUp(format!(
                            "gave up after {} attempts; last: {reason}",
                            p.attempts
                        ))),
                        p.attempts,
                    );
                } else {
                    tracing::debug!(individual = p.job.individual_id, %reason, "retrying elsewhere");
                    p.avoid = Some(w);
                    queue.push_back(p);
                }
            }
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

    fn probed(&mut self, w: usize, r: Result<u32, String>) {
        let worker = &mut self.workers[w];
        worker.probing = false;
        match r {
            Ok(concurrency) => {
                tracing::info!(worker = %worker.url, concurrency, "worker is back in the pool");
                worker.alive = true;
                self.alive.fetch_add(1, Ordering::Relaxed);
                worker.capacity = concurrency.max(1) as usize;
                worker.backoff = MIN_BACKOFF;
            }
            Err(e) => {
                worker.backoff = (worker.backoff * 2).min(MAX_BACKOFF);
                worker.next_probe = Instant::now() + worker.backoff;
                tracing::debug!(worker = %worker.url, error = %e, "probe failed");
            }
        }
    }
}
