//! Recording an evaluation: the pose of every rigid part at a fixed frame rate, for replays.
//!
//! The recorder only reads the world between physics steps ([`crate::episode::run`]'s observer), so a
//! recorded evaluation is bit-identical to one that is not recorded.

use crate::layout::{Layout, PartPose};
use crate::world::World;
use crate::{Evaluation, Physics, SettingsError, SimFailure};
use robot::Phenotype;

/// The poses of every rigid part at one moment.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedFrame {
    /// Simulated time (s).
    pub t: f64,
    /// Pose of each part, in [`Layout::parts`] order.
    pub parts: Vec<PartPose>,
}

/// A recorded run: where the boxes sit on the parts, and the parts' poses frame by frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// The boxes of the body on its rigid parts.
    pub layout: Layout,
    /// Frames at the asked rate from t = 0 (the start pose) to the end, or to the moment the run failed.
    pub frames: Vec<RecordedFrame>,
}

/// A recording and what the evaluation gave.
#[derive(Debug, Clone, PartialEq)]
pub struct Recorded {
    /// The frames (as far as the run went).
    pub recording: Recording,
    /// The evaluation, exactly as [`crate::evaluate`] gives it.
    pub outcome: Result<Evaluation, SimFailure>,
}

/// [`crate::evaluate`], recording the pose of every rigid part `frames_per_second` times a second (at the
/// first physics step at or after each frame's time, so at most the physics rate). The outcome is
/// bit-identical to [`crate::evaluate`]'s; a run that fails keeps the frames up to its failure, and one that
/// cannot start (bad settings, a brain that does not fit the body) has none.
pub fn record(
    phenotype: &Phenotype,
    settings: &crate::Settings,
    frames_per_second: f64,
) -> Recorded {
    let layout = Layout::of(&phenotype.body);
    let mut frames = Vec::new();
    let outcome = match check_rate(settings, frames_per_second) {
        Err(e) => Err(e),
        Ok(()) => {
            let fps = frames_per_second;
            // The same tolerance the episode uses for "an event is due now".
            let slack = 1e-6 * settings.timestep;
            let mut next = 0u64;
            crate::evaluate_inner(
                phenotype,
                settings,
                &Physics::default(),
                &|| false,
                &mut |t, world| {
                    if next as f64 / fps <= t + slack {
                        frames.push(RecordedFrame {
                            t,
                            parts: poses(world),
                        });
                        // Skip every frame time this step already covers.
                        while next as f64 / fps <= t + slack {
                            next += 1;
                        }
                    }
                },
            )
        }
    };
    Recorded {
        recording: Recording { layout, frames },
        outcome,
    }
}

fn check_rate(settings: &crate::Settings, fps: f64) -> Result<(), SimFailure> {
    settings.validate()?;
    if fps.is_finite() && fps > 0.0 && fps <= 1.0 / settings.timestep {
        Ok(())
    } else {
        Err(SimFailure::InvalidSettings(SettingsError {
            name: "frames_per_second",
            value: fps,
            expected: "0 < frames per second <= 1 / timestep",
        }))
    }
}

/// Every part's pose now.
fn poses(world: &World) -> Vec<PartPose> {
    world
        .parts
        .iter()
        .map(|&h| {
            let b = &world.physics.bodies[h];
            let p = b.translation();
            let q = b.rotation();
            PartPose {
                position: [p.x, p.y, p.z].map(f64::from),
                rotation: [q.x, q.y, q.z, q.w].map(f64::from),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world;

    #[test]
    fn a_recorded_pose_puts_every_box_where_the_engine_has_its_collider() {
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":90,"children":{
                "front":{"module":"brick","rotation":0,"children":{"left":{"module":"joint","rotation":0,
                "children":{"front":{"module":"brick","rotation":90}}}}}}},
                "left":{"module":"brick","rotation":90}}}"#,
        )
        .unwrap();
        let body = robot::Body::build(&tree).unwrap();
        let layout = Layout::of(&body);
        let mut w = world::build(&body, 1.0 / 120.0, &Physics::default()).unwrap();
        // Bend every hinge to its limit, so that the parts it carries turn and move.
        for _ in 0..240 {
            for i in 0..w.hinges.len() {
                let hinge = w.hinges[i];
                let angle = crate::servo::angle(&w, hinge);
                let drive = crate::servo::drive_limited(
                    crate::geometry::JOINT_RANGE,
                    angle,
                    crate::servo::SPEED_LIMIT,
                );
                crate::servo::set_drive(&mut w, hinge, drive);
            }
            w.physics.step();
        }
        let parts = poses(&w);
        let colliders: Vec<_> = w
            .physics
            .colliders
            .iter()
            .filter(|(_, c)| c.parent().is_some_and(|p| w.parts.contains(&p)))
            .map(|(_, c)| *c.position())
            .collect();
        assert_eq!(colliders.len(), layout.boxes.len());
        let mut turned = 0;
        for (b, c) in layout.boxes.iter().zip(&colliders) {
            let pose = parts[b.part];
            let centre = pose.apply(b.offset);
            let forward = pose.apply(b.corner([1.0, 0.0, 0.0]));
            let t = c.translation;
            let expected_forward =
                c.transform_point(rapier3d::math::Vec3::new(b.half[0] as f32, 0.0, 0.0));
            for k in 0..3 {
                assert!((centre[k] - f64::from(t[k])).abs() < 1e-5, "box {b:?}");
                assert!(
                    (forward[k] - f64::from(expected_forward[k])).abs() < 1e-5,
                    "box {b:?}"
                );
            }
            if pose.rotation[3].abs() < 0.99 {
                turned += 1;
            }
        }
        assert!(turned > 0, "the test must turn some part");
    }
}
