//! One run of a robot world: control ticks, servo updates, physics steps, pose samples and failure checks.

use crate::controller::Controller;
use crate::measure::{self, Balance};
use crate::servo;
use crate::world::World;
use crate::{Pose, Settings, SimFailure, geometry};

/// What a finished run measured.
#[derive(Debug, Clone)]
pub struct Run {
    /// The core at t = 0.
    pub first: Pose,
    /// The core at the end.
    pub last: Pose,
    /// Balance over the pose samples.
    pub balance: Balance,
    /// The pose samples, when the settings ask for them.
    pub trajectory: Vec<Pose>,
}

/// The whole physics steps of a run with `settings`, at least one.
pub(crate) fn step_count(settings: &Settings) -> u64 {
    // Validated settings bound duration / dt by 600 / 1e-4, so this fits easily.
    ((settings.duration / settings.timestep).round() as u64).max(1)
}

/// Whether event `k` of a series at `rate` per second (control ticks, pose samples) is due at step time `t`
/// of a run stepped by `dt`: with a tolerance far below a step, so that float noise cannot skip one.
pub(crate) fn is_due(k: u64, rate: f64, t: f64, dt: f64) -> bool {
    k as f64 / rate <= t + 1e-6 * dt
}

/// Simulates `world` under `controller` for the settings' duration (whole physics steps).
///
/// The controller sets targets at the control rate (held in between); every physics step, each servo
/// sets its motor from its target and the hinge's current angle; poses are sampled at the sample
/// rate, both ends included. Every step is checked, so a broken run stops at once with its reason.
///
/// `observe` is shown the world at the start of every step and at the end (with the simulated time); it
/// can only read it, so a run is the same whoever watches it.
pub fn run(
    world: &mut World,
    controller: &mut Controller,
    settings: &Settings,
    stop: &dyn Fn() -> bool,
    observe: &mut dyn FnMut(f64, &World),
) -> Result<Run, SimFailure> {
    let dt = settings.timestep;
    let steps = step_count(settings);
    let due = |k: u64, rate: f64, t: f64| is_due(k, rate, t, dt);

    let first = measure::core_pose(world, 0.0);
    let mut targets = vec![0.0; world.hinges.len()];
    let mut balance = Balance::default();
    let mut trajectory = Vec::new();
    let (mut next_sample, mut next_tick) = (0u64, 0u64);
    for step in 0..steps {
        let t = step as f64 * dt;
        if stop() {
            return Err(SimFailure::Stopped { t });
        }
        observe(t, world);
        while due(next_sample, settings.sample_rate, t) {
            let pose = measure::core_pose(world, t);
            balance.add(&pose);
            if settings.record_trajectory {
                trajectory.push(pose);
            }
            next_sample += 1;
        }
        while due(next_tick, settings.control_rate, t) {
            controller.targets(next_tick as f64 / settings.control_rate, &mut targets);
            controller.advance();
            next_tick += 1;
        }
        for (i, &target) in targets.iter().enumerate() {
            let hinge = world.hinges[i];
            let drive = servo::drive_limited(
                target * geometry::JOINT_RANGE,
                servo::angle(world, hinge),
                settings.servo_speed_limit,
            );
            servo::set_drive(world, hinge, drive);
        }
        world.physics.step();
        measure::check(world, t + dt)?;
    }
    let end = steps as f64 * dt;
    let last = measure::core_pose(world, end);
    observe(end, world);
    while due(next_sample, settings.sample_rate, end) {
        balance.add(&last);
        if settings.record_trajectory {
            trajectory.push(last);
        }
        next_sample += 1;
    }
    Ok(Run {
        first,
        last,
        balance,
        trajectory,
    })
}
