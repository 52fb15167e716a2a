//! The settings that choose between the paper's reading and the original Revolve code's
//! (docs/deviations.md, "Settings: the paper and the original code") each do what they say.

use rand::RngExt;
use robot::body::from_json;
use robot::brain::Brain;
use robot::cppn::{
    BIAS, CppnGenome, CppnMutation, CppnParams, InitialWeights, InnovationRegistry, Link, OUTPUT,
    WeightPerturbation,
};
use robot::lsystem::{cpg_network_with, joint_cells, neighbours_by};
use robot::rng::{Purpose, stream};
use robot::{
    Body, Cell, DecodeSettings, HybridGenome, HybridParams, LSystemGenome, LSystemParams,
    NeighbourRule, WeightMapping,
};

/// Five joints: front (1,0,0), left (0,1,0), one beside the front joint, one behind the core and one
/// above (or below) the brick behind the core.
fn small_body() -> Body {
    let tree = from_json(
        r#"{"module":"core","children":{
            "front":{"module":"joint","rotation":0},
            "left":{"module":"joint","rotation":0},
            "right":{"module":"brick","rotation":0,"children":{"left":{"module":"joint","rotation":0}}},
            "back":{"module":"brick","rotation":90,"children":{
                "front":{"module":"joint","rotation":0},"left":{"module":"joint","rotation":0}}}}}"#,
    )
    .unwrap();
    Body::build(&tree).unwrap()
}

#[test]
fn each_neighbour_rule_couples_the_pairs_it_says() {
    let body = small_body();
    let cells = joint_cells(&body);
    let c = |x, y, z| Cell { x, y, z };
    assert_eq!(
        &cells[..4],
        &[c(1, 0, 0), c(0, 1, 0), c(1, -1, 0), c(-2, 0, 0)]
    );
    assert_eq!((cells[4].x, cells[4].y, cells[4].z.abs()), (-1, 0, 1));
    // 3-D Manhattan distance at most 2.
    assert_eq!(
        neighbours_by(&body, NeighbourRule::Manhattan, 2),
        [(0, 1), (0, 2), (3, 4)]
    );
    // At most two cells between: distance at most 3.
    assert_eq!(
        neighbours_by(&body, NeighbourRule::EmptyCells, 2),
        [
            (0, 1),
            (0, 2),
            (0, 3),
            (0, 4),
            (1, 2),
            (1, 3),
            (1, 4),
            (3, 4)
        ]
    );
    // The original's 2-D rule: |dx| + |dy| exactly 2, z ignored. Neighbours at distance 1 (0-2, 3-4) are
    // not coupled, and 0-4 and 1-4, three apart in 3-D, are.
    assert_eq!(
        neighbours_by(&body, NeighbourRule::RevolvePlanar, 2),
        [(0, 1), (0, 4), (1, 4)]
    );
}

/// A CPPN whose output is tanh(b) everywhere: only the bias linked to the output, with weight b.
fn constant_cppn(b: f64) -> CppnGenome {
    let links = (0..=BIAS)
        .map(|i| Link {
            innovation: i,
            from: i,
            to: OUTPUT,
            weight: if i == BIAS { b } else { 0.0 },
        })
        .collect();
    CppnGenome::new(Vec::new(), links).unwrap()
}

#[test]
fn the_weight_mapping_is_scale_times_s_or_two_s_minus_one() {
    let body = small_body();
    let cppn = constant_cppn(0.5).compile();
    let s = 0.5f64.tanh();
    let scaled = DecodeSettings::default();
    let affine = DecodeSettings {
        weight_mapping: WeightMapping::RevolveAffine,
        ..scaled
    };
    let a = cpg_network_with(&body, &cppn, &scaled);
    let b = cpg_network_with(&body, &cppn, &affine);
    assert_eq!(a.oscillator_weights, vec![3.0 * s; 5]);
    assert_eq!(b.oscillator_weights, vec![2.0 * s - 1.0; 5]);
    assert_eq!(a.connections.len(), 3);
    assert!(a.connections.iter().all(|c| c.weight == 3.0 * s));
    assert!(b.connections.iter().all(|c| c.weight == 2.0 * s - 1.0));
    // The affine mapping ignores weight_scale; the range it reaches is (-3, 1).
    let other_scale = DecodeSettings {
        weight_scale: 7.0,
        ..affine
    };
    assert_eq!(cpg_network_with(&body, &cppn, &other_scale), b);
    for v in [-8.0, 8.0] {
        let w = cpg_network_with(&body, &constant_cppn(v).compile(), &affine).oscillator_weights[0];
        assert!((-3.0..=1.0).contains(&w), "{w}");
    }
}

#[test]
fn zero_initial_weights_give_every_gen0_cpg_weight_minus_one_and_draw_nothing() {
    let params = CppnParams {
        initial_weights: InitialWeights::Zero,
        ..CppnParams::default()
    };
    let mut rng = stream(3, Purpose::Genesis, 0, 0);
    let g = CppnGenome::random(&params, &mut rng);
    assert_eq!(g.links().len(), 9);
    assert!(g.links().iter().all(|l| l.weight == 0.0));
    // No draw was spent: the stream goes on as a fresh one.
    let next: u64 = rng.random();
    assert_eq!(next, stream(3, Purpose::Genesis, 0, 0).random::<u64>());
    // Uniform (the default) draws weights.
    let u = CppnGenome::random(
        &CppnParams::default(),
        &mut stream(3, Purpose::Genesis, 0, 0),
    );
    assert!(u.links().iter().all(|l| l.weight != 0.0));

    // Through a whole L-system genome with the original's mapping: every weight of every gen-0 robot is -1.
    let lparams = LSystemParams {
        cppn: params.clone(),
        weight_mapping: WeightMapping::RevolveAffine,
        ..LSystemParams::default()
    };
    let mut seen = 0;
    for id in 0..50 {
        let g = LSystemGenome::random(&lparams, &mut stream(4, Purpose::Genesis, 0, id));
        let Brain::Cpg(net) = g.decode(&lparams.decode_settings()).unwrap().brain else {
            panic!("a CPG brain");
        };
        seen += net.oscillator_weights.len();
        assert!(net.oscillator_weights.iter().all(|w| *w == -1.0));
        assert!(net.connections.iter().all(|c| c.weight == -1.0));
    }
    assert!(seen > 20, "{seen}");
    // The hybrid's genesis too.
    let h = HybridParams {
        cppn: params,
        ..HybridParams::default()
    };
    let g = HybridGenome::random(&h, &mut stream(5, Purpose::Genesis, 0, 0));
    assert!(g.cppn.links().iter().all(|l| l.weight == 0.0));
}

#[test]
fn the_multineat_perturbation_nudges_by_at_most_0_2_or_replaces_within_1() {
    let params = CppnParams {
        p_add_node: 0.0,
        p_add_link: 0.0,
        p_remove_link: 0.0,
        p_change_activation: 0.0,
        weight_perturbation: WeightPerturbation::MultiNeat,
        ..CppnParams::default()
    };
    // Weights of 5: a replacement (within 1) is always more than 0.2 away, so every change is told.
    let links = constant_cppn(5.0)
        .links()
        .iter()
        .map(|l| Link { weight: 5.0, ..*l })
        .collect();
    let parent = CppnGenome::new(Vec::new(), links).unwrap();
    let mut registry = InnovationRegistry::new();
    let (mut unchanged, mut nudged, mut replaced, n) = (0usize, 0usize, 0usize, 4000u64);
    for id in 0..n {
        let (child, op, applied) = parent.mutate(
            &params,
            &mut registry,
            &mut stream(7, Purpose::Mutation, 0, id),
        );
        assert_eq!(op, Some(CppnMutation::PerturbWeights));
        if !applied {
            assert_eq!(child, parent);
            unchanged += 1;
            continue;
        }
        for (c, p) in child.links().iter().zip(parent.links()) {
            if (c.weight - p.weight).abs() <= 0.2 {
                nudged += 1;
            } else {
                assert!(c.weight.abs() <= 1.0, "{} from {}", c.weight, p.weight);
                replaced += 1;
            }
        }
    }
    let share = |k: usize, of: f64| k as f64 / of;
    // A quarter of the mutations change nothing (that MultiNEAT's severe branch stores nothing) ...
    assert!(
        (share(unchanged, n as f64) - 0.25).abs() < 0.03,
        "{unchanged}"
    );
    // ... and in the others about a fifth of the weights are replaced.
    let weights = (n as usize - unchanged) * 9;
    assert!(
        (share(replaced, weights as f64) - 0.2).abs() < 0.03,
        "{replaced} of {weights}"
    );
    assert_eq!(nudged + replaced, weights);
    // The default: N(0, 0.5) on every weight, so changes beyond 0.2 are common and unbounded by 1.
    let gaussian = CppnParams {
        weight_perturbation: WeightPerturbation::Gaussian,
        ..params
    };
    let (child, _, applied) = parent.mutate(
        &gaussian,
        &mut registry,
        &mut stream(8, Purpose::Mutation, 0, 0),
    );
    assert!(applied);
    assert!(
        child
            .links()
            .iter()
            .zip(parent.links())
            .all(|(c, p)| c.weight != p.weight)
    );
}
