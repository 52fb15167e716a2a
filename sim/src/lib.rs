//! Physics evaluation of a robot phenotype in rapier3d: world building, servos, controllers, behavioural traits.
//!
//! `sim` knows nothing of gRPC or SQL. [`evaluate`] is the whole public contract: a phenotype and settings in,
//! traits (or the reason the run failed) out, bit-identical for the same inputs and binary. [`export`] writes the
//! same robot as models other simulators load (MJCF, URDF) with its gait.

pub mod config;
mod controller;
mod episode;
pub mod export;
pub mod geometry;
mod ground;
pub mod layout;
mod measure;
mod physics;
mod record;
pub mod servo;
mod world;

pub use config::{ConfigError, EvaluationConfig};
pub use ground::{HALF_EXTENT, Surface, Terrace, Terrain};
pub use layout::{Layout, PartPose, PlacedBox, PlacedHinge, Side};
pub use physics::{JointModel, Physics};
pub use record::{Recorded, RecordedFrame, Recording, record};
// The vocabulary of an evaluation, re-exported so that users of the engine need one crate.
pub use evaluation::{
    CpgOutput, Environment, EnvironmentFitness, Evaluation, FitnessTrait, GROUND_FRICTION, Ground,
    NamedEnvironment, Pose, Settings, SettingsError, SimFailure, TRAITS, TraitDescriptor, Traits,
    environments, schema,
};
pub use world::World;

use controller::{BrainError, Controller};
use robot::{Morphology, Phenotype};
use std::panic::AssertUnwindSafe;

/// How far the simulator's results are reproducible.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Determinism {
    /// Bit-identical for the same binary and CPU architecture.
    SameBinary,
    /// Bit-identical across platforms (rapier's enhanced-determinism feature).
    CrossPlatform,
}

impl Determinism {
    /// One line for logs and people.
    pub fn describe(self) -> &'static str {
        match self {
            Determinism::SameBinary => {
                "binary: bit-identical for the same binary and CPU architecture"
            }
            Determinism::CrossPlatform => {
                "enhanced: bit-identical across platforms (rapier enhanced-determinism)"
            }
        }
    }
}

/// Which determinism this build of the simulator offers, for the worker's Info call.
pub const DETERMINISM: Determinism = if cfg!(feature = "enhanced-determinism") {
    Determinism::CrossPlatform
} else {
    Determinism::SameBinary
};

/// This build's engine identity: the crate version, a hash of every source that decides a simulation's result
/// (the decoder, this crate, the patched rapier, the lock file's dependency versions, the compiler) and the
/// target, or `cross-platform` under [`Determinism::CrossPlatform`]. Builds with equal identities return
/// bit-identical results; the master refuses workers of another one.
pub const ENGINE: &str = env!("HEREDITY_ENGINE");

// A brain that cannot drive the body is the failure an evaluation reports.
impl From<BrainError> for SimFailure {
    fn from(e: BrainError) -> Self {
        match e {
            BrainError::Mismatch { brain, body } => SimFailure::BrainMismatch { brain, body },
            BrainError::Invalid(reason) => SimFailure::InvalidBrain { reason },
        }
    }
}

/// Simulates `phenotype` in `settings.environment` for `settings.duration` and measures its traits.
pub fn evaluate(phenotype: &Phenotype, settings: &Settings) -> Result<Evaluation, SimFailure> {
    evaluate_with(phenotype, settings, &Physics::default())
}

/// [`evaluate`] that checks `stop` between physics steps and ends with [`SimFailure::Stopped`] once it
/// returns true, so that a server can drop work nobody waits for any more. The result of a run that is not
/// stopped is bit-identical to [`evaluate`]'s.
pub fn evaluate_until(
    phenotype: &Phenotype,
    settings: &Settings,
    stop: &dyn Fn() -> bool,
) -> Result<Evaluation, SimFailure> {
    evaluate_inner(
        phenotype,
        settings,
        &Physics::default(),
        stop,
        &mut |_, _| {},
    )
}

/// [`evaluate`] with other engine parameters than the build's defaults: for the fidelity and speed studies.
pub fn evaluate_with(
    phenotype: &Phenotype,
    settings: &Settings,
    physics: &Physics,
) -> Result<Evaluation, SimFailure> {
    evaluate_inner(phenotype, settings, physics, &|| false, &mut |_, _| {})
}

/// [`evaluate_with`] that shows `observe` the world at the start of every physics step and at the end (with
/// the simulated time): for diagnostics of the physics, such as `benches/step_sensitivity.rs`'s contact
/// checks. The observer can only read the world, so the result is bit-identical to [`evaluate_with`]'s.
pub fn evaluate_observed(
    phenotype: &Phenotype,
    settings: &Settings,
    physics: &Physics,
    observe: &mut dyn FnMut(f64, &world::World),
) -> Result<Evaluation, SimFailure> {
    evaluate_inner(phenotype, settings, physics, &|| false, observe)
}

fn evaluate_inner(
    phenotype: &Phenotype,
    settings: &Settings,
    physics: &Physics,
    stop: &dyn Fn() -> bool,
    observe: &mut dyn FnMut(f64, &world::World),
) -> Result<Evaluation, SimFailure> {
    settings.validate()?;
    physics.validate()?;
    let body = &phenotype.body;
    let joints = body.joint_count();
    let mut controller = Controller::for_run(&phenotype.brain, joints, settings)?;
    let mut world = world::build_in(body, settings.timestep, physics, &settings.environment)
        .map_err(|e| SimFailure::InvalidBody { reason: e.0 })?;

    let run = guarded_run(&mut world, &mut controller, settings, stop, observe)?;
    let dx = run.last.position[0] - run.first.position[0];
    let dy = run.last.position[1] - run.first.position[1];
    Ok(Evaluation {
        traits: Traits {
            morphology: Morphology::of(body),
            speed: 100.0 * dx.hypot(dy) / run.last.t,
            balance: run.balance.value(),
        },
        trajectory: run.trajectory,
    })
}

/// [`episode::run`], with a panic inside rapier turned into [`SimFailure::Engine`].
///
/// A state that goes non-finite is found by the checks after every step ([`measure::check`]) and reported
/// as [`SimFailure::NonFinite`]; vendor/rapier3d patch 11 lets a multibody whose coordinates went NaN inside
/// a step finish it instead of panicking on them. Should rapier still panic on some broken state, the run is
/// a failed evaluation, never a crashed caller. The world is not used again after a panic.
fn guarded_run(
    world: &mut world::World,
    controller: &mut Controller,
    settings: &Settings,
    stop: &dyn Fn() -> bool,
    observe: &mut dyn FnMut(f64, &world::World),
) -> Result<episode::Run, SimFailure> {
    match std::panic::catch_unwind(AssertUnwindSafe(|| {
        episode::run(world, controller, settings, stop, observe)
    })) {
        Ok(run) => run,
        Err(panic) => Err(SimFailure::Engine {
            reason: panic_message(&*panic),
        }),
    }
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::math::Vec3;
    use robot::brain::reference_gait;

    #[test]
    fn a_broken_multibody_is_a_failure_not_a_panic() {
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
                "children":{"front":{"module":"brick","rotation":0}}}}}"#,
        )
        .unwrap();
        let body = robot::Body::build(&tree).unwrap();
        let settings = Settings::default();
        let mut world = world::build(&body, settings.timestep, &Physics::default()).unwrap();
        let core = world.core;
        world.physics.bodies[core].set_linvel(Vec3::new(f32::INFINITY, 0.0, 0.0), true);
        let brain = robot::Brain::Oscillators(reference_gait(1));
        let mut controller = Controller::new(&brain, 1, 0.125, CpgOutput::Clamp).unwrap();
        let err = guarded_run(
            &mut world,
            &mut controller,
            &settings,
            &|| false,
            &mut |_, _| {},
        )
        .unwrap_err();
        assert!(
            matches!(
                err,
                SimFailure::Engine { .. } | SimFailure::NonFinite { .. }
            ),
            "{err}"
        );
    }
}
