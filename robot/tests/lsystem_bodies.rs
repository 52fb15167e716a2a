//! Hand-written grammars develop into the bodies worked out by hand, and the CPG brain of the spider
//! reference body couples the joint pairs the neighbour rule gives.

use robot::body::{self, Body};
use robot::brain::{Brain, CpgConnection};
use robot::cppn::{CppnGenome, CppnParams, Link, OUTPUT};
use robot::lsystem::{
    Dropped, Grammar, LSystemGenome, ModuleSymbol, Symbol, cpg_network, neighbours, read, rewrite,
};
use robot::rng::{Purpose, stream};
use robot::{Cell, DecodeSettings, Rotation};

/// A grammar from rule texts like `"C add_front B"`, in the order C, B, BV, AJ1, AJ2.
fn grammar(rules: [&str; 5]) -> Grammar {
    let parse = |text: &str| -> Vec<Symbol> {
        text.split_whitespace()
            .map(|w| Symbol::from_name(w).unwrap_or_else(|| panic!("no symbol {w}")))
            .collect()
    };
    Grammar::from_rules(ModuleSymbol::ALL.into_iter().zip(rules.map(parse))).unwrap()
}

fn cells(body: &Body) -> Vec<Cell> {
    body.modules().iter().map(|m| m.cell).collect()
}

fn developed(g: &Grammar, max_modules: usize) -> (Body, robot::lsystem::Reading) {
    let (tree, reading) = read(&rewrite(g), max_modules);
    (Body::build_with_limit(&tree, max_modules).unwrap(), reading)
}

#[test]
fn a_front_chain_grows_one_brick_per_pass() {
    // C -> C add_front B, B -> add_front B:
    // pass 1: C af B; pass 2: C af B af af B; pass 3: C af B af af B af af af B.
    let g = grammar(["C add_front B", "add_front B", "BV", "AJ1", "AJ2"]);
    let sentence: Vec<&str> = rewrite(&g).iter().map(|s| s.name()).collect();
    assert_eq!(
        sentence.join(" "),
        "C add_front B add_front add_front B add_front add_front add_front B"
    );
    let (body, reading) = developed(&g, 50);
    assert_eq!(
        cells(&body),
        (0..4).map(|x| Cell::new(x, 0, 0)).collect::<Vec<_>>()
    );
    assert!(reading.dropped.is_empty(), "{:?}", reading.dropped);
}

#[test]
fn vertical_bricks_lift_the_body_off_the_ground() {
    // Only C grows (the other rules keep their symbol), so the sentence is C's tail three times:
    // C [af BV al B] [af BV al B] [af BV al B]. A BV on a level parent rolls 90 degrees, so its left
    // slot points up; a B on a BV rolls back by 270; each B's front then continues upwards or sideways.
    let g = grammar(["C add_front BV add_left B", "B", "BV", "AJ1", "AJ2"]);
    let (body, reading) = developed(&g, 50);
    assert!(reading.dropped.is_empty(), "{:?}", reading.dropped);
    // Worked out with the frame rules of docs/conventions.md: BV at +x faces +x with up -y (left = +z); the B on
    // its left faces +z with up -x; the BV on that B's front faces +z with up -y (left = -x); the B on
    // its left faces -x with up -z; the last BV faces -x with up -y (left = -z).
    assert_eq!(
        cells(&body),
        vec![
            Cell::new(0, 0, 0),
            Cell::new(1, 0, 0),
            Cell::new(1, 0, 1),
            Cell::new(1, 0, 2),
            Cell::new(0, 0, 2),
            Cell::new(-1, 0, 2),
            Cell::new(-1, 0, 1),
        ]
    );
    let rotations: Vec<u32> = body.modules()[1..]
        .iter()
        .map(|m| m.rotation.degrees())
        .collect();
    assert_eq!(rotations, vec![90, 270, 90, 270, 90, 270]);
    assert_eq!(body.extent(), [3, 1, 3]);
    let expected = body::from_json(
        r#"{"module":"core","children":{"front":{"module":"brick","rotation":90,"children":{"left":
        {"module":"brick","rotation":270,"children":{"front":{"module":"brick","rotation":90,"children":
        {"left":{"module":"brick","rotation":270,"children":{"front":{"module":"brick","rotation":90,
        "children":{"left":{"module":"brick","rotation":270}}}}}}}}}}}}}"#,
    )
    .unwrap();
    assert_eq!(Body::build(&expected).unwrap(), body);
}

#[test]
fn growth_stops_at_the_module_limit() {
    // C -> C af B; B -> eight "af B" segments. Pass 3 holds 1 + 9 * 8 = 73 bricks, each mounted on the
    // front of the one before: a straight chain that the limit cuts at 49 bricks.
    let chain = ["add_front B"; 8].join(" ");
    let g = grammar(["C add_front B", &chain, "BV", "AJ1", "AJ2"]);
    let sentence = rewrite(&g);
    let bricks = sentence
        .iter()
        .filter(|s| **s == Symbol::Module(ModuleSymbol::Brick))
        .count();
    assert_eq!(bricks, 73);
    let (body, reading) = developed(&g, 50);
    assert_eq!(body.size(), 50);
    assert_eq!(
        cells(&body),
        (0..50).map(|x| Cell::new(x, 0, 0)).collect::<Vec<_>>()
    );
    // Reading stops once the body is full.
    assert!(reading.read < sentence.len());
    let (small, _) = developed(&g, 7);
    assert_eq!(small.size(), 7);
}

#[test]
fn joints_take_no_joint_and_no_side_mounts() {
    // C's tail three times: af AJ1 (attached) al B (a joint has no left slot: dropped) af AJ2 (a joint
    // on a joint: dropped) af B (on the joint's front). The cursor stays on the joint after each drop.
    let g = grammar([
        "C add_front AJ1 add_left B add_front AJ2 add_front B",
        "B",
        "BV",
        "AJ1",
        "AJ2",
    ]);
    let (body, reading) = developed(&g, 50);
    assert_eq!(
        cells(&body),
        (0..7).map(|x| Cell::new(x, 0, 0)).collect::<Vec<_>>()
    );
    assert_eq!(body.joint_count(), 3);
    let mut dropped = reading.dropped.clone();
    dropped.sort_by_key(|(d, _)| format!("{d:?}"));
    assert_eq!(
        dropped,
        vec![(Dropped::JointOnJoint, 3), (Dropped::NoSlot, 3)]
    );
}

#[test]
fn the_cursor_follows_moves_and_mounts_wait_for_a_module() {
    // The sentence is C T T T with T = B ml al AJ2 mb mb ar BV (the other rules keep their symbol).
    // T1: B has no mount (dropped); ml at the core finds no left child; al AJ2 mounts on the core's left
    //     (rolled 90); mb back to the core, mb at the core stays; ar BV mounts on the core's right.
    // T2 (cursor on that BV): B dropped; ml finds no child; al AJ2 mounts on the BV's left, which points
    //     up; mb mb back to the core; ar BV finds the core's right taken (dropped).
    // T3: B dropped; ml moves onto the left AJ2; al AJ2: a joint has no left slot (dropped); mb mb to
    //     the core; ar BV: right taken (dropped).
    let g = grammar([
        "C B move_left add_left AJ2 move_back move_back add_right BV",
        "B",
        "BV",
        "AJ1",
        "AJ2",
    ]);
    let (body, reading) = developed(&g, 50);
    assert_eq!(
        cells(&body),
        vec![
            Cell::ORIGIN,
            Cell::new(0, 1, 0),
            Cell::new(0, -1, 0),
            Cell::new(0, -1, 1),
        ]
    );
    let rotations: Vec<Rotation> = body.modules().iter().map(|m| m.rotation).collect();
    assert_eq!(
        rotations,
        vec![Rotation::R0, Rotation::R90, Rotation::R90, Rotation::R0]
    );
    let mut dropped = reading.dropped.clone();
    dropped.sort_by_key(|(d, _)| format!("{d:?}"));
    assert_eq!(
        dropped,
        vec![
            (Dropped::NoMount, 3),
            (Dropped::NoSlot, 1),
            (Dropped::SlotTaken, 2)
        ]
    );
}

/// A CPPN with out = tanh(0.5 x1 - 0.25 x2 + w2), built by hand.
fn hand_cppn() -> CppnGenome {
    let link = |innovation, from, weight| Link {
        innovation,
        from,
        to: OUTPUT,
        weight,
    };
    CppnGenome::new(
        vec![],
        vec![link(0, 0, 0.5), link(4, 4, -0.25), link(7, 7, 1.0)],
    )
    .unwrap()
}

#[test]
fn the_spider_couples_neighbouring_joints_including_those_on_one_module() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../bodies/spider.json"
    ))
    .unwrap();
    let body = Body::build(&body::from_json(&text).unwrap()).unwrap();
    // Joints in body order (front, left, right, back limbs; inner then outer joint of each):
    // 0 (1,0,0) 1 (3,0,0) 2 (0,1,0) 3 (0,3,0) 4 (0,-1,0) 5 (0,-3,0) 6 (-1,0,0) 7 (-3,0,0).
    let joints: Vec<Cell> = robot::lsystem::joint_cells(&body);
    assert_eq!(
        joints,
        vec![
            Cell::new(1, 0, 0),
            Cell::new(3, 0, 0),
            Cell::new(0, 1, 0),
            Cell::new(0, 3, 0),
            Cell::new(0, -1, 0),
            Cell::new(0, -3, 0),
            Cell::new(-1, 0, 0),
            Cell::new(-3, 0, 0),
        ]
    );
    // Distance 2: the four inner joints, which all hang on the core, pairwise (6 pairs: 2 across and 4
    // around the corners), and each inner joint with the outer joint of its limb, two cells out (4).
    let expected = vec![
        (0, 1),
        (0, 2),
        (0, 4),
        (0, 6),
        (2, 3),
        (2, 4),
        (2, 6),
        (4, 5),
        (4, 6),
        (6, 7),
    ];
    assert_eq!(neighbours(&body, 2), expected);
    assert!(neighbours(&body, 1).is_empty());
    // The paper's looser wording (up to two empty cells between, distance 3) gives the same pairs here.
    assert_eq!(neighbours(&body, 3), expected);
    // Distance 4 adds each inner joint with the outer joints of the three other limbs.
    assert_eq!(neighbours(&body, 4).len(), 10 + 4 * 3);

    let net = cpg_network(&body, &hand_cppn().compile(), 2, 3.0);
    let w = |x1: f64, x2: f64, w2: f64| 3.0 * (0.5 * x1 + -0.25 * x2 + w2).tanh();
    let expected_w: Vec<f64> = joints
        .iter()
        .map(|c| w(f64::from(c.x), f64::from(c.x), -1.0))
        .collect();
    assert_eq!(net.oscillator_weights, expected_w);
    let expected_c: Vec<CpgConnection> = expected
        .iter()
        .map(|&(i, j)| CpgConnection {
            from: i,
            to: j,
            weight: w(f64::from(joints[i].x), f64::from(joints[j].x), 1.0),
        })
        .collect();
    assert_eq!(net.connections, expected_c);
    assert_eq!(Brain::Cpg(net).parameter_count(), 8 + 10);
}

#[test]
fn decoding_uses_the_settings() {
    let g = LSystemGenome {
        grammar: grammar([
            "C add_front AJ1 add_front B add_front AJ2 add_left B add_front AJ1",
            "B",
            "BV",
            "AJ1",
            "AJ2",
        ]),
        cppn: CppnGenome::random(
            &CppnParams::default(),
            &mut stream(5, Purpose::Genesis, 0, 0),
        ),
    };
    let base = DecodeSettings::default();
    let p = g.decode(&base).unwrap();
    let Brain::Cpg(net) = &p.brain else {
        panic!("CPG brain expected")
    };
    assert_eq!(net.oscillator_weights.len(), p.body.joint_count());
    let wide = g
        .decode(&DecodeSettings {
            neighbour_distance: 50,
            ..base
        })
        .unwrap();
    let j = p.body.joint_count();
    assert_eq!(wide.brain.parameter_count(), j + j * (j - 1) / 2);
    let doubled = g
        .decode(&DecodeSettings {
            weight_scale: 6.0,
            ..base
        })
        .unwrap();
    let (Brain::Cpg(a), Brain::Cpg(b)) = (&p.brain, &doubled.brain) else {
        panic!("CPG brains expected")
    };
    for (x, y) in a.oscillator_weights.iter().zip(&b.oscillator_weights) {
        assert_eq!(2.0 * x, *y);
    }
    assert_eq!(g.decode(&base.with_max_modules(3)).unwrap().body.size(), 3);
}
