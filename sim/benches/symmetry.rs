//! Symmetric drift: a body with four-fold symmetry under a symmetric gait cannot translate in exact
//! mechanics, so any speed it shows is the engine's bias. Prints each reference body's speed under the
//! in-phase gait beside its travelling wave, and the core's final displacement.
//!
//! `cargo bench -p sim --bench symmetry [-- --hz 120 --iters 4 --pgs 2 ...]` (engine options as in the
//! other benches).

mod common;

use common::{GAITS, Options, REFERENCE_BODIES, describe, with_gait};
use sim::evaluate_with;

fn main() {
    let options = Options::from_env();
    let (settings, physics) = (options.settings(), options.physics());
    println!(
        "symmetry: {} at 1/{:.0} s",
        describe(&physics),
        1.0 / settings.timestep
    );
    let settings = sim::Settings {
        record_trajectory: true,
        ..settings
    };
    let gait = |name: &str| GAITS.iter().find(|g| g.name == name).expect("known gait");
    for body in REFERENCE_BODIES {
        let run = |g: &str| evaluate_with(&with_gait(body, gait(g)), &settings, &physics).ok();
        let speed =
            |run: &Option<sim::Evaluation>| run.as_ref().map_or(f64::NAN, |e| e.traits.speed);
        let (in_phase, wave) = (run("in-phase"), run("wave"));
        let (drift, wave) = (speed(&in_phase), speed(&wave));
        // Where the in-phase run ended and how far it turned, so a bias shows its direction.
        let (moved, turned) = match in_phase.as_ref().map(|e| e.trajectory.as_slice()) {
            Some(poses @ [a, .., b]) => (
                [b.position[0] - a.position[0], b.position[1] - a.position[1]],
                total_turn(poses).to_degrees(),
            ),
            _ => ([f64::NAN; 2], f64::NAN),
        };
        println!(
            "  {body:7} in phase {drift:.4} cm/s, wave {wave:.4} cm/s, ratio {:.3}; in phase moved ({:+.2}, {:+.2}) mm, turned {turned:+.1} deg",
            drift / wave,
            moved[0] * 1e3,
            moved[1] * 1e3,
        );
    }
}

/// The core's yaw change over the run (rad), unwrapped sample by sample, so whole turns count.
fn total_turn(poses: &[sim::Pose]) -> f64 {
    use std::f64::consts::{PI, TAU};
    poses
        .windows(2)
        .map(|w| (w[1].rpy[2] - w[0].rpy[2] + PI).rem_euclid(TAU) - PI)
        .sum()
}
