//! Recording an evaluation for replays: it changes nothing, starts at the start pose and follows the run.

use robot::Body;
use robot::brain::{Brain, Phenotype, reference_gait};
use sim::{Layout, Settings, SimFailure, evaluate, record};

fn reference(name: &str) -> Phenotype {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let tree = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let body = Body::build(&tree).unwrap();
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

#[test]
fn recording_leaves_the_evaluation_bit_identical() {
    for name in ["spider", "gecko", "snake"] {
        let robot = reference(name);
        let s = settings(3.0);
        let plain = evaluate(&robot, &s).unwrap();
        let recorded = record(&robot, &s, 15.0);
        let replayed = recorded.outcome.unwrap();
        // Every float of the traits and of the core's sampled trajectory, bit for bit.
        assert_eq!(
            replayed.traits.speed.to_bits(),
            plain.traits.speed.to_bits(),
            "{name}"
        );
        assert_eq!(
            replayed.traits.balance.to_bits(),
            plain.traits.balance.to_bits(),
            "{name}"
        );
        assert_eq!(replayed, plain, "{name}");
        assert!(
            plain.traits.speed > 0.0,
            "{name} must move for the test to mean anything"
        );
    }
}

#[test]
fn frames_start_at_the_start_pose_and_follow_the_core() {
    let robot = reference("spider");
    let s = settings(2.0);
    let recorded = record(&robot, &s, 15.0);
    let e = recorded.outcome.unwrap();
    let rec = recorded.recording;
    assert_eq!(rec.layout, Layout::of(&robot.body));
    assert_eq!(rec.layout.parts.len(), 1 + robot.body.joint_count());
    // 0, 1/15, ..., 2 s: both ends included.
    assert_eq!(rec.frames.len(), 31);
    assert_eq!(rec.frames[0].t, 0.0);
    assert!((rec.frames[30].t - 2.0).abs() < 1e-9);
    for (k, f) in rec.frames.iter().enumerate() {
        assert!(
            (f.t - k as f64 / 15.0).abs() <= s.timestep,
            "frame {k} at {}",
            f.t
        );
        assert_eq!(f.parts.len(), rec.layout.parts.len());
    }
    // The first frame is the layout's start pose (the engine keeps positions in f32).
    for (pose, rest) in rec.frames[0].parts.iter().zip(rec.layout.rest()) {
        for k in 0..3 {
            assert!((pose.position[k] - rest.position[k]).abs() < 1e-7);
        }
        assert_eq!(pose.rotation, [0.0, 0.0, 0.0, 1.0]);
    }
    // The core (part 0) is where the trajectory says, at the start and at the end.
    let (first, last) = (e.trajectory.first().unwrap(), e.trajectory.last().unwrap());
    assert_eq!(rec.frames[0].parts[0].position, first.position);
    assert_eq!(rec.frames[30].parts[0].position, last.position);
    // Parts turn relative to each other: the legs swing (the cosine of half the angle between the core's
    // and the first leg's rotations changes).
    let gap = |f: &sim::RecordedFrame| {
        let (a, b) = (f.parts[0].rotation, f.parts[1].rotation);
        (0..4).map(|k| a[k] * b[k]).sum::<f64>().abs()
    };
    let spread: Vec<f64> = rec.frames.iter().map(gap).collect();
    let (lo, hi) = spread
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
    assert!(hi - lo > 1e-3, "a hinge must bend: {lo} .. {hi}");
}

#[test]
fn a_run_that_cannot_start_or_a_bad_rate_records_nothing_and_says_why() {
    let mut robot = reference("spider");
    let s = settings(1.0);
    for fps in [0.0, -1.0, f64::NAN, 1000.0] {
        let r = record(&robot, &s, fps);
        assert!(r.recording.frames.is_empty());
        match r.outcome {
            Err(SimFailure::InvalidSettings(e)) => assert_eq!(e.name, "frames_per_second"),
            other => panic!("fps {fps}: {other:?}"),
        }
    }
    robot.brain = Brain::Oscillators(reference_gait(1));
    let r = record(&robot, &s, 15.0);
    assert!(matches!(r.outcome, Err(SimFailure::BrainMismatch { .. })));
    assert!(r.recording.frames.is_empty());
    assert_eq!(r.recording.layout, Layout::of(&robot.body));
}
