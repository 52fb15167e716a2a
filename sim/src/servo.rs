//! The servo of a joint: position control toward the controller's target within torque and speed limits.
//!
//! Like a hobby servo (and RoboGen's servo model), the servo commands a joint speed proportional to the
//! angle error, saturated at its speed limit, and the motor reaches that speed with at most its stall
//! torque, its rotor inertia ([`ARMATURE`]) geared up onto the hinge. rapier solves the speed target as an
//! implicit motor constraint, so the servo stays stable at any time step; the proportional step is
//! discretised exactly, so it behaves the same at every step size.

use crate::world::{Hinge, World};
use rapier3d::math::Real;
use rapier3d::prelude::*;

/// Stall torque (N m): 1.8 kg cm.
pub const TORQUE_LIMIT: f64 = 0.177;
/// No-load speed (rad/s): 60 degrees in 0.2 s.
pub const SPEED_LIMIT: f64 = 5.24;
/// Angle error below which the servo slows down proportionally (rad), about 6 degrees.
pub const PROPORTIONAL_BAND: f64 = 0.1;
/// Gain from angle error to commanded speed (1/s).
pub const GAIN: f64 = SPEED_LIMIT / PROPORTIONAL_BAND;
/// Rotor inertia seen at the output shaft (kg m^2): a micro servo's rotor (about 1e-8 kg m^2) through its
/// gearbox (about 1:200, no-load motor speed over output speed). It bounds how fast the hinge can pick up
/// speed (stall torque / armature = 350 rad/s^2, full speed in 15 ms) and, like a real gearbox, softens the
/// blows a limb deals and takes. Only multibody hinges model it (rapier's armature).
pub const ARMATURE: f64 = 5e-4;
/// Motor damping (N m s/rad): how hard the motor holds its speed target. At this value a torque-limited
/// motor reaches its commanded speed within a millisecond for any limb these modules can form.
pub const DAMPING: f64 = 1.0;

/// The speed a servo commands for `error` = target - angle (rad), with the physics step `dt`.
///
/// The gain is that of the exact solution of `d angle/dt = GAIN * error` over one step, so a servo
/// inside its proportional band closes the same share of its error per second at any step size and can
/// never overshoot within a step.
pub(crate) fn commanded_speed(error: f64, dt: f64) -> f64 {
    let gain = -(-GAIN * dt).exp_m1() / dt;
    (gain * error).clamp(-SPEED_LIMIT, SPEED_LIMIT)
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

/// Sets the speed the hinge's motor drives toward (rad/s).
pub(crate) fn drive(world: &mut World, hinge: Hinge, speed: f64) {
    let speed = speed as Real;
    match hinge {
        Hinge::Impulse(h) => {
            if let Some(joint) = world.physics.impulse_joints.get_mut(h, false) {
                joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, speed, DAMPING as Real);
            }
        }
        Hinge::Multibody(h) => {
            if let Some((mb, link)) = world.physics.multibody_joints.get_mut(h)
                && let Some(l) = mb.link_mut(link)
            {
                l.joint
                    .data
                    .set_motor_velocity(JointAxis::AngX, speed, DAMPING as Real);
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
                drive(w, hinge, commanded_speed(target - a, dt));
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
            let fastest = angles
                .windows(2)
                .map(|a| ((a[1] - a[0]) / dt).abs())
                .fold(0.0, f64::max);
            assert!(
                fastest <= SPEED_LIMIT * 1.01,
                "rotation {rotation}: {fastest} rad/s"
            );
            // Full speed over most of the way: within 2 % of the target after the time the speed limit allows
            // plus three time constants of the proportional band.
            let reached = angles
                .iter()
                .position(|a| (a - target).abs() < 0.02 * target.abs())
                .unwrap();
            let allowed = target.abs() / SPEED_LIMIT + 3.0 / GAIN;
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
        // A load at the brick's centre, 0.041 m out from the hinge: 0.2 kg needs 0.08 N m (held), 1 kg needs
        // 0.40 N m, beyond the 0.177 N m stall torque, so the arm sags to the end of its range.
        let dt = 1.0 / 240.0;
        for (load, holds) in [(0.2, true), (1.0, false)] {
            let mut w = arm(0, dt);
            let brick = w.parts[1];
            w.physics.bodies[brick].set_additional_mass(load, true);
            let last = *swing(&mut w, 0.0, 1.0, dt).last().unwrap();
            if holds {
                assert!(last.abs() < 0.01, "load {load}: {last}");
            } else {
                assert!(
                    last > crate::geometry::JOINT_RANGE - 0.02,
                    "load {load}: {last}"
                );
            }
        }
    }

    #[test]
    fn speed_saturates_and_keeps_the_sign() {
        assert_eq!(commanded_speed(1.0, 1.0 / 240.0), SPEED_LIMIT);
        assert_eq!(commanded_speed(-1.0, 1.0 / 60.0), -SPEED_LIMIT);
        assert_eq!(commanded_speed(0.0, 1.0 / 60.0), 0.0);
    }

    #[test]
    fn inside_the_band_the_error_decays_alike_at_any_step() {
        // Closing the error step by step must give exp(-GAIN t) whatever the step.
        for dt in [1.0 / 60.0, 1.0 / 240.0, 1.0 / 1000.0] {
            let mut e: f64 = 0.05;
            let steps = (0.1 / dt).round() as usize;
            for _ in 0..steps {
                e -= commanded_speed(e, dt) * dt;
            }
            let exact = 0.05 * (-GAIN * steps as f64 * dt).exp();
            assert!((e - exact).abs() < 1e-12, "dt {dt}: {e} vs {exact}");
        }
    }
}
