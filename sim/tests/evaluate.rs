//! End-to-end behaviour of `sim::evaluate`: determinism, resting bodies, gaits, and bad input.

use robot::brain::{Brain, CpgConnection, CpgNetwork, Oscillator, Phenotype, reference_gait};
use robot::{Body, Morphology};
use sim::{Evaluation, Physics, Settings, SimFailure, evaluate, evaluate_until, evaluate_with};

fn body(json: &str) -> Body {
    Body::build(&robot::body::from_json(json).unwrap()).unwrap()
}

fn reference_body(name: &str) -> Body {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    body(&std::fs::read_to_string(path).unwrap())
}

fn with_gait(body: Body) -> Phenotype {
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(reference_gait(joints)),
    }
}

fn settings(duration: f64) -> Settings {
    Settings {
        duration,
        record_trajectory: true,
        ..Settings::default()
    }
}

fn bits(e: &Evaluation) -> Vec<u64> {
    let mut v = vec![e.traits.speed.to_bits(), e.traits.balance.to_bits()];
    for p in &e.trajectory {
        v.extend(p.position.iter().chain(&p.rpy).map(|x| x.to_bits()));
        v.push(p.t.to_bits());
    }
    v
}

fn displacement(e: &Evaluation) -> f64 {
    let (a, b) = (e.trajectory.first().unwrap(), e.trajectory.last().unwrap());
    (b.position[0] - a.position[0]).hypot(b.position[1] - a.position[1])
}

#[test]
fn a_run_stops_between_steps_when_asked_and_is_unchanged_when_not() {
    let spider = with_gait(reference_body("spider"));
    let s = settings(2.0);
    let never = evaluate_until(&spider, &s, &|| false).unwrap();
    assert_eq!(bits(&never), bits(&evaluate(&spider, &s).unwrap()));
    let calls = std::cell::Cell::new(0u32);
    let stop_at_100 = || {
        calls.set(calls.get() + 1);
        calls.get() > 100
    };
    match evaluate_until(&spider, &s, &stop_at_100) {
        Err(SimFailure::Stopped { t }) => {
            assert!((t - 100.0 * s.timestep).abs() < 1e-9, "stopped at {t}")
        }
        other => panic!("expected a stop, got {other:?}"),
    }
}

#[test]
fn the_same_input_gives_bit_identical_output() {
    let spider = with_gait(reference_body("spider"));
    let s = settings(5.0);
    let first = evaluate(&spider, &s).unwrap();
    let second = evaluate(&spider, &s).unwrap();
    assert_eq!(bits(&first), bits(&second));
    assert!(!first.trajectory.is_empty());
}

#[test]
fn a_lone_core_stays_put() {
    let core = Phenotype {
        body: body(r#"{"module":"core"}"#),
        brain: Brain::Oscillators(vec![]),
    };
    let e = evaluate(&core, &settings(10.0)).unwrap();
    // Landing from its 1 mm start height may slip it by a fraction of a millimetre, no more.
    assert!(displacement(&e) < 5e-4, "moved {} m", displacement(&e));
    assert!(e.traits.balance > 0.9999, "balance {}", e.traits.balance);
    // Then it rests: nothing moves after the first second.
    let rest: Vec<_> = e.trajectory.iter().filter(|p| p.t >= 1.0).collect();
    for p in &rest {
        for k in 0..3 {
            assert!((p.position[k] - rest[0].position[k]).abs() < 1e-6, "{p:?}");
        }
    }
    let last = e.trajectory.last().unwrap();
    // Resting on the ground: centre half a core height up (0.0225 m), within a millimetre.
    assert!(
        (last.position[2] - 0.0225).abs() < 1e-3,
        "{:?}",
        last.position
    );
    assert_eq!(e.traits.morphology, Morphology::of(&core.body));
}

#[test]
fn a_body_without_joints_settles_and_does_not_move() {
    // A plus of bricks with a vertical brick on the front: an uneven rigid body that rocks onto its feet.
    let rigid = Phenotype {
        body: body(
            r#"{"module":"core","children":{
                "front":{"module":"brick","rotation":90,"children":{"left":{"module":"brick","rotation":0}}},
                "left":{"module":"brick","rotation":0},"right":{"module":"brick","rotation":0},
                "back":{"module":"brick","rotation":0,"children":{"front":{"module":"brick","rotation":0}}}}}"#,
        ),
        brain: Brain::Oscillators(vec![]),
    };
    let e = evaluate(&rigid, &settings(10.0)).unwrap();
    assert!(e.traits.speed < 0.01, "speed {} cm/s", e.traits.speed);
    // After the first second nothing moves any more.
    let settled: Vec<_> = e.trajectory.iter().filter(|p| p.t >= 1.0).collect();
    let first = settled[0];
    for p in &settled {
        for k in 0..3 {
            assert!(
                (p.position[k] - first.position[k]).abs() < 2e-4,
                "{p:?} vs {first:?}"
            );
        }
    }
}

#[test]
fn reference_bodies_walk_with_the_fixed_gait_and_stay_on_the_ground() {
    for name in ["spider", "ant", "gecko", "snake"] {
        let robot = with_gait(reference_body(name));
        let s = Settings {
            sample_rate: 60.0,
            ..settings(10.0)
        };
        let e = evaluate(&robot, &s).unwrap_or_else(|f| panic!("{name}: {f}"));
        assert!(e.traits.speed.is_finite() && e.traits.balance.is_finite());
        for p in &e.trajectory {
            assert!(
                p.position.iter().chain(&p.rpy).all(|v| v.is_finite()),
                "{name}: {p:?}"
            );
            // The core's centre never goes more than a centimetre into the ground, nor flies off.
            assert!(
                p.position[2] > 0.0125 && p.position[2] < 0.3,
                "{name}: {p:?}"
            );
        }
        // It moves, and it is the gait that moves it: the same body with its joints held still does not.
        let still = Phenotype {
            brain: Brain::Oscillators(
                reference_gait(robot.body.joint_count())
                    .into_iter()
                    .map(|o| Oscillator {
                        amplitude: 0.0,
                        ..o
                    })
                    .collect(),
            ),
            ..robot.clone()
        };
        let rest = evaluate(&still, &s).unwrap();
        assert!(
            displacement(&e) > 0.005 && displacement(&e) > 20.0 * displacement(&rest),
            "{name}: walked {} m, resting body drifted {} m",
            displacement(&e),
            displacement(&rest)
        );
    }
}

#[test]
fn speed_and_balance_follow_their_definitions_on_the_trajectory() {
    let gecko = with_gait(reference_body("gecko"));
    let e = evaluate(&gecko, &settings(4.0)).unwrap();
    // 5 Hz over 4 s, both ends included.
    assert_eq!(e.trajectory.len(), 21);
    assert_eq!(e.trajectory[0].t, 0.0);
    assert!((e.trajectory[20].t - 4.0).abs() < 1e-9);
    assert!((e.traits.speed - 100.0 * displacement(&e) / 4.0).abs() < 1e-9);
    let tilt: f64 = e
        .trajectory
        .iter()
        .map(|p| p.rpy[0].abs().to_degrees() + p.rpy[1].abs().to_degrees())
        .sum();
    let balance = 1.0 - tilt / (360.0 * e.trajectory.len() as f64);
    assert!((e.traits.balance - balance).abs() < 1e-12);
    let quiet = evaluate(
        &gecko,
        &Settings {
            record_trajectory: false,
            ..settings(4.0)
        },
    )
    .unwrap();
    assert!(quiet.trajectory.is_empty());
    assert_eq!(quiet.traits, e.traits);
}

#[test]
fn a_cpg_brain_drives_the_spider_deterministically() {
    let spider = reference_body("spider");
    let n = spider.joint_count();
    let cpg = Phenotype {
        body: spider,
        brain: Brain::Cpg(CpgNetwork {
            oscillator_weights: (0..n).map(|i| 3.0 + 0.5 * i as f64).collect(),
            connections: (1..n)
                .map(|i| CpgConnection {
                    from: i - 1,
                    to: i,
                    weight: 0.7,
                })
                .collect(),
        }),
    };
    let s = settings(5.0);
    let a = evaluate(&cpg, &s).unwrap();
    let b = evaluate(&cpg, &s).unwrap();
    assert_eq!(bits(&a), bits(&b));
    assert!(
        displacement(&a) > 1e-3,
        "the CPG gait moved the spider {} m",
        displacement(&a)
    );
}

#[test]
fn a_brain_for_another_body_is_rejected() {
    let spider = reference_body("spider");
    let wrong = Phenotype {
        body: spider,
        brain: Brain::Oscillators(reference_gait(3)),
    };
    assert_eq!(
        evaluate(&wrong, &settings(1.0)).unwrap_err(),
        SimFailure::BrainMismatch { brain: 3, body: 8 }
    );
}

#[test]
fn bad_genes_and_settings_are_errors_not_numbers() {
    let mut robot = with_gait(reference_body("gecko"));
    if let Brain::Oscillators(o) = &mut robot.brain {
        o[2].period = f64::NAN;
    }
    let err = evaluate(&robot, &settings(1.0)).unwrap_err();
    assert!(
        matches!(&err, SimFailure::InvalidBrain { reason } if reason.contains("oscillator 2")),
        "{err}"
    );

    let gecko = with_gait(reference_body("gecko"));
    for bad in [
        Settings {
            timestep: 0.0,
            ..Settings::default()
        },
        Settings {
            duration: -1.0,
            ..Settings::default()
        },
        Settings {
            duration: 601.0,
            ..Settings::default()
        },
        Settings {
            control_rate: f64::NAN,
            ..Settings::default()
        },
    ] {
        let err = evaluate(&gecko, &bad).unwrap_err();
        assert!(
            matches!(err, SimFailure::InvalidSettings(_)),
            "{bad:?}: {err}"
        );
    }
    let too_many = Physics {
        stabilization_iterations: 65,
        ..Physics::default()
    };
    let err = evaluate_with(&gecko, &Settings::default(), &too_many).unwrap_err();
    assert!(
        matches!(&err, SimFailure::InvalidSettings(e) if e.name == "physics.stabilization_iterations"),
        "{err}"
    );
    let zero = Physics {
        solver_iterations: 0,
        ..Physics::default()
    };
    let err = evaluate_with(&gecko, &Settings::default(), &zero).unwrap_err();
    assert!(
        matches!(&err, SimFailure::InvalidSettings(e) if e.name == "physics.solver_iterations"),
        "{err}"
    );
}

/// The spider has four-fold symmetry: with every joint in phase its exact motion cannot carry the core
/// anywhere (it may turn it), so the speed it shows is the solver's bias. Symmetric sweeps with every sweep
/// soft (no rigid sweep) keep that bias under a tenth of the wave's speed, where one-way sweeps do not
/// (docs/fidelity.md, "Symmetric sweeps"). What the option does, not a recommendation: without a rigid
/// sweep the speeds do not converge as the step shrinks, which is why it is off by default.
#[test]
fn symmetric_soft_sweeps_keep_a_symmetric_gait_from_drifting() {
    let spider = reference_body("spider");
    let in_phase = Phenotype {
        brain: Brain::Oscillators(vec![
            Oscillator {
                period: 1.0,
                phase: 0.0,
                amplitude: 1.0,
            };
            spider.joint_count()
        ]),
        body: spider.clone(),
    };
    let wave = with_gait(spider);
    let s = Settings::default();
    let ratio = |physics: &Physics| {
        let speed = |p: &Phenotype| evaluate_with(p, &s, physics).unwrap().traits.speed;
        speed(&in_phase) / speed(&wave)
    };
    let symmetric = ratio(&Physics {
        symmetric_sweeps: true,
        stabilization_iterations: 0,
        ..Physics::default()
    });
    let one_way = ratio(&Physics {
        stabilization_iterations: 0,
        ..Physics::default()
    });
    assert!(
        symmetric < 0.1,
        "symmetric sweeps: drift / wave = {symmetric:.3}"
    );
    assert!(
        symmetric < one_way,
        "{symmetric:.3} against one-way {one_way:.3}"
    );
}

/// A straight chain of `modules` modules from the core's front, each a joint or a brick at one of the four
/// rotations, drawn from `seed` (xorshift): bodies far past the default limit, which a request may allow.
fn long_chain(modules: usize, seed: u64) -> Body {
    use robot::{ModuleKind, Node, Rotation, Slot};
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
    let mut node = Node::new(kinds[modules - 2].0, kinds[modules - 2].1, ());
    for &(kind, rotation) in kinds[..modules - 2].iter().rev() {
        let mut parent = Node::new(kind, rotation, ());
        parent.set_child(Slot::Front, node);
        node = parent;
    }
    let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
    core.set_child(Slot::Front, node);
    Body::build_with_limit(&core, modules).unwrap()
}

#[test]
fn a_chain_of_a_thousand_modules_that_goes_non_finite_is_a_failure_not_a_panic() {
    // Its state goes non-finite inside the second step; rapier used to panic there (a clamp on the NaN
    // joint coordinate, vendor/rapier3d patch 11), which became an engine failure with a backtrace.
    let chain = with_gait(long_chain(1000, 2));
    assert_eq!(chain.body.size(), 1000);
    let err = evaluate(&chain, &settings(2.0)).unwrap_err();
    assert_eq!(err, SimFailure::NonFinite { t: 2.0 / 120.0 });
    assert_eq!(err.to_string(), "physics went non-finite at t = 0.017 s");
}
