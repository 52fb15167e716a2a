//! Physical sense of the environments on the reference bodies: friction holds a still robot on a gentle
//! slope and lets it slide down a steep slippery one, a gait covers less ground uphill and more downhill, and
//! rough ground and steps carry a walking robot for a whole evaluation without a part going through them.

use robot::Body;
use robot::brain::{Brain, Oscillator, Phenotype, reference_gait};
use sim::{Environment, Evaluation, Ground, Settings, evaluate};

fn gecko() -> Body {
    let path = format!("{}/../bodies/gecko.json", env!("CARGO_MANIFEST_DIR"));
    let json = std::fs::read_to_string(path).unwrap();
    Body::build(&robot::body::from_json(&json).unwrap()).unwrap()
}

fn walking(body: Body) -> Phenotype {
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(reference_gait(joints)),
    }
}

/// Every joint held at its centre.
fn still(body: Body) -> Phenotype {
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(vec![
            Oscillator {
                period: 1.0,
                phase: 0.0,
                amplitude: 0.0,
            };
            joints
        ]),
    }
}

fn run(robot: &Phenotype, environment: Environment, duration: f64) -> Evaluation {
    let settings = Settings {
        duration,
        sample_rate: 20.0,
        record_trajectory: true,
        environment,
        ..Settings::default()
    };
    evaluate(robot, &settings).unwrap_or_else(|e| panic!("{environment:?}: {e}"))
}

fn slope(angle: f64, direction: f64, friction: f64) -> Environment {
    Environment {
        ground: Ground::Slope { angle, direction },
        friction,
    }
}

/// The core's travel from the first sample to the last (x, y).
fn travel(e: &Evaluation) -> [f64; 2] {
    let (a, b) = (e.trajectory.first().unwrap(), e.trajectory.last().unwrap());
    [b.position[0] - a.position[0], b.position[1] - a.position[1]]
}

#[test]
fn a_still_robot_stays_on_a_gentle_slope_and_slides_down_a_steep_slippery_one() {
    let held = run(&still(gecko()), slope(10.0, 0.0, 1.0), 10.0);
    let [dx, dy] = travel(&held);
    assert!(
        dx.hypot(dy) < 0.01,
        "moved {dx}, {dy} m on 10° at friction 1"
    );
    // Down a 30° slope at friction 0.1 gravity wins: about 4 m/s² along the slope, away from +x.
    let slid = run(&still(gecko()), slope(30.0, 0.0, 0.1), 1.0);
    let [dx, dy] = travel(&slid);
    assert!(
        dx < -0.5 && dy.abs() < 0.2 * dx.abs(),
        "moved {dx}, {dy} m on 30° at friction 0.1"
    );
}

#[test]
fn the_gaits_travel_is_shorter_uphill_and_longer_downhill() {
    let robot = walking(gecko());
    let flat = travel(&run(&robot, Environment::default(), 10.0));
    let along = |t: [f64; 2]| (t[0] * flat[0] + t[1] * flat[1]) / flat[0].hypot(flat[1]);
    let heading = flat[1].atan2(flat[0]).to_degrees();
    let on_flat = along(flat);
    assert!(on_flat > 0.2, "the gecko walks {on_flat} m on flat ground");
    let up = along(travel(&run(&robot, slope(10.0, heading, 1.0), 10.0)));
    let down = along(travel(&run(
        &robot,
        slope(10.0, heading + 180.0, 1.0),
        10.0,
    )));
    assert!(
        up < on_flat && on_flat < down,
        "up {up}, flat {on_flat}, down {down} m"
    );
}

#[test]
fn rough_ground_and_steps_carry_a_walking_robot_for_a_whole_evaluation() {
    let robot = walking(gecko());
    let amplitude = 0.03;
    let rough = Environment {
        ground: Ground::Rough {
            amplitude,
            wavelength: 0.5,
            seed: 7,
        },
        ..Environment::default()
    };
    // The run's own check fails an evaluation whose part sinks 5 cm below the ground under it.
    let e = run(&robot, rough, 30.0);
    for p in &e.trajectory {
        assert!(
            p.position[2] > -amplitude && p.position[2] < amplitude + 0.3,
            "the core at {:?} at {} s",
            p.position,
            p.t
        );
    }
    assert!(e.traits.speed > 0.0);
    let again = run(&robot, rough, 30.0);
    assert_eq!(e.traits.speed.to_bits(), again.traits.speed.to_bits());
    let other_seed = Environment {
        ground: Ground::Rough {
            amplitude,
            wavelength: 0.5,
            seed: 8,
        },
        ..Environment::default()
    };
    assert_ne!(run(&robot, other_seed, 30.0).traits.speed, e.traits.speed);
    let steps = Environment {
        ground: Ground::Steps {
            height: 0.02,
            depth: 0.3,
        },
        ..Environment::default()
    };
    let e = run(&robot, steps, 30.0);
    assert!(e.trajectory.iter().all(|p| p.position[2] > 0.0));
}
