//! The ground of an [`Environment`] in the world: its colliders, the gravity it implies, and its height under
//! a point (for the start pose and the check that no part went through it). The pictures of a robot draw
//! their ground from the same [`Terrain`] (its height, terraces and start pose).
//!
//! A slope is simulated in the slope's own frame: the ground stays the plane z = 0 and gravity tilts. That is
//! the same physics as a tilted plane, keeps every measure in the ground's frame (speed along the surface,
//! balance relative to it), and needs no start pose of its own. Rough ground is a heightfield of a smooth
//! random function; steps are square terraces of boxes rising outward from the start.

use crate::geometry;
use crate::layout::Layout;
use evaluation::{Environment, GROUND_FRICTION, Ground};
use rapier3d::math::{Pose, Real, Rotation, Vec3};
use rapier3d::prelude::*;

/// Half the side of the square of rough ground or steps around the start (m): more than any robot covers in
/// the longest evaluation at the speeds evolution reaches (tens of cm/s).
pub const HALF_EXTENT: f64 = 12.0;

/// Waves summed into rough ground.
const WAVES: usize = 6;

/// The ground of one evaluation.
#[derive(Debug, Clone)]
pub struct Terrain {
    shape: Shape,
    friction: f64,
}

#[derive(Debug, Clone)]
enum Shape {
    /// The plane z = 0 under gravity `gravity`.
    Plane { gravity: [f64; 3] },
    /// A heightfield of `waves`, `amplitude` its largest height, sampled every `cell` m.
    Rough {
        waves: Vec<Wave>,
        amplitude: f64,
        cell: f64,
    },
    /// Terraces `height` above each other and `depth` deep.
    Steps { height: f64, depth: f64 },
}

/// One terrace of steps: the square ring between `inner` and `outer` (half sides, m) with its tread at
/// `top` (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terrace {
    /// Half the side of the square the terrace surrounds (its riser).
    pub inner: f64,
    /// Half the side of its outer edge.
    pub outer: f64,
    /// The height of its tread.
    pub top: f64,
}

/// One sinusoid of rough ground: height w sin(k · p + phase), the weights summing to 1.
#[derive(Debug, Clone, Copy)]
struct Wave {
    k: [f64; 2],
    phase: f64,
    weight: f64,
}

impl Terrain {
    /// The ground of `environment`.
    pub fn new(environment: &Environment) -> Terrain {
        let shape = match environment.ground {
            Ground::Flat => Shape::Plane {
                gravity: [0.0, 0.0, geometry::GRAVITY],
            },
            Ground::Slope { angle, direction } => {
                // Gravity pulls down the slope, away from `direction`, and into it.
                let (a, d) = (angle.to_radians(), direction.to_radians());
                let g = -geometry::GRAVITY;
                Shape::Plane {
                    gravity: [-g * a.sin() * d.cos(), -g * a.sin() * d.sin(), -g * a.cos()],
                }
            }
            Ground::Rough {
                amplitude,
                wavelength,
                seed,
            } => Shape::Rough {
                waves: waves(wavelength, seed),
                amplitude,
                cell: (wavelength / 8.0).max(2.0 * HALF_EXTENT / 1024.0),
            },
            Ground::Steps { height, depth } => Shape::Steps { height, depth },
        };
        Terrain {
            shape,
            friction: environment.friction,
        }
    }

    /// Gravity in the world's frame (m/s²).
    pub fn gravity(&self) -> Vec3 {
        let g = self.gravity_components();
        Vec3::new(g[0] as Real, g[1] as Real, g[2] as Real)
    }

    /// Gravity in the world's frame (m/s²), in full precision: what an exported model writes.
    pub fn gravity_components(&self) -> [f64; 3] {
        match &self.shape {
            Shape::Plane { gravity } => *gravity,
            _ => [0.0, 0.0, geometry::GRAVITY],
        }
    }

    /// The ground's friction coefficient.
    pub fn friction(&self) -> f64 {
        self.friction
    }

    /// The ground's solid shapes, for a model another simulator loads.
    pub fn surface(&self) -> Surface {
        match &self.shape {
            Shape::Plane { .. } => Surface::Plane { boxes: Vec::new() },
            Shape::Rough { cell, .. } => {
                let (side, n) = self.grid(*cell);
                let heights = (0..n)
                    .flat_map(|i| (0..n).map(move |j| (i, j)))
                    .map(|(i, j)| {
                        let (x, y) = grid_point(side, *cell, i, j);
                        self.height_at(x, y)
                    })
                    .collect();
                Surface::Heightfield {
                    side,
                    samples: n,
                    heights,
                }
            }
            Shape::Steps { height, depth } => Surface::Plane {
                boxes: terrace_boxes(*height, *depth),
            },
        }
    }

    /// The height of the ground at (x, y) (m).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        match &self.shape {
            Shape::Plane { .. } => 0.0,
            Shape::Rough {
                waves, amplitude, ..
            } => amplitude * field(waves, x, y),
            Shape::Steps { height, depth } => height * terrace(x, y, *depth) as f64,
        }
    }

    /// The distance between the heightfield's samples of rough ground (m); none for other grounds.
    pub fn cell(&self) -> Option<f64> {
        match &self.shape {
            Shape::Rough { cell, .. } => Some(*cell),
            _ => None,
        }
    }

    /// The terraces of steps around the central plateau, inside out; none for other grounds.
    pub fn terraces(&self) -> Vec<Terrace> {
        match &self.shape {
            Shape::Steps { height, depth } => terraces(*height, *depth),
            _ => Vec::new(),
        }
    }

    /// How far to raise `layout` (which starts just above z = 0) so that it starts just above the ground
    /// under its footprint: the world's start pose, and the pictures' of a robot in this environment.
    pub fn start_lift(&self, layout: &Layout) -> f64 {
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for b in &layout.boxes {
            let centre = [
                layout.parts[b.part][0] + b.offset[0],
                layout.parts[b.part][1] + b.offset[1],
            ];
            let reach = b.half.iter().fold(0.0, |r: f64, h| r.max(*h)) * 3f64.sqrt();
            for k in 0..2 {
                min[k] = min[k].min(centre[k] - reach);
                max[k] = max[k].max(centre[k] + reach);
            }
        }
        if min[0] > max[0] {
            return 0.0;
        }
        self.highest_under(min, max)
    }

    /// The highest the ground's surface reaches over the rectangle from `min` to `max` (x, y), or above it:
    /// lifting a robot whose footprint this is by this much keeps it clear of the ground.
    pub fn highest_under(&self, min: [f64; 2], max: [f64; 2]) -> f64 {
        match &self.shape {
            Shape::Plane { .. } => 0.0,
            Shape::Rough { cell, .. } => {
                // The heightfield is linear between its vertices, so its highest point over the rectangle is
                // a vertex of a cell the rectangle touches.
                let (mut highest, cell) = (f64::NEG_INFINITY, *cell);
                let (i0, i1) = ((min[0] / cell).floor(), (max[0] / cell).ceil());
                let (j0, j1) = ((min[1] / cell).floor(), (max[1] / cell).ceil());
                let mut i = i0;
                while i <= i1 {
                    let mut j = j0;
                    while j <= j1 {
                        highest = highest.max(self.height_at(i * cell, j * cell));
                        j += 1.0;
                    }
                    i += 1.0;
                }
                highest
            }
            Shape::Steps { .. } => {
                let corners = [
                    (min[0], min[1]),
                    (min[0], max[1]),
                    (max[0], min[1]),
                    (max[0], max[1]),
                ];
                corners
                    .iter()
                    .map(|&(x, y)| self.height_at(x, y))
                    .fold(0.0, f64::max)
            }
        }
    }

    /// Inserts the ground's colliders on the fixed body `ground`, meeting `groups`.
    pub fn insert(
        &self,
        world: &mut PhysicsWorld,
        ground: RigidBodyHandle,
        groups: InteractionGroups,
    ) {
        let mut surface = |shape: SharedShape, pose: Pose| {
            let mut c = ColliderBuilder::new(shape)
                .position(pose)
                .friction(self.friction as Real)
                .collision_groups(groups);
            if self.friction != GROUND_FRICTION {
                // The contact's coefficient is the ground's (the modules' is 1, the largest allowed);
                // the default keeps the rule every evaluation before environments had.
                c = c.friction_combine_rule(CoefficientCombineRule::Min);
            }
            world.insert_collider(c, Some(ground));
        };
        match &self.shape {
            Shape::Plane { .. } => surface(SharedShape::halfspace(Vec3::Z), Pose::IDENTITY),
            Shape::Rough { cell, .. } => {
                let (heights, side) = self.heights(*cell);
                let scale = Vec3::new(side as Real, 1.0, side as Real);
                // The heightfield lies in its x-z plane with y up: turned a quarter about x, its y is the
                // world's z and its z the world's -y.
                let turn = Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2 as Real);
                surface(
                    SharedShape::heightfield(heights, scale),
                    Pose::from_parts(Vec3::ZERO, turn),
                );
            }
            Shape::Steps { height, depth } => {
                surface(SharedShape::halfspace(Vec3::Z), Pose::IDENTITY);
                for (half, centre) in terrace_boxes(*height, *depth) {
                    let v = |p: [f64; 3]| Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real);
                    surface(
                        SharedShape::cuboid(half[0] as Real, half[1] as Real, half[2] as Real),
                        Pose::from_parts(v(centre), Rotation::IDENTITY),
                    );
                }
            }
        }
    }

    /// The heightfield's heights (rows along its z, the world's -y; columns along x) and its side (m).
    fn heights(&self, cell: f64) -> (Array2<Real>, f64) {
        let (side, n) = self.grid(cell);
        let mut heights = Array2::zeros(n, n);
        for j in 0..n {
            for i in 0..n {
                let (x, y) = grid_point(side, cell, i, j);
                heights[(i, j)] = self.height_at(x, y) as Real;
            }
        }
        (heights, side)
    }

    /// The side (m) and the samples along each side of the heightfield of rough ground sampled every `cell`.
    fn grid(&self, cell: f64) -> (f64, usize) {
        let n = (2.0 * HALF_EXTENT / cell).ceil() as usize + 1;
        ((n - 1) as f64 * cell, n)
    }
}

/// The point (x, y) of sample (`i`, `j`) of a heightfield `side` m wide: rows from +y down, columns from -x.
fn grid_point(side: f64, cell: f64, i: usize, j: usize) -> (f64, f64) {
    (-side / 2.0 + j as f64 * cell, side / 2.0 - i as f64 * cell)
}

/// The solid shapes of a ground, for a model another simulator loads.
#[derive(Debug, Clone, PartialEq)]
pub enum Surface {
    /// The plane z = 0, and boxes on it (steps): (half extents, centre) each.
    Plane { boxes: Vec<([f64; 3], [f64; 3])> },
    /// A square heightfield centred on the start, `side` m wide, linear between `samples` x `samples`
    /// heights (m), row-major, rows from +y down to -y, each from -x to +x.
    Heightfield {
        side: f64,
        samples: usize,
        heights: Vec<f64>,
    },
}

/// The terrace a point is on: 0 within `depth` / 2 of the start in x and y, then one more every `depth`.
fn terrace(x: f64, y: f64, depth: f64) -> u32 {
    let r = x.abs().max(y.abs());
    ((r + depth / 2.0) / depth).floor().min(f64::from(u32::MAX)) as u32
}

/// Every terrace of steps `height` high and `depth` deep out to [`HALF_EXTENT`], inside out.
fn terraces(height: f64, depth: f64) -> Vec<Terrace> {
    let mut out = Vec::new();
    let mut k = 1u32;
    loop {
        let inner = depth / 2.0 + f64::from(k - 1) * depth;
        if inner >= HALF_EXTENT {
            break;
        }
        out.push(Terrace {
            inner,
            outer: inner + depth,
            top: f64::from(k) * height,
        });
        k += 1;
    }
    out
}

/// The boxes of every terrace: (half extents, centre), each from 1 m below the ground up to its top.
fn terrace_boxes(height: f64, depth: f64) -> Vec<([f64; 3], [f64; 3])> {
    let mut boxes = Vec::new();
    for Terrace { inner, outer, top } in terraces(height, depth) {
        let (hz, cz) = ((top + 1.0) / 2.0, (top - 1.0) / 2.0);
        let (mid, half_tread) = ((inner + outer) / 2.0, depth / 2.0);
        // Two strips across the whole terrace in y, two between them in x.
        for s in [-1.0, 1.0] {
            boxes.push(([half_tread, outer, hz], [s * mid, 0.0, cz]));
            boxes.push(([inner, half_tread, hz], [0.0, s * mid, cz]));
        }
    }
    boxes
}

/// The waves of rough ground of `wavelength` from `seed`: directions, wavelengths within ±30 % and phases
/// drawn from a SplitMix64 stream of the seed, so that one seed is one ground on every machine.
fn waves(wavelength: f64, seed: u64) -> Vec<Wave> {
    let mut state = seed ^ 0x5eed_6a0d_0000_0000;
    let mut uniform = move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    let weight = 1.0 / WAVES as f64;
    (0..WAVES)
        .map(|_| {
            let angle = std::f64::consts::TAU * uniform();
            let length = wavelength * (0.7 + 0.6 * uniform());
            let k = std::f64::consts::TAU / length;
            Wave {
                k: [k * angle.cos(), k * angle.sin()],
                phase: std::f64::consts::TAU * uniform(),
                weight,
            }
        })
        .collect()
}

/// The sum of the waves at (x, y), in [-1, 1].
fn field(waves: &[Wave], x: f64, y: f64) -> f64 {
    waves
        .iter()
        .map(|w| w.weight * (w.k[0] * x + w.k[1] * y + w.phase).sin())
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_ground_is_the_plane_under_plain_gravity() {
        let t = Terrain::new(&Environment::default());
        assert_eq!(t.gravity(), Vec3::new(0.0, 0.0, geometry::GRAVITY as Real));
        assert_eq!(t.height_at(3.0, -2.0), 0.0);
    }

    #[test]
    fn a_slope_tilts_gravity_down_and_away_from_its_uphill_direction() {
        let slope = |angle, direction| Environment {
            ground: Ground::Slope { angle, direction },
            ..Environment::default()
        };
        let g = Terrain::new(&slope(30.0, 0.0)).gravity();
        assert!((f64::from(g.length()) - 9.81).abs() < 1e-5);
        assert!((f64::from(g.x) + 9.81 * 0.5).abs() < 1e-5 && g.y.abs() < 1e-6);
        let g = Terrain::new(&slope(10.0, 90.0)).gravity();
        assert!(g.y < 0.0 && g.x.abs() < 1e-6, "{g:?}");
    }

    #[test]
    fn rough_ground_is_seeded_bounded_and_bumpy_at_its_wavelength() {
        let rough = |seed| {
            Terrain::new(&Environment {
                ground: Ground::Rough {
                    amplitude: 0.05,
                    wavelength: 0.5,
                    seed,
                },
                ..Environment::default()
            })
        };
        let (a, b) = (rough(1), rough(2));
        let samples: Vec<f64> = (0..200)
            .map(|k| a.height_at(k as f64 * 0.037, 0.3))
            .collect();
        assert!(samples.iter().all(|h| h.abs() <= 0.05));
        assert!(samples.iter().any(|h| h.abs() > 0.01), "{samples:?}");
        assert_eq!(a.height_at(1.0, 2.0), rough(1).height_at(1.0, 2.0));
        assert_ne!(a.height_at(1.0, 2.0), b.height_at(1.0, 2.0));
        // The highest point under a rectangle is at least every point of it.
        let top = a.highest_under([-0.2, -0.1], [0.3, 0.25]);
        for k in 0..50 {
            let (x, y) = (-0.2 + 0.01 * k as f64, -0.1 + 0.007 * k as f64);
            assert!(a.height_at(x, y) <= top + 1e-3, "{x} {y}");
        }
    }

    #[test]
    fn steps_rise_one_height_per_depth_outward() {
        let t = Terrain::new(&Environment {
            ground: Ground::Steps {
                height: 0.03,
                depth: 0.4,
            },
            ..Environment::default()
        });
        assert_eq!(t.height_at(0.1, -0.15), 0.0);
        assert!((t.height_at(0.3, 0.0) - 0.03).abs() < 1e-12);
        assert!((t.height_at(-0.1, -0.7) - 0.06).abs() < 1e-12);
        assert!((t.highest_under([-0.3, -0.1], [0.1, 0.1]) - 0.03).abs() < 1e-12);
        let boxes = terrace_boxes(0.03, 0.4);
        assert_eq!(boxes.len(), 4 * 30);
        // The terraces the pictures draw are the ground's: each tread at its top, its riser at its inner edge.
        let terraces = t.terraces();
        assert_eq!(terraces.len(), 30);
        for (k, r) in terraces.iter().enumerate() {
            assert_eq!(t.height_at((r.inner + r.outer) / 2.0, 0.0), r.top);
            assert_eq!(t.height_at(0.0, r.outer - 1e-9), r.top);
            let below = if k == 0 { 0.0 } else { terraces[k - 1].top };
            assert_eq!(t.height_at(r.inner - 1e-9, 0.0), below, "{k}");
        }
    }
}
