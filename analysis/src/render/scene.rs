//! The boxes of a body in world coordinates (m): in its start pose, or in a recorded frame of a replay, on
//! the ground of the environment it is evaluated in.

use robot::{Body, ModuleKind};
use sim::geometry;
use sim::{Environment, Layout, PartPose, Terrain};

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
    /// Where the robot is: its ground is drawn under it ([`super::floor`]).
    pub environment: Environment,
}

impl Scene {
    /// The body in its start pose, where the simulator starts it: modules in their grid cells, the lowest
    /// point [`geometry::START_CLEARANCE`] above the ground (a millimetre, not visible).
    pub fn of_body(body: &Body) -> Scene {
        let layout = Layout::of(body);
        Scene::posed(&layout, &layout.rest())
    }

    /// The body in the start pose the simulator gives it in `environment`: raised just above the highest
    /// ground under its footprint, on that ground.
    pub fn of_body_in(body: &Body, environment: &Environment) -> Scene {
        Scene::start(&Layout::of(body), environment)
    }

    /// The start pose of `layout` in `environment` ([`Scene::of_body_in`]).
    pub fn start(layout: &Layout, environment: &Environment) -> Scene {
        let lift = Terrain::new(environment).start_lift(layout);
        let rest: Vec<PartPose> = layout
            .rest()
            .into_iter()
            .map(|mut p| {
                p.position[2] += lift;
                p
            })
            .collect();
        Scene::posed(layout, &rest).on(*environment)
    }

    /// The same boxes on the ground of `environment` (their poses are the simulation's already).
    pub fn on(self, environment: Environment) -> Scene {
        Scene {
            environment,
            ..self
        }
    }

    /// The boxes of `layout` with its rigid parts at `poses` (in [`Layout::parts`] order, as a recorded
    /// frame gives them); parts without a pose stay where they start.
    pub fn posed(layout: &Layout, poses: &[PartPose]) -> Scene {
        let pose = |part: usize| {
            poses.get(part).copied().unwrap_or_else(|| {
                PartPose::at(layout.parts.get(part).copied().unwrap_or([0.0; 3]))
            })
        };
        let cuboids = layout
            .boxes
            .iter()
            .map(|b| {
                let p = pose(b.part);
                Cuboid {
                    part: Part::of(b.kind),
                    module: b.module,
                    corners: std::array::from_fn(|i| {
                        let sign = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
                        p.apply(b.corner([sign(0), sign(1), sign(2)]))
                    }),
                }
            })
            .collect();
        // The hinge turns about the joint's left axis through the hinge point (its servo half's origin);
        // drawn a little longer than the joint is wide so that it shows on both sides.
        let w = 0.65 * geometry::JOINT_WIDTH;
        let axes = layout
            .hinges
            .iter()
            .map(|h| {
                let p = pose(h.child);
                Axis {
                    ends: [-w, w].map(|l| p.apply(h.axis.map(|a| a * l))),
                }
            })
            .collect();
        Scene {
            cuboids,
            axes,
            environment: Environment::default(),
        }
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

/// The six faces of a cuboid as corner indices, counter-clockwise seen from outside.
pub const FACES: [[usize; 4]; 6] = [
    [0, 4, 6, 2], // -forward
    [1, 3, 7, 5], // +forward
    [0, 1, 5, 4], // -left
    [2, 6, 7, 3], // +left
    [0, 2, 3, 1], // -up
    [4, 5, 7, 6], // +up
];
