//! The integer 3-D grid every module sits on, and the orientation frames of modules (z up).

use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::{Add, Neg, Sub};

/// A cell of the module grid, or an integer direction vector on it.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
pub struct Cell {
    /// Towards the core's front.
    pub x: i32,
    /// Towards the core's left.
    pub y: i32,
    /// Up.
    pub z: i32,
}

impl Cell {
    /// The core's cell.
    pub const ORIGIN: Cell = Cell::new(0, 0, 0);
    /// Unit +x.
    pub const X: Cell = Cell::new(1, 0, 0);
    /// Unit +y.
    pub const Y: Cell = Cell::new(0, 1, 0);
    /// Unit +z.
    pub const Z: Cell = Cell::new(0, 0, 1);

    /// A cell from its coordinates.
    pub const fn new(x: i32, y: i32, z: i32) -> Self {
        Cell { x, y, z }
    }

    /// Cross product, used to rotate unit vectors by quarter turns.
    pub const fn cross(self, o: Cell) -> Cell {
        Cell::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }

    /// 3-D Manhattan distance.
    pub const fn manhattan(self, o: Cell) -> i32 {
        (self.x - o.x).abs() + (self.y - o.y).abs() + (self.z - o.z).abs()
    }

    /// Coordinates as an array.
    pub const fn to_array(self) -> [i32; 3] {
        [self.x, self.y, self.z]
    }
}

impl Add for Cell {
    type Output = Cell;
    fn add(self, o: Cell) -> Cell {
        Cell::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}

impl Sub for Cell {
    type Output = Cell;
    fn sub(self, o: Cell) -> Cell {
        Cell::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}

impl Neg for Cell {
    type Output = Cell;
    fn neg(self) -> Cell {
        Cell::new(-self.x, -self.y, -self.z)
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {}, {})", self.x, self.y, self.z)
    }
}

/// A quarter-turn rotation of a module about its attachment axis, relative to its parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub enum Rotation {
    /// No rotation.
    #[default]
    R0,
    /// 90 degrees, right-hand rule about the attachment direction.
    R90,
    /// 180 degrees.
    R180,
    /// 270 degrees.
    R270,
}

impl Rotation {
    /// Every rotation, in increasing angle.
    pub const ALL: [Rotation; 4] = [Rotation::R0, Rotation::R90, Rotation::R180, Rotation::R270];

    /// The angle in degrees.
    pub const fn degrees(self) -> u32 {
        match self {
            Rotation::R0 => 0,
            Rotation::R90 => 90,
            Rotation::R180 => 180,
            Rotation::R270 => 270,
        }
    }

    /// The rotation for an angle in degrees, if it is one of 0, 90, 180, 270.
    pub const fn from_degrees(deg: i64) -> Option<Rotation> {
        match deg {
            0 => Some(Rotation::R0),
            90 => Some(Rotation::R90),
            180 => Some(Rotation::R180),
            270 => Some(Rotation::R270),
            _ => None,
        }
    }

    /// Whether this rotation turns the module's up vector sideways.
    pub const fn is_quarter(self) -> bool {
        matches!(self, Rotation::R90 | Rotation::R270)
    }
}

/// The orientation of a module: where it faces and which way is its up.
///
/// Both vectors are axis-aligned unit vectors of the grid and always perpendicular.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame {
    /// Outward direction of the module, away from its parent.
    pub forward: Cell,
    /// The module's up vector.
    pub up: Cell,
}

impl Frame {
    /// The core's frame: facing +x with +z up.
    pub const CORE: Frame = Frame {
        forward: Cell::X,
        up: Cell::Z,
    };

    /// `up x forward`.
    pub const fn left(self) -> Cell {
        self.up.cross(self.forward)
    }

    /// `-left`.
    pub const fn right(self) -> Cell {
        let l = self.left();
        Cell::new(-l.x, -l.y, -l.z)
    }

    /// The outward direction of a slot of a module with this frame.
    pub const fn slot_direction(self, slot: Slot) -> Cell {
        match slot {
            Slot::Front => self.forward,
            Slot::Left => self.left(),
            Slot::Right => self.right(),
            Slot::Back => Cell::new(-self.forward.x, -self.forward.y, -self.forward.z),
        }
    }

    /// The frame of a child attached through `slot` with `rotation`.
    ///
    /// The child faces along the slot direction `d`; its up is this frame's up turned about `d` by the
    /// rotation (right-hand rule). Every slot direction is perpendicular to `up`, so a quarter turn of `up`
    /// about `d` is `d x up`.
    pub const fn child(self, slot: Slot, rotation: Rotation) -> Frame {
        let d = self.slot_direction(slot);
        let quarter = d.cross(self.up);
        let up = match rotation {
            Rotation::R0 => self.up,
            Rotation::R90 => quarter,
            Rotation::R180 => Cell::new(-self.up.x, -self.up.y, -self.up.z),
            Rotation::R270 => Cell::new(-quarter.x, -quarter.y, -quarter.z),
        };
        Frame { forward: d, up }
    }
}

/// An attachment point of a module. The core has all four, a brick front/left/right, a joint front.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Slot {
    /// Along the module's forward vector.
    Front,
    /// Along the module's left vector.
    Left,
    /// Along the module's right vector.
    Right,
    /// Opposite the forward vector (core only).
    Back,
}

impl Slot {
    /// Every slot, in the canonical order used for iteration and for the joint order of a body.
    pub const ALL: [Slot; 4] = [Slot::Front, Slot::Left, Slot::Right, Slot::Back];

    /// Index into per-slot arrays.
    pub const fn index(self) -> usize {
        match self {
            Slot::Front => 0,
            Slot::Left => 1,
            Slot::Right => 2,
            Slot::Back => 3,
        }
    }

    /// The name used in body files.
    pub const fn name(self) -> &'static str {
        match self {
            Slot::Front => "front",
            Slot::Left => "left",
            Slot::Right => "right",
            Slot::Back => "back",
        }
    }

    /// The slot for a body-file name.
    pub fn from_name(name: &str) -> Option<Slot> {
        Slot::ALL.into_iter().find(|s| s.name() == name)
    }
}

impl fmt::Display for Slot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_slots_point_along_the_axes() {
        let f = Frame::CORE;
        assert_eq!(f.slot_direction(Slot::Front), Cell::X);
        assert_eq!(f.slot_direction(Slot::Left), Cell::Y);
        assert_eq!(f.slot_direction(Slot::Back), -Cell::X);
        assert_eq!(f.slot_direction(Slot::Right), -Cell::Y);
    }

    #[test]
    fn quarter_turn_on_the_front_makes_left_point_up() {
        let brick = Frame::CORE.child(Slot::Front, Rotation::R90);
        assert_eq!(brick.forward, Cell::X);
        assert_eq!(brick.up, -Cell::Y);
        assert_eq!(brick.left(), Cell::Z);
        assert_eq!(brick.right(), -Cell::Z);
    }

    #[test]
    fn rotations_compose_back_to_level() {
        let j = Frame::CORE.child(Slot::Back, Rotation::R90);
        let b = j.child(Slot::Front, Rotation::R270);
        assert_eq!(b.up, Cell::Z);
        assert_eq!(b.forward, -Cell::X);
        let flipped = Frame::CORE.child(Slot::Left, Rotation::R180);
        assert_eq!(flipped.up, -Cell::Z);
    }
}
