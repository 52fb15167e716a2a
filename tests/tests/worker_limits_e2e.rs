//! What a worker refuses to be tied up by, tried from a gRPC client over a real socket: requests past the
//! bounds on work, evaluations whose caller has gone, a shutdown with work still running, and a flood of
//! maximal requests while Info and health must keep answering.

use heredity_tests::WorkerProcess;
use proto::convert::{self, EvaluateJob};
use proto::v1;
use proto::v1::worker_client::WorkerClient;
use robot::brain::reference_gait;
use robot::cppn::{Activation, CppnGenome, HiddenNode, Link};
use robot::{Body, DecodeSettings, Genotype, TreeGenome};
use sim::Settings;
use std::time::{Duration, Instant};
use tonic::Code;
use tonic::transport::Channel;

fn spider() -> TreeGenome {
    let path = heredity_tests::binaries::workspace_root().join("bodies/spider.json");
    let body = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let joints = Body::build(&body).unwrap().joint_count();
    TreeGenome::from_body(&body, &reference_gait(joints)).unwrap()
}

/// The spider for `duration` s at `timestep`, decoded with at most `max_modules` modules.
fn request(id: u64, duration: f64, timestep: f64, max_modules: usize) -> v1::EvaluateRequest {
    convert::evaluate_request(&EvaluateJob {
        individual_id: id,
        seed: id,
        genotype: Genotype::Tree(spider()),
        decode: DecodeSettings::default().with_max_modules(max_modules),
        settings: Settings {
            duration,
            timestep,
            ..Settings::default()
        },
    })
}

/// About half a minute of CPU, within the bounds: 300 simulated seconds at 1/2000 s of the 17-module spider.
fn long_request(id: u64) -> v1::EvaluateRequest {
    request(id, 300.0, 1.0 / 2000.0, 20)
}

async fn client(w: &WorkerProcess) -> WorkerClient<Channel> {
    WorkerClient::connect(w.url()).await.unwrap()
}

/// An L-system genome whose CPPN has 1000 hidden nodes in a chain, each also fed by an input and feeding the
/// output: valid, and far too much decode work with 1000 modules and every joint coupled to every other.
fn huge_cppn_request() -> v1::EvaluateRequest {
    let hidden: Vec<HiddenNode> = (0..1000)
        .map(|k| HiddenNode {
            id: 10 + k,
            activation: Activation::ALL[0],
        })
        .collect();
    let mut links = Vec::new();
    let mut link = |from, to| {
        links.push(Link {
            innovation: links.len() as u64 + 100,
            from,
            to,
            weight: 0.5,
        })
    };
    for k in 0..1000u64 {
        link(k % 8, 10 + k);
        link(10 + k, 9);
        if k > 0 {
            link(9 + k, 10 + k);
        }
    }
    let cppn = CppnGenome::new(hidden, links).unwrap();
    let mut genome = robot::LSystemGenome::random(
        &robot::LSystemParams::default(),
        &mut robot::rng::stream(1, robot::rng::Purpose::Genesis, 0, 0),
    );
    genome.cppn = cppn;
    convert::evaluate_request(&EvaluateJob {
        individual_id: 7,
        seed: 7,
        genotype: Genotype::LSystem(genome),
        decode: DecodeSettings {
            max_modules: 1000,
            neighbour_distance: 100,
            ..DecodeSettings::default()
        },
        settings: Settings {
            duration: 1.0,
            ..Settings::default()
        },
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn requests_past_the_bounds_on_work_are_invalid_argument_at_once() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    for (req, says) in [
        (request(1, 600.0, 1e-4, 50), "simulated steps"),
        (huge_cppn_request(), "decode work"),
    ] {
        let t = Instant::now();
        let status = c.evaluate(req).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
        assert!(status.message().contains(says), "{status:?}");
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "refused after {:?}",
            t.elapsed()
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_evaluation_whose_caller_has_gone_frees_its_slot() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    let mut abandoned = tonic::Request::new(long_request(1));
    abandoned.set_timeout(Duration::from_secs(1));
    let status = c.evaluate(abandoned).await.unwrap_err();
    // tonic's client reports its own timeout as CANCELLED ("Timeout expired").
    assert!(
        matches!(status.code(), Code::DeadlineExceeded | Code::Cancelled),
        "{status:?}"
    );
    // The only slot is free again soon after: a short evaluation is taken, not refused as busy.
    let freed = Instant::now();
    loop {
        match c.evaluate(request(2, 1.0, 1.0 / 120.0, 20)).await {
            Ok(_) => break,
            Err(s) if s.code() == Code::ResourceExhausted => {
                assert!(
                    freed.elapsed() < Duration::from_secs(5),
                    "the slot is still held {:?} after its caller left; log:\n{}",
                    freed.elapsed(),
                    w.log()
                );
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
            Err(s) => panic!("{s:?}"),
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_abandons_work_still_running_after_the_grace_period_and_exits() {
    let mut w = WorkerProcess::start(&["--concurrency", "1", "--grace-seconds", "1"]);
    let mut c = client(&w).await;
    let running = tokio::spawn(async move { c.evaluate(long_request(1)).await });
    let started = Instant::now();
    while !w.log().contains("simulating id=1 ") {
        assert!(started.elapsed() < Duration::from_secs(30), "{}", w.log());
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    w.terminate().unwrap();
    let status = running.await.unwrap().unwrap_err();
    assert_eq!(status.code(), Code::Unavailable, "{status:?}");
    let exited = tokio::task::spawn_blocking(move || w.wait_for_exit(Duration::from_secs(10)))
        .await
        .unwrap();
    assert!(
        exited.is_some_and(|s| s.success()),
        "worker still running 10 s after SIGTERM with a 1-s grace period"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn under_a_flood_of_maximal_requests_info_and_health_are_not_queued_behind_it() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let end = Instant::now() + Duration::from_secs(4);
    let mut flood = Vec::new();
    for k in 0..6 {
        let mut c = client(&w).await;
        flood.push(tokio::spawn(async move {
            let mut sent = 0;
            while Instant::now() < end {
                // Alternately the longest simulation and the costliest decode the bounds allow.
                let req = if k % 2 == 0 {
                    request(k, 100.0, 1.0 / 4000.0, 50)
                } else {
                    let mut r = huge_cppn_request();
                    r.decode.as_mut().unwrap().max_modules = 100;
                    r.decode.as_mut().unwrap().neighbour_distance = 2;
                    r
                };
                let mut req = tonic::Request::new(req);
                req.set_timeout(Duration::from_millis(500));
                let _ = c.evaluate(req).await;
                sent += 1;
            }
            sent
        }));
    }
    let mut info = client(&w).await;
    let channel = Channel::from_shared(w.url())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
    let mut worst = Duration::ZERO;
    while Instant::now() < end {
        let t = Instant::now();
        info.info(v1::InfoRequest {}).await.unwrap();
        health
            .check(tonic_health::pb::HealthCheckRequest {
                service: String::new(),
            })
            .await
            .unwrap();
        worst = worst.max(t.elapsed() / 2);
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let mut sent = 0;
    for f in flood {
        sent += f.await.unwrap();
    }
    assert!(sent > 6, "the flood sent only {sent} requests");
    // Not queued behind the flood's simulations, each of which runs for seconds; a generous bound, since
    // on a loaded 2-core machine a call can wait for a core (the latency itself is the worker_rpc bench's).
    assert!(
        worst < Duration::from_secs(1),
        "Info or health took {worst:?} under the flood"
    );
}
