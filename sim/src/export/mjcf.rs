//! The MJCF (MuJoCo) model of a body.

use super::{
    ModelOptions, box_name, hinges_by_parent, joint_name, num, nums, part_name, settings_line,
    xml_text,
};
use crate::{Layout, Surface, Terrain, geometry, servo};
use robot::Body;
use std::fmt::Write;

/// The MJCF model of `body`: one MuJoCo body per rigid part (the core's with a free joint), one box geom
/// per module half with its mass (MuJoCo derives the inertia of a uniform box, as rapier does), a hinge
/// per joint with its range and the servo's rotor inertia as armature, a position actuator per hinge, the
/// ground of the settings' environment (a plane, a heightfield or steps, with its friction; a slope is the
/// plane under tilted gravity, as heredity simulates it), gravity and the start pose.
///
/// The servo becomes MuJoCo's position actuator with heredity's gain and damping (`kp` = damping x gain,
/// `kv` = damping) and its stall torque as the force range. Inside the servo's proportional band that is
/// heredity's servo exactly; outside it, heredity's motor follows its torque-speed line (no torque at the
/// no-load speed), where the position actuator gives the stall torque at any speed. The exact law is
/// torque = damping x (clamp(gain x (target - angle), +-speed limit) - speed), clipped at the stall
/// torque; the `heredity_*` numerics carry its constants for a controller that applies it.
pub fn mjcf(body: &Body, options: &ModelOptions) -> String {
    let layout = Layout::of(body);
    let children = hinges_by_parent(&layout);
    let terrain = Terrain::new(&options.settings.environment);
    let kp = options.physics.motor_damping * servo::GAIN;
    let kv = options.physics.motor_damping;
    let mut s = String::new();
    let _ = writeln!(s, "<mujoco model=\"{}\">", xml_text(&options.name));
    let _ = writeln!(s, "  <!-- {} -->", xml_text(&options.provenance));
    let _ = writeln!(
        s,
        "  <!-- heredity settings: {} -->",
        xml_text(&settings_line(options))
    );
    let _ = writeln!(
        s,
        "  <!-- The servos are position actuators (kp = {}, kv = {}, force range +-{} N m): heredity's servo inside its \
         proportional band of {} rad; outside it heredity's motor loses torque along its torque-speed line (none at {} rad/s), \
         which a position actuator does not model. The gait file gives every joint's target at each control tick. -->",
        num(kp),
        num(kv),
        num(servo::TORQUE_LIMIT),
        num(options.settings.servo_speed_limit / servo::GAIN),
        num(options.settings.servo_speed_limit),
    );
    let _ = writeln!(
        s,
        "  <!-- rapier limits each contact's friction by the magnitude of its tangent impulse: MuJoCo's elliptic cone. \
         The step is heredity's; MuJoCo's soft contacts (solref 0.02 s) want 1 ms or less. -->"
    );
    let _ = writeln!(s, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(
        s,
        "  <option timestep=\"{}\" gravity=\"{}\" integrator=\"implicitfast\" cone=\"elliptic\"/>",
        num(options.settings.timestep),
        nums(&terrain.gravity_components())
    );
    let _ = writeln!(s, "  <custom>");
    for (name, value) in [
        ("heredity_servo_gain", servo::GAIN),
        (
            "heredity_servo_speed_limit",
            options.settings.servo_speed_limit,
        ),
        ("heredity_servo_torque_limit", servo::TORQUE_LIMIT),
        ("heredity_motor_damping", options.physics.motor_damping),
        ("heredity_control_rate", options.settings.control_rate),
        ("heredity_duration", options.settings.duration),
        ("heredity_sample_rate", options.settings.sample_rate),
    ] {
        let _ = writeln!(s, "    <numeric name=\"{name}\" data=\"{}\"/>", num(value));
    }
    let _ = writeln!(s, "  </custom>");
    // Robot geoms collide with the ground always, and with each other unless self-collisions are off;
    // MuJoCo never lets a body touch its parent, which are the two parts a hinge joins, as in rapier.
    let (robot_type, robot_affinity) = if options.physics.self_collisions {
        (3, 3)
    } else {
        (2, 1)
    };
    let _ = writeln!(s, "  <default>");
    let _ = writeln!(
        s,
        "    <geom type=\"box\" friction=\"{}\" condim=\"3\" contype=\"{robot_type}\" conaffinity=\"{robot_affinity}\"/>",
        num(geometry::FRICTION)
    );
    let _ = writeln!(
        s,
        "    <joint type=\"hinge\" armature=\"{}\" damping=\"0\" range=\"{} {}\"/>",
        num(options.physics.armature),
        num(-geometry::JOINT_RANGE),
        num(geometry::JOINT_RANGE)
    );
    let _ = writeln!(
        s,
        "    <position kp=\"{}\" kv=\"{}\" forcerange=\"{} {}\" ctrlrange=\"{} {}\"/>",
        num(kp),
        num(kv),
        num(-servo::TORQUE_LIMIT),
        num(servo::TORQUE_LIMIT),
        num(-geometry::JOINT_RANGE),
        num(geometry::JOINT_RANGE)
    );
    let _ = writeln!(s, "  </default>");
    write_ground(&mut s, &terrain);
    let [x, y, z] = layout.parts[0];
    let start = [x, y, z + terrain.start_lift(&layout)];
    write_part(&mut s, &layout, &children, 0, start, 2);
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <actuator>");
    for k in 0..layout.hinges.len() {
        let j = joint_name(k);
        let _ = writeln!(s, "    <position name=\"servo{k}\" joint=\"{j}\"/>");
    }
    let _ = writeln!(s, "  </actuator>");
    let _ = writeln!(s, "</mujoco>");
    s
}

/// Writes the ground's asset (a heightfield), opens the world body and writes the ground's geoms. They
/// collide with the robot only; a friction other than the modules' is the contact's (rapier's minimum rule),
/// which MuJoCo takes from the geom of higher priority.
fn write_ground(s: &mut String, terrain: &Terrain) {
    let friction = if terrain.friction() == geometry::FRICTION {
        String::new()
    } else {
        format!(
            " friction=\"{} 0.005 0.0001\" priority=\"1\"",
            num(terrain.friction())
        )
    };
    let surface = terrain.surface();
    if let Surface::Heightfield {
        side,
        samples,
        heights,
    } = &surface
    {
        // MuJoCo scales elevations in [0, 1] by the size's third value, from the geom's z.
        let low = heights.iter().copied().fold(f64::INFINITY, f64::min);
        let high = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let range = (high - low).max(f64::MIN_POSITIVE);
        let elevation: Vec<String> = heights.iter().map(|h| num((h - low) / range)).collect();
        let _ = writeln!(s, "  <asset>");
        let _ = writeln!(
            s,
            "    <hfield name=\"ground\" nrow=\"{samples}\" ncol=\"{samples}\" size=\"{} {} {} 1\" elevation=\"{}\"/>",
            num(side / 2.0),
            num(side / 2.0),
            num(range),
            elevation.join(" ")
        );
        let _ = writeln!(s, "  </asset>");
        let _ = writeln!(s, "  <worldbody>");
        let _ = writeln!(
            s,
            "    <geom name=\"ground\" type=\"hfield\" hfield=\"ground\" pos=\"0 0 {}\" contype=\"1\" conaffinity=\"2\"{friction}/>",
            num(low)
        );
        return;
    }
    let _ = writeln!(s, "  <worldbody>");
    let _ = writeln!(
        s,
        "    <geom name=\"ground\" type=\"plane\" size=\"0 0 0.05\" contype=\"1\" conaffinity=\"2\"{friction}/>"
    );
    if let Surface::Plane { boxes } = surface {
        for (k, (half, centre)) in boxes.iter().enumerate() {
            let _ = writeln!(
                s,
                "    <geom name=\"step{k}\" type=\"box\" size=\"{}\" pos=\"{}\" contype=\"1\" conaffinity=\"2\"{friction}/>",
                nums(half),
                nums(centre)
            );
        }
    }
}

/// Writes part `p` (whose frame is at `pos` in its parent's frame) with its boxes and the parts it carries.
fn write_part(
    s: &mut String,
    layout: &Layout,
    children: &[Vec<usize>],
    p: usize,
    pos: [f64; 3],
    depth: usize,
) {
    let pad = "  ".repeat(depth);
    let _ = writeln!(
        s,
        "{pad}<body name=\"{}\" pos=\"{}\">",
        part_name(layout, p),
        nums(&pos)
    );
    match layout.hinges.iter().position(|h| h.child == p) {
        Some(k) => {
            let axis = layout.hinges[k].axis;
            let _ = writeln!(
                s,
                "{pad}  <joint name=\"{}\" axis=\"{}\"/>",
                joint_name(k),
                nums(&axis)
            );
        }
        None => {
            let _ = writeln!(s, "{pad}  <freejoint name=\"root\"/>");
        }
    }
    for b in layout.boxes.iter().filter(|b| b.part == p) {
        let [f, l, _] = b.axes;
        let _ = writeln!(
            s,
            "{pad}  <geom name=\"{}\" size=\"{}\" pos=\"{}\" xyaxes=\"{} {}\" mass=\"{}\"/>",
            box_name(b),
            nums(&b.half),
            nums(&b.offset),
            nums(&f),
            nums(&l),
            num(b.mass)
        );
    }
    for &k in children.get(p).map_or(&[][..], |c| c.as_slice()) {
        let h = layout.hinges[k];
        write_part(s, layout, children, h.child, h.anchor, depth + 1);
    }
    let _ = writeln!(s, "{pad}</body>");
}
