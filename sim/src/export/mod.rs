//! A robot as another simulator reads it: MJCF (MuJoCo) and URDF models of its body, and its gait.
//!
//! Both models are written from the same [`Layout`] the rapier world is built from, so every box, mass
//! and hinge is the one heredity simulates. The brain is an open-loop controller (oscillators or a CPG
//! that reads no sensor), so its joint targets at the control ticks ([`Gait`]) are the whole controller:
//! a model and its gait replay the robot anywhere. Writing text only, no IO: the caller decides where it
//! goes.

mod gait;
mod inertia;
mod mjcf;
mod urdf;

pub use gait::Gait;
pub use inertia::{Inertial, part_inertial};
pub use mjcf::mjcf;
pub use urdf::urdf;

use crate::{Physics, Settings};

/// What a model is written with, and the words that say where it came from.
#[derive(Debug, Clone)]
pub struct ModelOptions {
    /// Model name (MJCF `model`, URDF `robot`).
    pub name: String,
    /// One line on what made the file (program, commit, source of the robot); written into every file.
    pub provenance: String,
    /// The experiment's simulation settings (step, control rate, servo speed limit).
    pub settings: Settings,
    /// The engine parameters (armature, motor damping, self-collisions).
    pub physics: Physics,
}

/// Name of the hinge of body joint `k` in every exported file (and the gait's column).
pub fn joint_name(k: usize) -> String {
    format!("joint{k}")
}

/// Shortest text that reads back as the same `f64`.
fn num(x: f64) -> String {
    // `{}` prints the shortest round-tripping decimal; -0 would read back fine but looks odd.
    if x == 0.0 { "0".into() } else { format!("{x}") }
}

fn nums(xs: &[f64]) -> String {
    xs.iter().map(|&x| num(x)).collect::<Vec<_>>().join(" ")
}

/// Escapes text for an XML attribute or comment.
fn xml_text(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace("--", "- -")
}

/// The parts each part carries through a hinge: `children[p]` are indices into [`Layout::hinges`].
fn hinges_by_parent(layout: &crate::Layout) -> Vec<Vec<usize>> {
    let mut children = vec![Vec::new(); layout.parts.len()];
    for (k, h) in layout.hinges.iter().enumerate() {
        if let Some(c) = children.get_mut(h.parent) {
            c.push(k);
        }
    }
    children
}

/// Name of a module's box in every exported file (MJCF geom, URDF collision and visual).
pub fn box_name(b: &crate::PlacedBox) -> String {
    let kind = match b.kind {
        robot::ModuleKind::Core => "core",
        robot::ModuleKind::Brick => "brick",
        robot::ModuleKind::Joint => "joint",
    };
    match b.side {
        crate::Side::Parent if b.kind == robot::ModuleKind::Joint => {
            format!("m{}_{kind}_frame", b.module)
        }
        crate::Side::Parent => format!("m{}_{kind}", b.module),
        crate::Side::Child => format!("m{}_{kind}_servo", b.module),
    }
}

/// Name of rigid part `p` of `layout` (MJCF body, URDF link): `core` for the core's part, `partK` for the
/// part hinge K carries.
pub fn part_name(layout: &crate::Layout, p: usize) -> String {
    match layout.hinges.iter().position(|h| h.child == p) {
        Some(k) => format!("part{k}"),
        None => "core".into(),
    }
}

/// The settings a file was made with, as one line.
fn settings_line(o: &ModelOptions) -> String {
    format!(
        "step {} s, control rate {} Hz, servo speed limit {} rad/s, armature {} kg m^2, motor damping {} N m s/rad, self-collisions {}",
        num(o.settings.timestep),
        num(o.settings.control_rate),
        num(o.settings.servo_speed_limit),
        num(o.physics.armature),
        num(o.physics.motor_damping),
        if o.physics.self_collisions {
            "on"
        } else {
            "off"
        }
    ) + &ground_text(&o.settings.environment)
}

/// The ground, after the settings line, unless flat at the default friction (as every file before
/// environments said nothing of it).
fn ground_text(e: &evaluation::Environment) -> String {
    if e.is_default() {
        return String::new();
    }
    format!(", ground {:?}, friction {}", e.ground, num(e.friction))
}
