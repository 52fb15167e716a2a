//! Real worker processes on 127.0.0.1 over gRPC: the traits match the in-process simulation bit for bit,
//! on two processes; bad input gets INVALID_ARGUMENT naming the problem and the worker keeps serving; a
//! saturated worker answers RESOURCE_EXHAUSTED; Info and health answer; SIGTERM lets in-flight work finish.

use heredity_tests::WorkerProcess;
use proto::convert::{self, EvaluateJob, Outcome};
use proto::v1;
use proto::v1::worker_client::WorkerClient;
use robot::brain::reference_gait;
use robot::rng::{Purpose, stream};
use robot::{Body, Genotype, TreeGenome, TreeParams};
use sim::{Evaluation, Settings, SimFailure};
use std::time::Duration;
use tonic::transport::Channel;
use tonic::{Code, Status};

const MAX_MODULES: usize = 50;

fn settings(duration: f64) -> Settings {
    Settings {
        duration,
        ..Settings::default()
    }
}

fn reference_genomes() -> Vec<(String, TreeGenome)> {
    let dir = heredity_tests::binaries::workspace_root().join("bodies");
    let mut out = Vec::new();
    for name in ["ant", "gecko", "snake", "spider"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap();
        let body = robot::body::from_json(&text).unwrap();
        let joints = Body::build(&body).unwrap().joint_count();
        out.push((
            name.to_string(),
            TreeGenome::from_body(&body, &reference_gait(joints)).unwrap(),
        ));
    }
    out
}

fn random_genome(seed: u64) -> TreeGenome {
    TreeGenome::random(
        &TreeParams::default(),
        &mut stream(seed, Purpose::Genesis, 0, 0),
    )
}

/// The batch of the determinism tests: random genomes from several seeds and the reference bodies.
fn batch() -> Vec<(String, TreeGenome)> {
    let mut out: Vec<_> = (0..8)
        .map(|seed| (format!("random seed {seed}"), random_genome(seed)))
        .collect();
    out.extend(reference_genomes());
    out
}

fn job(id: u64, genome: &TreeGenome, settings: Settings) -> EvaluateJob {
    EvaluateJob {
        individual_id: id,
        seed: 1000 + id,
        genotype: Genotype::Tree(genome.clone()),
        decode: robot::DecodeSettings::default().with_max_modules(MAX_MODULES),
        settings,
    }
}

fn in_process(job: &EvaluateJob) -> Result<Evaluation, SimFailure> {
    sim::evaluate(&job.genotype.decode(&job.decode).unwrap(), &job.settings)
}

async fn client(w: &WorkerProcess) -> WorkerClient<Channel> {
    WorkerClient::connect(w.url())
        .await
        .unwrap_or_else(|e| panic!("connect to {}: {e}", w.url()))
}

/// Every number of an evaluation as bits, so that "equal" means bit-identical (and NaN would not hide).
fn bits(e: &Evaluation) -> Vec<u64> {
    let m = &e.traits.morphology;
    let mut v = vec![
        u64::from(m.size),
        u64::from(m.joints),
        u64::from(m.bricks),
        u64::from(m.extent[0]),
        u64::from(m.extent[1]),
        u64::from(m.extent[2]),
    ];
    v.extend(
        [
            m.proportion,
            m.coverage,
            m.limbs,
            m.symmetry,
            m.branching,
            e.traits.speed,
            e.traits.balance,
        ]
        .map(f64::to_bits),
    );
    for p in &e.trajectory {
        v.extend(
            [p.t]
                .iter()
                .chain(&p.position)
                .chain(&p.rpy)
                .map(|x| x.to_bits()),
        );
    }
    v
}

/// Checks a response against the in-process result of the same job.
fn assert_same(name: &str, resp: &v1::EvaluateResponse, expected: &Result<Evaluation, SimFailure>) {
    match (convert::outcome_from_proto(resp).unwrap(), expected) {
        (Outcome::Evaluated(got), Ok(want)) => {
            assert_eq!(bits(&got), bits(want), "{name}: traits differ");
        }
        (Outcome::Failed(reason), Err(f)) => assert_eq!(reason, f.to_string(), "{name}"),
        (got, want) => panic!("{name}: worker said {got:?}, in-process {want:?}"),
    }
}

/// Evaluates every job on one worker, one at a time.
async fn evaluate_all(w: &WorkerProcess, jobs: &[EvaluateJob]) -> Vec<v1::EvaluateResponse> {
    let mut c = client(w).await;
    let mut out = Vec::new();
    for j in jobs {
        let resp = c
            .evaluate(convert::evaluate_request(j))
            .await
            .unwrap_or_else(|s| panic!("job {}: {s}", j.individual_id))
            .into_inner();
        assert_eq!(resp.individual_id, j.individual_id);
        out.push(resp);
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_workers_give_the_in_process_traits_bit_for_bit() {
    let a = WorkerProcess::start(&["--concurrency", "1"]);
    let b = WorkerProcess::start(&["--concurrency", "1"]);
    let named = batch();
    let jobs: Vec<_> = named
        .iter()
        .enumerate()
        .map(|(i, (_, g))| job(i as u64, g, settings(3.0)))
        .collect();
    let expected: Vec<_> = jobs.iter().map(in_process).collect();
    let (ra, rb) = tokio::join!(evaluate_all(&a, &jobs), evaluate_all(&b, &jobs));
    for (i, (name, _)) in named.iter().enumerate() {
        assert_same(&format!("{name} on worker A"), &ra[i], &expected[i]);
        assert_same(&format!("{name} on worker B"), &rb[i], &expected[i]);
    }
    // One debug line per evaluation. The log reaches us through a pipe drained by another thread, so the
    // last line may still be on its way when the last response is in.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    while a.log().matches("evaluated").count() < jobs.len()
        && tokio::time::Instant::now() < deadline
    {
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(
        a.log().matches("evaluated").count(),
        jobs.len(),
        "{}",
        a.log()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_thirty_second_evaluation_is_bit_identical_across_processes() {
    let a = WorkerProcess::start(&[]);
    let b = WorkerProcess::start(&[]);
    let spider = reference_genomes().pop().unwrap().1;
    let jobs = vec![
        job(
            1,
            &spider,
            Settings {
                record_trajectory: true,
                ..settings(30.0)
            },
        ),
        job(2, &random_genome(11), settings(30.0)),
    ];
    let expected: Vec<_> = jobs.iter().map(in_process).collect();
    let (ra, rb) = tokio::join!(evaluate_all(&a, &jobs), evaluate_all(&b, &jobs));
    for i in 0..jobs.len() {
        assert_same("A", &ra[i], &expected[i]);
        assert_same("B", &rb[i], &expected[i]);
    }
    // 30 s at 5 Hz: the trajectory came over the wire too.
    assert!(ra[0].trajectory.len() >= 150, "{}", ra[0].trajectory.len());
}

/// The module list of a request's tree genome.
fn tree_modules(r: &mut v1::EvaluateRequest) -> &mut Vec<v1::Module> {
    match &mut r.genotype.as_mut().expect("a genotype").encoding {
        Some(v1::genotype::Encoding::Tree(t)) => &mut t.modules,
        _ => panic!("a tree genotype"),
    }
}

/// Requests that are bad in one way each, with what the error message must name.
fn bad_requests() -> Vec<(&'static str, v1::EvaluateRequest, &'static str)> {
    let good = convert::evaluate_request(&job(5, &reference_genomes()[1].1, settings(2.0)));
    let edit = |f: &dyn Fn(&mut v1::EvaluateRequest)| {
        let mut r = good.clone();
        f(&mut r);
        r
    };
    let collision = {
        // front brick, its left brick, that one's left brick: (0,1,0), where the core's left brick sits.
        let m = |kind: v1::ModuleKind, parent: u32, slot: v1::Slot| v1::Module {
            kind: kind as i32,
            parent,
            slot: slot as i32,
            ..Default::default()
        };
        vec![
            m(v1::ModuleKind::Core, 0, v1::Slot::Unspecified),
            m(v1::ModuleKind::Brick, 0, v1::Slot::Front),
            m(v1::ModuleKind::Brick, 1, v1::Slot::Left),
            m(v1::ModuleKind::Brick, 2, v1::Slot::Left),
            m(v1::ModuleKind::Brick, 0, v1::Slot::Left),
        ]
    };
    vec![
        (
            "no genotype",
            edit(&|r| r.genotype = None),
            "missing genotype",
        ),
        (
            "no encoding",
            edit(&|r| r.genotype.as_mut().unwrap().encoding = None),
            "missing genotype encoding",
        ),
        (
            "joint without genes",
            edit(&|r| {
                let j = tree_modules(r)
                    .iter_mut()
                    .find(|m| m.kind == v1::ModuleKind::Joint as i32)
                    .unwrap();
                j.oscillator = None;
            }),
            "joint without oscillator genes",
        ),
        (
            "unknown slot",
            edit(&|r| tree_modules(r)[1].slot = 7),
            "core: unknown slot 7",
        ),
        (
            "rotation 45",
            edit(&|r| tree_modules(r)[1].rotation = 45),
            "rotation 45 at core.",
        ),
        (
            "collision",
            edit(&|r| *tree_modules(r) = collision.clone()),
            "both occupy cell (0, 1, 0)",
        ),
        (
            "no sim settings",
            edit(&|r| r.sim = None),
            "missing sim settings",
        ),
        (
            "zero settings",
            edit(&|r| r.sim = Some(v1::SimSettings::default())),
            "settings.duration = 0 is out of range",
        ),
        (
            "negative duration",
            edit(&|r| r.sim.as_mut().unwrap().duration = -5.0),
            "settings.duration = -5",
        ),
        (
            "absurd duration",
            edit(&|r| r.sim.as_mut().unwrap().duration = 601.0),
            "settings.duration = 601",
        ),
        (
            "zero step",
            edit(&|r| r.sim.as_mut().unwrap().timestep = 0.0),
            "settings.timestep = 0",
        ),
        (
            "huge step",
            edit(&|r| r.sim.as_mut().unwrap().timestep = 1.0),
            "settings.timestep = 1",
        ),
        (
            "NaN control rate",
            edit(&|r| r.sim.as_mut().unwrap().control_rate = f64::NAN),
            "settings.control_rate = NaN",
        ),
        (
            "no decode settings",
            edit(&|r| r.decode = None),
            "missing decode settings",
        ),
        (
            "module limit 0",
            edit(&|r| r.decode.as_mut().unwrap().max_modules = 0),
            "decode.max_modules = 0",
        ),
        (
            "over the module limit",
            edit(&|r| r.decode.as_mut().unwrap().max_modules = 4),
            "more than the limit of 4",
        ),
    ]
}

/// Sends raw bytes as an Evaluate request, to reach what a typed client never sends.
async fn evaluate_raw(url: &str, bytes: Vec<u8>) -> Result<v1::EvaluateResponse, Status> {
    let channel = Channel::from_shared(url.to_string())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut grpc = tonic::client::Grpc::new(channel);
    grpc.ready().await.unwrap();
    let path = tonic::codegen::http::uri::PathAndQuery::from_static("/heredity.v1.Worker/Evaluate");
    grpc.unary(tonic::Request::new(bytes), path, raw::RawCodec)
        .await
        .map(tonic::Response::into_inner)
}

mod raw {
    //! A codec that writes the request bytes as they are and reads a normal response.
    use prost::bytes::BufMut;
    use proto::v1;
    use tonic::Status;
    use tonic::codec::{Codec, EncodeBuf, Encoder};

    pub struct RawCodec;

    pub struct RawEncoder;

    impl Encoder for RawEncoder {
        type Item = Vec<u8>;
        type Error = Status;
        fn encode(&mut self, item: Vec<u8>, buf: &mut EncodeBuf<'_>) -> Result<(), Status> {
            buf.put_slice(&item);
            Ok(())
        }
    }

    impl Codec for RawCodec {
        type Encode = Vec<u8>;
        type Decode = v1::EvaluateResponse;
        type Encoder = RawEncoder;
        type Decoder = tonic_prost::ProstDecoder<v1::EvaluateResponse>;
        fn encoder(&mut self) -> RawEncoder {
            RawEncoder
        }
        fn decoder(&mut self) -> Self::Decoder {
            Default::default()
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_input_is_invalid_argument_naming_the_problem_and_the_worker_keeps_serving() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    for (name, req, needle) in bad_requests() {
        let status = c.evaluate(req).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{name}: {status:?}");
        assert!(
            status.message().contains(needle),
            "{name}: {needle:?} not in {:?}",
            status.message()
        );
    }
    // Bytes that are not a protobuf message at all.
    let status = evaluate_raw(&w.url(), vec![0xff; 64]).await.unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    assert!(
        status.message().contains("not a valid heredity.v1 message"),
        "{status:?}"
    );
    // Over the 4 MiB limit.
    let status = evaluate_raw(&w.url(), vec![0; 5 * 1024 * 1024])
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::InvalidArgument, "{status:?}");
    assert!(
        status.message().contains("over the size limit")
            && status.message().contains("found 5242880 bytes"),
        "{status:?}"
    );
    // Still serving, on the old connection and a new one.
    let good = job(9, &reference_genomes()[0].1, settings(2.0));
    let resp = c
        .evaluate(convert::evaluate_request(&good))
        .await
        .unwrap()
        .into_inner();
    assert_same("after bad input", &resp, &in_process(&good));
    let resp = client(&w)
        .await
        .evaluate(convert::evaluate_request(&good))
        .await
        .unwrap()
        .into_inner();
    assert_same("new connection", &resp, &in_process(&good));
    // Rejections are logged at warn.
    assert!(w.log().contains("rejected"), "{}", w.log());
}

/// Starts `long` on the worker and waits until its simulation is running (the worker logs it).
async fn start_long(
    w: &WorkerProcess,
    c: &WorkerClient<Channel>,
    long: &EvaluateJob,
) -> tokio::task::JoinHandle<Result<tonic::Response<v1::EvaluateResponse>, Status>> {
    let mut c = c.clone();
    let req = convert::evaluate_request(long);
    let running = tokio::spawn(async move { c.evaluate(req).await });
    let needle = format!("simulating id={} ", long.individual_id);
    let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
    while !w.log().contains(&needle) {
        assert!(
            tokio::time::Instant::now() < deadline && !running.is_finished(),
            "the long evaluation never started; log:\n{}",
            w.log()
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    running
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_saturated_worker_answers_resource_exhausted() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let spider = reference_genomes().pop().unwrap().1;
    let long = job(1, &spider, settings(60.0));
    let probe = job(2, &spider, settings(0.5));
    let mut c = client(&w).await;
    let running = start_long(&w, &c, &long).await;
    let status = c
        .evaluate(convert::evaluate_request(&probe))
        .await
        .unwrap_err();
    assert_eq!(status.code(), Code::ResourceExhausted, "{status:?}");
    assert!(status.message().contains("busy"), "{status:?}");
    assert!(
        !running.is_finished(),
        "the long evaluation ended too soon to test"
    );
    let resp = running.await.unwrap().unwrap().into_inner();
    assert_same("long", &resp, &in_process(&long));
    // The slot is free again.
    let resp = c
        .evaluate(convert::evaluate_request(&probe))
        .await
        .unwrap()
        .into_inner();
    assert_same("probe", &resp, &in_process(&probe));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn info_and_health_respond() {
    let w = WorkerProcess::start(&["--concurrency", "3"]);
    let info = client(&w)
        .await
        .info(v1::InfoRequest {})
        .await
        .unwrap()
        .into_inner();
    assert_eq!(info.version, env!("CARGO_PKG_VERSION"));
    assert_eq!(info.concurrency, 3);
    let cores = std::thread::available_parallelism().unwrap().get() as u32;
    assert_eq!(info.cores, cores);
    assert_eq!(info.arch, std::env::consts::ARCH);
    assert_eq!(info.encodings, ["tree", "lsystem", "hybrid"]);
    let mode = if sim::DETERMINISM == sim::Determinism::CrossPlatform {
        v1::DeterminismMode::CrossPlatform
    } else {
        v1::DeterminismMode::SameBinary
    };
    assert_eq!(info.determinism, mode as i32);

    use tonic_health::pb::health_check_response::ServingStatus;
    use tonic_health::pb::{HealthCheckRequest, health_client::HealthClient};
    let channel = Channel::from_shared(w.url())
        .unwrap()
        .connect()
        .await
        .unwrap();
    let mut health = HealthClient::new(channel);
    for service in ["", "heredity.v1.Worker"] {
        let resp = health
            .check(HealthCheckRequest {
                service: service.into(),
            })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(resp.status, ServingStatus::Serving as i32, "{service:?}");
    }
    let unknown = health
        .check(HealthCheckRequest {
            service: "no.such.Service".into(),
        })
        .await
        .unwrap_err();
    assert_eq!(unknown.code(), Code::NotFound);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_lets_an_in_flight_evaluation_finish() {
    let mut w = WorkerProcess::start(&["--concurrency", "1"]);
    let spider = reference_genomes().pop().unwrap().1;
    let long = job(1, &spider, settings(60.0));
    let c = client(&w).await;
    let running = start_long(&w, &c, &long).await;
    w.terminate().unwrap();
    let resp = running
        .await
        .unwrap()
        .unwrap_or_else(|s| panic!("in-flight evaluation cut off by SIGTERM: {s:?}"))
        .into_inner();
    assert_same("in flight at SIGTERM", &resp, &in_process(&long));
    let status = tokio::task::spawn_blocking(move || {
        let s = w.wait_for_exit(Duration::from_secs(30));
        (s, w.log())
    })
    .await
    .unwrap();
    match status {
        (Some(s), _) => assert!(s.success(), "worker exited with {s}"),
        (None, log) => panic!("worker still running 30 s after SIGTERM; log:\n{log}"),
    }
}

/// The tree genome of a straight chain of `modules` modules from the core's front, each a joint or a brick
/// at one of the four rotations, drawn from `seed` (xorshift), driven by the reference gait: far past the
/// default limit, which a request may raise.
fn long_chain(modules: usize, seed: u64) -> TreeGenome {
    use robot::{BodyTree, ModuleKind, Node, Rotation, Slot};
    let mut x = seed * 2_654_435_761 + 1;
    let mut draw = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        match x % 4 {
            0 => (ModuleKind::Joint, Rotation::R0),
            1 => (ModuleKind::Joint, Rotation::R90),
            2 => (ModuleKind::Brick, Rotation::R0),
            _ => (ModuleKind::Brick, Rotation::R90),
        }
    };
    let kinds: Vec<_> = (0..modules).map(|_| draw()).collect();
    let mut node: BodyTree = Node::new(kinds[modules - 2].0, kinds[modules - 2].1, ());
    for &(kind, rotation) in kinds[..modules - 2].iter().rev() {
        let mut parent = Node::new(kind, rotation, ());
        parent.set_child(Slot::Front, node);
        node = parent;
    }
    let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
    core.set_child(Slot::Front, node);
    let joints = Body::build_with_limit(&core, modules)
        .unwrap()
        .joint_count();
    TreeGenome::from_body(&core, &reference_gait(joints)).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_whose_physics_goes_non_finite_is_a_failed_evaluation_saying_so_without_a_panic() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    // Two chains of 1,000 modules that go non-finite inside the engine's second step: rapier used to
    // panic there, and each evaluation left a panic message (a backtrace with RUST_BACKTRACE) in the log.
    for (id, seed) in [(1, 2), (2, 6)] {
        let job = EvaluateJob {
            individual_id: id,
            seed: 1,
            genotype: Genotype::Tree(long_chain(1000, seed)),
            decode: robot::DecodeSettings {
                allow_joint_on_joint: true,
                ..robot::DecodeSettings::default().with_max_modules(1000)
            },
            settings: settings(30.0),
        };
        let resp = c
            .evaluate(convert::evaluate_request(&job))
            .await
            .unwrap()
            .into_inner();
        assert_eq!(resp.status, v1::EvaluationStatus::Failed as i32, "{resp:?}");
        assert_eq!(resp.failure, "physics went non-finite at t = 0.017 s");
    }
    // The worker said so once each, and nothing panicked.
    let log = w.log();
    assert_eq!(
        log.matches("simulation failed: physics went non-finite at t = 0.017 s")
            .count(),
        2,
        "{log}"
    );
    for sign in ["panicked", "backtrace", "RUST_BACKTRACE"] {
        assert!(!log.contains(sign), "{sign:?} in the worker's log:\n{log}");
    }
    // And it still serves.
    let resp = c
        .evaluate(convert::evaluate_request(&job(
            3,
            &random_genome(1),
            settings(1.0),
        )))
        .await
        .unwrap()
        .into_inner();
    assert_eq!(resp.status, v1::EvaluationStatus::Ok as i32);
}
