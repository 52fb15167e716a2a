//! The rapier world of a body: ground, one rigid body per group of rigidly attached modules, a hinge per joint.
//!
//! Modules joined without a joint between them share one rigid body (compound colliders), so only joints
//! split bodies. A joint module is cut at its hinge axis: the frame half belongs to the parent's body, the
//! servo half to the child's. Contacts between the two bodies a hinge connects are disabled, so the halves
//! of a bending joint never fight each other or the modules they touch.

use crate::geometry;
use crate::ground::Terrain;
use crate::layout::{Layout, PlacedBox, PlacedHinge, Side};
use crate::physics::{JointModel, Physics};
use crate::servo;
use evaluation::Environment;
use rapier3d::math::{Mat3, Pose, Real, Rotation, Vec3};
use rapier3d::prelude::*;
use robot::{Body, ModuleKind};

/// A hinge of the world, in body joint order.
#[derive(Debug, Clone, Copy)]
pub enum Hinge {
    /// Maximal-coordinates constraint between two rigid bodies.
    Impulse(ImpulseJointHandle),
    /// Reduced-coordinates link of the robot's multibody.
    Multibody(MultibodyJointHandle),
}

/// A simulated robot on the ground.
pub struct World {
    /// Every rapier set and pipeline.
    pub physics: PhysicsWorld,
    /// The core's rigid body; its origin is the core's centre.
    pub core: RigidBodyHandle,
    /// Every rigid body of the robot.
    pub parts: Vec<RigidBodyHandle>,
    /// The hinges, in body joint order.
    pub hinges: Vec<Hinge>,
    /// Motor damping of every servo (N m s/rad).
    pub motor_damping: f64,
    /// The ground.
    pub terrain: Terrain,
}

/// Why the engine refused a body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BuildError(pub String);

fn vec3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real)
}

/// The rotation that takes a box's (forward, left, up) axes onto its part's axes.
fn axes_rotation([f, l, u]: [[f64; 3]; 3]) -> Rotation {
    Rotation::from_mat3(&Mat3::from_cols(vec3(f), vec3(l), vec3(u)))
}

/// Builds the world of `body` on flat ground for one evaluation with time step `dt`.
#[cfg(test)]
pub fn build(body: &Body, dt: f64, physics: &Physics) -> Result<World, BuildError> {
    build_in(body, dt, physics, &Environment::default())
}

/// Builds the world of `body` in `environment` for one evaluation with time step `dt`.
pub fn build_in(
    body: &Body,
    dt: f64,
    physics: &Physics,
    environment: &Environment,
) -> Result<World, BuildError> {
    let terrain = Terrain::new(environment);
    let mut world = PhysicsWorld::new();
    world.gravity = terrain.gravity();
    let p = &mut world.integration_parameters;
    p.dt = dt as Real;
    p.num_solver_iterations = physics.solver_iterations;
    p.length_unit = physics.length_unit as Real;
    // Shape-cast CCD with substeps only costs time here: nothing is thin or fast enough to tunnel, and the
    // cheaper soft CCD (per body, `Physics::soft_ccd`) keeps falling parts from sinking in.
    p.max_ccd_substeps = 0;
    p.num_internal_pgs_iterations = physics.pgs_iterations;
    p.num_internal_stabilization_iterations = physics.stabilization_iterations;
    p.friction_in_bias_pass = physics.friction_in_bias_pass;
    p.normalized_prediction_distance = (physics.prediction_distance / physics.length_unit) as Real;
    p.contact_recycling = physics.contact_recycling;
    p.multibody_mass_matrix_every_substep = physics.mass_matrix_every_substep;
    p.multibody_free_acceleration_every_substep = physics.free_acceleration_every_substep;
    p.multibody_implicit_coriolis = physics.implicit_coriolis;
    p.symmetric_generic_sweeps = physics.symmetric_sweeps;
    p.static_contact_softness.natural_frequency = physics.ground_stiffness_hz as Real;

    let ground = world.insert_body(RigidBodyBuilder::fixed());
    terrain.insert(
        &mut world,
        ground,
        InteractionGroups::new(GROUND, ROBOT, InteractionTestMode::And),
    );

    let modules = body.modules();
    if let Some(i) = (0..modules.len()).find(|&i| modules[i].parent.is_some_and(|(p, _)| p >= i)) {
        return Err(BuildError(format!("module {i} placed before its parent")));
    }
    if modules.first().is_none_or(|m| m.kind != ModuleKind::Core) {
        return Err(BuildError("body has no core".into()));
    }
    let groups = robot_groups(physics);
    let layout = Layout::of(body);
    let lift = terrain.start_lift(&layout);

    // Boxes come module by module in pre-order, so every part is created (at its box's first use) before
    // the boxes and hinges that hang on it; a hinge follows its joint's child-side box.
    let mut parts: Vec<RigidBodyHandle> = Vec::with_capacity(layout.parts.len());
    let mut hinges = Vec::new();
    let mut next_hinge = layout.hinges.iter();
    for b in &layout.boxes {
        if b.part == parts.len() {
            let [x, y, z] = layout.parts[b.part];
            parts.push(world.insert_body(rigid_body([x, y, z + lift], physics)));
        }
        let body_handle = *parts
            .get(b.part)
            .ok_or_else(|| BuildError(format!("module {} placed before its part", b.module)))?;
        attach(&mut world, body_handle, b, groups);
        if b.side == Side::Child {
            let h = next_hinge
                .next()
                .filter(|h| h.module == b.module)
                .ok_or_else(|| BuildError(format!("joint {} has no hinge", b.module)))?;
            hinges.push(hinge(&mut world, physics, h, parts[h.parent], body_handle)?);
        }
    }
    let core = parts.first().copied();
    let core = core.ok_or_else(|| BuildError("body has no core".into()))?;
    if let Some(&Hinge::Multibody(h)) = hinges.first()
        && let Some((mb, _)) = world.multibody_joints.get_mut(h)
    {
        // rapier gives every angular degree of freedom of a multibody a viscous damping of 0.1 N m s/rad,
        // the free root's included: that would drag the whole robot's turning and eat most of a servo's
        // torque at speed. The servo model holds the hinges; nothing else should damp them.
        mb.damping_mut().fill(0.0);
        // Each hinge carries its servo's rotor inertia through the gearbox; the free root (the first six
        // degrees of freedom) carries none.
        let dofs = mb.armature().len();
        for i in ROOT_DOFS..dofs {
            mb.armature_mut()[i] = physics.armature as Real;
        }
    }
    debug_assert_eq!(modules[0].kind, ModuleKind::Core);
    Ok(World {
        physics: world,
        core,
        parts,
        hinges,
        motor_damping: physics.motor_damping,
        terrain,
    })
}

/// Degrees of freedom of a multibody's free-floating root, which come first in its coordinates.
const ROOT_DOFS: usize = 6;

/// Collision group of the ground.
const GROUND: Group = Group::GROUP_1;
/// Collision group of every robot part.
const ROBOT: Group = Group::GROUP_2;

/// Robot parts always meet the ground; they meet each other unless self-collisions are off.
fn robot_groups(physics: &Physics) -> InteractionGroups {
    let filter = if physics.self_collisions {
        GROUND | ROBOT
    } else {
        GROUND
    };
    InteractionGroups::new(ROBOT, filter, InteractionTestMode::And)
}

fn rigid_body(origin: [f64; 3], physics: &Physics) -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic()
        .translation(vec3(origin))
        .can_sleep(physics.sleeping)
        .ccd_enabled(false)
        .soft_ccd_prediction(physics.soft_ccd as Real)
}

/// Adds the collider of box `b` to its part's rigid body.
fn attach(
    world: &mut PhysicsWorld,
    body: RigidBodyHandle,
    b: &PlacedBox,
    groups: InteractionGroups,
) {
    let collider = ColliderBuilder::cuboid(b.half[0] as Real, b.half[1] as Real, b.half[2] as Real)
        .position(Pose::from_parts(vec3(b.offset), axes_rotation(b.axes)))
        .mass(b.mass as Real)
        .friction(geometry::FRICTION as Real)
        .collision_groups(groups);
    world.insert_collider(collider, Some(body));
}

/// The hinge `h` between its parent's body and its own child-side body.
fn hinge(
    world: &mut PhysicsWorld,
    physics: &Physics,
    h: &PlacedHinge,
    parent: RigidBodyHandle,
    child: RigidBodyHandle,
) -> Result<Hinge, BuildError> {
    // Bodies start unrotated, so world directions are also each body's local directions.
    let joint = RevoluteJointBuilder::new(vec3(h.axis))
        .local_anchor1(vec3(h.anchor))
        .local_anchor2(Vec3::ZERO)
        .limits([
            -geometry::JOINT_RANGE as Real,
            geometry::JOINT_RANGE as Real,
        ])
        .motor_model(MotorModel::ForceBased)
        .motor_velocity(0.0, physics.motor_damping as Real)
        .motor_max_force(servo::TORQUE_LIMIT as Real)
        .contacts_enabled(false);
    match physics.joints {
        JointModel::Impulse => Ok(Hinge::Impulse(
            world.insert_impulse_joint(parent, child, joint),
        )),
        JointModel::Multibody => world
            .insert_multibody_joint(parent, child, joint)
            .map(Hinge::Multibody)
            .ok_or_else(|| BuildError("rapier refused a multibody link".into())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::parry::query;

    fn reference(name: &str) -> Body {
        let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        Body::build(&robot::body::from_json(&text).unwrap()).unwrap()
    }

    fn bodies() -> Vec<Body> {
        let mut v: Vec<Body> = ["spider", "ant", "gecko", "snake"].map(reference).into();
        // A body that curls around the core, so parts of other rigid bodies sit in the core's slab.
        v.push(
            Body::build(
                &robot::body::from_json(
                    r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,"children":{
                    "front":{"module":"brick","rotation":0,"children":{"left":{"module":"joint","rotation":90,
                    "children":{"front":{"module":"brick","rotation":0,"children":{"left":{"module":"brick",
                    "rotation":0,"children":{"front":{"module":"joint","rotation":0}}}}}}}}}}},
                    "left":{"module":"brick","rotation":90}}}"#,
                )
                .unwrap(),
            )
            .unwrap(),
        );
        v
    }

    fn build_default(body: &Body) -> World {
        build(body, 1.0 / 60.0, &Physics::default()).unwrap()
    }

    #[test]
    fn only_joints_split_rigid_bodies() {
        for body in bodies() {
            let w = build_default(&body);
            assert_eq!(w.parts.len(), 1 + body.joint_count());
            assert_eq!(w.hinges.len(), body.joint_count());
            // Every collider of the robot hangs on one of its parts; the ground is the one left over.
            let robot_colliders = w
                .physics
                .colliders
                .iter()
                .filter(|(_, c)| c.parent().is_some_and(|p| w.parts.contains(&p)))
                .count();
            assert_eq!(robot_colliders, body.size() + body.joint_count());
        }
    }

    #[test]
    fn the_masses_of_the_modules_add_up() {
        for body in bodies() {
            let w = build_default(&body);
            let total: f64 = w
                .parts
                .iter()
                .map(|&p| f64::from(w.physics.bodies[p].mass()))
                .sum();
            let expected: f64 = body
                .modules()
                .iter()
                .map(|m| match m.kind {
                    ModuleKind::Core => geometry::CORE_MASS,
                    ModuleKind::Brick => geometry::BRICK_MASS,
                    ModuleKind::Joint => geometry::JOINT_MASS,
                })
                .sum();
            assert!((total - expected).abs() < 1e-6, "{total} vs {expected}");
        }
    }

    #[test]
    fn parts_of_different_bodies_start_apart_and_the_robot_just_above_the_ground() {
        for body in bodies() {
            let w = build_default(&body);
            let robot: Vec<_> = w
                .physics
                .colliders
                .iter()
                .filter_map(|(_, c)| c.parent().filter(|p| w.parts.contains(p)).map(|p| (p, c)))
                .collect();
            let mut lowest = f32::INFINITY;
            for (i, (p1, c1)) in robot.iter().enumerate() {
                lowest = lowest.min(c1.compute_aabb().mins.z);
                for (p2, c2) in &robot[i + 1..] {
                    if p1 == p2 {
                        continue;
                    }
                    let d = query::distance(c1.position(), c1.shape(), c2.position(), c2.shape())
                        .unwrap()
                        .distance;
                    // Two collider margins apart at least: neighbours never start in contact.
                    assert!(
                        d > 2.0 * geometry::COLLIDER_MARGIN as f32 - 1e-5,
                        "distance {d}"
                    );
                }
            }
            assert!(
                (f64::from(lowest) - geometry::START_CLEARANCE).abs() < 1e-5,
                "{lowest}"
            );
        }
    }
}
