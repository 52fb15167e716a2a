//! A worker that stops answering with its connection open (SIGSTOP, as a frozen host or a hung node):
//! with a five-minute deadline its evaluations still go to the other worker within seconds, none is lost
//! or answered twice, and it takes work again once it runs again. A worker that is only slow (large bodies,
//! more simulations than cores, on a machine shared with other jobs) is never set aside.

use master::config::Config;
use master::dispatch::{
    Connection, Job, JobResult, Policy, Pool, Security, SystemResolver, Target,
};
use master::evolution::Breeder;
use proto::convert::{self, EvaluateJob};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::process::Stdio;
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::{AsyncBufReadExt, BufReader};
use tokio::process::{Child, Command};
use tokio::sync::mpsc;

/// The shipped configs' deadline: what a hung worker used to cost each call that landed on it.
const DEADLINE: Duration = Duration::from_secs(300);

/// A worker process (the master binary's local worker) on 127.0.0.1, killed when dropped.
struct Worker {
    child: Child,
    addr: SocketAddr,
}

impl Worker {
    async fn start(concurrency: usize) -> Worker {
        let mut child = Command::new(env!("CARGO_BIN_EXE_master"))
            .args(["local-worker", "serve", "--listen", "127.0.0.1:0"])
            .args(["--concurrency", &concurrency.to_string()])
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

    fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// Sends `signal` (`-STOP`, `-CONT`) to this worker's process, and to no other.
    fn signal(&self, signal: &str) {
        let pid = self.child.id().expect("the worker runs");
        let ok = std::process::Command::new("kill")
            .args([signal, &pid.to_string()])
            .status()
            .unwrap()
            .success();
        assert!(ok, "kill {signal} {pid}");
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // A stopped process still dies of SIGKILL; continue it anyway so nothing is left stopped.
        if let Some(pid) = self.child.id() {
            let _ = std::process::Command::new("kill")
                .args(["-CONT", &pid.to_string()])
                .status();
        }
    }
}

fn policy() -> Policy {
    Policy {
        engine: sim::ENGINE.to_string(),
        deadline: DEADLINE,
        unresponsive_after: Duration::from_secs(2),
        heartbeat: Duration::from_secs(1),
        max_attempts: 3,
        connect_timeout: Duration::from_secs(5),
        resolve_every: Duration::from_secs(5),
    }
}

async fn pool(workers: &[&Worker]) -> Pool {
    let targets: Vec<Target> = workers
        .iter()
        .map(|w| Target::parse(&w.url()).unwrap())
        .collect();
    Pool::connect(
        &targets,
        policy(),
        Connection {
            security: Security::none(),
            resolver: Arc::new(SystemResolver),
        },
    )
    .await
    .unwrap()
}

/// `n` random first-generation robots, simulated for `duration` s each.
fn jobs(n: u32, duration: f64) -> Vec<Job> {
    let text = "name = \"hung\"\nencoding = \"tree\"\nseed = 9\npopulation_size = 4\ngenerations = 1\n\
                database = \"unused.sqlite\"\n";
    let cfg = Config::parse(text).unwrap();
    let breeder = Breeder::new(&cfg, cfg.seed);
    let settings = sim::Settings {
        duration,
        ..cfg.sim.clone()
    };
    (0..n)
        .map(|p| Job {
            individual_id: i64::from(p),
            environment: 0,
            cost: 0,
            request: convert::evaluate_request(&EvaluateJob {
                individual_id: u64::from(p),
                seed: breeder.eval_seed(0, p),
                genotype: breeder.genesis(p),
                decode: breeder.decode_settings(),
                settings: settings.clone(),
            }),
        })
        .collect()
}

/// Checks that every one of `n` jobs has exactly one result, and that each is an evaluation.
fn each_once(results: &[JobResult], n: usize) {
    let mut per_job: HashMap<i64, usize> = HashMap::new();
    for r in results {
        *per_job.entry(r.individual_id).or_default() += 1;
        assert!(
            r.outcome.is_ok(),
            "job {}: {:?}",
            r.individual_id,
            r.outcome
        );
    }
    assert_eq!(per_job.len(), n, "every job has a result");
    assert!(per_job.values().all(|&k| k == 1), "no job answered twice");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stopped_worker_costs_seconds_not_the_deadline_and_rejoins_when_continued() {
    let a = Worker::start(1).await;
    let b = Worker::start(1).await;
    let mut pool = pool(&[&a, &b]).await;
    let jobs = jobs(40, 4.0);

    // B is stopped while it evaluates, with five results in: its connection stays open.
    let (tx, mut rx) = mpsc::unbounded_channel();
    let started = Instant::now();
    let mut stopped_at = None;
    let mut results = Vec::new();
    let collect = async {
        while let Some(r) = rx.recv().await {
            results.push(r);
            if results.len() == 5 {
                b.signal("-STOP");
                stopped_at = Some(Instant::now());
            }
        }
    };
    tokio::join!(pool.run(jobs.clone(), tx), collect);
    let took = started.elapsed();
    each_once(&results, jobs.len());
    let stopped_at = stopped_at.expect("B was stopped");
    let after_stop = stopped_at.elapsed();
    println!(
        "40 jobs in {:.1} s, {:.1} s of them with B stopped",
        took.as_secs_f64(),
        after_stop.as_secs_f64()
    );
    // A generous bound on a loaded machine, far below the deadline the stopped calls had.
    assert!(
        took < Duration::from_secs(150),
        "the run took {took:?}: it waited for the stopped worker"
    );
    assert_eq!(pool.alive_urls(), vec![a.url()], "B is set aside");
    let hedged = results.iter().filter(|r| r.attempts > 1).count();
    assert!(hedged >= 1, "what B held was sent to A too");

    // B runs again: the next run probes it back in and gives it work.
    b.signal("-CONT");
    let (tx, mut rx) = mpsc::unbounded_channel();
    let again = jobs[..20].to_vec();
    pool.run(again, tx).await;
    let mut results = Vec::new();
    while let Ok(r) = rx.try_recv() {
        results.push(r);
    }
    each_once(&results, 20);
    assert!(
        results
            .iter()
            .any(|r| r.worker.as_deref() == Some(b.url().as_str())),
        "B serves again after SIGCONT"
    );
    let mut alive = pool.alive_urls();
    alive.sort();
    let mut both = vec![a.url(), b.url()];
    both.sort();
    assert_eq!(alive, both);
}

/// A chain of `modules` modules from the core's front (joint, brick, joint, ...): a large body whose
/// evaluation is among the longest a default experiment has.
fn chain(modules: usize) -> robot::BodyTree {
    use robot::{ModuleKind, Node, Rotation, Slot};
    let kind = |k: usize| {
        if k % 2 == 1 {
            ModuleKind::Joint
        } else {
            ModuleKind::Brick
        }
    };
    let mut node = Node::new(kind(modules - 1), Rotation::R0, ());
    for k in (1..modules - 1).rev() {
        let mut parent = Node::new(kind(k), Rotation::R0, ());
        parent.set_child(Slot::Front, node);
        node = parent;
    }
    let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
    core.set_child(Slot::Front, node);
    core
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_busy_with_large_bodies_on_a_loaded_machine_is_not_set_aside() {
    // Four slots on a machine of two cores shared with other jobs: every simulation runs at a fraction
    // of a core, each for many seconds, and the worker's probes must still be answered.
    let w = Worker::start(4).await;
    let mut pool = pool(&[&w]).await;
    let tree = chain(50);
    let joints = robot::Body::build(&tree).unwrap().joint_count();
    let genome =
        robot::TreeGenome::from_body(&tree, &robot::brain::reference_gait(joints)).unwrap();
    let jobs: Vec<Job> = (0..4)
        .map(|p| Job {
            individual_id: p,
            environment: 0,
            cost: 0,
            request: convert::evaluate_request(&EvaluateJob {
                individual_id: p as u64,
                seed: 1,
                genotype: robot::Genotype::Tree(genome.clone()),
                decode: robot::DecodeSettings::default(),
                // Long enough to span several probes even on an idle machine (about 7 s on two cores).
                settings: sim::Settings {
                    duration: 45.0,
                    ..sim::Settings::default()
                },
            }),
        })
        .collect();
    let (tx, mut rx) = mpsc::unbounded_channel();
    let started = Instant::now();
    pool.run(jobs, tx).await;
    let took = started.elapsed();
    let mut results = Vec::new();
    while let Ok(r) = rx.try_recv() {
        results.push(r);
    }
    each_once(&results, 4);
    println!(
        "4 evaluations of a 50-module chain, 4 at once, in {:.1} s",
        took.as_secs_f64()
    );
    // Unanswered probes would have set the only worker aside and sent its work again.
    assert!(
        results.iter().all(|r| r.attempts == 1),
        "a busy worker was taken for a hung one: {:?}",
        results.iter().map(|r| r.attempts).collect::<Vec<_>>()
    );
    assert_eq!(pool.alive_urls(), vec![w.url()]);
    // Long enough to have been probed many times while busy.
    assert!(took > Duration::from_secs(3), "{took:?}");
}
