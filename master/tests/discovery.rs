//! Workers behind a DNS name that change while the master runs, with a resolver the test controls: new
//! addresses join, vanished ones (a worker killed among them) are dropped, no evaluation is lost or done
//! twice, and the database is the one a run on fixed workers gives.

use master::config::Config;
use master::dispatch::{Connection, Job, ManualResolver, Policy, Pool, Security, Target};
use master::evolution::Breeder;
use proto::convert::{self, EvaluateJob};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::process::Stdio;
use std::sync::Arc;
use std::time::Duration;
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};
use tokio::sync::mpsc;

/// A worker process (the master binary's local worker) on 127.0.0.1, killed when dropped.
struct Worker {
    child: Child,
    addr: SocketAddr,
}

async fn start_worker() -> Worker {
    let mut child = Command::new(env!("CARGO_BIN_EXE_master"))
        .args([
            "local-worker",
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--concurrency",
            "2",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let addr = loop {
        let line = lines
            .next_line()
            .await
            .unwrap()
            .expect("worker exited before listening");
        if let Some(a) = line.strip_prefix("listening on ") {
            break a.trim().parse().unwrap();
        }
    };
    tokio::spawn(async move { while let Ok(Some(_)) = lines.next_line().await {} });
    Worker { child, addr }
}

fn config(dir: &std::path::Path, population: u32, generations: u32) -> (Config, String) {
    let text = format!(
        "name = \"discovery\"\nencoding = \"tree\"\nseed = 5\npopulation_size = {population}\n\
         generations = {generations}\ndatabase = \"{}\"\n[sim]\nduration = 2.0\n",
        dir.join("unused.sqlite").display()
    );
    (Config::parse(&text).unwrap(), text)
}

fn policy() -> Policy {
    Policy {
        engine: sim::ENGINE.to_string(),
        deadline: Duration::from_secs(60),
        unresponsive_after: Duration::from_secs(2),
        heartbeat: Duration::from_secs(1),
        max_attempts: 3,
        connect_timeout: Duration::from_secs(5),
        resolve_every: Duration::from_millis(50),
    }
}

async fn pool_behind(name: &ManualResolver) -> Pool {
    let target = Target::parse("dns:///workers.heredity.test:50051").unwrap();
    Pool::connect(
        &[target],
        policy(),
        Connection {
            security: Security::none(),
            resolver: Arc::new(name.clone()),
        },
    )
    .await
    .unwrap()
}

fn sorted(mut v: Vec<String>) -> Vec<String> {
    v.sort();
    v
}

fn url(w: &Worker) -> String {
    format!("http://{}", w.addr)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn workers_follow_the_names_addresses_and_no_job_is_lost_or_done_twice() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, _) = config(dir.path(), 4, 1);
    let breeder = Breeder::new(&cfg, cfg.seed);
    let jobs: Vec<Job> = (0..60u32)
        .map(|p| Job {
            individual_id: i64::from(p),
            environment: 0,
            cost: 0,
            request: convert::evaluate_request(&EvaluateJob {
                individual_id: u64::from(p),
                seed: breeder.eval_seed(0, p),
                genotype: breeder.genesis(p),
                decode: breeder.decode_settings(),
                settings: cfg.sim.clone(),
            }),
        })
        .collect();
    let mut w = [
        start_worker().await,
        start_worker().await,
        start_worker().await,
    ];
    let name = ManualResolver::new(vec![w[0].addr, w[1].addr]);
    let mut pool = pool_behind(&name).await;
    assert_eq!(
        sorted(pool.alive_urls()),
        sorted(vec![url(&w[0]), url(&w[1])])
    );

    let (tx, mut rx) = mpsc::unbounded_channel();
    let mut results = Vec::new();
    let collect = async {
        while let Some(r) = rx.recv().await {
            results.push(r);
            match results.len() {
                // A third worker appears behind the name.
                10 => name.set(vec![w[0].addr, w[1].addr, w[2].addr]),
                // The first is killed mid-run and vanishes from the name.
                25 => {
                    w[0].child.start_kill().unwrap();
                    name.set(vec![w[1].addr, w[2].addr]);
                }
                _ => {}
            }
        }
    };
    tokio::join!(pool.run(jobs.clone(), tx), collect);

    let mut per_job: HashMap<i64, usize> = HashMap::new();
    for r in &results {
        *per_job.entry(r.individual_id).or_default() += 1;
        assert!(
            r.outcome.is_ok(),
            "job {} failed: {:?}",
            r.individual_id,
            r.outcome
        );
    }
    assert_eq!(per_job.len(), 60, "every job has a result");
    assert!(
        per_job.values().all(|&n| n == 1),
        "no job is answered twice"
    );
    let by = |u: String| {
        results
            .iter()
            .filter(|r| r.worker.as_deref() == Some(u.as_str()))
            .count()
    };
    assert!(
        by(url(&w[2])) > 0,
        "the worker that joined mid-run took work"
    );
    assert_eq!(
        sorted(pool.alive_urls()),
        sorted(vec![url(&w[1]), url(&w[2])])
    );

    // A name that stops resolving keeps its last addresses; one that comes back is followed again.
    name.fail();
    resolved_again(&name).await;
    let (tx, mut rx) = mpsc::unbounded_channel();
    pool.run(jobs[..8].to_vec(), tx).await;
    let mut n = 0;
    while let Ok(r) = rx.try_recv() {
        assert!(r.outcome.is_ok(), "{:?}", r.outcome);
        n += 1;
    }
    assert_eq!(n, 8);
    assert_eq!(
        sorted(pool.alive_urls()),
        sorted(vec![url(&w[1]), url(&w[2])])
    );
    name.set(vec![w[2].addr]);
    resolved_again(&name).await;
    let (tx, mut rx) = mpsc::unbounded_channel();
    pool.run(jobs[..4].to_vec(), tx).await;
    while let Ok(r) = rx.try_recv() {
        assert_eq!(r.worker.as_deref(), Some(url(&w[2]).as_str()));
    }
    assert_eq!(sorted(pool.alive_urls()), sorted(vec![url(&w[2])]));
}

/// Waits until the pool has resolved its name twice more, so that one whole resolution began after the
/// test changed the name's answer and was applied before the next began.
async fn resolved_again(name: &ManualResolver) {
    let seen = name.resolutions();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while name.resolutions() < seen + 2 {
        assert!(
            std::time::Instant::now() < deadline,
            "the pool stopped resolving its name"
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

async fn individuals(db: &std::path::Path) -> Vec<String> {
    let reader = lineage::Reader::open(db).await.unwrap();
    let mut snapshot = reader.snapshot().await.unwrap();
    let rows = snapshot.individuals().await.unwrap();
    drop(snapshot);
    reader.close().await;
    let bits = |v: Option<f64>| v.map(f64::to_bits);
    rows.iter()
        .map(|r| {
            format!(
                "{} {} {} {:?} {:?} {} {} {:?} {:?} {:?}",
                r.id,
                r.generation,
                r.position,
                r.parents,
                r.genotype,
                r.eval_seed,
                r.status.name(),
                r.failure,
                bits(r.fitness),
                r.traits.iter().map(|v| bits(*v)).collect::<Vec<_>>()
            )
        })
        .collect()
}

/// Waits until `db` holds generation `g` (written whole, before any of it is dispatched).
async fn wait_for_generation(db: &std::path::Path, g: u32) {
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    let generation = |r: &String| r.split(' ').nth(1).and_then(|x| x.parse::<u32>().ok());
    while !individuals(db)
        .await
        .iter()
        .any(|r| generation(r) == Some(g))
    {
        assert!(
            std::time::Instant::now() < deadline,
            "generation {g} not written after 300 s"
        );
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
}

/// Waits until `db` holds at least `n` evaluated (or failed) individuals and returns how many it holds then.
async fn wait_for_results(db: &std::path::Path, n: usize) -> usize {
    // Generous, so that only a run that stopped making progress fails here; it fails instead of hanging.
    let deadline = std::time::Instant::now() + Duration::from_secs(300);
    loop {
        let done = individuals(db)
            .await
            .iter()
            .filter(|r| !r.contains(" pending "))
            .count();
        if done >= n {
            return done;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "only {done} of {n} results stored after 300 s"
        );
        tokio::time::sleep(Duration::from_millis(2)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_whose_workers_come_and_go_stores_what_a_run_on_fixed_workers_stores() {
    let dir = tempfile::tempdir().unwrap();
    const POPULATION: usize = 10;
    const TOTAL: usize = 8 * POPULATION;
    let (cfg, text) = config(dir.path(), POPULATION as u32, 8);
    let mut w = [
        start_worker().await,
        start_worker().await,
        start_worker().await,
    ];

    // On fixed workers.
    let fixed_db = dir.path().join("fixed.sqlite");
    let store = lineage::Store::open(&fixed_db).await.unwrap();
    let mut fixed = Pool::connect(
        &[Target::Url(url(&w[0]))],
        policy(),
        Connection {
            security: Security::none(),
            resolver: Arc::new(ManualResolver::default()),
        },
    )
    .await
    .unwrap();
    master::run::run_one(&store, &mut fixed, &cfg, &text, 0)
        .await
        .unwrap();
    store.close().await.unwrap();
    drop(fixed);

    // Behind a name whose addresses change six times during the run, one worker killed along the way. The
    // changes follow the run's progress, not a clock, so that a fast machine cannot finish the run before
    // them: change k comes when generation k + 2 has been written, that is while it is evaluated.
    let name = ManualResolver::new(vec![w[0].addr, w[1].addr]);
    let moving_db = dir.path().join("moving.sqlite");
    let store = lineage::Store::open(&moving_db).await.unwrap();
    let mut pool = pool_behind(&name).await;
    let (a, b, c) = (w[0].addr, w[1].addr, w[2].addr);
    // Sent once the first change is applied: the worker it lists may then be killed.
    let (listed_tx, listed_rx) = tokio::sync::oneshot::channel();
    let changes = {
        let name = name.clone();
        let db = moving_db.clone();
        tokio::spawn(async move {
            let mut listed_tx = Some(listed_tx);
            let mut applied_at = Vec::new();
            for (k, set) in [
                vec![b, c],
                vec![c],
                vec![a, c],
                vec![a, b, c],
                vec![a, b],
                vec![b, c],
            ]
            .into_iter()
            .enumerate()
            {
                // Generation k + 2 is written whole before any of it is dispatched: the change comes while
                // it is evaluated.
                wait_for_generation(&db, k as u32 + 2).await;
                name.set(set);
                applied_at.push(wait_for_results(&db, 0).await);
                if let Some(tx) = listed_tx.take() {
                    tx.send(()).unwrap();
                }
            }
            applied_at
        })
    };
    let killer = async {
        // Worker 1 dies in generation 2 while the name lists it (once the pool has taken up the first change);
        // it is listed again later.
        listed_rx.await.unwrap();
        resolved_again(&name).await;
        w[1].child.start_kill().unwrap();
    };
    let (done, ()) = tokio::join!(
        master::run::run_one(&store, &mut pool, &cfg, &text, 0),
        killer
    );
    done.unwrap();
    let applied_at = changes.await.unwrap();
    assert!(
        applied_at.iter().all(|&n| n < TOTAL) && applied_at.windows(2).all(|w| w[0] < w[1]),
        "each change of the workers came in a generation of its own before the last (results stored at \
         each: {applied_at:?})"
    );
    store.close().await.unwrap();

    let (f, m) = (individuals(&fixed_db).await, individuals(&moving_db).await);
    assert_eq!(f.len(), TOTAL);
    assert!(
        !m.iter()
            .any(|r| r.contains("GaveUp") || r.contains(" pending ")),
        "no evaluation was given up on or left: {m:#?}"
    );
    assert_eq!(m, f, "the workers that ran the evaluations change nothing");
}
