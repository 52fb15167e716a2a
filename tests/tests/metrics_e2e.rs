//! Prometheus metrics of real processes: a master run with two worker processes, all three serving
//! `/metrics` over HTTP, scraped during the run and after it; the counts agree with the database, also when
//! a worker is killed mid-run and its evaluations are retried.

mod support;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use support::binary;
use support::db::read;

const POPULATION: usize = 8;
const GENERATIONS: usize = 6;

/// A child process killed when dropped, with the addresses it announced on stdout.
struct Announced {
    child: Child,
    lines: BTreeMap<String, String>,
}

impl Drop for Announced {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `cmd` with stdout piped and waits for a line starting with each of `prefixes`
/// ("metrics on ", "listening on "), keeping what follows each.
fn announced(mut cmd: Command, prefixes: &[&str]) -> Announced {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start the process");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines() {
            let Ok(line) = line else { break };
            let _ = tx.send(line);
        }
    });
    let mut lines = BTreeMap::new();
    let end = Instant::now() + Duration::from_secs(60);
    while lines.len() < prefixes.len() {
        let left = end.saturating_duration_since(Instant::now());
        let line = rx
            .recv_timeout(left)
            .unwrap_or_else(|_| panic!("no {prefixes:?} lines within 60 s (got {lines:?})"));
        for p in prefixes {
            if let Some(rest) = line.strip_prefix(p) {
                lines.insert(p.to_string(), rest.trim().to_string());
            }
        }
    }
    Announced { child, lines }
}

fn worker() -> Announced {
    let mut cmd = Command::new(binary("worker"));
    cmd.args([
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--concurrency",
        "2",
        "--metrics",
        "127.0.0.1:0",
    ])
    .stderr(Stdio::null());
    announced(cmd, &["metrics on ", "listening on "])
}

/// One scrape: `name{labels}` -> value, after checking the page's shape (every sample under a TYPE).
fn scrape(addr: &str) -> BTreeMap<String, f64> {
    let mut s = TcpStream::connect(addr).expect("connect to the metrics endpoint");
    s.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    s.write_all(b"GET /metrics HTTP/1.1\r\nHost: test\r\nConnection: close\r\n\r\n")
        .unwrap();
    let mut reply = String::new();
    s.read_to_string(&mut reply).expect("read the answer");
    let (head, body) = reply.split_once("\r\n\r\n").expect("an HTTP answer");
    assert!(head.starts_with("HTTP/1.1 200 OK"), "{head}");
    assert!(
        head.to_ascii_lowercase()
            .contains("content-type: text/plain; version=0.0.4"),
        "{head}"
    );
    let mut typed: Vec<String> = Vec::new();
    let mut samples = BTreeMap::new();
    for line in body.lines() {
        if let Some(t) = line.strip_prefix("# TYPE ") {
            typed.push(t.split(' ').next().unwrap().to_string());
            continue;
        }
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        let (key, value) = line.rsplit_once(' ').expect("a sample line");
        let name = key.split('{').next().unwrap();
        assert!(
            typed.iter().any(|t| name == t
                || ["_bucket", "_sum", "_count"]
                    .iter()
                    .any(|s| name.strip_suffix(s) == Some(t))),
            "{name} has no TYPE line before it"
        );
        let v = match value {
            "+Inf" => f64::INFINITY,
            v => v.parse().unwrap_or_else(|e| panic!("{line}: {e}")),
        };
        samples.insert(key.to_string(), v);
    }
    samples
}

fn get(m: &BTreeMap<String, f64>, key: &str) -> f64 {
    *m.get(key)
        .unwrap_or_else(|| panic!("{key} is not exposed: {m:#?}"))
}

/// (individuals, evaluated, finished runs) of the database, or zeros while it does not exist yet.
fn stored(db: &Path) -> (usize, usize, usize) {
    match read(db) {
        Ok(c) => (
            c.individuals.len(),
            c.individuals
                .iter()
                .filter(|i| i.status != lineage::Status::Pending)
                .count(),
            c.experiments.iter().filter(|e| e.finished).count(),
        ),
        Err(_) => (0, 0, 0),
    }
}

fn write_config(dir: &Path, duration: f64) -> (std::path::PathBuf, std::path::PathBuf) {
    let db = dir.join("metrics.sqlite");
    let config = dir.join("metrics.toml");
    std::fs::write(
        &config,
        format!(
            "name = \"metrics\"\nencoding = \"tree\"\nseed = 5\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[sim]\nduration = {duration:?}\n",
            db.display()
        ),
    )
    .unwrap();
    (config, db)
}

/// `master run` on `urls`, serving metrics and holding them after the run; its stderr goes to dir/master.log.
fn master(dir: &Path, config: &Path, urls: &[String]) -> Announced {
    let log = std::fs::File::create(dir.join("master.log")).unwrap();
    let mut cmd = Command::new(binary("master"));
    cmd.arg("run").arg("--config").arg(config);
    for u in urls {
        cmd.args(["--worker", u]);
    }
    cmd.args(["--metrics", "127.0.0.1:0", "--metrics-hold", "120"])
        .env("RUST_LOG", "info")
        .stderr(log);
    announced(cmd, &["metrics on "])
}

/// SIGTERM ends the master's hold at once, and it exits cleanly. The signal is sent once the master says
/// (in `dir/master.log`) that it holds: the run is stored before the master reaches its hold, and a SIGTERM in
/// between ends the master as any process, which is not what this checks.
fn stop_master(master: &mut Announced, dir: &Path) {
    let holding = Instant::now() + Duration::from_secs(60);
    while !std::fs::read_to_string(dir.join("master.log"))
        .is_ok_and(|log| log.contains("serving the final metrics before exiting"))
    {
        assert!(
            Instant::now() < holding,
            "the master never started its metrics hold"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    rustix::process::kill_process(
        rustix::process::Pid::from_child(&master.child),
        rustix::process::Signal::TERM,
    )
    .unwrap();
    let end = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Some(s) = master.child.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < end, "the master did not exit on SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(status.success(), "{status:?}");
}

/// Retries in the database: the sum of attempts - 1.
fn retries_in(contents: &support::db::Contents) -> u32 {
    contents.individuals.iter().map(|i| i.attempts - 1).sum()
}

#[test]
fn scraped_counts_follow_the_run_and_end_equal_to_the_database() {
    let dir = tempfile::tempdir().unwrap();
    let (config, db) = write_config(dir.path(), 3.0);
    let workers = [worker(), worker()];
    let urls: Vec<String> = workers
        .iter()
        .map(|w| format!("http://{}", w.lines["listening on "]))
        .collect();
    let worker_metrics: Vec<String> = workers
        .iter()
        .map(|w| w.lines["metrics on "].clone())
        .collect();
    // Before any work: every metric is there, at 0.
    for m in &worker_metrics {
        let w = scrape(m);
        assert_eq!(get(&w, "heredity_worker_evaluations_done_total"), 0.0);
        assert_eq!(get(&w, "heredity_worker_slots"), 2.0);
        assert_eq!(
            get(
                &w,
                "heredity_worker_evaluations_failed_total{cause=\"rejected\"}"
            ),
            0.0
        );
    }

    let mut master = master(dir.path(), &config, &urls);
    let master_metrics = master.lines["metrics on "].clone();

    // During the run: the counter never runs ahead of the database (it counts committed results), never
    // goes down, and the pool's two workers are alive.
    let total = POPULATION * GENERATIONS;
    let mut last = 0.0;
    let mut mid_run = 0;
    let end = Instant::now() + Duration::from_secs(300);
    loop {
        assert!(Instant::now() < end, "the run did not finish in 300 s");
        let m = scrape(&master_metrics);
        let (_, evaluated, finished) = stored(&db);
        let done = get(&m, "heredity_master_evaluations_done_total");
        assert!(done >= last, "done went down: {last} -> {done}");
        assert!(
            done <= evaluated as f64,
            "{done} results counted, {evaluated} in the database"
        );
        last = done;
        if done > 0.0 && (done as usize) < total {
            mid_run += 1;
            assert_eq!(get(&m, "heredity_master_workers_alive"), 2.0);
            let in_flight = get(&m, "heredity_master_evaluations_in_flight");
            assert!(
                (0.0..=POPULATION as f64).contains(&in_flight),
                "{in_flight}"
            );
            assert_eq!(get(&m, "heredity_master_runs_in_flight"), 1.0);
        }
        if finished == 1 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(mid_run > 0, "no scrape fell inside the run");

    // After it: the master holds its final counts, equal to the database's.
    let contents = read(&db).unwrap();
    let m = scrape(&master_metrics);
    assert_eq!(contents.individuals.len(), total);
    let done = get(&m, "heredity_master_evaluations_done_total");
    assert_eq!(done, total as f64, "{m:#?}");
    assert_eq!(
        get(&m, "heredity_master_individuals_stored_total"),
        total as f64
    );
    let retries = retries_in(&contents);
    assert_eq!(
        get(&m, "heredity_master_evaluations_retried_total"),
        f64::from(retries)
    );
    for code in lineage::FailureCode::ALL {
        let in_db = contents
            .individuals
            .iter()
            .filter(|i| matches!(&i.failure, Some((Some(c), _)) if *c == code))
            .count();
        let key = format!(
            "heredity_master_evaluations_failed_total{{cause=\"{}\"}}",
            code.name()
        );
        assert_eq!(get(&m, &key), in_db as f64, "{key}");
    }
    assert_eq!(
        get(&m, "heredity_master_generations_done_total"),
        GENERATIONS as f64
    );
    assert_eq!(
        get(&m, "heredity_master_generation"),
        (GENERATIONS - 1) as f64
    );
    assert_eq!(get(&m, "heredity_master_evaluations_in_flight"), 0.0);
    assert_eq!(get(&m, "heredity_master_runs_in_flight"), 0.0);
    assert_eq!(get(&m, "heredity_master_workers_alive"), 2.0);
    // Every result came back from a worker, so each has a wall time in the histogram.
    assert_eq!(get(&m, "heredity_master_evaluation_seconds_count"), done);
    assert_eq!(
        get(&m, "heredity_master_evaluation_seconds_bucket{le=\"+Inf\"}"),
        done
    );

    // The workers' counts add up to the master's: each stored result was done once on one worker, plus at
    // most one more per retry.
    let scraped: Vec<_> = worker_metrics.iter().map(|a| scrape(a)).collect();
    let sum = |key: &str| scraped.iter().map(|w| get(w, key)).sum::<f64>();
    let worker_done = sum("heredity_worker_evaluations_done_total");
    assert!(
        (done..=done + f64::from(retries)).contains(&worker_done),
        "workers did {worker_done}, the master stored {done} with {retries} retries"
    );
    assert_eq!(sum("heredity_worker_evaluation_seconds_count"), worker_done);
    assert_eq!(sum("heredity_worker_evaluations_in_flight"), 0.0);
    assert!(
        scraped
            .iter()
            .all(|w| get(w, "heredity_worker_evaluations_done_total") > 0.0),
        "both workers took work: {scraped:#?}"
    );
    if retries == 0 {
        assert_eq!(worker_done, done);
        let (ws, ms) = (
            sum("heredity_worker_evaluation_seconds_sum"),
            get(&m, "heredity_master_evaluation_seconds_sum"),
        );
        assert!((ws - ms).abs() <= 1e-9 * ms.max(1.0), "{ws} vs {ms}");
    }

    stop_master(&mut master, dir.path());
}

#[test]
fn a_worker_killed_mid_run_shows_as_retries_and_one_worker_alive() {
    let dir = tempfile::tempdir().unwrap();
    // Longer evaluations, so that the killed worker is nearly always in the middle of some.
    let (config, db) = write_config(dir.path(), 5.0);
    let mut workers = [worker(), worker()];
    let urls: Vec<String> = workers
        .iter()
        .map(|w| format!("http://{}", w.lines["listening on "]))
        .collect();
    let victim_metrics = workers[1].lines["metrics on "].clone();
    let mut master = master(dir.path(), &config, &urls);
    let master_metrics = master.lines["metrics on "].clone();
    let total = (POPULATION * GENERATIONS) as f64;

    // Kill the second worker (kill -9) once a generation is done, while it evaluates.
    let end = Instant::now() + Duration::from_secs(300);
    let victim_before = loop {
        assert!(Instant::now() < end, "no point to kill the worker at");
        let m = scrape(&master_metrics);
        let done = get(&m, "heredity_master_evaluations_done_total");
        assert!(
            done < total,
            "the run ended before the worker could be killed"
        );
        if done >= POPULATION as f64 {
            let v = scrape(&victim_metrics);
            if get(&v, "heredity_worker_evaluations_in_flight") > 0.0 {
                let _ = workers[1].child.kill();
                let _ = workers[1].child.wait();
                break get(&v, "heredity_worker_evaluations_done_total");
            }
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(
        wait_finished(&db, Duration::from_secs(300)),
        "the run did not finish"
    );

    let contents = read(&db).unwrap();
    let m = scrape(&master_metrics);
    let retries = retries_in(&contents);
    eprintln!("{retries} retries after the kill");
    assert_eq!(get(&m, "heredity_master_evaluations_done_total"), total);
    assert_eq!(
        get(&m, "heredity_master_evaluations_retried_total"),
        f64::from(retries),
        "retries counted vs the database's attempts"
    );
    // Nothing lost: every evaluation has a result, none given up for want of a worker.
    assert!(
        contents
            .individuals
            .iter()
            .all(|i| i.status != lineage::Status::Pending
                && !matches!(&i.failure, Some((Some(lineage::FailureCode::GaveUp), _)))),
        "an evaluation was lost"
    );
    assert_eq!(get(&m, "heredity_master_workers_alive"), 1.0);
    // The survivor's count and the victim's last one add up to no more than what was stored and retried.
    let survivor = get(
        &scrape(&workers[0].lines["metrics on "]),
        "heredity_worker_evaluations_done_total",
    );
    assert!(
        survivor + victim_before <= total + f64::from(retries),
        "{survivor} + {victim_before} > {total} + {retries}"
    );
    // The victim finished at most its 2 slots' worth after its last scrape.
    assert!(survivor >= total - victim_before - 2.0, "{survivor}");
    stop_master(&mut master, dir.path());
}

fn wait_finished(db: &Path, timeout: Duration) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if stored(db).2 == 1 {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}
