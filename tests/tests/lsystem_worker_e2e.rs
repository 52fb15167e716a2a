//! L-system genotypes through a real worker process on 127.0.0.1: valid ones give the in-process traits
//! bit for bit (with non-default decode settings, so those travel too); bad grammars, bad CPPNs and bad
//! decode settings get INVALID_ARGUMENT naming the problem, and the worker keeps serving.

use heredity_tests::WorkerProcess;
use proto::convert::{self, EvaluateJob, Outcome};
use proto::v1;
use proto::v1::worker_client::WorkerClient;
use robot::cppn::{CppnParams, InnovationRegistry};
use robot::rng::{Purpose, stream};
use robot::{DecodeSettings, Genotype, LSystemGenome, LSystemParams};
use sim::Settings;
use tonic::Code;
use tonic::transport::Channel;

/// Random genomes and genomes after a few structure-heavy mutations (hidden nodes, new links).
fn genomes() -> Vec<LSystemGenome> {
    let params = LSystemParams {
        cppn: CppnParams {
            p_add_node: 0.3,
            p_add_link: 0.4,
            ..CppnParams::default()
        },
        ..LSystemParams::default()
    };
    let mut registry = InnovationRegistry::new();
    (0..6u64)
        .map(|id| {
            let mut g = LSystemGenome::random(&params, &mut stream(21, Purpose::Genesis, 0, id));
            for k in 0..id * 3 {
                registry.begin_generation();
                g = g.mutate(
                    &params,
                    &mut registry,
                    &mut stream(21, Purpose::Mutation, k, id),
                );
            }
            g
        })
        .collect()
}

fn job(id: u64, g: &LSystemGenome, decode: DecodeSettings) -> EvaluateJob {
    EvaluateJob {
        individual_id: id,
        seed: 500 + id,
        genotype: Genotype::LSystem(g.clone()),
        decode,
        settings: Settings {
            duration: 3.0,
            ..Settings::default()
        },
    }
}

async fn client(w: &WorkerProcess) -> WorkerClient<Channel> {
    WorkerClient::connect(w.url())
        .await
        .unwrap_or_else(|e| panic!("connect to {}: {e}", w.url()))
}

/// Every number of an evaluation's traits as bits.
fn bits(t: &sim::Traits) -> Vec<u64> {
    let m = &t.morphology;
    let mut v: Vec<u64> = [
        m.size,
        m.joints,
        m.bricks,
        m.extent[0],
        m.extent[1],
        m.extent[2],
    ]
    .map(u64::from)
    .to_vec();
    v.extend(
        [
            m.proportion,
            m.coverage,
            m.limbs,
            m.symmetry,
            m.branching,
            t.speed,
            t.balance,
        ]
        .map(f64::to_bits),
    );
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn valid_lsystem_genotypes_evaluate_as_in_process() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    let settings = [
        DecodeSettings::default(),
        DecodeSettings {
            neighbour_distance: 4,
            weight_scale: 1.5,
            ..DecodeSettings::default()
        },
    ];
    let mut coupled = 0;
    for (i, g) in genomes().iter().enumerate() {
        for (k, decode) in settings.iter().enumerate() {
            let j = job((10 * i + k) as u64, g, *decode);
            let phenotype = j.genotype.decode(&j.decode).unwrap();
            if let robot::Brain::Cpg(net) = &phenotype.brain {
                coupled += net.connections.len();
            }
            let expected = sim::evaluate(&phenotype, &j.settings);
            let resp = c
                .evaluate(convert::evaluate_request(&j))
                .await
                .unwrap_or_else(|s| panic!("genome {i}, settings {k}: {s}"))
                .into_inner();
            match (convert::outcome_from_proto(&resp).unwrap(), expected) {
                (Outcome::Evaluated(got), Ok(want)) => {
                    assert_eq!(
                        bits(&got.traits),
                        bits(&want.traits),
                        "genome {i}, settings {k}"
                    )
                }
                (Outcome::Failed(reason), Err(f)) => assert_eq!(reason, f.to_string()),
                (got, want) => panic!("genome {i}: worker said {got:?}, in-process {want:?}"),
            }
        }
    }
    // Some brains had couplings, so the CPPN-weighted network was exercised, not only lone oscillators.
    assert!(coupled > 0);
}

/// A valid request and the message of its genotype, to break in one way each.
fn good() -> v1::EvaluateRequest {
    let g = genomes().pop().unwrap();
    convert::evaluate_request(&job(1, &g, DecodeSettings::default()))
}

fn lsystem(r: &mut v1::EvaluateRequest) -> &mut v1::LSystemGenome {
    match &mut r.genotype.as_mut().expect("a genotype").encoding {
        Some(v1::genotype::Encoding::Lsystem(g)) => g,
        _ => panic!("an L-system genotype"),
    }
}

fn rule(r: &mut v1::EvaluateRequest, symbol: v1::GrammarSymbol) -> &mut v1::GrammarRule {
    lsystem(r)
        .grammar
        .as_mut()
        .unwrap()
        .rules
        .iter_mut()
        .find(|x| x.symbol == symbol as i32)
        .unwrap()
}

fn cppn(r: &mut v1::EvaluateRequest) -> &mut v1::CppnGenome {
    lsystem(r).cppn.as_mut().unwrap()
}

type Edit = fn(&mut v1::EvaluateRequest);

/// Requests that are bad in one way each, with what the error message must name.
fn bad_requests() -> Vec<(&'static str, Edit, &'static str)> {
    vec![
        (
            "unknown symbol",
            |r| rule(r, v1::GrammarSymbol::Brick).body.push(99),
            "enum value 99, which is not in the alphabet",
        ),
        (
            "rule for a non-module symbol",
            |r| {
                rule(r, v1::GrammarSymbol::BrickVertical).symbol =
                    v1::GrammarSymbol::MoveBack as i32
            },
            "a rule for move_back",
        ),
        (
            "empty axiom rule",
            |r| rule(r, v1::GrammarSymbol::Core).body.clear(),
            "the rule for the axiom C is empty",
        ),
        (
            "CPPN cycle",
            |r| {
                let c = cppn(r);
                c.nodes.push(v1::CppnNode {
                    id: 7000,
                    activation: v1::CppnActivation::Tanh as i32,
                });
                c.nodes.push(v1::CppnNode {
                    id: 7001,
                    activation: v1::CppnActivation::Sine as i32,
                });
                for (innovation, from, to) in [(80_000, 7000, 7001), (80_001, 7001, 7000)] {
                    c.links.push(v1::CppnLink {
                        innovation,
                        from,
                        to,
                        weight: 0.5,
                    });
                }
            },
            "links form a cycle through nodes 7000 -> 7001 -> 7000",
        ),
        (
            "CPPN dangling link",
            |r| {
                cppn(r).links.push(v1::CppnLink {
                    innovation: 80_002,
                    from: 2,
                    to: 6666,
                    weight: 0.5,
                })
            },
            "is dangling: node 6666 does not exist",
        ),
        (
            "unknown activation",
            |r| {
                cppn(r).nodes.push(v1::CppnNode {
                    id: 7002,
                    activation: 77,
                })
            },
            "unknown activation enum value 77",
        ),
        (
            "neighbour distance 0",
            |r| r.decode.as_mut().unwrap().neighbour_distance = 0,
            "decode.neighbour_distance = 0 is out of range",
        ),
        (
            "NaN weight scale",
            |r| r.decode.as_mut().unwrap().weight_scale = f64::NAN,
            "decode.weight_scale = NaN is out of range",
        ),
    ]
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_lsystem_genotypes_are_invalid_argument_naming_the_problem() {
    let w = WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = client(&w).await;
    let good = good();
    for (name, edit, needle) in bad_requests() {
        let mut req = good.clone();
        edit(&mut req);
        let status = c.evaluate(req).await.unwrap_err();
        assert_eq!(status.code(), Code::InvalidArgument, "{name}: {status:?}");
        assert!(
            status.message().contains(needle),
            "{name}: {needle:?} not in {:?}",
            status.message()
        );
    }
    // The worker still serves the unbroken request.
    let resp = c.evaluate(good).await.unwrap().into_inner();
    assert!(convert::outcome_from_proto(&resp).is_ok());
}
