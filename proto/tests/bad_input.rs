//! Every kind of bad message gets a typed error whose message names the problem and where it is.

mod common;

use evaluation::Settings;
use proto::convert::*;
use proto::v1;
use robot::body::MAX_MODULES;
use robot::{BodyError, Genotype};

const CORE: i32 = v1::ModuleKind::Core as i32;
const BRICK: i32 = v1::ModuleKind::Brick as i32;
const JOINT: i32 = v1::ModuleKind::Joint as i32;
const NONE: i32 = v1::Slot::Unspecified as i32;
const FRONT: i32 = v1::Slot::Front as i32;
const LEFT: i32 = v1::Slot::Left as i32;
const BACK: i32 = v1::Slot::Back as i32;

/// A module of a flat list: kind, rotation, parent index, slot.
fn m(kind: i32, rotation: u32, parent: u32, slot: i32) -> v1::Module {
    v1::Module {
        kind,
        rotation,
        oscillator: None,
        parent,
        slot,
    }
}

fn core() -> v1::Module {
    m(CORE, 0, 0, NONE)
}

fn joint(parent: u32, slot: i32, osc: Option<(f64, f64, f64)>) -> v1::Module {
    v1::Module {
        oscillator: osc.map(|(period, phase, amplitude)| v1::Oscillator {
            period,
            phase,
            amplitude,
        }),
        ..m(JOINT, 0, parent, slot)
    }
}

fn body_err(modules: Vec<v1::Module>) -> (ConvertError, String) {
    let e = body_from_proto(&v1::Body { modules }, MAX_MODULES).unwrap_err();
    let s = e.to_string();
    (e, s)
}

fn genome_err(modules: Vec<v1::Module>) -> String {
    tree_genome_from_proto(&v1::TreeGenome { modules }, MAX_MODULES)
        .unwrap_err()
        .to_string()
}

#[test]
fn unknown_slot_names_the_path() {
    let (_, msg) = body_err(vec![
        core(),
        m(BRICK, 0, 0, BACK),
        m(BRICK, 0, 1, FRONT),
        m(BRICK, 0, 2, 7),
    ]);
    assert_eq!(msg, "core.back.front: unknown slot 7");
    let (_, msg) = body_err(vec![core(), m(BRICK, 0, 0, NONE)]);
    assert_eq!(msg, "core: unknown slot 0");
}

#[test]
fn bad_rotation_names_the_value_and_the_path() {
    let (_, msg) = body_err(vec![core(), m(BRICK, 45, 0, LEFT)]);
    assert_eq!(
        msg,
        "rotation 45 at core.left is not one of 0, 90, 180, 270"
    );
    let (_, msg) = body_err(vec![m(CORE, 90, 0, NONE)]);
    assert!(
        msg.contains("rotation 90 at core") && msg.contains("core has no rotation"),
        "{msg}"
    );
}

#[test]
fn structural_problems_are_named() {
    let (_, msg) = body_err(vec![core(), m(BRICK, 0, 0, FRONT), m(BRICK, 0, 0, FRONT)]);
    assert_eq!(msg, "core: duplicate slot front");
    let (_, msg) = body_err(vec![core(), m(BRICK, 0, 0, FRONT), m(BRICK, 0, 1, BACK)]);
    assert!(
        msg.starts_with("core.front: a brick has no back slot"),
        "{msg}"
    );
    let (_, msg) = body_err(vec![core(), m(0, 0, 0, FRONT)]);
    assert!(
        msg.starts_with("core.front: unknown module kind 0"),
        "{msg}"
    );
    let (_, msg) = body_err(vec![core(), m(CORE, 0, 0, FRONT)]);
    assert!(
        msg.contains("core.front") && msg.contains("exactly one core"),
        "{msg}"
    );
    let (_, msg) = body_err(vec![m(BRICK, 0, 0, NONE)]);
    assert_eq!(msg, "the root module is a brick, it must be the core");
    let (_, msg) = body_err(vec![m(CORE, 0, 0, FRONT)]);
    assert!(
        msg.starts_with("core: the first module hangs from nothing"),
        "{msg}"
    );
    let (_, msg) = body_err(vec![core(), m(BRICK, 0, 2, FRONT), m(BRICK, 0, 0, LEFT)]);
    assert_eq!(msg, "modules[1]: parent 2 does not come before it");
    let (_, msg) = body_err(vec![core(), m(BRICK, 0, 1, FRONT)]);
    assert_eq!(msg, "modules[1]: parent 1 does not come before it");
    let (_, msg) = body_err(vec![]);
    assert_eq!(
        msg,
        "body: the module list is empty, it must start with the core"
    );
}

#[test]
fn a_collision_is_rejected_and_names_the_cell() {
    // front brick (1,0,0) facing +x, its left (1,1,0) facing +y, whose left is (0,1,0): the core's left brick.
    let (e, msg) = body_err(vec![
        core(),
        m(BRICK, 0, 0, FRONT),
        m(BRICK, 0, 1, LEFT),
        m(BRICK, 0, 2, LEFT),
        m(BRICK, 0, 0, LEFT),
    ]);
    assert!(
        matches!(e, ConvertError::Body(BodyError::Collision { .. })),
        "{e:?}"
    );
    assert!(
        msg.contains("(0, 1, 0)") && msg.starts_with("invalid body"),
        "{msg}"
    );
}

#[test]
fn too_many_modules_is_rejected_before_any_work() {
    let mut modules = vec![core()];
    modules.extend((0..61).map(|i| m(BRICK, 0, i, FRONT)));
    let (e, msg) = body_err(modules);
    assert_eq!(
        e,
        ConvertError::Body(BodyError::TooManyModules {
            count: 62,
            max: MAX_MODULES
        })
    );
    assert!(msg.contains("62 modules"), "{msg}");
}

#[test]
fn genes_must_sit_on_joints_and_stay_in_range() {
    assert_eq!(
        genome_err(vec![core(), joint(0, FRONT, None)]),
        "core.front: joint without oscillator genes"
    );
    let mut b = m(BRICK, 0, 0, LEFT);
    b.oscillator = Some(v1::Oscillator::default());
    assert!(genome_err(vec![core(), b]).starts_with("core.left: a brick carries oscillator genes"));
    let (e, _) = body_err(vec![core(), joint(0, FRONT, Some((1.0, 0.0, 1.0)))]);
    assert!(e.to_string().contains("a plain body has no genes"), "{e}");
    for (osc, gene) in [
        ((0.0, 0.5, 0.5), "period = 0"),
        ((f64::NAN, 0.5, 0.5), "period = NaN"),
        ((6.0, 0.5, 0.5), "period = 6"),
        ((1.0, -0.1, 0.5), "phase = -0.1"),
        ((1.0, 1.0, 0.5), "phase = 1 is out of range [0, 1)"),
        ((1.0, 0.5, 1.5), "amplitude = 1.5"),
        ((1.0, 0.5, f64::INFINITY), "amplitude = inf"),
    ] {
        let msg = genome_err(vec![core(), joint(0, BACK, Some(osc))]);
        assert!(
            msg.starts_with("core.back: oscillator ") && msg.contains(gene),
            "{msg}"
        );
    }
}

#[test]
fn modules_may_come_in_any_order_after_their_parents() {
    // Not pre-order (the back brick's child comes last), still one valid body.
    let modules = vec![
        core(),
        m(BRICK, 0, 0, BACK),
        m(BRICK, 90, 0, FRONT),
        m(BRICK, 0, 1, LEFT),
    ];
    let tree = body_from_proto(&v1::Body { modules }, MAX_MODULES).unwrap();
    assert_eq!(tree.size(), 4);
    assert_eq!(
        tree.at(&[robot::Slot::Back, robot::Slot::Left])
            .map(|n| n.kind),
        Some(robot::ModuleKind::Brick)
    );
    assert_eq!(
        tree.child(robot::Slot::Front).map(|n| n.rotation),
        Some(robot::Rotation::R90)
    );
}

fn good_request() -> v1::EvaluateRequest {
    let (_, body) = common::reference_bodies().remove(0);
    evaluate_request(&EvaluateJob {
        individual_id: 1,
        seed: 2,
        genotype: Genotype::Tree(common::with_random_genes(&body, 3)),
        decode: robot::DecodeSettings::default().with_max_modules(MAX_MODULES),
        settings: Settings::default(),
    })
}

fn job_err(edit: impl FnOnce(&mut v1::EvaluateRequest)) -> String {
    let mut req = good_request();
    edit(&mut req);
    job_from_proto(&req).unwrap_err().to_string()
}

#[test]
fn requests_name_missing_and_bad_fields() {
    assert!(job_from_proto(&good_request()).is_ok());
    assert_eq!(job_err(|r| r.genotype = None), "missing genotype");
    assert_eq!(
        job_err(|r| r.genotype.as_mut().unwrap().encoding = None),
        "missing genotype encoding"
    );
    assert_eq!(job_err(|r| r.sim = None), "missing sim settings");
    assert_eq!(job_err(|r| r.decode = None), "missing decode settings");
    let msg = job_err(|r| r.sim.as_mut().unwrap().timestep = 0.0);
    assert!(
        msg.starts_with("settings.timestep = 0 is out of range"),
        "{msg}"
    );
    let msg = job_err(|r| r.sim.as_mut().unwrap().duration = 601.0);
    assert!(
        msg.starts_with("settings.duration = 601 is out of range"),
        "{msg}"
    );
    let msg = job_err(|r| r.sim.as_mut().unwrap().duration = -1.0);
    assert!(
        msg.starts_with("settings.duration = -1 is out of range"),
        "{msg}"
    );
    let msg = job_err(|r| r.sim.as_mut().unwrap().control_rate = 0.0);
    assert!(msg.starts_with("settings.control_rate = 0"), "{msg}");
    let msg = job_err(|r| r.sim.as_mut().unwrap().sample_rate = f64::NAN);
    assert!(msg.starts_with("settings.sample_rate = NaN"), "{msg}");
    let msg = job_err(|r| *r.sim.as_mut().unwrap() = v1::SimSettings::default());
    assert!(
        msg.starts_with("settings.duration = 0"),
        "zero settings are invalid, not defaults: {msg}"
    );
    let msg = job_err(|r| {
        let s = r.sim.as_mut().unwrap();
        // A fine step so that the sample rate itself is allowed: only the trajectory's length is at fault.
        (s.record_trajectory, s.duration, s.timestep, s.sample_rate) = (true, 600.0, 0.001, 100.0);
    });
    assert!(
        msg.starts_with("settings.sample_rate = 100 is not valid"),
        "{msg}"
    );
    assert!(msg.contains("50000 samples"), "{msg}");
    // The same rate without a trajectory only feeds the balance trait: fine.
    let mut req = good_request();
    let s = req.sim.as_mut().unwrap();
    (s.duration, s.timestep, s.sample_rate) = (600.0, 0.001, 100.0);
    assert!(job_from_proto(&req).is_ok());
    let msg = job_err(|r| r.decode.as_mut().unwrap().max_modules = 0);
    assert!(
        msg.starts_with("decode.max_modules = 0 is out of range"),
        "{msg}"
    );
    let msg = job_err(|r| r.decode.as_mut().unwrap().max_modules = u32::MAX);
    assert!(msg.contains("max_modules = 4294967295"), "{msg}");
    // The ant has more than 5 modules: that limit rejects the genotype.
    let msg = job_err(|r| r.decode.as_mut().unwrap().max_modules = 5);
    assert!(msg.contains("more than the limit of 5"), "{msg}");
}

#[test]
fn responses_that_make_no_sense_are_rejected() {
    let ok = |edit: fn(&mut v1::EvaluateResponse)| {
        let mut r = v1::EvaluateResponse {
            status: v1::EvaluationStatus::Ok as i32,
            traits: Some(v1::Traits {
                size: 1,
                extent_x: 1,
                extent_y: 1,
                extent_z: 1,
                ..Default::default()
            }),
            ..Default::default()
        };
        edit(&mut r);
        outcome_from_proto(&r).map_err(|e| e.to_string())
    };
    assert!(ok(|_| {}).is_ok());
    assert_eq!(
        ok(|r| r.traits = None).unwrap_err(),
        "missing traits of an OK evaluation"
    );
    assert_eq!(
        ok(|r| r.status = 0).unwrap_err(),
        "evaluate_response.status: unknown value 0"
    );
    assert_eq!(
        ok(|r| r.status = 99).unwrap_err(),
        "evaluate_response.status: unknown value 99"
    );
    assert!(
        ok(|r| r.traits.as_mut().unwrap().speed = f64::NAN)
            .unwrap_err()
            .starts_with("traits.speed = NaN")
    );
    assert!(
        ok(|r| r.traits.as_mut().unwrap().size = 0)
            .unwrap_err()
            .starts_with("traits.size = 0")
    );
    assert!(
        ok(|r| r.status = v1::EvaluationStatus::Failed as i32)
            .unwrap_err()
            .contains("failure reason")
    );
}
