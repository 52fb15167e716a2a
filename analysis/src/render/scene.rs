//! The boxes of a body in its start pose, in world coordinates (m), resting on the ground (z = 0).

use robot::{Body, ModuleKind};
use sim::geometry::{self, LocalBox};

/// What a box is part of, which decides its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Part {
    /// The core module.
    Core,
    /// A brick.
    Brick,
    /// Either half of a joint module.
    Joint,
}

impl Part {
    /// Every part, in drawing-legend order.
    pub const ALL: [Part; 3] = [Part::Core, Part::Brick, Part::Joint];

    /// The part a module of `kind` is drawn as.
    pub fn of(kind: ModuleKind) -> Part {
        match kind {
            ModuleKind::Core => Part::Core,
            ModuleKind::Brick => Part::Brick,
            ModuleKind::Joint => Part::Joint,
        }
    }

    /// Its colour, fully lit (saturated hues, so that shading keeps them apart from each other and from
    /// the grey ground).
    pub fn colour(self) -> [u8; 3] {
        match self {
            Part::Core => [235, 180, 30],
            Part::Brick => [50, 110, 215],
            Part::Joint => [215, 55, 50],
        }
    }
}

/// One box: its eight corners (bit 0 of the index: +forward, bit 1: +left, bit 2: +up).
#[derive(Debug, Clone, PartialEq)]
pub struct Cuboid {
    /// What it belongs to.
    pub part: Part,
    /// Index of its module in [`Body::modules`].
    pub module: usize,
    /// Corners in world coordinates (m).
    pub corners: [[f64; 3]; 8],
}

/// A line drawn over the boxes: a joint's hinge axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// End points in world coordinates (m).
    pub ends: [[f64; 3]; 2],
}

/// Everything a picture shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The boxes of every module.
    pub cuboids: Vec<Cuboid>,
    /// The hinge axis of every joint.
    pub axes: Vec<Axis>,
}

impl Scene {
    /// The body in its start pose: modules in their grid cells, lifted so the lowest point touches the
    /// ground.
    pub fn of_body(body: &Body) -> Scene {
        let mut cuboids = Vec::new();
        let mut axes = Vec::new();
        for (i, m) in body.modules().iter().enumerate() {
            let parts = geometry::parts(m.kind);
            for b in std::iter::once(parts.parent_side).chain(parts.child_side) {
                cuboids.push(Cuboid {
                    part: Part::of(m.kind),
                    module: i,
                    corners: corners(m, &b),
                });
            }
            if m.kind == ModuleKind::Joint {
                // The hinge turns about the module's left axis through its cell centre; drawn a little
                // longer than the joint is wide so that it shows on both sides.
                let w = 0.65 * geometry::JOINT_WIDTH;
                axes.push(Axis {
                    ends: [-w, w].map(|l| geometry::to_world(m.frame, m.cell, [0.0, l, 0.0])),
                });
            }
        }
        let lowest = cuboids
            .iter()
            .flat_map(|c| c.corners.iter().map(|p| p[2]))
            .fold(f64::INFINITY, f64::min);
        let lift = |p: &mut [f64; 3]| p[2] -= lowest;
        cuboids
            .iter_mut()
            .for_each(|c| c.corners.iter_mut().for_each(lift));
        axes.iter_mut()
            .for_each(|a| a.ends.iter_mut().for_each(lift));
        Scene { cuboids, axes }
    }

    /// The smallest and largest world coordinates of the boxes.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in self.cuboids.iter().flat_map(|c| c.corners.iter()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    }
}

/// The corners of box `b` of module `m`.
fn corners(m: &robot::body::PlacedModule, b: &LocalBox) -> [[f64; 3]; 8] {
    std::array::from_fn(|i| {
        let sign = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
        let local = [0, 1, 2].map(|k| b.centre[k] + sign(k) * b.half[k]);
        geometry::to_world(m.frame, m.cell, local)
    })
}

/// The six faces of a cuboid as corner indices, counter-clockwise seen from outside.
pub const FACES: [[usize; 4]; 6] = [
    [0, 4, 6, 2], // -forward
    [1, 3, 7, 5], // +forward
    [0, 1, 5, 4], // -left
    [2, 6, 7, 3], // +left
    [0, 2, 3, 1], // -up
    [4, 5, 7, 6], // +up
];
