//! Every physical dimension and mass of the modules, and where a grid cell sits in space.
//!
//! The grid is the layout: each module is centred in its cell and oriented by its [`Frame`]. A cell is
//! [`PITCH`] wide along every axis, except the row, column and layer through the core, which are as wide as
//! the core along that axis. So bricks and joints touch each other and the core face to face, and no two
//! modules can overlap, because the body model already forbids two modules in one cell.

use robot::{Cell, Frame, ModuleKind};

/// Width of an ordinary grid cell (m): a brick's side, so bricks and joints touch face to face.
pub const PITCH: f64 = BRICK_SIZE[0];

/// Core box (m): forward, left, up in the core's frame.
pub const CORE_SIZE: [f64; 3] = [0.089, 0.089, 0.045];
/// Core mass (kg), battery and board included.
pub const CORE_MASS: f64 = 0.090;

/// Brick box (m): forward, left, up in the brick's frame.
pub const BRICK_SIZE: [f64; 3] = [0.041, 0.041, 0.0355];
/// Brick mass (kg).
pub const BRICK_MASS: f64 = 0.0102;

/// Joint module length from parent face to child face (m): it fills its cell, the hinge axis in the middle.
pub const JOINT_LENGTH: f64 = PITCH;
/// Joint width along its hinge axis (its left vector) (m), RoboGen's slot width.
pub const JOINT_WIDTH: f64 = 0.034;
/// Joint thickness along its up vector (m), RoboGen's servo height.
pub const JOINT_HEIGHT: f64 = 0.016;
/// Joint mass (kg), split evenly between the frame on the parent side and the servo on the child side.
pub const JOINT_MASS: f64 = 0.011;

/// Hinge range either side of straight (rad): +-45 degrees.
pub const JOINT_RANGE: f64 = std::f64::consts::FRAC_PI_4;

/// Gap left between a collider and its cell wall (m), so that parts of different rigid bodies that sit in
/// neighbouring cells do not start in contact; far below any length that matters for locomotion.
pub const COLLIDER_MARGIN: f64 = 0.0005;

/// Friction coefficient of the ground and of every module.
pub const FRICTION: f64 = 1.0;

/// Gravity along z (m/s^2).
pub const GRAVITY: f64 = -9.81;

/// Height of the robot's lowest point above the ground at t = 0 (m): just clear of it, so it settles at once.
pub const START_CLEARANCE: f64 = 0.001;

/// An axis-aligned box in a module's own frame: centre and half extents along forward, left, up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalBox {
    /// Centre relative to the cell centre, along forward, left, up (m).
    pub centre: [f64; 3],
    /// Half extents along forward, left, up (m), collider margin already taken off.
    pub half: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
}

impl LocalBox {
    fn centred(size: [f64; 3], mass: f64) -> LocalBox {
        LocalBox {
            centre: [0.0; 3],
            half: size.map(|s| s / 2.0 - COLLIDER_MARGIN),
            mass,
        }
    }
}

/// The rigid pieces of one module: which side of a joint they belong to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModuleParts {
    /// The piece fixed to the parent (the whole module for a core or brick).
    pub parent_side: LocalBox,
    /// The piece carried by the hinge (joints only).
    pub child_side: Option<LocalBox>,
}

/// The colliders and masses of a module of `kind`.
pub fn parts(kind: ModuleKind) -> ModuleParts {
    match kind {
        ModuleKind::Core => ModuleParts {
            parent_side: LocalBox::centred(CORE_SIZE, CORE_MASS),
            child_side: None,
        },
        ModuleKind::Brick => ModuleParts {
            parent_side: LocalBox::centred(BRICK_SIZE, BRICK_MASS),
            child_side: None,
        },
        ModuleKind::Joint => {
            let quarter = JOINT_LENGTH / 4.0;
            let half = [
                quarter - COLLIDER_MARGIN,
                JOINT_WIDTH / 2.0 - COLLIDER_MARGIN,
                JOINT_HEIGHT / 2.0 - COLLIDER_MARGIN,
            ];
            let side = |sign: f64| LocalBox {
                centre: [sign * quarter, 0.0, 0.0],
                half,
                mass: JOINT_MASS / 2.0,
            };
            ModuleParts {
                parent_side: side(-1.0),
                child_side: Some(side(1.0)),
            }
        }
    }
}

/// Centre of a grid cell in space (m), the core's centre at the origin.
pub fn cell_centre(cell: Cell) -> [f64; 3] {
    let [x, y, z] = cell.to_array();
    [
        axis_position(x, CORE_SIZE[0]),
        axis_position(y, CORE_SIZE[1]),
        axis_position(z, CORE_SIZE[2]),
    ]
}

/// Position along one axis of cell index `i`, when the central slab is `core` wide.
fn axis_position(i: i32, core: f64) -> f64 {
    if i == 0 {
        return 0.0;
    }
    let steps = f64::from(i.unsigned_abs()) - 0.5;
    f64::from(i.signum()) * (core / 2.0 + steps * PITCH)
}

/// The rotation of a module frame as a matrix whose columns are forward, left, up in world coordinates.
pub fn frame_axes(frame: Frame) -> [[f64; 3]; 3] {
    let v = |c: Cell| c.to_array().map(f64::from);
    [v(frame.forward), v(frame.left()), v(frame.up)]
}

/// A point given in a module's frame (forward, left, up), relative to the cell centre, in world coordinates.
pub fn to_world(frame: Frame, cell: Cell, local: [f64; 3]) -> [f64; 3] {
    let axes = frame_axes(frame);
    let mut p = cell_centre(cell);
    for (axis, l) in axes.iter().zip(local) {
        for (pk, ak) in p.iter_mut().zip(axis) {
            *pk += ak * l;
        }
    }
    p
}

/// Lowest z reached by a box of a module at rest in its cell (m).
pub fn lowest_point(frame: Frame, cell: Cell, b: &LocalBox) -> f64 {
    let axes = frame_axes(frame);
    let centre = to_world(frame, cell, b.centre);
    let reach: f64 = axes.iter().zip(b.half).map(|(a, h)| a[2].abs() * h).sum();
    centre[2] - reach
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::{Rotation, Slot};

    #[test]
    fn modules_on_the_core_touch_its_faces() {
        // The core's front neighbour: core face at 0.0445, brick centre half a pitch further.
        let c = cell_centre(Cell::new(1, 0, 0));
        assert!((c[0] - (0.0445 + 0.0205)).abs() < 1e-12);
        // Two cells out: one pitch further.
        let c2 = cell_centre(Cell::new(2, 0, 0));
        assert!((c2[0] - c[0] - PITCH).abs() < 1e-12);
        let below = cell_centre(Cell::new(0, 0, -1));
        assert!((below[2] + 0.0225 + 0.0205).abs() < 1e-12);
        assert_eq!(cell_centre(Cell::new(0, -3, 0))[1], -(0.0445 + 2.5 * PITCH));
    }

    #[test]
    fn masses_add_up() {
        let joint = parts(ModuleKind::Joint);
        let total = joint.parent_side.mass + joint.child_side.map_or(0.0, |b| b.mass);
        assert!((total - JOINT_MASS).abs() < 1e-15);
        assert_eq!(parts(ModuleKind::Brick).parent_side.mass, BRICK_MASS);
        assert!(parts(ModuleKind::Core).child_side.is_none());
    }

    #[test]
    fn joint_halves_meet_at_the_cell_centre_and_fill_the_cell() {
        let j = parts(ModuleKind::Joint);
        let c = j.child_side.unwrap();
        let p = j.parent_side;
        assert!((p.centre[0] + p.half[0] + COLLIDER_MARGIN).abs() < 1e-12);
        assert!((c.centre[0] - c.half[0] - COLLIDER_MARGIN).abs() < 1e-12);
        assert!((c.centre[0] + c.half[0] + COLLIDER_MARGIN - PITCH / 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_rotated_brick_stands_on_its_side() {
        // Rotated 90 on the core's front: its left points up, so its 0.041 side is vertical.
        let frame = Frame::CORE.child(Slot::Front, Rotation::R90);
        let b = parts(ModuleKind::Brick).parent_side;
        let low = lowest_point(frame, Cell::new(1, 0, 0), &b);
        assert!((low + 0.0205 - COLLIDER_MARGIN).abs() < 1e-12);
        let flat = lowest_point(Frame::CORE, Cell::new(1, 0, 0), &b);
        assert!((flat + 0.01775 - COLLIDER_MARGIN).abs() < 1e-12);
    }

    #[test]
    fn local_points_follow_the_frame() {
        // A joint on the core's left faces +y; its forward quarter point lies further along +y.
        let frame = Frame::CORE.child(Slot::Left, Rotation::R0);
        let p = to_world(frame, Cell::new(0, 1, 0), [0.01, 0.0, 0.0]);
        assert!((p[1] - (0.0445 + 0.0205 + 0.01)).abs() < 1e-12);
        assert_eq!(p[0], 0.0);
    }
}
