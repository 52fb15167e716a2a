//! The master against thousands of worker connections: how many evaluations a second it sustains, what it
//! costs in CPU and memory, how long a freed slot waits for its next evaluation, and what its own work per
//! generation (breeding and the SQLite writes) takes.
//!
//! `cargo bench -p master --bench scale [-- --connections 100,1000,5000 --slots 2000 --runs 40
//! --concurrent-runs N --population 100 --generations 10 --rate 20000]`
//!
//! The workers are stubs in this process, one gRPC server on its own loopback port per connection, that
//! answer `Evaluate` after a delay drawn from the evaluations of the one-run paper study (run 0 of each arm of
//! `docs/study/paper/data/paper-study.csv.gz`, 10,000 wall times) scaled so that all slots together could
//! answer `--rate` evaluations a second, with fixed traits. `--slots` slots are shared out over the
//! connections (at least one each). The master is the release binary, a child process given every
//! connection with `--worker`, running `--runs` runs of a tree experiment with `--population` robots and
//! `--generations` generations into a fresh database; its CPU time and resident memory are read from
//! `/proc`. The output ends with the rows of docs/performance-master.md, "The master at scale".

use bench_rows::Table;
use flate2::read::GzDecoder;
use proto::v1::worker_server::{Worker, WorkerServer};
use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use tokio::sync::Semaphore;
use tonic::{Request, Response, Status};

/// The bench's options, from the command line.
struct Options {
    connections: Vec<usize>,
    slots: usize,
    runs: u32,
    concurrent_runs: Option<u32>,
    population: u32,
    generations: u32,
    rate: f64,
}

impl Options {
    fn parse(args: &[String]) -> Options {
        let value = |flag: &str| {
            args.iter()
                .position(|a| a == flag)
                .and_then(|i| args.get(i + 1))
                .map(String::as_str)
        };
        let number = |flag: &str, default: &str| -> f64 {
            let v = value(flag).unwrap_or(default);
            v.parse()
                .unwrap_or_else(|_| panic!("{flag} wants a number, not {v:?}"))
        };
        let connections = value("--connections")
            .unwrap_or("100,1000,5000")
            .split(',')
            .map(|c| {
                c.trim()
                    .parse()
                    .unwrap_or_else(|_| panic!("--connections wants numbers, not {c:?}"))
            })
            .collect();
        Options {
            connections,
            slots: number("--slots", "2000") as usize,
            runs: number("--runs", "40") as u32,
            concurrent_runs: value("--concurrent-runs")
                .map(|_| number("--concurrent-runs", "0") as u32),
            population: number("--population", "100") as u32,
            generations: number("--generations", "10") as u32,
            rate: number("--rate", "20000"),
        }
    }
}

/// What every stub has seen, over all connections.
#[derive(Default)]
struct Tally {
    /// When each evaluation was answered, in microseconds since the start.
    answered_us: Mutex<Vec<u64>>,
    /// For each request that found a slot its connection had freed before: how long the slot stood free.
    refill_us: Mutex<Vec<u64>>,
    busy: AtomicU64,
}

/// One stub connection: `slots` evaluations at once, each answered after its drawn delay.
struct Stub {
    slots: Arc<Semaphore>,
    capacity: u32,
    delays: Arc<Vec<f64>>,
    draw: AtomicU64,
    /// When each of this connection's freed slots was freed, oldest first.
    freed: Mutex<VecDeque<Instant>>,
    tally: Arc<Tally>,
    start: Instant,
}

/// SplitMix64: a delay index from a counter, so that the stubs need no shared random state.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[tonic::async_trait]
impl Worker for Stub {
    async fn evaluate(
        &self,
        request: Request<proto::v1::EvaluateRequest>,
    ) -> Result<Response<proto::v1::EvaluateResponse>, Status> {
        let arrived = Instant::now();
        let Ok(_slot) = self.slots.try_acquire() else {
            self.tally.busy.fetch_add(1, Ordering::Relaxed);
            return Err(Status::resource_exhausted("every slot is busy"));
        };
        if let Some(freed) = self.freed.lock().unwrap().pop_front() {
            let gap = arrived.duration_since(freed).as_micros() as u64;
            self.tally.refill_us.lock().unwrap().push(gap);
        }
        let n = self.draw.fetch_add(1, Ordering::Relaxed);
        let request = request.into_inner();
        let i = mix(request.individual_id ^ n.rotate_left(32)) as usize % self.delays.len();
        let delay = self.delays[i];
        tokio::time::sleep(Duration::from_secs_f64(delay)).await;
        let done = Instant::now();
        self.freed.lock().unwrap().push_back(done);
        let at = done.duration_since(self.start).as_micros() as u64;
        self.tally.answered_us.lock().unwrap().push(at);
        Ok(Response::new(proto::v1::EvaluateResponse {
            individual_id: request.individual_id,
            status: proto::v1::EvaluationStatus::Ok as i32,
            traits: Some(fixed_traits()),
            failure: String::new(),
            trajectory: Vec::new(),
            wall_seconds: delay,
        }))
    }

    async fn info(
        &self,
        _request: Request<proto::v1::InfoRequest>,
    ) -> Result<Response<proto::v1::InfoResponse>, Status> {
        Ok(Response::new(proto::v1::InfoResponse {
            version: env!("CARGO_PKG_VERSION").to_string(),
            cores: self.capacity,
            concurrency: self.capacity,
            determinism: if sim::DETERMINISM == sim::Determinism::CrossPlatform {
                proto::v1::DeterminismMode::CrossPlatform as i32
            } else {
                proto::v1::DeterminismMode::SameBinary as i32
            },
            arch: std::env::consts::ARCH.to_string(),
            encodings: vec!["tree".into(), "lsystem".into(), "hybrid".into()],
            engine: sim::ENGINE.to_string(),
        }))
    }
}

/// A body of ten modules that walks 1 cm/s: every answer the same, so that selection costs what it always does.
fn fixed_traits() -> proto::v1::Traits {
    proto::v1::Traits {
        size: 10,
        joints: 4,
        bricks: 5,
        extent_x: 3,
        extent_y: 5,
        extent_z: 1,
        proportion: 0.6,
        coverage: 0.4,
        limbs: 0.5,
        symmetry: 0.5,
        branching: 0.25,
        speed: 1.0,
        balance: 0.9,
    }
}

/// The wall times of run 0 of each arm of the paper study: what one run's evaluations cost.
fn paper_delays() -> Vec<f64> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study/paper/data/paper-study.csv.gz");
    let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = BufReader::new(GzDecoder::new(file)).lines();
    let header = lines.next().expect("a header").expect("readable");
    let column = |name: &str| {
        header
            .split(',')
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {}", path.display()))
    };
    let (run, wall) = (column("run"), column("wall_seconds"));
    lines
        .map(|l| l.expect("readable"))
        .filter_map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            (cells.get(run) == Some(&"0"))
                .then(|| cells.get(wall).and_then(|w| w.parse::<f64>().ok()))
                .flatten()
        })
        .collect()
}

/// Starts `connections` stubs sharing `slots` slots; returns their URLs.
async fn start_stubs(
    connections: usize,
    slots: usize,
    delays: Arc<Vec<f64>>,
    tally: Arc<Tally>,
    start: Instant,
) -> Vec<String> {
    let mut urls = Vec::with_capacity(connections);
    for c in 0..connections {
        let capacity = (slots / connections + usize::from(c < slots % connections)).max(1);
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .expect("bind a loopback port");
        urls.push(format!(
            "http://{}",
            listener.local_addr().expect("an address")
        ));
        let stub = Stub {
            slots: Arc::new(Semaphore::new(capacity)),
            capacity: capacity as u32,
            delays: delays.clone(),
            draw: AtomicU64::new(c as u64),
            freed: Mutex::new(VecDeque::new()),
            tally: tally.clone(),
            start,
        };
        let incoming = tokio_stream::wrappers::TcpListenerStream::new(listener);
        tokio::spawn(
            tonic::transport::Server::builder()
                .add_service(WorkerServer::new(stub))
                .serve_with_incoming(incoming),
        );
    }
    urls
}

/// The experiment the master runs: the paper's tree setup at the bench's size.
fn write_config(dir: &Path, o: &Options) -> PathBuf {
    let path = dir.join("scale.toml");
    let text = format!(
        "name = \"scale\"\nencoding = \"tree\"\nseed = 1\npopulation_size = {}\ngenerations = {}\n\
         tournament_size = 2\ndatabase = \"scale.sqlite\"\n\n[tree]\nmin_modules = 10\nmax_modules = 50\n\n\
         [sim]\nduration = 30.0\ncontrol_rate = 8.0\nsample_rate = 5.0\n\n[dispatch]\ndeadline = 300.0\n\
         max_attempts = 3\n",
        o.population, o.generations
    );
    std::fs::write(&path, text).expect("write the config");
    path
}

/// What `/proc` says of the master.
#[derive(Clone, Copy, Default)]
struct Usage {
    /// CPU seconds, user and system.
    cpu_s: f64,
    /// Peak resident memory (bytes).
    peak: u64,
    /// Resident memory of its own (heap and stacks, not mapped files: SQLite's shared memory and the
    /// binary), bytes.
    anon: u64,
}

/// A `/proc/PID/status` figure in bytes.
fn status_bytes(status: &str, key: &str) -> Option<u64> {
    let kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix(key))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

/// The master's CPU time and memory, from `/proc`.
fn master_usage(pid: u32) -> Option<Usage> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    // Fields 14 and 15 of stat (utime, stime), counted after the command's closing parenthesis.
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    Some(Usage {
        cpu_s: ticks / clock_ticks(),
        peak: status_bytes(&status, "VmHWM:")?,
        anon: status_bytes(&status, "RssAnon:")?,
    })
}

fn clock_ticks() -> f64 {
    std::process::Command::new("getconf")
        .arg("CLK_TCK")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(100.0)
}

fn percentile(sorted: &[u64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize] as f64
}

/// The figures of one configuration.
struct Figures {
    connections: usize,
    slots: usize,
    evaluations: usize,
    wall_s: f64,
    steady_rate: f64,
    cpu_share: f64,
    peak_rss: u64,
    peak_anon: u64,
    refill_ms: (f64, f64),
    master_s_per_generation: (f64, f64),
    busy: u64,
}

async fn measure(o: &Options, connections: usize, delays: &[f64]) -> Figures {
    let mean = delays.iter().sum::<f64>() / delays.len() as f64;
    let slots = o.slots.max(connections);
    // All slots busy answer slots / mean delay a second: scale the delays so that this is --rate.
    let scale = slots as f64 / (o.rate * mean);
    let scaled: Arc<Vec<f64>> = Arc::new(delays.iter().map(|d| d * scale).collect());
    let tally = Arc::new(Tally::default());
    let start = Instant::now();
    let urls = start_stubs(connections, slots, scaled, tally.clone(), start).await;

    let dir = tempfile::tempdir().expect("temp dir");
    let config = write_config(dir.path(), o);
    let db = dir.path().join("scale.sqlite");
    let mut master = tokio::process::Command::new(env!("CARGO_BIN_EXE_master"));
    master
        .args(["run", "--config"])
        .arg(&config)
        .arg("--db")
        .arg(&db)
        .args(["--runs", &o.runs.to_string()])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    if let Some(n) = o.concurrent_runs {
        master.args(["--concurrent-runs", &n.to_string()]);
    }
    for u in &urls {
        master.args(["--worker", u]);
    }
    let launched = Instant::now();
    let mut child = master.spawn().expect("start the master");
    let pid = child.id().expect("a pid");
    let mut usage = Usage::default();
    let mut peak_anon = 0;
    let status = loop {
        tokio::select! {
            s = child.wait() => break s.expect("wait for the master"),
            () = tokio::time::sleep(Duration::from_millis(200)) => {
                if let Some(u) = master_usage(pid) {
                    usage = u;
                    peak_anon = peak_anon.max(u.anon);
                }
            }
        }
    };
    let wall_s = launched.elapsed().as_secs_f64();
    assert!(status.success(), "the master failed: {status}");

    let mut answered = std::mem::take(&mut *tally.answered_us.lock().unwrap());
    answered.sort_unstable();
    let n = answered.len();
    let (t10, t90) = (answered[n / 10] as f64, answered[n * 9 / 10] as f64);
    let steady_rate = (n * 8 / 10) as f64 / ((t90 - t10) / 1e6);
    let mut refill = std::mem::take(&mut *tally.refill_us.lock().unwrap());
    refill.sort_unstable();
    let master_s = master_seconds(&db).await;
    Figures {
        connections,
        slots,
        evaluations: n,
        wall_s,
        steady_rate,
        cpu_share: usage.cpu_s / wall_s,
        peak_rss: usage.peak,
        peak_anon,
        refill_ms: (
            percentile(&refill, 0.5) / 1e3,
            percentile(&refill, 0.99) / 1e3,
        ),
        master_s_per_generation: master_s,
        busy: tally.busy.load(Ordering::Relaxed),
    }
}

/// The master's own seconds per generation (breeding and writing it and its results), median and p99.
async fn master_seconds(db: &Path) -> (f64, f64) {
    let reader = lineage::Reader::open(db).await.expect("open the database");
    let generations = reader
        .snapshot()
        .await
        .expect("read")
        .generations()
        .await
        .expect("generations");
    let mut us: Vec<u64> = generations
        .iter()
        .filter_map(|g| g.master_seconds)
        .map(|s| (s * 1e6) as u64)
        .collect();
    us.sort_unstable();
    (percentile(&us, 0.5) / 1e6, percentile(&us, 0.99) / 1e6)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let o = Options::parse(&args);
    let delays = paper_delays();
    let mean = delays.iter().sum::<f64>() / delays.len() as f64;
    println!(
        "{} evaluation times of the one-run paper study, mean {mean:.3} s; stubs scaled to answer {} a second \
         with every slot busy; {} runs ({} in flight) x {} generations x {} robots",
        delays.len(),
        o.rate,
        o.runs,
        o.concurrent_runs
            .map_or("all".to_string(), |n| n.to_string()),
        o.generations,
        o.population,
    );
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let mut table = Table::new(
        "| connections | slots | evaluations | evaluations/s (steady) | master CPU (of one core) | master peak RSS (of its own) | slot refill p50 / p99 | master s per generation p50 / p99 |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|",
    );
    for &c in &o.connections {
        let f = rt.block_on(measure(&o, c, &delays));
        println!(
            "{} connections, {} slots: {} evaluations in {:.1} s, {:.0}/s steady, master {:.0} % of a core, \
             {:.0} MB peak ({:.0} MB of its own), refill {:.1} / {:.1} ms, master {:.3} / {:.3} s per generation, {} busy answers",
            f.connections,
            f.slots,
            f.evaluations,
            f.wall_s,
            f.steady_rate,
            f.cpu_share * 100.0,
            f.peak_rss as f64 / 1e6,
            f.peak_anon as f64 / 1e6,
            f.refill_ms.0,
            f.refill_ms.1,
            f.master_s_per_generation.0,
            f.master_s_per_generation.1,
            f.busy,
        );
        table.row(&[
            f.connections.to_string(),
            f.slots.to_string(),
            f.evaluations.to_string(),
            format!("{:.0}", f.steady_rate),
            format!("{:.0} %", f.cpu_share * 100.0),
            format!(
                "{:.0} MB ({:.0} MB)",
                f.peak_rss as f64 / 1e6,
                f.peak_anon as f64 / 1e6
            ),
            format!("{:.1} / {:.1} ms", f.refill_ms.0, f.refill_ms.1),
            format!(
                "{:.3} / {:.3}",
                f.master_s_per_generation.0, f.master_s_per_generation.1
            ),
        ]);
    }
    bench_rows::print(
        "docs/performance-master.md, \"The master at scale\"",
        &[&table],
    );
}
