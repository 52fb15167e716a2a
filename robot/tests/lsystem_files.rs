//! L-system genome files: a written genome reads back equal, and every kind of bad file is a typed error
//! that names the problem.

use robot::cppn::CppnError;
use robot::lsystem::{LSystemError, LSystemGenome, LSystemParams, ModuleSymbol, Symbol};
use robot::rng::{Purpose, stream};
use serde_json::{Value, json};

fn good() -> Value {
    json!({
        "grammar": {
            "C": ["C", "add_front", "B", "move_front"],
            "B": ["add_left", "AJ1", "move_back"],
            "BV": [],
            "AJ1": ["AJ1"],
            "AJ2": ["add_right", "BV", "move_left"]
        },
        "cppn": {
            "nodes": [{"id": 10, "activation": "sine"}],
            "links": [
                {"innovation": 0, "from": 0, "to": 10, "weight": 0.5},
                {"innovation": 1, "from": 10, "to": 9, "weight": -1.25},
                {"innovation": 2, "from": 8, "to": 9, "weight": 0.125}
            ]
        }
    })
}

fn err(edit: impl FnOnce(&mut Value)) -> LSystemError {
    let mut v = good();
    edit(&mut v);
    LSystemGenome::from_value(&v).unwrap_err()
}

#[test]
fn a_written_genome_reads_back_equal() {
    let g = LSystemGenome::from_value(&good()).unwrap();
    assert_eq!(
        g.grammar.rule(ModuleSymbol::BrickVertical),
        &[] as &[Symbol]
    );
    assert_eq!(LSystemGenome::from_json(&g.to_json()).unwrap(), g);
    let r = LSystemGenome::random(
        &LSystemParams::default(),
        &mut stream(1, Purpose::Genesis, 0, 0),
    );
    assert_eq!(LSystemGenome::from_json(&r.to_json()).unwrap(), r);
}

#[test]
fn bad_grammars_are_named() {
    let e = err(|v| v["grammar"]["B"][1] = json!("XJ"));
    assert!(matches!(&e, LSystemError::UnknownSymbol { rule, position: 1, .. } if rule == "B"));
    assert!(e.to_string().contains("XJ"), "{e}");

    let e = err(|v| v["grammar"]["add_left"] = json!(["B"]));
    assert!(matches!(&e, LSystemError::RuleForNonModule { symbol } if symbol == "add_left"));

    let e = err(|v| v["grammar"]["Q"] = json!([]));
    assert!(matches!(&e, LSystemError::UnknownSymbol { symbol, .. } if symbol == "Q"));

    assert_eq!(
        err(|v| v["grammar"]["C"] = json!([])),
        LSystemError::EmptyCoreRule
    );
    assert!(matches!(
        err(|v| v["grammar"]["C"] = json!(["B", "C"])),
        LSystemError::CoreRuleStart { .. }
    ));
    assert!(matches!(
        err(|v| v["grammar"]["AJ2"] = json!(["C"])),
        LSystemError::MisplacedCore {
            rule: ModuleSymbol::JointVertical,
            position: 0
        }
    ));
    assert_eq!(
        err(|v| {
            v["grammar"].as_object_mut().unwrap().remove("AJ1");
        }),
        LSystemError::MissingRule {
            symbol: ModuleSymbol::JointHorizontal
        }
    );
    assert!(matches!(
        err(|v| v["grammar"] = json!([])),
        LSystemError::Json(_)
    ));
    assert!(matches!(
        err(|v| v["extra"] = json!(1)),
        LSystemError::Json(m) if m.contains("extra")
    ));
}

#[test]
fn bad_cppns_are_named() {
    let cppn = |e: LSystemError| match e {
        LSystemError::Cppn(c) => c,
        other => panic!("expected a CPPN error, got {other}"),
    };
    let e = cppn(err(|v| v["cppn"]["links"][0]["from"] = json!(11)));
    assert!(matches!(e, CppnError::DanglingLink { missing: 11, .. }));
    assert!(e.to_string().contains("dangling"), "{e}");

    let e = cppn(err(|v| {
        v["cppn"]["links"]
            .as_array_mut()
            .unwrap()
            .push(json!({"innovation": 7, "from": 10, "to": 10, "weight": 1.0}))
    }));
    assert_eq!(e, CppnError::Cycle { nodes: vec![10] });

    let e = cppn(err(|v| v["cppn"]["nodes"][0]["activation"] = json!("relu")));
    assert!(matches!(&e, CppnError::UnknownActivation { node: 10, name } if name == "relu"));

    let e = cppn(err(|v| v["cppn"]["links"][2]["weight"] = json!(9.0)));
    assert!(matches!(e, CppnError::BadWeight { innovation: 2, .. }));

    let e = cppn(err(|v| v["cppn"]["links"][1]["to"] = json!(3)));
    assert!(matches!(e, CppnError::LinkIntoInput { to: 3, .. }));

    let e = cppn(err(|v| v["cppn"]["nodes"][0]["bias"] = json!(1)));
    assert!(matches!(e, CppnError::Json(_)));
}
