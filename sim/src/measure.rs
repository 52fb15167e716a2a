//! What is measured during a run: core pose samples, balance, and the checks that end a broken run.

use crate::world::World;
use crate::{Pose, SimFailure};
use rapier3d::math::Rotation;

/// A part whose centre of mass is this far below the ground under it (m) went through it: more than the largest
/// half-size of any module (the core's 0.0445), while contacts never let a part sink more than millimetres.
pub const FELL_THROUGH_Z: f64 = -0.05;

/// A part faster than this (m/s) has run away: twenty times the fastest a limb tip can swing (the servo
/// speed limit times a 0.1 m limb), or a drop from 5 m. Well below rapier's own speed clamp.
pub const RUNAWAY_SPEED: f64 = 10.0;

/// Roll, pitch, yaw (rad) of a rotation, z-y-x (yaw about z, then pitch about y, then roll about x).
pub fn roll_pitch_yaw(q: Rotation) -> [f64; 3] {
    let (x, y, z, w) = (
        f64::from(q.x),
        f64::from(q.y),
        f64::from(q.z),
        f64::from(q.w),
    );
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

/// The core's pose now.
pub fn core_pose(world: &World, t: f64) -> Pose {
    let core = &world.physics.bodies[world.core];
    let p = core.translation();
    Pose {
        t,
        position: [f64::from(p.x), f64::from(p.y), f64::from(p.z)],
        rpy: roll_pitch_yaw(*core.rotation()),
    }
}

/// Running sum for balance: 1 - sum(|roll| + |pitch|) / (180 * 2 * N), angles in degrees in [0, 180].
#[derive(Debug, Clone, Default)]
pub struct Balance {
    tilt_degrees: f64,
    samples: usize,
}

impl Balance {
    /// Adds one pose sample.
    pub fn add(&mut self, pose: &Pose) {
        let [roll, pitch, _] = pose.rpy;
        // |angle| of an angle in [-180, 180] is already folded into [0, 180].
        self.tilt_degrees += roll.abs().to_degrees() + pitch.abs().to_degrees();
        self.samples += 1;
    }

    /// The balance over the samples so far (1 for a run without samples).
    pub fn value(&self) -> f64 {
        if self.samples == 0 {
            return 1.0;
        }
        1.0 - self.tilt_degrees / (180.0 * 2.0 * self.samples as f64)
    }
}

/// Checks the state after a step: non-finite numbers, parts through the ground, runaway speeds.
pub fn check(world: &World, t: f64) -> Result<(), SimFailure> {
    // rapier quarantines (disables) a body whose state went non-finite and restores its last pose, so
    // its report is the only reliable sign of it.
    if !world.physics.quarantine().is_empty() {
        return Err(SimFailure::NonFinite { t });
    }
    let mut lowest = f64::INFINITY;
    let mut fastest: f64 = 0.0;
    for &h in &world.parts {
        let b = &world.physics.bodies[h];
        let com = b.center_of_mass();
        let v = b.linvel();
        if !(com.is_finite() && v.is_finite() && b.angvel().is_finite() && b.rotation().is_finite())
        {
            return Err(SimFailure::NonFinite { t });
        }
        let below = f64::from(com.z) - world.terrain.height_at(f64::from(com.x), f64::from(com.y));
        lowest = lowest.min(below);
        fastest = fastest.max(f64::from(v.length()));
    }
    if lowest < FELL_THROUGH_Z {
        return Err(SimFailure::FellThrough { t, z: lowest });
    }
    if fastest > RUNAWAY_SPEED {
        return Err(SimFailure::Runaway { t, speed: fastest });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Physics;
    use crate::world;
    use rapier3d::math::Vec3;

    fn arm() -> World {
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
                "children":{"front":{"module":"brick","rotation":0}}}}}"#,
        )
        .unwrap();
        world::build(
            &robot::Body::build(&tree).unwrap(),
            1.0 / 60.0,
            &Physics::default(),
        )
        .unwrap()
    }

    #[test]
    fn a_sound_world_passes_and_broken_ones_are_named() {
        let w = arm();
        assert_eq!(check(&w, 0.0), Ok(()));

        let mut sunk = arm();
        let brick = sunk.parts[1];
        sunk.physics.bodies[brick].set_translation(Vec3::new(0.1, 0.0, -0.2), false);
        assert!(
            matches!(check(&sunk, 1.0), Err(SimFailure::FellThrough { t: 1.0, z }) if z < -0.15)
        );

        let mut fast = arm();
        fast.physics.bodies[fast.core].set_linvel(Vec3::new(0.0, 30.0, 0.0), false);
        assert!(
            matches!(check(&fast, 2.0), Err(SimFailure::Runaway { t: 2.0, speed }) if (speed - 30.0).abs() < 1e-3)
        );

        let mut nan = arm();
        nan.physics.bodies[nan.core].set_angvel(Vec3::new(f32::NAN, 0.0, 0.0), false);
        assert_eq!(check(&nan, 3.0), Err(SimFailure::NonFinite { t: 3.0 }));
    }

    #[test]
    fn rapier_quarantine_is_reported_as_non_finite() {
        // rapier quarantines plain rigid bodies (a multibody root panics instead, see `evaluate_with`).
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0}}}"#,
        )
        .unwrap();
        let physics = Physics {
            joints: crate::physics::JointModel::Impulse,
            ..Physics::default()
        };
        let mut w =
            world::build(&robot::Body::build(&tree).unwrap(), 1.0 / 60.0, &physics).unwrap();
        w.physics.bodies[w.core].set_linvel(Vec3::new(f32::INFINITY, 0.0, 0.0), true);
        w.physics.step();
        assert_eq!(
            check(&w, 1.0 / 60.0),
            Err(SimFailure::NonFinite { t: 1.0 / 60.0 })
        );
    }

    #[test]
    fn rpy_of_simple_rotations() {
        let r = roll_pitch_yaw(Rotation::from_axis_angle(Vec3::X, 0.3));
        assert!((r[0] - 0.3).abs() < 1e-6 && r[1].abs() < 1e-6 && r[2].abs() < 1e-6);
        let p = roll_pitch_yaw(Rotation::from_axis_angle(Vec3::Y, -0.4));
        assert!((p[1] + 0.4).abs() < 1e-6 && p[0].abs() < 1e-6);
        let y = roll_pitch_yaw(Rotation::from_axis_angle(Vec3::Z, 2.0));
        assert!((y[2] - 2.0).abs() < 1e-6 && y[0].abs() < 1e-6 && y[1].abs() < 1e-6);
        // Upside down: roll of 180 degrees, the worst tilt.
        let flip = roll_pitch_yaw(Rotation::from_axis_angle(Vec3::X, std::f32::consts::PI));
        assert!((flip[0].abs() - std::f64::consts::PI).abs() < 1e-6);
    }

    #[test]
    fn balance_follows_the_design_formula() {
        let pose = |roll: f64, pitch: f64| Pose {
            t: 0.0,
            position: [0.0; 3],
            rpy: [roll.to_radians(), pitch.to_radians(), 1.0],
        };
        let mut b = Balance::default();
        b.add(&pose(0.0, 0.0));
        assert_eq!(b.value(), 1.0);
        b.add(&pose(-90.0, 45.0));
        // 1 - (0 + 135) / (360 * 2).
        assert!((b.value() - (1.0 - 135.0 / 720.0)).abs() < 1e-12);
        let mut upside_down = Balance::default();
        upside_down.add(&pose(180.0, 0.0));
        assert!((upside_down.value() - 0.5).abs() < 1e-12);
    }
}
