//! A worker behind a slow and lossy link: the master reaches one of its two workers through a relay that
//! delays every chunk of the TCP stream by 100 ms ± 50 ms each way and holds one chunk in twenty a further
//! 200 ms, what a lost segment costs a TCP stream (Linux's minimum retransmission timeout). The run gives
//! the database of an undisturbed run, bit for bit, and prints what the link costs against the same two
//! workers reached directly (docs/remote.md, "A slow or lossy link").
//!
//! The relay stands in for `tc netem`, which this project's test machines' kernel is built without
//! (`CONFIG_NET_SCH_NETEM` unset): it delays in order, as TCP delivers, so it models the latency, jitter and
//! retransmission stalls the master sees, not the packets themselves.

mod support;

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use support::db::{contents, read};
use support::{Proc, master_ok, start_worker};

const POPULATION: usize = 8;
const GENERATIONS: usize = 4;
const DELAY: Duration = Duration::from_millis(100);
const JITTER_MS: u64 = 50;
const LOST_ONE_IN: u64 = 20;
const RETRANSMIT: Duration = Duration::from_millis(200);

/// SplitMix64, for the relay's delays.
struct Draws(u64);

impl Draws {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }

    /// One chunk's delay: DELAY ± JITTER, and RETRANSMIT more for one chunk in LOST_ONE_IN.
    fn delay(&mut self) -> Duration {
        let jitter = self.below(2 * JITTER_MS + 1);
        let mut d = DELAY + Duration::from_millis(jitter) - Duration::from_millis(JITTER_MS);
        if self.below(LOST_ONE_IN) == 0 {
            d += RETRANSMIT;
        }
        d
    }
}

/// Copies `from` to `to`, each chunk delivered at its arrival plus a drawn delay, never before the chunk
/// ahead of it.
fn pump(mut from: TcpStream, mut to: TcpStream, seed: u64) {
    let (tx, rx) = mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        let mut draws = Draws(seed);
        let mut last = Instant::now();
        let mut buf = vec![0u8; 16 * 1024];
        while let Ok(n) = from.read(&mut buf) {
            if n == 0 {
                break;
            }
            last = last.max(Instant::now() + draws.delay());
            if tx.send((last, buf[..n].to_vec())).is_err() {
                break;
            }
        }
    });
    std::thread::spawn(move || {
        for (due, chunk) in rx {
            std::thread::sleep(due.saturating_duration_since(Instant::now()));
            if to.write_all(&chunk).is_err() {
                break;
            }
        }
        let _ = to.shutdown(Shutdown::Write);
    });
}

/// A relay on 127.0.0.1 to `target`, stopped on drop (connections already made end with their peers).
struct SlowLink {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

impl SlowLink {
    fn to(target: &str) -> SlowLink {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        listener.set_nonblocking(true).unwrap();
        let addr = listener.local_addr().unwrap();
        let stop = Arc::new(AtomicBool::new(false));
        let (target, stopped) = (target.to_string(), stop.clone());
        std::thread::spawn(move || {
            let mut seed = 1;
            while !stopped.load(Ordering::Relaxed) {
                let Ok((client, _)) = listener.accept() else {
                    std::thread::sleep(Duration::from_millis(5));
                    continue;
                };
                client.set_nonblocking(false).unwrap();
                let Ok(server) = TcpStream::connect(&target) else {
                    continue;
                };
                for s in [&client, &server] {
                    s.set_nodelay(true).unwrap();
                }
                pump(
                    client.try_clone().unwrap(),
                    server.try_clone().unwrap(),
                    seed,
                );
                pump(server, client, seed + 1);
                seed += 2;
            }
        });
        SlowLink { addr, stop }
    }

    fn url(&self) -> String {
        format!("http://{}", self.addr)
    }
}

impl Drop for SlowLink {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn config(dir: &Path) -> PathBuf {
    let path = dir.join("lossy.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"lossy\"\nencoding = \"tree\"\nseed = 41\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[sim]\nduration = 1.0\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

/// The run of `cfg` into `db` on the workers at `urls`; its wall time.
fn run_on(cfg: &Path, db: &Path, urls: &[String]) -> Duration {
    let mut args = vec![
        "run".to_string(),
        "--config".into(),
        cfg.to_str().unwrap().into(),
        "--db".into(),
        db.to_str().unwrap().into(),
    ];
    for u in urls {
        args.extend(["--worker".to_string(), u.clone()]);
    }
    let started = Instant::now();
    master_ok(&args.iter().map(String::as_str).collect::<Vec<_>>());
    started.elapsed()
}

/// A worker on loopback whose log (each evaluation a line) goes to `log`.
fn logged_worker(log: &Path) -> Proc {
    let mut cmd = std::process::Command::new(support::binary("worker"));
    cmd.args(["serve", "--listen", "127.0.0.1:0", "--concurrency", "1"])
        .env("RUST_LOG", "worker=debug")
        .stderr(std::fs::File::create(log).unwrap());
    support::listening(cmd).expect("worker exited before listening")
}

/// Evaluations a worker has logged.
fn evaluations_in(log: &Path) -> usize {
    std::fs::read_to_string(log)
        .unwrap()
        .matches("evaluated")
        .count()
}

#[test]
fn a_worker_behind_a_slow_lossy_link_changes_nothing_but_the_time() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d);
    let slow_log = d.join("slow.log");
    let slow = logged_worker(&slow_log);
    let fast: Proc = start_worker("127.0.0.1:0", 1);
    let link = SlowLink::to(slow.addr.as_deref().unwrap());

    // The one-worker run first: it is the reference, and it builds the master if it is stale, which would
    // otherwise count in a timed run.
    let one = d.join("one.sqlite");
    run_on(&cfg, &one, &[fast.url()]);
    let direct = d.join("direct.sqlite");
    let direct_time = run_on(&cfg, &direct, &[slow.url(), fast.url()]);
    let slow_done_direct = evaluations_in(&slow_log);
    let lossy = d.join("lossy.sqlite");
    let lossy_time = run_on(&cfg, &lossy, &[link.url(), fast.url()]);

    let reference = contents(&one);
    assert_eq!(contents(&direct), reference, "two workers vs one");
    assert_eq!(
        contents(&lossy),
        reference,
        "one worker behind the slow link vs one"
    );
    let c = read(&lossy).unwrap();
    assert!(c.experiments.iter().all(|e| e.finished));
    let through_link = evaluations_in(&slow_log) - slow_done_direct;
    assert!(through_link > 0, "no evaluation went through the slow link");
    println!(
        "slow link (100 ms ± 50 ms each way, 1 chunk in 20 held 200 ms more): {} evaluations in {:.1} s \
         against {:.1} s with both workers direct ({:.2}x); {through_link} went through the link",
        POPULATION * GENERATIONS,
        lossy_time.as_secs_f64(),
        direct_time.as_secs_f64(),
        lossy_time.as_secs_f64() / direct_time.as_secs_f64(),
    );
}
