//! L-system genotypes through the wire: evolved genomes round-trip bit for bit, and every kind of bad
//! grammar or CPPN is a typed error whose message names the problem.

use proptest::prelude::*;
use prost::Message;
use proto::convert::*;
use proto::v1;
use robot::body::MAX_MODULES;
use robot::cppn::{CppnError, CppnParams, InnovationRegistry};
use robot::lsystem::{LSystemError, ModuleSymbol};
use robot::rng::{Purpose, stream};
use robot::{Genotype, LSystemGenome, LSystemParams};

fn wire<M: Message + Default>(m: &M) -> M {
    M::decode(m.encode_to_vec().as_slice()).expect("our own encoding decodes")
}

/// A genome after `steps` structure-heavy mutations, so that hidden nodes and new links occur.
fn evolved(seed: u64, steps: u64) -> LSystemGenome {
    let params = LSystemParams {
        cppn: CppnParams {
            p_add_node: 0.3,
            p_add_link: 0.3,
            ..CppnParams::default()
        },
        ..LSystemParams::default()
    };
    let mut registry = InnovationRegistry::new();
    let mut g = LSystemGenome::random(&params, &mut stream(seed, Purpose::Genesis, 0, 0));
    for k in 0..steps {
        registry.begin_generation();
        g = g.mutate(
            &params,
            &mut registry,
            &mut stream(seed, Purpose::Mutation, k, 0),
        );
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn evolved_genomes_round_trip_bit_for_bit(seed: u64, steps in 0u64..30) {
        let g = evolved(seed, steps);
        let back = lsystem_genome_from_proto(&wire(&lsystem_genome_to_proto(&g))).unwrap();
        prop_assert_eq!(&back, &g);
        let bits = |g: &LSystemGenome| g.cppn.links().iter().map(|l| l.weight.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back), bits(&g));
        let genotype = Genotype::LSystem(g);
        prop_assert_eq!(
            genotype_from_proto(&wire(&genotype_to_proto(&genotype)), MAX_MODULES).unwrap(),
            genotype
        );
    }
}

fn good() -> v1::LSystemGenome {
    lsystem_genome_to_proto(&evolved(3, 40))
}

/// The error for `good()` changed by `edit`, with its message.
fn bad(edit: impl FnOnce(&mut v1::LSystemGenome)) -> (ConvertError, String) {
    let mut g = good();
    edit(&mut g);
    let genotype = v1::Genotype {
        encoding: Some(v1::genotype::Encoding::Lsystem(g)),
    };
    let e = genotype_from_proto(&wire(&genotype), MAX_MODULES).unwrap_err();
    let msg = e.to_string();
    (e, msg)
}

fn rule(g: &mut v1::LSystemGenome, symbol: v1::GrammarSymbol) -> &mut v1::GrammarRule {
    g.grammar
        .as_mut()
        .unwrap()
        .rules
        .iter_mut()
        .find(|r| r.symbol == symbol as i32)
        .unwrap()
}

#[test]
fn bad_grammars_are_named() {
    let (e, msg) = bad(|g| rule(g, v1::GrammarSymbol::Brick).body.push(77));
    assert!(
        matches!(&e, ConvertError::LSystem(LSystemError::UnknownSymbol { rule, .. }) if rule == "B"),
        "{e:?}"
    );
    assert!(
        msg.contains("77") && msg.contains("not in the alphabet"),
        "{msg}"
    );

    let (_, msg) =
        bad(|g| rule(g, v1::GrammarSymbol::Brick).symbol = v1::GrammarSymbol::AddLeft as i32);
    assert!(msg.contains("a rule for add_left"), "{msg}");

    let (e, msg) = bad(|g| rule(g, v1::GrammarSymbol::Core).body.clear());
    assert_eq!(e, ConvertError::LSystem(LSystemError::EmptyCoreRule));
    assert!(msg.contains("axiom C is empty"), "{msg}");

    let (e, _) =
        bad(|g| rule(g, v1::GrammarSymbol::Core).body[0] = v1::GrammarSymbol::Brick as i32);
    assert!(matches!(
        e,
        ConvertError::LSystem(LSystemError::CoreRuleStart { .. })
    ));

    let (e, _) = bad(|g| {
        g.grammar
            .as_mut()
            .unwrap()
            .rules
            .retain(|r| r.symbol != v1::GrammarSymbol::JointVertical as i32)
    });
    assert_eq!(
        e,
        ConvertError::LSystem(LSystemError::MissingRule {
            symbol: ModuleSymbol::JointVertical
        })
    );

    let (e, _) = bad(|g| g.grammar = None);
    assert_eq!(e, ConvertError::Missing("lsystem.grammar"));
}

#[test]
fn bad_cppns_are_named() {
    let cppn = |e: ConvertError| match e {
        ConvertError::LSystem(LSystemError::Cppn(c)) => c,
        other => panic!("expected a CPPN error, got {other}"),
    };
    // A cycle: a new hidden node fed by the output's source chain and feeding itself.
    let (e, msg) = bad(|g| {
        let c = g.cppn.as_mut().unwrap();
        c.nodes.push(v1::CppnNode {
            id: 5000,
            activation: v1::CppnActivation::Sine as i32,
        });
        c.links.push(v1::CppnLink {
            innovation: 90_000,
            from: 5000,
            to: 5000,
            weight: 1.0,
        });
    });
    assert_eq!(cppn(e), CppnError::Cycle { nodes: vec![5000] });
    assert!(msg.contains("cycle"), "{msg}");

    let (e, msg) = bad(|g| {
        g.cppn.as_mut().unwrap().links.push(v1::CppnLink {
            innovation: 90_001,
            from: 4321,
            to: 9,
            weight: 0.5,
        })
    });
    assert!(matches!(
        cppn(e),
        CppnError::DanglingLink { missing: 4321, .. }
    ));
    assert!(msg.contains("dangling") && msg.contains("4321"), "{msg}");

    let (e, _) = bad(|g| {
        let c = g.cppn.as_mut().unwrap();
        c.nodes.push(v1::CppnNode {
            id: 5001,
            activation: 42,
        });
    });
    assert!(matches!(
        cppn(e),
        CppnError::UnknownActivation { node: 5001, .. }
    ));

    let (e, _) = bad(|g| g.cppn.as_mut().unwrap().links[0].weight = f64::NAN);
    assert!(matches!(cppn(e), CppnError::BadWeight { .. }));

    let (e, _) = bad(|g| g.cppn = None);
    assert_eq!(e, ConvertError::Missing("lsystem.cppn"));
}

#[test]
fn decode_settings_travel_and_zeros_are_rejected() {
    let decode = robot::DecodeSettings {
        max_modules: 40,
        neighbour_distance: 3,
        weight_scale: 1.25,
        ..Default::default()
    };
    let job = EvaluateJob {
        individual_id: 4,
        seed: 5,
        genotype: Genotype::LSystem(evolved(8, 10)),
        decode,
        settings: evaluation::Settings::default(),
    };
    let req = wire(&evaluate_request(&job));
    assert_eq!(job_from_proto(&req).unwrap(), job);
    let err = |edit: fn(&mut v1::DecodeSettings)| {
        let mut r = req.clone();
        edit(r.decode.as_mut().unwrap());
        job_from_proto(&r).unwrap_err().to_string()
    };
    assert_eq!(
        err(|d| d.neighbour_distance = 0),
        "decode.neighbour_distance = 0 is out of range: 1 <= neighbour_distance <= 100"
    );
    assert!(err(|d| d.neighbour_distance = 101).contains("neighbour_distance = 101"));
    assert_eq!(
        err(|d| d.weight_scale = 0.0),
        "decode.weight_scale = 0 is out of range: 0 < weight_scale <= 100"
    );
    assert!(err(|d| d.weight_scale = f64::INFINITY).contains("weight_scale = inf"));
}
