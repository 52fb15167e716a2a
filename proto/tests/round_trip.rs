//! Domain -> proto -> wire bytes -> proto -> domain is lossless for every kind of value.

mod common;

use common::{random_body, reference_bodies, with_random_genes};
use evaluation::{Evaluation, Pose, Settings, SimFailure, Traits};
use proptest::prelude::*;
use prost::Message;
use proto::convert::*;
use proto::v1;
use robot::body::MAX_MODULES;
use robot::brain::Oscillator;
use robot::rng::{Purpose, stream};
use robot::{Genotype, Morphology, TreeGenome, TreeParams};

/// Through the wire format too, so that the encoding (not only the structs) is exercised.
fn wire<M: Message + Default>(m: &M) -> M {
    M::decode(m.encode_to_vec().as_slice()).expect("our own encoding decodes")
}

fn genome_round_trip(g: &TreeGenome) {
    let back = tree_genome_from_proto(&wire(&tree_genome_to_proto(g)), MAX_MODULES)
        .unwrap_or_else(|e| panic!("valid genome rejected: {e}"));
    assert_eq!(&back, g);
    let genotype = Genotype::Tree(g.clone());
    let back = genotype_from_proto(&wire(&genotype_to_proto(&genotype)), MAX_MODULES).unwrap();
    assert_eq!(back, genotype);
}

#[test]
fn reference_bodies_round_trip() {
    for (name, body) in reference_bodies() {
        let back = body_from_proto(&wire(&body_to_proto(&body)), MAX_MODULES)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back, body, "{name}");
    }
}

#[test]
fn reference_bodies_with_genes_round_trip() {
    for (i, (_, body)) in reference_bodies().into_iter().enumerate() {
        for seed in 0..20 {
            genome_round_trip(&with_random_genes(&body, seed * 10 + i as u64));
        }
    }
}

#[test]
fn genes_on_the_edges_of_their_ranges_round_trip() {
    let (_, body) = reference_bodies().remove(0);
    for (period, phase, amplitude) in [
        (0.25, 0.0, 0.0),
        (5.0, 0.999_999_999, 1.0),
        (1.0, 0.999_999, 0.5),
    ] {
        let genome = TreeGenome {
            root: body.map(&mut |n| {
                (n.kind == robot::ModuleKind::Joint).then_some(Oscillator {
                    period,
                    phase,
                    amplitude,
                })
            }),
        };
        genome_round_trip(&genome);
    }
}

#[test]
fn settings_round_trip() {
    let settings = [
        Settings::default(),
        Settings {
            duration: 600.0,
            timestep: 1e-4,
            control_rate: 10_000.0,
            sample_rate: 0.1,
            record_trajectory: true,
            cpg_output: evaluation::CpgOutput::FourTanhPositionMotor,
            servo_speed_limit: 1.0,
            environment: evaluation::Environment {
                ground: evaluation::Ground::Slope {
                    angle: 10.0,
                    direction: -90.0,
                },
                friction: 0.4,
            },
        },
        Settings {
            environment: evaluation::Environment {
                ground: evaluation::Ground::Rough {
                    amplitude: 0.03,
                    wavelength: 0.5,
                    seed: u64::MAX,
                },
                ..evaluation::Environment::default()
            },
            ..Settings::default()
        },
        Settings {
            environment: evaluation::Environment {
                ground: evaluation::Ground::Steps {
                    height: 0.02,
                    depth: 0.3,
                },
                friction: 1.0,
            },
            ..Settings::default()
        },
        Settings {
            cpg_output: evaluation::CpgOutput::FourTanh,
            ..Settings::default()
        },
    ];
    for s in settings {
        assert_eq!(
            sim_settings_from_proto(&wire(&sim_settings_to_proto(&s))).unwrap(),
            s
        );
    }
    for (n, d, w) in [(1, 1, 1e-9), (50, 2, 3.0), (MAX_DECODE_MODULES, 100, 100.0)] {
        let s = robot::DecodeSettings {
            max_modules: n,
            neighbour_distance: d,
            weight_scale: w,
            ..Default::default()
        };
        assert_eq!(
            decode_settings_from_proto(&wire(&decode_settings_to_proto(&s))).unwrap(),
            s
        );
    }
    let revolve = robot::DecodeSettings {
        allow_joint_on_joint: true,
        neighbour_rule: robot::NeighbourRule::RevolvePlanar,
        weight_mapping: robot::WeightMapping::RevolveAffine,
        ..Default::default()
    };
    let empty = robot::DecodeSettings {
        neighbour_rule: robot::NeighbourRule::EmptyCells,
        ..Default::default()
    };
    for s in [revolve, empty] {
        assert_eq!(
            decode_settings_from_proto(&wire(&decode_settings_to_proto(&s))).unwrap(),
            s
        );
    }
}

#[test]
fn the_zero_values_of_new_setting_fields_are_todays_defaults() {
    // What a master from before these fields sends: only the old fields set.
    let old_decode = v1::DecodeSettings {
        max_modules: 50,
        neighbour_distance: 2,
        weight_scale: 3.0,
        ..Default::default()
    };
    assert_eq!(
        decode_settings_from_proto(&old_decode).unwrap(),
        robot::DecodeSettings::default()
    );
    let d = Settings::default();
    let old_sim = v1::SimSettings {
        duration: d.duration,
        timestep: d.timestep,
        control_rate: d.control_rate,
        sample_rate: d.sample_rate,
        record_trajectory: false,
        ..Default::default()
    };
    assert_eq!(sim_settings_from_proto(&old_sim).unwrap(), d);
    let bad = v1::DecodeSettings {
        neighbour_rule: 9,
        ..old_decode
    };
    let e = decode_settings_from_proto(&bad).unwrap_err().to_string();
    assert!(e.contains("decode.neighbour_rule"), "{e}");
}

fn traits_strategy() -> impl Strategy<Value = Traits> {
    let f = || -1e6f64..1e6;
    (
        (1u32..100, any::<u32>(), any::<u32>()),
        (1u32..20, 1u32..20, 1u32..20),
        (f(), f(), f(), f(), f()),
        (f(), f()),
    )
        .prop_map(
            |((size, joints, bricks), (x, y, z), (p, c, l, s, b), (speed, balance))| Traits {
                morphology: Morphology {
                    size,
                    joints,
                    bricks,
                    extent: [x, y, z],
                    proportion: p,
                    coverage: c,
                    limbs: l,
                    symmetry: s,
                    branching: b,
                },
                speed,
                balance,
            },
        )
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (any::<f64>(), any::<[f64; 3]>(), any::<[f64; 3]>())
        .prop_filter("NaN never equals itself", |(t, p, r)| {
            !t.is_nan() && p.iter().chain(r).all(|v| !v.is_nan())
        })
        .prop_map(|(t, position, rpy)| Pose { t, position, rpy })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn random_bodies_round_trip(seed in any::<u64>(), target in 1usize..=MAX_MODULES) {
        let body = random_body(seed, target);
        prop_assert_eq!(body_from_proto(&wire(&body_to_proto(&body)), MAX_MODULES).unwrap(), body.clone());
        genome_round_trip(&with_random_genes(&body, seed));
    }

    #[test]
    fn traits_round_trip(t in traits_strategy()) {
        prop_assert_eq!(traits_from_proto(&wire(&traits_to_proto(&t))).unwrap(), t);
    }

    #[test]
    fn poses_round_trip(p in pose_strategy()) {
        prop_assert_eq!(pose_from_proto(&wire(&pose_to_proto(&p))), p);
    }

    #[test]
    fn responses_round_trip(t in traits_strategy(), poses in prop::collection::vec(pose_strategy(), 0..20), id in any::<u64>()) {
        let evaluation = Evaluation { traits: t, trajectory: poses };
        let resp = wire(&evaluate_response(id, &Ok(evaluation.clone()), 0.25));
        prop_assert_eq!(resp.individual_id, id);
        prop_assert_eq!(outcome_from_proto(&resp).unwrap(), Outcome::Evaluated(evaluation));
    }
}

#[test]
fn failures_round_trip_with_their_reason() {
    let failure = SimFailure::FellThrough { t: 1.5, z: -2.0 };
    let resp = wire(&evaluate_response(9, &Err(failure.clone()), 0.1));
    assert_eq!(resp.status, v1::EvaluationStatus::Failed as i32);
    assert!(resp.traits.is_none());
    assert_eq!(
        outcome_from_proto(&resp).unwrap(),
        Outcome::Failed(failure.to_string())
    );
}

#[test]
fn jobs_round_trip() {
    for (i, (_, body)) in reference_bodies().into_iter().enumerate() {
        let job = EvaluateJob {
            individual_id: i as u64 * 1000 + 7,
            seed: u64::MAX - i as u64,
            genotype: Genotype::Tree(with_random_genes(&body, i as u64)),
            decode: robot::DecodeSettings {
                max_modules: 20 + i,
                neighbour_distance: 1 + i as u32,
                weight_scale: 0.5 + i as f64,
                ..Default::default()
            },
            settings: Settings {
                record_trajectory: i % 2 == 0,
                ..Settings::default()
            },
        };
        assert_eq!(job_from_proto(&wire(&evaluate_request(&job))).unwrap(), job);
    }
}

// The tree encoding's own operators: these need `TreeGenome::random/mutate/crossover`.
proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn random_mutated_and_crossed_genomes_round_trip(seed in any::<u64>()) {
        let params = TreeParams::default();
        let a = TreeGenome::random(&params, &mut stream(seed, Purpose::Genesis, 0, 0));
        let b = TreeGenome::random(&params, &mut stream(seed, Purpose::Genesis, 0, 1));
        let m = a.mutate(&params, &mut stream(seed, Purpose::Mutation, 1, 0));
        let c = a.crossover(&b, &params, &mut stream(seed, Purpose::Crossover, 1, 0));
        for g in [&a, &b, &m, &c] {
            genome_round_trip(g);
        }
    }
}

#[test]
fn a_chain_of_max_modules_survives_the_wire() {
    // A straight chain is the deepest tree a body can be: the message must not hit the decoder's nesting limit.
    let mut chain = robot::Node::new(robot::ModuleKind::Brick, robot::Rotation::R0, ());
    for _ in 0..MAX_MODULES - 2 {
        let mut b = robot::Node::new(robot::ModuleKind::Brick, robot::Rotation::R0, ());
        b.set_child(robot::Slot::Front, chain);
        chain = b;
    }
    let mut body = robot::Node::new(robot::ModuleKind::Core, robot::Rotation::R0, ());
    body.set_child(robot::Slot::Front, chain);
    assert_eq!(body.size(), MAX_MODULES);
    let genotype = Genotype::Tree(TreeGenome {
        root: body.map(&mut |_| None),
    });
    let job = EvaluateJob {
        individual_id: 1,
        seed: 1,
        genotype,
        decode: robot::DecodeSettings::default().with_max_modules(MAX_MODULES),
        settings: Settings::default(),
    };
    assert_eq!(job_from_proto(&wire(&evaluate_request(&job))).unwrap(), job);
}
