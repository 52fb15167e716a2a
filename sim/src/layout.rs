//! Where every box of a body sits at t = 0: which rigid part carries it and where on that part.
//!
//! The world is built from this layout ([`crate::world::build`]) and pictures of the start pose and of
//! recorded frames are drawn from it, so the two cannot disagree. Modules rigidly attached share one
//! rigid part; a joint is cut at its hinge, its frame half on the parent's part, its servo half on a part of
//! its own whose origin is the hinge point. Every part starts unrotated, so at rest a part's axes are the
//! world's axes.

use crate::geometry::{self, LocalBox};
use robot::body::PlacedModule;
use robot::{Body, ModuleKind};

/// Which side of its module's hinge a box is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The whole of a core or brick, or a joint's frame half, fixed to the parent's part.
    Parent,
    /// A joint's servo half, carried by the hinge.
    Child,
}

/// One box of a module, placed on its rigid part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedBox {
    /// Index of its module in [`Body::modules`].
    pub module: usize,
    /// The module's kind.
    pub kind: ModuleKind,
    /// Which half of the module it is.
    pub side: Side,
    /// Index of the rigid part that carries it, in [`Layout::parts`].
    pub part: usize,
    /// Its centre relative to the part's origin, in the part's frame (m).
    pub offset: [f64; 3],
    /// Its forward, left and up axes in the part's frame (unit vectors).
    pub axes: [[f64; 3]; 3],
    /// Half extents along those axes (m), collider margin taken off.
    pub half: [f64; 3],
    /// Mass (kg).
    pub mass: f64,
}

impl PlacedBox {
    /// The corner on the `signs` side (each +1 or -1, along forward, left, up), in the part's frame.
    pub fn corner(&self, signs: [f64; 3]) -> [f64; 3] {
        let mut p = self.offset;
        for ((axis, h), s) in self.axes.iter().zip(self.half).zip(signs) {
            for (pk, ak) in p.iter_mut().zip(axis) {
                *pk += ak * s * h;
            }
        }
        p
    }
}

/// A hinge between two rigid parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlacedHinge {
    /// Index of its joint module in [`Body::modules`].
    pub module: usize,
    /// The part on the parent's side.
    pub parent: usize,
    /// The part it carries, whose origin is the hinge point.
    pub child: usize,
    /// The hinge point relative to the parent part's origin (m).
    pub anchor: [f64; 3],
    /// The hinge axis (the joint's left vector), the same in both parts' frames at rest.
    pub axis: [f64; 3],
}

/// The boxes of a body on its rigid parts, and where the parts start.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Where each rigid part's origin starts (world, m): the core's centre first, then each joint's hinge
    /// point in body joint order. The body is raised so that its lowest point is
    /// [`geometry::START_CLEARANCE`] above the ground.
    pub parts: Vec<[f64; 3]>,
    /// Every box, in the order the world adds their colliders (module by module, parent side first).
    pub boxes: Vec<PlacedBox>,
    /// Every hinge, in body joint order.
    pub hinges: Vec<PlacedHinge>,
}

/// A rigid part's pose in the world: position of its origin and rotation from its frame to the world's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PartPose {
    /// Origin (m).
    pub position: [f64; 3],
    /// Unit quaternion (x, y, z, w).
    pub rotation: [f64; 4],
}

impl PartPose {
    /// Unrotated at `position`.
    pub fn at(position: [f64; 3]) -> PartPose {
        PartPose {
            position,
            rotation: [0.0, 0.0, 0.0, 1.0],
        }
    }

    /// A point given in the part's frame, in world coordinates.
    pub fn apply(&self, local: [f64; 3]) -> [f64; 3] {
        let [x, y, z, w] = self.rotation;
        let q = [x, y, z];
        // v' = v + 2 w (q x v) + 2 q x (q x v)
        let c = cross(q, local);
        let cc = cross(q, c);
        [0, 1, 2].map(|k| self.position[k] + local[k] + 2.0 * (w * c[k] + cc[k]))
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

impl Layout {
    /// The layout of `body` at t = 0.
    pub fn of(body: &Body) -> Layout {
        let modules = body.modules();
        let lift = geometry::START_CLEARANCE - lowest_point(modules);
        let mut parts: Vec<[f64; 3]> = Vec::new();
        let mut boxes = Vec::new();
        let mut hinges = Vec::new();
        // `out_part[i]`: the part children of module i attach to (a joint's own child-side part).
        let mut out_part: Vec<usize> = vec![0; modules.len()];
        for (i, m) in modules.iter().enumerate() {
            let centre = geometry::cell_centre(m.cell);
            let centre = [centre[0], centre[1], centre[2] + lift];
            let part = match m.parent {
                // A body lists its modules in pre-order, the core first, so a parent comes before its
                // children; the world refuses a body that breaks this before it uses the layout.
                Some((parent, _)) => out_part.get(parent).copied().unwrap_or(0),
                None => {
                    parts.push(centre);
                    parts.len() - 1
                }
            };
            let origin = parts[part];
            let pieces = geometry::parts(m.kind);
            boxes.push(placed(
                i,
                m,
                Side::Parent,
                part,
                origin,
                lift,
                &pieces.parent_side,
            ));
            out_part[i] = part;
            if let Some(child_side) = pieces.child_side {
                parts.push(centre);
                let child = parts.len() - 1;
                boxes.push(placed(i, m, Side::Child, child, centre, lift, &child_side));
                out_part[i] = child;
                hinges.push(PlacedHinge {
                    module: i,
                    parent: part,
                    child,
                    anchor: [0, 1, 2].map(|k| centre[k] - origin[k]),
                    axis: m.frame.left().to_array().map(f64::from),
                });
            }
        }
        Layout {
            parts,
            boxes,
            hinges,
        }
    }

    /// Every part at its start position, unrotated.
    pub fn rest(&self) -> Vec<PartPose> {
        self.parts.iter().map(|&p| PartPose::at(p)).collect()
    }
}

/// Box `piece` of module `m` on the part whose origin is at `origin` (world, at rest, lifted by `lift`).
fn placed(
    module: usize,
    m: &PlacedModule,
    side: Side,
    part: usize,
    origin: [f64; 3],
    lift: f64,
    piece: &LocalBox,
) -> PlacedBox {
    let mut at = geometry::to_world(m.frame, m.cell, piece.centre);
    at[2] += lift;
    PlacedBox {
        module,
        kind: m.kind,
        side,
        part,
        offset: [0, 1, 2].map(|k| at[k] - origin[k]),
        axes: geometry::frame_axes(m.frame),
        half: piece.half,
        mass: piece.mass,
    }
}

/// Lowest point of the body at rest in its grid layout, before lifting (m).
fn lowest_point(modules: &[PlacedModule]) -> f64 {
    modules
        .iter()
        .flat_map(|m| {
            let p = geometry::parts(m.kind);
            [Some(p.parent_side), p.child_side]
                .into_iter()
                .flatten()
                .map(move |b| geometry::lowest_point(m.frame, m.cell, &b))
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_about_z_takes_x_to_y() {
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let pose = PartPose {
            position: [1.0, 2.0, 3.0],
            rotation: [0.0, 0.0, h, h],
        };
        let p = pose.apply([1.0, 0.0, 0.0]);
        for (a, b) in p.iter().zip([1.0, 3.0, 3.0]) {
            assert!((a - b).abs() < 1e-12, "{p:?}");
        }
    }

    #[test]
    fn the_lowest_corner_starts_just_above_the_ground() {
        let tree = robot::body::from_json(
            r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
                "children":{"front":{"module":"brick","rotation":90}}}}}"#,
        )
        .unwrap();
        let layout = Layout::of(&Body::build(&tree).unwrap());
        assert_eq!(layout.parts.len(), 2);
        assert_eq!(layout.boxes.len(), 4);
        let rest = layout.rest();
        let lowest = layout
            .boxes
            .iter()
            .flat_map(|b| {
                let pose = rest[b.part];
                (0..8).map(move |i| {
                    let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
                    pose.apply(b.corner([s(0), s(1), s(2)]))[2]
                })
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (lowest - geometry::START_CLEARANCE).abs() < 1e-12,
            "{lowest}"
        );
    }
}
