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
    let gait = |name: &str| GAITS.iter().find(|g| g.name == name).expect("known gait");
    for body in REFERENCE_BODIES {
        let speed = |g: &str| {
            evaluate_with(&with_gait(body, gait(g)), &settings, &physics)
                .map_or(f64::NAN, |e| e.traits.speed)
        };
        let (drift, wave) = (speed("in-phase"), speed("wave"));
        println!(
            "  {body:7} in phase {drift:.4} cm/s, wave {wave:.4} cm/s, ratio {:.3}",
            drift / wave
        );
    }
}
