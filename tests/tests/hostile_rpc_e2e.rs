//! Hostile gRPC callers over a real socket, below the generated client: an Evaluate call without a message,
//! and a bounded, seeded property test that sends mutated requests (hostile settings, broken bodies and brains,
//! random bytes, broken gRPC framing, odd headers), Info and health calls to one worker process. Every answer
//! must be OK with finite traits, or a status the worker's convention allows with a message that names the
//! problem; never INTERNAL or UNKNOWN; and the worker must still serve at the end.

use heredity_tests::WorkerProcess;
use http_body_util::{BodyExt, Full};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use prost::Message;
use proto::convert::{self, EvaluateJob};
use proto::v1;
use robot::brain::reference_gait;
use robot::{Body, DecodeSettings, Genotype, TreeGenome};
use sim::Settings;
use std::time::{Duration, Instant};
use tonic::codegen::{Bytes, Service, http};
use tonic::transport::Channel;
use tonic::{Code, Status};

const EVALUATE: &str = "/heredity.v1.Worker/Evaluate";
const INFO: &str = "/heredity.v1.Worker/Info";
const HEALTH: &str = "/grpc.health.v1.Health/Check";

/// Generated cases of the property test: enough to reach every kind of mutation many times, few enough for
/// a few seconds against one worker (2,000 took 13 s).
const CASES: u32 = 600;

/// How long one call may take before the worker counts as tied up: every accepted request simulates at most
/// a few seconds (durations of the mutations stay short; the bounds refuse the rest at once).
const CALL_TIMEOUT: Duration = Duration::from_secs(10);

/// What came back: the status (from the headers of a trailers-only answer, else from the trailers) and the
/// bytes of the response messages, gRPC frames included.
struct Answer {
    status: Status,
    data: Vec<u8>,
}

/// One gRPC call whose HTTP/2 body is exactly `body` (frames included, so framing can be broken too), with
/// extra `headers`.
async fn raw_call(
    channel: &mut Channel,
    url: &str,
    path: &str,
    headers: &[(String, String)],
    body: Vec<u8>,
) -> Result<Answer, String> {
    let mut req = http::Request::builder()
        .method("POST")
        .uri(format!("{url}{path}"))
        .header("te", "trailers");
    let mut content_type = false;
    for (k, v) in headers {
        content_type |= k == "content-type";
        req = req.header(k.as_str(), v.as_str());
    }
    if !content_type {
        req = req.header("content-type", "application/grpc");
    }
    let req = req
        .body(tonic::body::Body::new(Full::new(Bytes::from(body))))
        .map_err(|e| format!("cannot build the request: {e}"))?;
    std::future::poll_fn(|cx| channel.poll_ready(cx))
        .await
        .map_err(|e| format!("channel not ready: {e}"))?;
    let resp = channel
        .call(req)
        .await
        .map_err(|e| format!("the call failed below gRPC: {e}"))?;
    let http_status = resp.status();
    if let Some(status) = Status::from_header_map(resp.headers()) {
        return Ok(Answer {
            status,
            data: Vec::new(),
        });
    }
    let collected = resp
        .into_body()
        .collect()
        .await
        .map_err(|e| format!("the response body broke off: {e}"))?;
    let status = collected
        .trailers()
        .and_then(Status::from_header_map)
        .ok_or_else(|| format!("no grpc-status in the answer (HTTP {http_status})"))?;
    Ok(Answer {
        status,
        data: collected.to_bytes().to_vec(),
    })
}

/// `msg` as one uncompressed gRPC frame.
fn framed(msg: &[u8]) -> Vec<u8> {
    let mut out = vec![0u8];
    out.extend_from_slice(&(msg.len() as u32).to_be_bytes());
    out.extend_from_slice(msg);
    out
}

/// The messages of a response body (uncompressed frames).
fn unframe(mut data: &[u8]) -> Result<Vec<&[u8]>, String> {
    let mut out = Vec::new();
    while !data.is_empty() {
        if data.len() < 5 || data[0] != 0 {
            return Err(format!("a broken response frame: {data:?}"));
        }
        let len = u32::from_be_bytes([data[1], data[2], data[3], data[4]]) as usize;
        let rest = &data[5..];
        if rest.len() < len {
            return Err("a truncated response frame".into());
        }
        out.push(&rest[..len]);
        data = &rest[len..];
    }
    Ok(out)
}

fn spider() -> TreeGenome {
    let path = heredity_tests::binaries::workspace_root().join("bodies/spider.json");
    let body = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let joints = Body::build(&body).unwrap().joint_count();
    TreeGenome::from_body(&body, &reference_gait(joints)).unwrap()
}

/// Valid requests to mutate, one per encoding, each simulating half a second.
fn seeds() -> Vec<v1::EvaluateRequest> {
    let settings = Settings {
        duration: 0.5,
        ..Settings::default()
    };
    let rng = |k| robot::rng::stream(3, robot::rng::Purpose::Genesis, 0, k);
    let genotypes = [
        Genotype::Tree(spider()),
        Genotype::LSystem(robot::LSystemGenome::random(
            &robot::LSystemParams::default(),
            &mut rng(1),
        )),
        Genotype::Hybrid(robot::HybridGenome::random(
            &robot::HybridParams::default(),
            &mut rng(2),
        )),
    ];
    genotypes
        .into_iter()
        .enumerate()
        .map(|(k, genotype)| {
            convert::evaluate_request(&EvaluateJob {
                individual_id: k as u64 + 1,
                seed: 11,
                genotype,
                decode: DecodeSettings::default().with_max_modules(20),
                settings: settings.clone(),
            })
        })
        .collect()
}

/// Numbers a careless or hostile caller may put in a float field; the plausible ones stay small so that
/// accepted requests simulate quickly.
fn hostile_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            0.0,
            -0.0,
            1e-300,
            5e-324,
            600.000_001,
            1e300,
            f64::MAX,
            f64::MIN,
            1e-4,
            0.05,
        ]),
        0.0..2.0f64,
        -10.0..10.0f64,
    ]
}

fn hostile_u32() -> impl Strategy<Value = u32> {
    prop_oneof![
        prop::sample::select(vec![0u32, 1, 2, 20, 50, 100, 1000, 1001, u32::MAX]),
        any::<u32>(),
    ]
}

fn hostile_i32() -> impl Strategy<Value = i32> {
    prop_oneof![-2..14i32, any::<i32>()]
}

/// One change to a valid request.
#[derive(Debug, Clone)]
enum Mutation {
    /// Sets one of the float fields of the sim or decode settings.
    Float(usize, f64),
    /// Sets one of the integer fields (max_modules, neighbour_distance, the enums).
    Int(usize, u32, i32),
    /// Drops the genotype, the decode settings or the sim settings.
    Drop(usize),
    /// Changes one module of a tree or hybrid body.
    Module {
        at: usize,
        kind: i32,
        rotation: u32,
        parent: u32,
        slot: i32,
        oscillator: Option<(f64, f64, f64)>,
    },
    /// Appends `n` bricks, each on the front of the one before: a deep body.
    Chain(usize),
    /// Changes one CPPN node or link of an L-system or hybrid brain.
    Cppn {
        at: usize,
        id: u64,
        from: u64,
        to: u64,
        weight: f64,
        activation: i32,
    },
    /// Appends `n` links between random nodes.
    Links(usize, u64),
    /// Gives one grammar rule a body of `n` random symbols.
    Rule { at: usize, symbol: i32, n: usize },
    /// Sets the ids.
    Ids(u64, u64),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (0usize..7, hostile_f64()).prop_map(|(k, v)| Mutation::Float(k, v)),
        3 => (0usize..6, hostile_u32(), hostile_i32()).prop_map(|(k, u, i)| Mutation::Int(k, u, i)),
        1 => (0usize..3).prop_map(Mutation::Drop),
        3 => (
            any::<usize>(),
            hostile_i32(),
            prop::sample::select(vec![0u32, 90, 180, 270, 45, u32::MAX]),
            hostile_u32(),
            hostile_i32(),
            prop::option::of((hostile_f64(), hostile_f64(), hostile_f64())),
        )
            .prop_map(|(at, kind, rotation, parent, slot, oscillator)| Mutation::Module {
                at,
                kind,
                rotation,
                parent,
                slot,
                oscillator,
            }),
        1 => prop_oneof![1usize..40, Just(5000usize)].prop_map(Mutation::Chain),
        3 => (
            any::<usize>(),
            prop_oneof![0u64..20, any::<u64>()],
            prop_oneof![0u64..20, any::<u64>()],
            prop_oneof![0u64..20, any::<u64>()],
            hostile_f64(),
            hostile_i32(),
        )
            .prop_map(|(at, id, from, to, weight, activation)| Mutation::Cppn {
                at,
                id,
                from,
                to,
                weight,
                activation,
            }),
        1 => (prop_oneof![1usize..50, Just(20_000usize)], any::<u64>())
            .prop_map(|(n, seed)| Mutation::Links(n, seed)),
        2 => (any::<usize>(), hostile_i32(), prop_oneof![0usize..20, Just(50_000usize)])
            .prop_map(|(at, symbol, n)| Mutation::Rule { at, symbol, n }),
        1 => (any::<u64>(), any::<u64>()).prop_map(|(a, b)| Mutation::Ids(a, b)),
    ]
}

/// The modules of a tree or hybrid body, if the request has one.
fn modules(req: &mut v1::EvaluateRequest) -> Option<&mut Vec<v1::Module>> {
    use v1::genotype::Encoding;
    match req.genotype.as_mut()?.encoding.as_mut()? {
        Encoding::Tree(t) => Some(&mut t.modules),
        Encoding::Hybrid(h) => h.body.as_mut().map(|b| &mut b.modules),
        Encoding::Lsystem(_) => None,
    }
}

fn cppn(req: &mut v1::EvaluateRequest) -> Option<&mut v1::CppnGenome> {
    use v1::genotype::Encoding;
    match req.genotype.as_mut()?.encoding.as_mut()? {
        Encoding::Tree(_) => None,
        Encoding::Hybrid(h) => h.cppn.as_mut(),
        Encoding::Lsystem(l) => l.cppn.as_mut(),
    }
}

fn apply(req: &mut v1::EvaluateRequest, m: &Mutation) {
    match *m {
        Mutation::Float(k, v) => {
            if k < 5 {
                let Some(s) = req.sim.as_mut() else { return };
                *[
                    &mut s.duration,
                    &mut s.timestep,
                    &mut s.control_rate,
                    &mut s.sample_rate,
                    &mut s.servo_speed_limit,
                ][k] = v;
            } else if let Some(d) = req.decode.as_mut() {
                d.weight_scale = v;
            }
        }
        Mutation::Int(k, u, i) => {
            let (Some(d), Some(s)) = (req.decode.as_mut(), req.sim.as_mut()) else {
                return;
            };
            match k {
                0 => d.max_modules = u,
                1 => d.neighbour_distance = u,
                2 => d.neighbour_rule = i,
                3 => d.weight_mapping = i,
                4 => s.cpg_output = i,
                _ => d.allow_joint_on_joint = u % 2 == 1,
            }
        }
        Mutation::Drop(0) => req.genotype = None,
        Mutation::Drop(1) => req.decode = None,
        Mutation::Drop(_) => req.sim = None,
        Mutation::Module {
            at,
            kind,
            rotation,
            parent,
            slot,
            oscillator,
        } => {
            if let Some(ms) = modules(req).filter(|ms| !ms.is_empty()) {
                let n = ms.len();
                ms[at % n] = v1::Module {
                    kind,
                    rotation,
                    oscillator: oscillator.map(|(period, phase, amplitude)| v1::Oscillator {
                        period,
                        phase,
                        amplitude,
                    }),
                    parent,
                    slot,
                };
            }
        }
        Mutation::Chain(n) => {
            if let Some(ms) = modules(req) {
                for _ in 0..n {
                    let parent = ms.len().saturating_sub(1) as u32;
                    ms.push(v1::Module {
                        kind: v1::ModuleKind::Brick as i32,
                        rotation: 0,
                        oscillator: None,
                        parent,
                        slot: v1::Slot::Front as i32,
                    });
                }
            }
        }
        Mutation::Cppn {
            at,
            id,
            from,
            to,
            weight,
            activation,
        } => {
            if let Some(c) = cppn(req) {
                if !c.nodes.is_empty() && at % 2 == 0 {
                    let n = c.nodes.len();
                    c.nodes[at % n] = v1::CppnNode { id, activation };
                } else if !c.links.is_empty() {
                    let n = c.links.len();
                    let l = &mut c.links[at % n];
                    (l.from, l.to, l.weight) = (from, to, weight);
                }
            }
        }
        Mutation::Links(n, seed) => {
            if let Some(c) = cppn(req) {
                let ids: Vec<u64> = (0..10).chain(c.nodes.iter().map(|n| n.id)).collect();
                let mut x = seed | 1;
                let mut next = || {
                    // xorshift: cheap, reproducible picks of node ids.
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x
                };
                for k in 0..n {
                    let from = ids[next() as usize % ids.len()];
                    let to = ids[next() as usize % ids.len()];
                    c.links.push(v1::CppnLink {
                        innovation: 1_000_000 + k as u64,
                        from,
                        to,
                        weight: 0.5,
                    });
                }
            }
        }
        Mutation::Rule { at, symbol, n } => {
            use v1::genotype::Encoding;
            let Some(Encoding::Lsystem(l)) =
                req.genotype.as_mut().and_then(|g| g.encoding.as_mut())
            else {
                return;
            };
            if let Some(g) = l.grammar.as_mut().filter(|g| !g.rules.is_empty()) {
                let len = g.rules.len();
                let r = &mut g.rules[at % len];
                r.symbol = symbol;
                r.body = (0..n).map(|k| (k as i32 * 7 + symbol) % 14).collect();
            }
        }
        Mutation::Ids(a, b) => (req.individual_id, req.seed) = (a, b),
    }
}

/// A change to the bytes of the HTTP/2 body: the message, or its gRPC frame.
#[derive(Debug, Clone)]
enum Edit {
    Flip {
        at: usize,
        bit: u8,
    },
    Set {
        at: usize,
        byte: u8,
    },
    Insert {
        at: usize,
        byte: u8,
    },
    Truncate {
        at: usize,
    },
    /// Byte 0 of the frame: 1 claims compression, 2..=255 is no flag at all.
    Flag(u8),
    /// Bytes 1..5 of the frame: the length it claims.
    Length(u32),
    /// A second copy of the whole body after the first (two messages in a unary call).
    Twice,
    /// Random bytes after the body.
    Junk(Vec<u8>),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, bit)| Edit::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Edit::Set { at, byte }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Edit::Insert { at, byte }),
        any::<usize>().prop_map(|at| Edit::Truncate { at }),
        any::<u8>().prop_map(Edit::Flag),
        prop_oneof![any::<u32>(), 0u32..64, Just(u32::MAX), Just(5_000_000u32)]
            .prop_map(Edit::Length),
        Just(Edit::Twice),
        prop::collection::vec(any::<u8>(), 1..16).prop_map(Edit::Junk),
    ]
}

/// Edits the whole body; `frame` is false when only the message (after the 5-byte header) may change.
fn apply_edit(bytes: &mut Vec<u8>, e: &Edit, frame: bool) {
    let start = if frame { 0 } else { 5.min(bytes.len()) };
    let span = bytes.len() - start;
    match e {
        Edit::Flip { at, bit } if span > 0 => bytes[start + at % span] ^= 1 << (bit % 8),
        Edit::Set { at, byte } if span > 0 => bytes[start + at % span] = *byte,
        Edit::Insert { at, byte } => bytes.insert(start + at % (span + 1), *byte),
        Edit::Truncate { at } => bytes.truncate(start + at % (span + 1)),
        Edit::Flag(f) if frame && !bytes.is_empty() => bytes[0] = *f,
        Edit::Length(n) if frame && bytes.len() >= 5 => {
            bytes[1..5].copy_from_slice(&n.to_be_bytes())
        }
        Edit::Twice if frame => bytes.extend_from_slice(&bytes.clone()),
        Edit::Junk(j) if frame => bytes.extend_from_slice(j),
        _ => {}
    }
}

/// One call of the property test.
#[derive(Debug, Clone)]
enum Call {
    /// A valid request of `seed` with field mutations, sent well-framed.
    Fields {
        seed: usize,
        mutations: Vec<Mutation>,
    },
    /// A valid request of `seed` with its message bytes edited, then framed, so that the length stays right.
    Bytes { seed: usize, edits: Vec<Edit> },
    /// A valid request of `seed`, framed, then the whole body edited (frame header included), with odd
    /// headers.
    Frames {
        seed: usize,
        edits: Vec<Edit>,
        headers: Vec<(String, String)>,
    },
    /// Random bytes as the message of a call to `path`.
    Random { path: &'static str, bytes: Vec<u8> },
}

fn header() -> impl Strategy<Value = (String, String)> {
    prop_oneof![
        prop::sample::select(vec!["gzip", "identity", "zstd", "deflate", "x-bogus", ""])
            .prop_map(|v| ("grpc-encoding".to_string(), v.to_string())),
        prop::sample::select(vec![
            "application/grpc",
            "application/grpc+proto",
            "application/grpc+json",
            "application/json",
            "text/plain",
        ])
        .prop_map(|v| ("content-type".to_string(), v.to_string())),
        // None that can expire: a deadline the test's own client enforces too would race the answer.
        prop::sample::select(vec!["9S", "99999999H", "-1S", "abc", "10000000000S", "1x"])
            .prop_map(|v| ("grpc-timeout".to_string(), v.to_string())),
        "[a-z]{1,8}".prop_map(|v| ("grpc-accept-encoding".to_string(), v)),
    ]
}

fn call() -> impl Strategy<Value = Call> {
    prop_oneof![
        5 => (0usize..3, prop::collection::vec(mutation(), 1..4))
            .prop_map(|(seed, mutations)| Call::Fields { seed, mutations }),
        3 => (0usize..3, prop::collection::vec(edit(), 1..6))
            .prop_map(|(seed, edits)| Call::Bytes { seed, edits }),
        3 => (
            0usize..3,
            prop::collection::vec(edit(), 0..3),
            prop::collection::vec(header(), 0..2),
        )
            .prop_map(|(seed, edits, headers)| Call::Frames { seed, edits, headers }),
        2 => (
            prop::sample::select(vec![EVALUATE, INFO, HEALTH, "/heredity.v1.Worker/Nope"]),
            prop::collection::vec(any::<u8>(), 0..256),
        )
            .prop_map(|(path, bytes)| Call::Random { path, bytes }),
    ]
}

/// The codes a worker may answer a hostile call with: the caller's mistake, a full worker, a method or
/// compression it does not have, or a health service it does not know.
const ALLOWED: [Code; 4] = [
    Code::InvalidArgument,
    Code::ResourceExhausted,
    Code::Unimplemented,
    Code::NotFound,
];

/// Checks one answer: OK with a well-formed response (finite traits if evaluated), or an allowed code with
/// a message.
fn check_answer(
    path: &str,
    answer: &Answer,
    id: Option<u64>,
    deadline: bool,
) -> Result<(), String> {
    let s = &answer.status;
    if s.code() != Code::Ok {
        // A call with a deadline (grpc-timeout) may run out of it: tonic answers CANCELLED "Timeout expired".
        let timed_out = deadline && s.code() == Code::Cancelled;
        if !ALLOWED.contains(&s.code()) && !timed_out {
            return Err(format!("{path}: answered {:?} {:?}", s.code(), s.message()));
        }
        if s.message().trim().is_empty() {
            return Err(format!("{path}: {:?} without a message", s.code()));
        }
        return Ok(());
    }
    let messages = unframe(&answer.data)?;
    let [msg] = messages[..] else {
        return Err(format!("{path}: OK with {} messages", messages.len()));
    };
    if path != EVALUATE {
        return Ok(());
    }
    let resp =
        v1::EvaluateResponse::decode(msg).map_err(|e| format!("unreadable response: {e}"))?;
    if let Some(id) = id
        && resp.individual_id != id
    {
        return Err(format!(
            "response for {} to request {id}",
            resp.individual_id
        ));
    }
    match v1::EvaluationStatus::try_from(resp.status) {
        Ok(v1::EvaluationStatus::Ok) => {
            let t = resp.traits.ok_or("OK without traits")?;
            let floats = [
                t.proportion,
                t.coverage,
                t.limbs,
                t.symmetry,
                t.branching,
                t.speed,
                t.balance,
            ];
            if !floats.iter().all(|v| v.is_finite()) || !resp.wall_seconds.is_finite() {
                return Err(format!("OK with a non-finite trait: {floats:?}"));
            }
        }
        Ok(v1::EvaluationStatus::Failed) if !resp.failure.is_empty() => {}
        other => return Err(format!("OK carrying status {other:?}: {resp:?}")),
    }
    Ok(())
}

/// Sends the call `c` (a seed request mutated, edited or replaced) to the worker at `url` and checks the
/// answer; its status code.
fn send(
    rt: &tokio::runtime::Runtime,
    ch: &Channel,
    url: &str,
    seeds: &[v1::EvaluateRequest],
    c: &Call,
) -> Result<Code, TestCaseError> {
    let (path, headers, body, id) = match c {
        Call::Fields { seed, mutations } => {
            let mut req = seeds[*seed].clone();
            for m in mutations {
                apply(&mut req, m);
            }
            (
                EVALUATE,
                vec![],
                framed(&req.encode_to_vec()),
                Some(req.individual_id),
            )
        }
        Call::Bytes { seed, edits } => {
            let mut body = framed(&seeds[*seed].encode_to_vec());
            for e in edits {
                apply_edit(&mut body, e, false);
            }
            let len = (body.len() - 5) as u32;
            body[1..5].copy_from_slice(&len.to_be_bytes());
            (EVALUATE, vec![], body, None)
        }
        Call::Frames {
            seed,
            edits,
            headers,
        } => {
            let mut body = framed(&seeds[*seed].encode_to_vec());
            for e in edits {
                apply_edit(&mut body, e, true);
            }
            (EVALUATE, headers.clone(), body, None)
        }
        Call::Random { path, bytes } => (*path, vec![], framed(bytes), None),
    };
    let answer = rt
        .block_on(async {
            let mut ch = ch.clone();
            tokio::time::timeout(CALL_TIMEOUT, raw_call(&mut ch, url, path, &headers, body)).await
        })
        .map_err(|_| TestCaseError::fail(format!("{path}: no answer within {CALL_TIMEOUT:?}")))?
        .map_err(TestCaseError::fail)?;
    let deadline = headers.iter().any(|(k, _)| k == "grpc-timeout");
    check_answer(path, &answer, id, deadline).map_err(TestCaseError::fail)?;
    Ok(answer.status.code())
}

/// A runner of `cases` calls from a fixed seed: CI sends the same calls every time, and a failure
/// reproduces.
fn runner(cases: u32) -> TestRunner {
    let config = Config {
        cases,
        failure_persistence: None,
        // Each shrinking step is a round trip to the worker: keep a failure's report quick.
        max_shrink_iters: 16,
        ..Config::default()
    };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[12; 32]))
}

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

async fn channel(w: &WorkerProcess) -> Channel {
    Channel::from_shared(w.url())
        .unwrap()
        .connect()
        .await
        .unwrap()
}

#[test]
fn an_evaluate_call_without_a_message_is_invalid_argument_naming_it() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let rt = runtime();
    rt.block_on(async {
        let mut ch = channel(&w).await;
        // An empty HTTP/2 body: the request's headers end the stream, no gRPC frame at all.
        let answer = raw_call(&mut ch, &w.url(), EVALUATE, &[], Vec::new())
            .await
            .unwrap();
        let s = answer.status;
        assert_eq!(s.code(), Code::InvalidArgument, "{s:?}");
        assert!(s.message().contains("no message"), "{s:?}");
        // The worker goes on serving.
        let info = raw_call(&mut ch, &w.url(), INFO, &[], framed(&[]))
            .await
            .unwrap();
        assert_eq!(info.status.code(), Code::Ok, "{:?}", info.status);
    });
}

#[test]
fn hostile_calls_get_ok_or_a_named_refusal_and_the_worker_keeps_serving() {
    let mut w = WorkerProcess::start(&["--concurrency", "2"]);
    let rt = runtime();
    let url = w.url();
    let ch = rt.block_on(channel(&w));
    let seeds = seeds();
    let mut runner = runner(CASES);
    let started = Instant::now();
    let seen = std::sync::Mutex::new(std::collections::BTreeMap::<String, u32>::new());
    let result = runner.run(&call(), |c| {
        let code = send(&rt, &ch, &url, &seeds, &c)?;
        let mut seen = seen.lock().unwrap();
        *seen.entry(format!("{code:?}")).or_default() += 1;
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}\nworker log:\n{}", w.log());
    }
    let seen = seen.into_inner().unwrap();
    eprintln!("{CASES} hostile calls in {:?}: {seen:?}", started.elapsed());
    // The generator reaches both sides: requests the worker evaluates and requests it refuses.
    assert!(seen.get("Ok").is_some_and(|&n| n >= 10), "{seen:?}");
    assert!(
        seen.get("InvalidArgument").is_some_and(|&n| n >= 10),
        "{seen:?}"
    );

    // Alive, and still answering Info and health.
    assert!(
        w.wait_for_exit(Duration::ZERO).is_none(),
        "the worker exited"
    );
    rt.block_on(async {
        let mut c = v1::worker_client::WorkerClient::new(ch.clone());
        let info = c.info(v1::InfoRequest {}).await.unwrap().into_inner();
        assert_eq!(info.concurrency, 2);
        let mut h = tonic_health::pb::health_client::HealthClient::new(ch.clone());
        let s = h
            .check(tonic_health::pb::HealthCheckRequest {
                service: String::new(),
            })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(
            s.status,
            tonic_health::pb::health_check_response::ServingStatus::Serving as i32
        );
    });
    assert!(!w.log().contains("panicked"), "{}", w.log());
}

/// Resident memory (KiB) and open file descriptors of process `pid`, from /proc.
fn resources(pid: u32) -> (u64, usize) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap();
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd"))
        .unwrap()
        .count();
    (rss, fds)
}

/// A soak: `HEREDITY_SOAK_CALLS` (20,000) valid and hostile calls to one worker, its resident memory and open
/// descriptors sampled every tenth of the run and printed. Ignored in CI (a few minutes);
/// `cargo test -p heredity-tests --test hostile_rpc_e2e -- --ignored --nocapture`. It fails if the
/// descriptors grow or if memory grows over the second half of the run by more than a tenth of its
/// mid-run size: a leak grows with the calls, an allocator keeping freed pages for reuse levels off.
#[test]
#[ignore = "a soak of a few minutes; run with --ignored"]
fn a_long_stream_of_valid_and_hostile_calls_leaves_memory_and_descriptors_flat() {
    let calls: u32 = std::env::var("HEREDITY_SOAK_CALLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    let w = WorkerProcess::start(&["--concurrency", "2"]);
    let rt = runtime();
    let url = w.url();
    let ch = rt.block_on(channel(&w));
    let seeds = seeds();
    let every = (calls / 10).max(1);
    let started = Instant::now();
    let samples = std::sync::Mutex::new(vec![(0, resources(w.pid()))]);
    let sent = std::sync::atomic::AtomicU32::new(0);
    let result = runner(calls).run(&call(), |c| {
        send(&rt, &ch, &url, &seeds, &c)?;
        let n = sent.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if n.is_multiple_of(every) {
            samples.lock().unwrap().push((n, resources(w.pid())));
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}\nworker log:\n{}", w.log());
    }
    let samples = samples.into_inner().unwrap();
    eprintln!(
        "{calls} calls in {:.0} s; calls, resident MiB, open descriptors:",
        started.elapsed().as_secs_f64()
    );
    for (n, (rss, fds)) in &samples {
        eprintln!("{n:>8} {:>8.1} {fds:>4}", *rss as f64 / 1024.0);
    }
    let (half, last) = (samples[samples.len() / 2].1, samples[samples.len() - 1].1);
    assert!(last.1 <= half.1 + 2, "descriptors grow: {samples:?}");
    assert!(
        last.0 <= half.0 + half.0 / 10,
        "memory grows over the second half: {samples:?}"
    );
}
