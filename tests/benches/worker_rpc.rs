//! What a gRPC round trip to a real worker process on loopback costs next to the simulation itself.
//! Run with `cargo bench -p heredity-tests --bench worker_rpc`; prints a table, then the rows of
//! docs/performance-master.md, "Worker round trips (gRPC on loopback)".

use bench_rows::{Table, significant};
use heredity_tests::WorkerProcess;
use proto::convert::{self, EvaluateJob};
use proto::v1;
use proto::v1::worker_client::WorkerClient;
use robot::brain::reference_gait;
use robot::{Body, Genotype, TreeGenome};
use sim::Settings;
use std::time::Instant;
use tonic::transport::Channel;

fn spider() -> TreeGenome {
    let path = heredity_tests::binaries::workspace_root().join("bodies/spider.json");
    let body = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let joints = Body::build(&body).unwrap().joint_count();
    TreeGenome::from_body(&body, &reference_gait(joints)).unwrap()
}

fn job(genome: &TreeGenome, duration: f64) -> EvaluateJob {
    EvaluateJob {
        individual_id: 1,
        seed: 1,
        genotype: Genotype::Tree(genome.clone()),
        decode: robot::DecodeSettings::default(),
        settings: Settings {
            duration,
            ..Settings::default()
        },
    }
}

/// Median of `n` timings of `f`, in seconds.
async fn median<F, Fut>(n: usize, mut f: F) -> f64
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let mut t = Vec::with_capacity(n);
    for _ in 0..n {
        let start = Instant::now();
        f().await;
        t.push(start.elapsed().as_secs_f64());
    }
    t.sort_by(f64::total_cmp);
    t[n / 2]
}

/// Medians of `n` gRPC evaluations and `n` in-process ones of the same job, interleaved so that both see
/// the same load on a shared machine (s).
async fn paired_medians(c: &WorkerClient<Channel>, n: usize, job: &EvaluateJob) -> (f64, f64) {
    let phenotype = job
        .genotype
        .decode(&robot::DecodeSettings::default())
        .unwrap();
    let req = convert::evaluate_request(job);
    let (mut rpc, mut local) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for _ in 0..n {
        let start = Instant::now();
        c.clone().evaluate(req.clone()).await.unwrap();
        rpc.push(start.elapsed().as_secs_f64());
        let start = Instant::now();
        sim::evaluate(&phenotype, &job.settings).unwrap();
        local.push(start.elapsed().as_secs_f64());
    }
    rpc.sort_by(f64::total_cmp);
    local.sort_by(f64::total_cmp);
    (rpc[n / 2], local[n / 2])
}

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = WorkerClient::connect(w.url()).await.unwrap();
    let lone = TreeGenome::from_body(
        &robot::body::from_json(r#"{"module":"core"}"#).unwrap(),
        &[],
    )
    .unwrap();
    let spider = spider();

    let info = median(2000, || {
        let mut c = c.clone();
        async move {
            c.info(v1::InfoRequest {}).await.unwrap();
        }
    })
    .await;

    let mut rows = Vec::new();
    for (name, genome, duration, n) in [
        ("lone core", &lone, 0.1, 1000),
        ("spider", &spider, 1.0, 200),
        ("spider", &spider, 30.0, 15),
    ] {
        let (rpc, local) = paired_medians(&c, n, &job(genome, duration)).await;
        rows.push((name, duration, n, rpc, local));
    }
    let _ = c.info(v1::InfoRequest {}).await.unwrap();

    println!(
        "worker over gRPC on loopback, one call at a time; medians, gRPC and in-process runs interleaved"
    );
    println!("  Info round trip: {:.0} µs", info * 1e6);
    println!(
        "  {:<18} {:>12} {:>12} {:>12}",
        "evaluation", "gRPC ms", "in-proc ms", "overhead ms"
    );
    let mut table = Table::new(
        "| call | gRPC | in-process | overhead |",
        "|---|---:|---:|---:|",
    );
    table.row(&[
        "Info",
        &format!("{} µs", significant(info * 1e6, 3)),
        "",
        "",
    ]);
    for &(name, duration, n, rpc, local) in &rows {
        println!(
            "  {:<18} {:>12.3} {:>12.3} {:>12.3}",
            format!("{name}, {duration} s"),
            rpc * 1e3,
            local * 1e3,
            (rpc - local) * 1e3
        );
        // A 30-s evaluation's own spread between calls is larger than the call's cost.
        let overhead = if rpc > local {
            format!("{} ms", significant((rpc - local) * 1e3, 2))
        } else {
            "within noise".to_string()
        };
        table.row(&[
            format!("{name}, {duration} s simulated ({n} calls)"),
            format!("{} ms", significant(rpc * 1e3, 3)),
            format!("{} ms", significant(local * 1e3, 3)),
            overhead,
        ]);
    }
    bench_rows::print(
        "docs/performance-master.md, \"Worker round trips (gRPC on loopback)\"",
        &[&table],
    );
}
