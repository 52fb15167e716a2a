//! From world coordinates to the picture: a view direction, a projection, and the fit to the image.

use super::floor::{Tilt, to_simulation};

/// How depth shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Projection {
    /// Parallel projection: sizes do not shrink with distance, so cells can be compared across the body.
    Isometric,
    /// A pinhole camera about five body sizes away.
    Perspective,
}

/// Where the picture is seen from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Angle about the vertical axis, from +x towards +y (radians).
    pub azimuth: f64,
    /// Angle above the ground plane (radians); pi/2 looks straight down.
    pub elevation: f64,
    /// Parallel or pinhole.
    pub projection: Projection,
}

impl Default for Camera {
    /// Seen from the front left and above, like the usual isometric drawing.
    fn default() -> Self {
        Camera {
            azimuth: (-55.0f64).to_radians(),
            elevation: 30.0f64.to_radians(),
            projection: Projection::Isometric,
        }
    }
}

impl Camera {
    /// Straight down from above, parallel: each grid cell is a square of the picture.
    pub fn top_down() -> Camera {
        Camera {
            azimuth: 0.0,
            elevation: std::f64::consts::FRAC_PI_2,
            projection: Projection::Isometric,
        }
    }

    /// The view basis: towards the eye, screen right and screen up (unit vectors).
    pub fn basis(&self) -> [[f64; 3]; 3] {
        let (se, ce) = self.elevation.sin_cos();
        let (sa, ca) = self.azimuth.sin_cos();
        let eye = [ce * ca, ce * sa, se];
        let right = [-sa, ca, 0.0];
        // up = eye x right
        let up = [
            eye[1] * right[2] - eye[2] * right[1],
            eye[2] * right[0] - eye[0] * right[2],
            eye[0] * right[1] - eye[1] * right[0],
        ];
        [eye, right, up]
    }
}

/// A camera fitted to a scene: world point to pixel, and depth for drawing order.
#[derive(Debug, Clone)]
pub struct View {
    basis: [[f64; 3]; 3],
    centre: [f64; 3],
    /// Distance from the centre to the eye (perspective only), in metres.
    distance: Option<f64>,
    scale: f64,
    offset: [f64; 2],
    size: [u32; 2],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl View {
    /// A view of the points `extent` (every point that must show) by `camera`, filling a `size` picture with
    /// a margin.
    pub fn fit(camera: &Camera, extent: &[[f64; 3]], size: [u32; 2]) -> View {
        View::fit_in(camera, None, extent, size)
    }

    /// [`View::fit`] of a scene shown turned by `tilt` ([`super::floor::tilt`]): the camera is where
    /// `camera` says in the display, so in the simulation's frame (the scene's) its basis is turned back.
    pub fn fit_in(
        camera: &Camera,
        tilt: Option<&Tilt>,
        extent: &[[f64; 3]],
        size: [u32; 2],
    ) -> View {
        let basis = match tilt {
            None => camera.basis(),
            Some(t) => camera.basis().map(|b| to_simulation(t, b)),
        };
        let n = extent.len().max(1) as f64;
        let mut centre = [0.0; 3];
        for p in extent {
            for k in 0..3 {
                centre[k] += p[k] / n;
            }
        }
        let radius = extent
            .iter()
            .map(|p| dot(sub(*p, centre), sub(*p, centre)).sqrt())
            .fold(0.0, f64::max)
            .max(1e-3);
        let distance = match camera.projection {
            Projection::Isometric => None,
            Projection::Perspective => Some(5.0 * radius),
        };
        let mut view = View {
            basis,
            centre,
            distance,
            scale: 1.0,
            offset: [0.0; 2],
            size,
        };
        let projected: Vec<[f64; 2]> = extent.iter().map(|p| view.plane(*p)).collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &projected {
            for k in 0..2 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let margin = 0.06;
        let usable = [0, 1].map(|k| f64::from(size[k]) * (1.0 - 2.0 * margin));
        let span = [0, 1].map(|k| (hi[k] - lo[k]).max(1e-9));
        view.scale = (usable[0] / span[0]).min(usable[1] / span[1]);
        // Centre the projected extent in the picture.
        view.offset = [0, 1].map(|k| {
            f64::from(size[k]) / 2.0
                - view.scale * (lo[k] + hi[k]) / 2.0 * if k == 0 { 1.0 } else { -1.0 }
        });
        view
    }

    /// The same view with every pixel moved by `by` (right, down).
    pub fn shifted(&self, by: [f64; 2]) -> View {
        let mut v = self.clone();
        v.offset = [v.offset[0] + by[0], v.offset[1] + by[1]];
        v
    }

    /// Towards the eye, in the scene's frame (unit length).
    pub fn eye(&self) -> [f64; 3] {
        self.basis[0]
    }

    /// Whether the ground plane z = 0 of the scene is seen from above (not edge-on or from below).
    pub fn sees_ground(&self) -> bool {
        self.basis[0][2] > 0.0
    }

    /// The picture's size in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// Screen-plane coordinates before scaling (right, up).
    fn plane(&self, p: [f64; 3]) -> [f64; 2] {
        let [_, right, up] = self.basis;
        let d = sub(p, self.centre);
        let (x, y) = (dot(d, right), dot(d, up));
        match self.distance {
            None => [x, y],
            Some(dist) => {
                let f = dist / (dist - self.depth(p)).max(1e-6);
                [x * f, y * f]
            }
        }
    }

    /// Pixel coordinates of a world point (x right, y down).
    pub fn pixel(&self, p: [f64; 3]) -> [f64; 2] {
        let [x, y] = self.plane(p);
        [
            self.offset[0] + self.scale * x,
            self.offset[1] - self.scale * y,
        ]
    }

    /// Distance towards the eye (larger is nearer).
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        dot(sub(p, self.centre), self.basis[0])
    }

    /// Whether a face with outward `normal` at `point` faces the eye.
    pub fn faces_eye(&self, point: [f64; 3], normal: [f64; 3]) -> bool {
        let towards = match self.distance {
            None => self.basis[0],
            Some(dist) => {
                let eye = [0, 1, 2].map(|k| self.centre[k] + dist * self.basis[0][k]);
                sub(eye, point)
            }
        };
        dot(normal, towards) > 0.0
    }
}

/// `a - b`.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
