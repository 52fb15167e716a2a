//! The ground of an environment as pictures draw it, from the physics' own [`sim::Terrain`]: its heights,
//! its terraces and, for a slope, the rotation that shows the slope as one.
//!
//! A slope is simulated as tilted gravity over the plane z = 0, so in the simulation's frame the floor is
//! flat and the robot stands on it as on flat ground. Pictures turn the whole scene (ground, robot, path and
//! light together) by [`tilt`], the rotation that makes that gravity point straight down: the ground then
//! rises by the slope's angle towards its direction and the robot leans with it, as it would on a real
//! hillside. Turning the scene rather than drawing a tilted plane under an upright robot keeps every recorded
//! pose as it is and shows what the physics did: the robot upright relative to the ground it walks on. The
//! light turns with the scene, so a robot's colours are the same on every ground.

use sim::geometry::PITCH;
use sim::{Environment, Ground, Terrain};

/// A rotation for display: `rows[i]` is display axis i in the simulation's frame, so that a point p of the
/// simulation is shown at `rows · p`.
pub type Tilt = [[f64; 3]; 3];

/// The rotation that shows `environment`'s slope as a slope: about the level axis across the uphill
/// direction, by the slope's angle, so that the simulation's tilted gravity points straight down. None for
/// every other ground, which is drawn as simulated.
pub fn tilt(environment: &Environment) -> Option<Tilt> {
    let Ground::Slope { angle, direction } = environment.ground else {
        return None;
    };
    let (a, d) = (angle.to_radians(), direction.to_radians());
    // Rodrigues' formula about the unit axis u = (sin d, -cos d, 0).
    let u = [d.sin(), -d.cos(), 0.0];
    let (s, c) = a.sin_cos();
    let cross = [[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]];
    Some(std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            let identity = if i == j { c } else { 0.0 };
            identity + s * cross[i][j] + (1.0 - c) * u[i] * u[j]
        })
    }))
}

/// `v` of the display in the simulation's frame (the inverse of `tilt`, its transpose).
pub fn to_simulation(tilt: &Tilt, v: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|j| (0..3).map(|i| tilt[i][j] * v[i]).sum())
}

/// The height of `environment`'s ground at (x, y): the physics' [`Terrain::height_at`] (0 on a slope, in
/// the simulation's frame).
pub fn height_at(environment: &Environment, x: f64, y: f64) -> f64 {
    Terrain::new(environment).height_at(x, y)
}

/// Rough ground's heights sampled on a square lattice, the surface pictures draw: every
/// `step` m from the origin, with `PITCH / step` a whole number so that every so many lattice lines are the
/// ground grid's lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Relief {
    /// The lattice's spacing (m).
    pub step: f64,
    /// Lattice lines per grid pitch.
    pub per_pitch: i64,
    /// Lattice index of the first column (x = `i0` · `step`) and row (y = `j0` · `step`).
    pub origin: [i64; 2],
    /// Columns (along x) and rows (along y).
    pub count: [usize; 2],
    /// Heights (m), row by row: the sample at column i and row j is `heights[j * count[0] + i]`.
    pub heights: Vec<f64>,
}

impl Relief {
    /// The heights of rough `terrain` over the grid cells `grid` (first and last grid line along x, then
    /// along y, in pitches), sampled at the heightfield's own spacing or finer; none for other grounds.
    pub fn of(terrain: &Terrain, grid: [i64; 4]) -> Option<Relief> {
        let cell = terrain.cell()?;
        let per_pitch = (PITCH / cell).ceil().max(1.0) as i64;
        let step = PITCH / per_pitch as f64;
        let origin = [grid[0] * per_pitch, grid[2] * per_pitch];
        let count = [
            ((grid[1] - grid[0]) * per_pitch + 1).max(1) as usize,
            ((grid[3] - grid[2]) * per_pitch + 1).max(1) as usize,
        ];
        let mut heights = Vec::with_capacity(count[0] * count[1]);
        for j in 0..count[1] {
            for i in 0..count[0] {
                let [x, y] = Relief::xy(step, origin, i, j);
                heights.push(terrain.height_at(x, y));
            }
        }
        Some(Relief {
            step,
            per_pitch,
            origin,
            count,
            heights,
        })
    }

    fn xy(step: f64, origin: [i64; 2], i: usize, j: usize) -> [f64; 2] {
        [
            (origin[0] + i as i64) as f64 * step,
            (origin[1] + j as i64) as f64 * step,
        ]
    }

    /// The sample at column i and row j, in the simulation's frame (m).
    pub fn point(&self, i: usize, j: usize) -> [f64; 3] {
        let [x, y] = Relief::xy(self.step, self.origin, i, j);
        [x, y, self.heights[j * self.count[0] + i]]
    }

    /// Whether column i (`along_x` false) or row j (true) lies on a line of the ground grid.
    pub fn on_grid(&self, index: usize, along_x: bool) -> bool {
        let o = self.origin[usize::from(along_x)];
        (o + index as i64).rem_euclid(self.per_pitch) == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mul(t: &Tilt, v: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|j| t[i][j] * v[j]).sum())
    }

    #[test]
    fn the_tilt_turns_the_simulated_gravity_straight_down_and_raises_the_uphill_side() {
        for (angle, direction) in [(10.0, 0.0), (30.0, 90.0), (20.0, -135.0), (45.0, 200.0)] {
            let e = Environment {
                ground: Ground::Slope { angle, direction },
                ..Environment::default()
            };
            let t = tilt(&e).unwrap();
            let g = Terrain::new(&e).gravity();
            let down = mul(&t, [g.x, g.y, g.z].map(f64::from));
            assert!(down[0].abs() < 1e-5 && down[1].abs() < 1e-5, "{down:?}");
            assert!((down[2] + 9.81).abs() < 1e-5, "{down:?}");
            // A metre uphill along the ground is shown sin(angle) m higher.
            let d = f64::to_radians(direction);
            let up = mul(&t, [d.cos(), d.sin(), 0.0]);
            assert!((up[2] - angle.to_radians().sin()).abs() < 1e-12, "{up:?}");
            let back = to_simulation(&t, mul(&t, [0.3, -0.2, 0.7]));
            assert!((back[0] - 0.3).abs() + (back[1] + 0.2).abs() + (back[2] - 0.7).abs() < 1e-12);
        }
        assert_eq!(tilt(&Environment::default()), None);
    }

    #[test]
    fn the_relief_is_the_physics_height_at_every_sample_and_meets_the_grid_lines() {
        let e = Environment {
            ground: Ground::Rough {
                amplitude: 0.04,
                wavelength: 0.3,
                seed: 7,
            },
            ..Environment::default()
        };
        let terrain = Terrain::new(&e);
        let r = Relief::of(&terrain, [-3, 4, -2, 5]).unwrap();
        assert!(r.step <= terrain.cell().unwrap());
        assert_eq!(
            r.count,
            [7 * r.per_pitch as usize + 1, 7 * r.per_pitch as usize + 1]
        );
        for j in 0..r.count[1] {
            for i in 0..r.count[0] {
                let [x, y, z] = r.point(i, j);
                assert_eq!(z, terrain.height_at(x, y));
                assert_eq!(z, height_at(&e, x, y));
            }
        }
        let [x, y, _] = r.point(0, 0);
        assert!((x + 3.0 * PITCH).abs() < 1e-12 && (y + 2.0 * PITCH).abs() < 1e-12);
        assert!(r.on_grid(0, false) && r.on_grid(r.per_pitch as usize, true));
        assert!(!r.on_grid(1, false) || r.per_pitch == 1);
        assert_eq!(
            Relief::of(&Terrain::new(&Environment::default()), [0, 1, 0, 1]),
            None
        );
    }
}
