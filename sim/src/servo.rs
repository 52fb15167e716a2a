//! The servo of a joint: position control toward the controller's target within torque and speed limits.
//!
//! A hobby servo is a DC motor behind a gearbox, driven by a proportional controller on the angle error:
//! the drive saturates outside a narrow band around the target ([`PROPORTIONAL_BAND`]), and the motor's
//! torque falls linearly from its stall torque at rest to zero at its no-load speed (the DC motor's
//! torque-speed line, from its back-EMF). So the servo asks for the speed `GAIN * error`, saturated at
//! [`SPEED_LIMIT`], and its torque is `DAMPING * (asked speed - joint speed)`, at most [`TORQUE_LIMIT`],
//! with its rotor inertia ([`ARMATURE`]) geared onto the hinge.
//!
//! rapier solves that torque implicitly: inside the band as a spring (stiffness `DAMPING * GAIN`) and damper
//! toward the target, outside it as a damper toward the saturated speed. Both are exact for any step, so
//! the servo's own dynamics (a 15-ms motor time constant, a 9-Hz closed loop) need no small step to
//! converge; they are slow enough that a step of a few milliseconds resolves them.

use crate::world::{Hinge, World};
use rapier3d::math::Real;
use rapier3d::prelude::*;

/// Stall torque (N m): 1.8 kg cm.
pub const TORQUE_LIMIT: f64 = 0.177;
/// No-load speed (rad/s).
pub const SPEED_LIMIT: f64 = evaluation::SERVO_SPEED_LIMIT;
/// Angle error below which the servo's drive falls proportionally (rad), about 6 degrees.
pub const PROPORTIONAL_BAND: f64 = 0.1;
/// Gain from angle error to asked speed (1/s).
pub const GAIN: f64 = SPEED_LIMIT / PROPORTIONAL_BAND;
/// Rotor inertia seen at the output shaft (kg m^2): a micro servo's rotor (about 1e-8 kg m^2) through its
/// gearbox (about 1:200, no-load motor speed over output speed). With [`DAMPING`] it sets the motor's
/// mechanical time constant (15 ms) and, like a real gearbox, softens the blows a limb deals and takes.
/// Only multibody hinges model it (rapier's armature).
pub const ARMATURE: f64 = 5e-4;
/// Slope of the motor's torque-speed line (N m s/rad): stall torque over no-load speed, so that a fully
/// driven motor gives its stall torque at rest and none at its no-load speed.
pub const DAMPING: f64 = TORQUE_LIMIT / SPEED_LIMIT;

/// What a servo asks its motor for in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Drive {
    /// Inside the band: toward this angle (rad), with a drive proportional to the error.
    Hold(f64),
    /// Outside the band: at this speed (rad/s), the saturated drive.
    Slew(f64),
}

/// What a servo at `angle` asks for to reach `target` (both rad), at most the motor's no-load speed.
#[cfg(test)]
pub(crate) fn drive_for(target: f64, angle: f64) -> Drive {
    drive_limited(target, angle, SPEED_LIMIT)
}

/// What a servo at `angle` asks for to reach `target` (both rad): the speed `GAIN * error`, saturated at
/// `limit` (rad/s). A lower limit than [`SPEED_LIMIT`] narrows the proportional band to `limit / GAIN`
/// and leaves the motor itself (gain, torque-speed line) unchanged, as the original code's clamp on its
/// PID command did.
pub(crate) fn drive_limited(target: f64, angle: f64, limit: f64) -> Drive {
    let error = target - angle;
    // At the motor's own limit, exactly the band's comparison, so that the default changes no bit.
    let band = if limit == SPEED_LIMIT {
        PROPORTIONAL_BAND
    } else {
        limit / GAIN
    };
    if error.abs() <= band {
        Drive::Hold(target)
    } else {
        Drive::Slew(limit.copysign(error))
    }
}

/// The angle of a hinge (rad): the child's rotation about the joint's left vector, right-hand rule.
pub(crate) fn angle(world: &World, hinge: Hinge) -> f64 {
    match hinge {
        Hinge::Impulse(h) => {
            let Some(joint) = world.physics.impulse_joints.get(h) else {
                return 0.0;
            };
            let bodies = &world.physics.bodies;
            let (Some(b1), Some(b2)) = (bodies.get(joint.body1()), bodies.get(joint.body2()))
            else {
                return 0.0;
            };
            let f1 = *b1.rotation() * joint.data.local_frame1.rotation;
            let f2 = *b2.rotation() * joint.data.local_frame2.rotation;
            let rel = f1.inverse() * f2;
            // The same reading as rapier's RevoluteJoint::angle, in [-pi, pi].
            let half = f64::from(rel.x.clamp(-1.0, 1.0)).asin();
            if f1.dot(f2) < 0.0 {
                -2.0 * half
            } else {
                2.0 * half
            }
        }
        Hinge::Multibody(h) => world
            .physics
            .multibody_joints
            .get(h)
            .and_then(|(mb, link)| mb.link(link))
            .map_or(0.0, |l| f64::from(l.joint.coords()[3])),
    }
}

/// Sets the hinge's motor for one step of `drive`, with the world's motor damping.
pub(crate) fn set_drive(world: &mut World, hinge: Hinge, drive: Drive) {
    let damping = world.motor_damping;
    // Torque = stiffness * (position - angle) + damping * (velocity - speed), solved implicitly by rapier.
    let (position, velocity, stiffness) = match drive {
        Drive::Hold(target) => (target, 0.0, damping * GAIN),
        Drive::Slew(speed) => (0.0, speed, 0.0),
    };
    let set = |data: &mut GenericJoint| {
        data.set_motor(
            JointAxis::AngX,
            position as Real,
            velocity as Real,
            stiffness as Real,
            damping as Real,
        );
    };
    match hinge {
        Hinge::Impulse(h) => {
            if let Some(joint) = world.physics.impulse_joints.get_mut(h, false) {
                set(&mut joint.data);
            }
        }
        Hinge::Multibody(h) => {
            if let Some((mb, link)) = world.physics.multibody_joints.get_mut(h)
                && let Some(l) = mb.link_mut(link)
            {
                set(&mut l.joint.data);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::Physics;
    use crate::world;
    use rapier3d::math::Vec3;
    use robot::Body;

    /// A core held fixed 0.2 m above the ground with an arm (joint + brick) on its front, so that the arm
    /// swings freely under gravity: the world and its hinge.
    fn arm(rotation: u32, dt: f64) -> World {
        let tree = robot::body::from_json(&format!(
            r#"{{"module":"core","children":{{"front":{{"module":"joint","rotation":{rotation},
                "children":{{"front":{{"module":"brick","rotation":0}}}}}}}}}}"#
        ))
        .unwrap();
        let mut w = world::build(&Body::build(&tree).unwrap(), dt, &Physics::default()).unwrap();
        for &part in &w.parts {
            let b = &mut w.physics.bodies[part];
            b.set_translation(b.translation() + Vec3::Z * 0.2, true);
        }
        w.physics.bodies[w.core].set_body_type(RigidBodyType::Fixed, true);
        w
    }

    /// Drives the arm's hinge toward `target` for `seconds`; the angle after each step.
    fn swing(w: &mut World, target: f64, seconds: f64, dt: f64) -> Vec<f64> {
        let hinge = w.hinges[0];
        (0..(seconds / dt).round() as usize)
            .map(|_| {
                let a = angle(w, hinge);
                set_drive(w, hinge, drive_for(target, a));
                w.physics.step();
                angle(w, hinge)
            })
            .collect()
    }

    #[test]
    fn a_joint_follows_its_target_within_the_speed_limit() {
        let dt = 1.0 / 240.0;
        // Rotation 0 lifts and lowers the brick against gravity, rotation 90 swings it sideways.
        for (rotation, target) in [(0, -0.6), (0, 0.3), (90, 0.7), (90, -0.2)] {
            let mut w = arm(rotation, dt);
            let angles = swing(&mut w, target, 0.6, dt);
            let last = *angles.last().unwrap();
            assert!(
                (last - target).abs() < 0.005,
                "rotation {rotation}: {last} vs {target}"
            );
            // The torque-speed line caps the speed at the no-load speed, plus what gravity adds when it
            // pulls the brick along (its torque over the line's slope, a few per cent here).
            let fastest = angles
                .windows(2)
                .map(|a| ((a[1] - a[0]) / dt).abs())
                .fold(0.0, f64::max);
            assert!(
                fastest <= SPEED_LIMIT * 1.05,
                "rotation {rotation}: {fastest} rad/s"
            );
            // Full speed over most of the way: within 2 % of the target after the time the speed limit allows,
            // plus three time constants of the band and of the motor.
            let reached = angles
                .iter()
                .position(|a| (a - target).abs() < 0.02 * target.abs())
                .unwrap();
            let allowed = target.abs() / SPEED_LIMIT + 3.0 / GAIN + 3.0 * ARMATURE / DAMPING;
            assert!(
                reached as f64 * dt <= allowed,
                "rotation {rotation}: {reached} steps"
            );
        }
    }

    #[test]
    fn the_range_stops_a_joint_at_45_degrees() {
        let dt = 1.0 / 240.0;
        let mut w = arm(0, dt);
        let last = *swing(&mut w, -1.2, 0.5, dt).last().unwrap();
        assert!((last + crate::geometry::JOINT_RANGE).abs() < 0.01, "{last}");
    }

    #[test]
    fn a_positive_angle_turns_the_child_about_the_joint_left_vector() {
        // The arm faces +x with left +y: a right-hand turn about +y tilts forward toward -z.
        let dt = 1.0 / 240.0;
        let mut w = arm(0, dt);
        let brick = w.parts[1];
        let z0 = w.physics.bodies[brick].center_of_mass().z;
        swing(&mut w, 0.4, 0.3, dt);
        assert!(w.physics.bodies[brick].center_of_mass().z < z0 - 0.01);
        // Rotation 90: left is +z, so a positive turn swings the brick toward +y.
        let mut w = arm(90, dt);
        let brick = w.parts[1];
        swing(&mut w, 0.4, 0.3, dt);
        assert!(w.physics.bodies[brick].center_of_mass().y > 0.01);
    }

    #[test]
    fn the_torque_limit_decides_what_an_arm_can_hold() {
        // A load at the brick's centre, 0.041 m out from the hinge: 0.2 kg needs 0.08 N m, held with the
        // droop a proportional servo needs for that torque; 1 kg needs 0.40 N m, beyond the 0.177 N m
        // stall torque, so the arm sags to the end of its range.
        let dt = 1.0 / 240.0;
        for (load, holds) in [(0.2, true), (1.0, false)] {
            let mut w = arm(0, dt);
            let brick = w.parts[1];
            w.physics.bodies[brick].set_additional_mass(load, true);
            let last = *swing(&mut w, 0.0, 1.0, dt).last().unwrap();
            if holds {
                let droop = f64::from(load) * 9.81 * 0.041 / (DAMPING * GAIN);
                assert!(
                    last > 0.0 && (last - droop).abs() < 0.25 * droop,
                    "load {load}: {last} vs {droop}"
                );
            } else {
                assert!(
                    last > crate::geometry::JOINT_RANGE - 0.02,
                    "load {load}: {last}"
                );
            }
        }
    }

    #[test]
    fn the_drive_saturates_outside_the_band() {
        assert_eq!(drive_for(1.0, 0.0), Drive::Slew(SPEED_LIMIT));
        assert_eq!(drive_for(-0.5, 0.2), Drive::Slew(-SPEED_LIMIT));
        assert_eq!(drive_for(0.3, 0.25), Drive::Hold(0.3));
        // The default limit is the motor's: the band is PROPORTIONAL_BAND wide.
        assert_eq!(drive_limited(0.1, 0.0, SPEED_LIMIT), Drive::Hold(0.1));
        assert_eq!(
            drive_limited(0.1001, 0.0, SPEED_LIMIT),
            Drive::Slew(SPEED_LIMIT)
        );
        // A 1 rad/s limit (the original's PID clamp) saturates beyond 1 / GAIN = 0.019 rad.
        assert_eq!(drive_limited(0.05, 0.0, 1.0), Drive::Slew(1.0));
        assert_eq!(drive_limited(-0.05, 0.0, 1.0), Drive::Slew(-1.0));
        assert_eq!(drive_limited(0.015, 0.0, 1.0), Drive::Hold(0.015));
    }

    #[test]
    fn a_lower_speed_limit_slows_the_joint_to_it() {
        let dt = 1.0 / 240.0;
        let mut w = arm(90, dt);
        let hinge = w.hinges[0];
        let mut angles = Vec::new();
        for _ in 0..(0.8 / dt) as usize {
            let a = angle(&w, hinge);
            set_drive(&mut w, hinge, drive_limited(0.6, a, 1.0));
            w.physics.step();
            angles.push(angle(&w, hinge));
        }
        let fastest = angles
            .windows(2)
            .map(|a| ((a[1] - a[0]) / dt).abs())
            .fold(0.0, f64::max);
        assert!(fastest <= 1.02, "{fastest} rad/s");
        // 0.6 rad at 1 rad/s takes 0.6 s, not the 0.11 s of the motor's own limit.
        let reached = angles.iter().position(|a| (a - 0.6).abs() < 0.012).unwrap();
        assert!((0.55..0.75).contains(&(reached as f64 * dt)), "{reached}");
    }

    #[test]
    fn a_swing_is_the_same_at_a_coarse_and_a_fine_step() {
        // The servo is solved implicitly, so its motion does not depend on the step: angles along a swing to
        // 0.6 rad and back, sampled every 50 ms, agree at 1/60 s and 1/960 s.
        let sample = |dt: f64| {
            let mut w = arm(90, dt);
            let mut a = swing(&mut w, 0.6, 0.3, dt);
            a.extend(swing(&mut w, -0.2, 0.3, dt));
            let every = (0.05 / dt).round() as usize;
            a.into_iter()
                .skip(every - 1)
                .step_by(every)
                .collect::<Vec<_>>()
        };
        let (coarse, fine) = (sample(1.0 / 60.0), sample(1.0 / 960.0));
        assert_eq!(coarse.len(), fine.len());
        for (c, f) in coarse.iter().zip(&fine) {
            assert!((c - f).abs() < 0.03, "{coarse:?} vs {fine:?}");
        }
    }
}
