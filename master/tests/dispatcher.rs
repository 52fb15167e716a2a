//! One pool serving several runs at once, against in-process stub workers that log the order they are
//! sent evaluations in: within a lap the largest body of any run goes first; a run a lap ahead waits while a
//! run behind it has an evaluation waiting, so a run of small bodies is never starved by one of large ones;
//! each run gets exactly its own results; and the pool returns at once when its runs are done or gone.

use master::dispatch::{
    Batch, Connection, Dispatcher, Job, JobResult, Policy, Pool, Security, SystemResolver, Target,
};
use proto::v1::worker_server::{Worker, WorkerServer};
use proto::v1::{EvaluateRequest, EvaluateResponse, EvaluationStatus, InfoRequest, InfoResponse};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::mpsc;
use tonic::{Request, Response, Status};

/// A worker with `concurrency` slots that answers every evaluation after `delay` and logs the individual
/// ids in the order their requests arrive.
struct Stub {
    delay: Duration,
    concurrency: u32,
    log: Arc<Mutex<Vec<u64>>>,
}

#[tonic::async_trait]
impl Worker for Stub {
    async fn evaluate(
        &self,
        request: Request<EvaluateRequest>,
    ) -> Result<Response<EvaluateResponse>, Status> {
        let id = request.into_inner().individual_id;
        self.log.lock().unwrap().push(id);
        tokio::time::sleep(self.delay).await;
        Ok(Response::new(EvaluateResponse {
            individual_id: id,
            status: EvaluationStatus::Ok as i32,
            ..Default::default()
        }))
    }

    async fn info(&self, _: Request<InfoRequest>) -> Result<Response<InfoResponse>, Status> {
        Ok(Response::new(InfoResponse {
            version: env!("CARGO_PKG_VERSION").into(),
            cores: 1,
            concurrency: self.concurrency,
            determinism: proto::v1::DeterminismMode::SameBinary as i32,
            arch: std::env::consts::ARCH.into(),
            encodings: vec!["tree".into()],
            engine: sim::ENGINE.into(),
        }))
    }
}

/// A pool of one stub worker with one slot, so that the order it is sent evaluations in is the pool's
/// order; and the stub's log.
async fn one_slot(delay: Duration) -> (Pool, Arc<Mutex<Vec<u64>>>) {
    let log = Arc::new(Mutex::new(Vec::new()));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let stub = Stub {
        delay,
        concurrency: 1,
        log: log.clone(),
    };
    tokio::spawn(
        tonic::transport::Server::builder()
            .add_service(WorkerServer::new(stub))
            .serve_with_incoming(tonic::transport::server::TcpIncoming::from(listener)),
    );
    let policy = Policy {
        engine: sim::ENGINE.to_string(),
        deadline: Duration::from_secs(60),
        unresponsive_after: Duration::from_secs(10),
        heartbeat: Duration::from_secs(1),
        max_attempts: 3,
        connect_timeout: Duration::from_secs(5),
        resolve_every: Duration::from_secs(5),
    };
    let target = Target::parse(&format!("http://{addr}")).unwrap();
    let pool = Pool::connect(
        &[target],
        policy,
        Connection {
            security: Security::none(),
            resolver: Arc::new(SystemResolver),
        },
    )
    .await
    .unwrap();
    (pool, log)
}

/// A job for individual `id` with expected cost `cost`.
fn job(id: u64, cost: usize) -> Job {
    Job {
        individual_id: id as i64,
        environment: 0,
        cost,
        request: EvaluateRequest {
            individual_id: id,
            ..Default::default()
        },
    }
}

/// Every result of a batch, until its channel ends.
async fn collect(mut rx: mpsc::UnboundedReceiver<JobResult>) -> Vec<i64> {
    let mut ids = Vec::new();
    while let Some(r) = rx.recv().await {
        assert!(r.outcome.is_ok(), "{r:?}");
        ids.push(r.individual_id);
    }
    ids.sort();
    ids
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn within_a_lap_the_largest_body_of_any_run_goes_first_then_the_earlier_run() {
    let (mut pool, log) = one_slot(Duration::from_millis(5)).await;
    let (dispatcher, intake) = Dispatcher::new();
    // Three runs' generation 0, handed in before the pool serves: ids are 100 x run + job.
    let runs = [
        vec![(0, 3), (1, 1)],
        vec![(100, 5), (101, 2)],
        vec![(200, 3)],
    ];
    let mut receivers = Vec::new();
    for (r, jobs) in runs.iter().enumerate() {
        let jobs = jobs.iter().map(|&(id, cost)| job(id, cost)).collect();
        receivers.push(dispatcher.evaluate(0, r as u64, jobs).unwrap());
    }
    // A later lap of the first run, with the largest bodies of all: it goes last.
    receivers.push(dispatcher.evaluate(1, 0, vec![job(10, 99)]).unwrap());
    drop(dispatcher);
    let collected = async {
        let mut all = Vec::new();
        for rx in receivers {
            all.push(collect(rx).await);
        }
        all
    };
    let ((), results) = tokio::join!(pool.serve(intake), collected);
    assert_eq!(*log.lock().unwrap(), [100, 0, 200, 101, 1, 10]);
    assert_eq!(results, [vec![0, 1], vec![100, 101], vec![200], vec![10]]);
}

/// Run `run` of `generations` generations, each `sizes[run]` bodies of cost `cost`, one generation after
/// another: the next is handed in once the last result of the one before is in. Ids are
/// 1000 x run + 10 x generation + job.
async fn produce(dispatcher: Dispatcher, run: u64, generations: u32, cost: usize) {
    for g in 0..generations {
        let ids: Vec<u64> = (0..3).map(|k| 1000 * run + 10 * u64::from(g) + k).collect();
        let jobs = ids.iter().map(|&id| job(id, cost)).collect();
        let rx = dispatcher.evaluate(g, run, jobs).unwrap();
        let got = collect(rx).await;
        assert_eq!(got, ids.iter().map(|&i| i as i64).collect::<Vec<_>>());
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_a_lap_ahead_waits_for_the_run_behind_it_so_small_bodies_never_starve() {
    // One slot, 60 ms per evaluation: a run hands in its next generation long before a slot frees.
    let (mut pool, log) = one_slot(Duration::from_millis(60)).await;
    let (dispatcher, intake) = Dispatcher::new();
    const GENERATIONS: u32 = 4;
    // Run 0 has the largest bodies: by size alone its next generation would always go before the small
    // bodies of run 1 still waiting.
    let big = produce(dispatcher.clone(), 0, GENERATIONS, 50);
    let small = produce(dispatcher.clone(), 1, GENERATIONS, 1);
    drop(dispatcher);
    tokio::join!(pool.serve(intake), big, small);
    let log = log.lock().unwrap().clone();
    assert_eq!(log.len(), 2 * 3 * GENERATIONS as usize);
    let at = |id: u64| log.iter().position(|&x| x == id).unwrap();
    for g in 0..GENERATIONS as u64 - 1 {
        let behind = (0..3).map(|k| at(1000 + 10 * g + k)).max().unwrap();
        let ahead = (0..3).map(|k| at(10 * (g + 1) + k)).min().unwrap();
        assert!(
            behind < ahead,
            "run 1's generation {g} (last sent at {behind}) waits for run 0's generation {} (first sent at \
             {ahead}): {log:?}",
            g + 1
        );
    }
    // And the large bodies lead each lap they share with small ones.
    assert_eq!(&log[..4], [0, 1, 2, 1000]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_pool_returns_at_once_when_its_runs_are_done_or_gone() {
    let (mut pool, log) = one_slot(Duration::from_secs(30)).await;
    // Nothing handed in: the pool returns as soon as the dispatcher goes.
    let (dispatcher, intake) = Dispatcher::new();
    drop(dispatcher);
    let t = Instant::now();
    pool.serve(intake).await;
    assert!(t.elapsed() < Duration::from_secs(1), "{:?}", t.elapsed());

    // A run that goes while its evaluation runs (30 s on the stub) and another waits: neither is waited for.
    let (dispatcher, intake) = Dispatcher::new();
    let (results, rx) = mpsc::unbounded_channel();
    dispatcher
        .submit(Batch {
            lap: 0,
            run: 0,
            jobs: vec![job(1, 2), job(2, 1)],
            results,
        })
        .unwrap();
    drop(dispatcher);
    let t = Instant::now();
    let gone = async {
        while log.lock().unwrap().is_empty() {
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        drop(rx);
    };
    let ((), ()) = tokio::join!(pool.serve(intake), gone);
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    assert_eq!(*log.lock().unwrap(), [1], "the waiting job was never sent");
}
