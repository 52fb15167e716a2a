//! The URDF model of a body.

use super::{
    ModelOptions, box_name, joint_name, num, nums, part_inertial, part_name, settings_line,
    xml_text,
};
use crate::{Layout, geometry, servo};
use robot::Body;
use std::fmt::Write;

/// The URDF model of `body`: one link per rigid part (the core's link is the root, free in space) with its
/// mass, centre of mass and inertia and a collision and visual box per module half, and a revolute joint
/// per hinge with its range, the stall torque as effort and the no-load speed as velocity.
///
/// URDF has no ground, no start pose, no rotor inertia and no actuator model: the comments carry the start
/// position of the core and the servo's constants (armature, motor damping, gain), and the gait file the
/// targets. Parts start unrotated, so every joint's origin is a pure translation.
pub fn urdf(body: &Body, options: &ModelOptions) -> String {
    let layout = Layout::of(body);
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<!-- {} -->", xml_text(&options.provenance));
    let _ = writeln!(
        s,
        "<!-- heredity settings: {} -->",
        xml_text(&settings_line(options))
    );
    let _ = writeln!(
        s,
        "<!-- Start: the core link's origin at ({}) m in the world, unrotated, on flat ground with friction {}, gravity {} m/s^2. \
         Servos: position control with gain {} 1/s up to {} rad/s, torque = {} N m s/rad x (asked speed - joint speed) \
         up to {} N m, rotor inertia {} kg m^2 at each joint. -->",
        nums(&layout.parts[0]),
        num(geometry::FRICTION),
        num(geometry::GRAVITY),
        num(servo::GAIN),
        num(options.settings.servo_speed_limit),
        num(options.physics.motor_damping),
        num(servo::TORQUE_LIMIT),
        num(options.physics.armature),
    );
    let _ = writeln!(s, "<robot name=\"{}\">", xml_text(&options.name));
    for p in 0..layout.parts.len() {
        write_link(&mut s, &layout, p);
    }
    for (k, h) in layout.hinges.iter().enumerate() {
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"revolute\">", joint_name(k));
        let _ = writeln!(s, "    <parent link=\"{}\"/>", part_name(&layout, h.parent));
        let _ = writeln!(s, "    <child link=\"{}\"/>", part_name(&layout, h.child));
        let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>", nums(&h.anchor));
        let _ = writeln!(s, "    <axis xyz=\"{}\"/>", nums(&h.axis));
        let _ = writeln!(
            s,
            "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
            num(-geometry::JOINT_RANGE),
            num(geometry::JOINT_RANGE),
            num(servo::TORQUE_LIMIT),
            num(options.settings.servo_speed_limit)
        );
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    s
}

fn write_link(s: &mut String, layout: &Layout, p: usize) {
    let i = part_inertial(layout, p);
    let _ = writeln!(s, "  <link name=\"{}\">", part_name(layout, p));
    let _ = writeln!(s, "    <inertial>");
    let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", nums(&i.com));
    let _ = writeln!(s, "      <mass value=\"{}\"/>", num(i.mass));
    let m = i.inertia;
    let _ = writeln!(
        s,
        "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
        num(m[0][0]),
        num(m[0][1]),
        num(m[0][2]),
        num(m[1][1]),
        num(m[1][2]),
        num(m[2][2])
    );
    let _ = writeln!(s, "    </inertial>");
    for b in layout.boxes.iter().filter(|b| b.part == p) {
        let size = b.half.map(|h| 2.0 * h);
        let rpy = rpy_of(b.axes);
        for element in ["collision", "visual"] {
            let _ = writeln!(s, "    <{element} name=\"{}\">", box_name(b));
            let _ = writeln!(
                s,
                "      <origin xyz=\"{}\" rpy=\"{}\"/>",
                nums(&b.offset),
                nums(&rpy)
            );
            let _ = writeln!(
                s,
                "      <geometry><box size=\"{}\"/></geometry>",
                nums(&size)
            );
            let _ = writeln!(s, "    </{element}>");
        }
    }
    let _ = writeln!(s, "  </link>");
}

/// URDF's roll, pitch, yaw (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)) of the rotation whose
/// columns are `axes`.
fn rpy_of(axes: [[f64; 3]; 3]) -> [f64; 3] {
    // r[i][j]: row i, column j.
    let r = |i: usize, j: usize| axes[j][i];
    let sin_pitch = (-r(2, 0)).clamp(-1.0, 1.0);
    if sin_pitch.abs() > 1.0 - 1e-12 {
        // Pitch of +-90 degrees: roll and yaw turn about the same axis; put it all in roll.
        let pitch = std::f64::consts::FRAC_PI_2.copysign(sin_pitch);
        let roll = if sin_pitch > 0.0 {
            r(0, 1).atan2(r(1, 1))
        } else {
            (-r(0, 1)).atan2(r(1, 1))
        };
        return [roll, pitch, 0.0];
    }
    [
        r(2, 1).atan2(r(2, 2)),
        sin_pitch.asin(),
        r(1, 0).atan2(r(0, 0)),
    ]
}

#[cfg(test)]
mod tests {
    use super::rpy_of;

    /// R = Rz(y) Ry(p) Rx(r), as columns.
    fn columns([roll, pitch, yaw]: [f64; 3]) -> [[f64; 3]; 3] {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        let m = [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ];
        [0, 1, 2].map(|j| [m[0][j], m[1][j], m[2][j]])
    }

    #[test]
    fn every_quarter_turn_rotation_reads_back_as_itself() {
        let q = std::f64::consts::FRAC_PI_2;
        for a in 0..4 {
            for b in -1..=1 {
                for c in 0..4 {
                    let axes = columns([a as f64 * q, b as f64 * q, c as f64 * q]);
                    let back = columns(rpy_of(axes));
                    for (x, y) in axes.iter().flatten().zip(back.iter().flatten()) {
                        assert!((x - y).abs() < 1e-12, "{axes:?} -> {back:?}");
                    }
                }
            }
        }
    }
}
