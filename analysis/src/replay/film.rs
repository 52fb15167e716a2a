//! A replay's frames as pictures: a camera that follows the core at a fixed scale, the ground of the
//! environment under it, the core's path so far on the ground, and the time and speed in the top left
//! corner.

use super::Replay;
use crate::render::floor::{self, Tilt};
use crate::render::{Camera, Ground, Overlay, Picture, Projection, Scene, View, picture_with};
use sim::Terrain;
use sim::geometry::PITCH;

/// Every frame of a replay, ready to draw.
#[derive(Debug, Clone)]
pub struct Film {
    /// The boxes of each frame.
    pub scenes: Vec<Scene>,
    /// The time of each frame (s).
    pub times: Vec<f64>,
    /// The core's centre in each frame (m).
    pub core: Vec<[f64; 3]>,
    /// Where the camera looks in each frame (x, y, m): the core's position averaged over
    /// [`CAMERA_SMOOTHING`] either side, so the camera follows the robot but not the sway of its gait.
    pub centre: Vec<[f64; 2]>,
    /// Text shown on every frame under the time and speed (why the gait is missing).
    pub notes: Vec<String>,
    /// Half the side of the square the camera keeps in view around the core (m).
    pub radius: f64,
    /// Height of the highest point of any frame (m).
    pub height: f64,
    /// How the scene is turned for display (a slope's [`floor::tilt`]).
    pub tilt: Option<Tilt>,
    terrain: Terrain,
    camera: Camera,
    size: u32,
}

impl Film {
    /// The frames of `replay`; a replay without frames (its run could not start) has one, the start pose.
    pub fn new(replay: &Replay, look: &super::Look) -> Film {
        let layout = &replay.recording.layout;
        let environment = replay.environment;
        let (mut scenes, mut times, mut core) = (Vec::new(), Vec::new(), Vec::new());
        for f in &replay.recording.frames {
            scenes.push(Scene::posed(layout, &f.parts).on(environment));
            times.push(f.t);
            core.push(f.parts.first().map_or([0.0; 3], |p| p.position));
        }
        if scenes.is_empty() {
            scenes.push(Scene::start(layout, &environment));
            times.push(0.0);
            let [x, y, z] = layout.parts.first().copied().unwrap_or([0.0; 3]);
            core.push([x, y, z + Terrain::new(&environment).start_lift(layout)]);
        }
        let centre = smoothed(&times, &core);
        let (mut radius, mut height) = (0.1f64, 0.05f64);
        for (scene, c) in scenes.iter().zip(&centre) {
            for p in scene.cuboids.iter().flat_map(|b| b.corners.iter()) {
                radius = radius.max((p[0] - c[0]).abs()).max((p[1] - c[1]).abs());
                height = height.max(p[2]);
            }
        }
        let notes = match (&replay.outcome, replay.verdict()) {
            (Err(f), _) => vec![format!("gait missing: {}", short(&f.to_string()))],
            (Ok(_), super::Verdict::StoredFailure(reason)) => {
                vec![format!("stored evaluation failed: {}", short(&reason))]
            }
            _ => Vec::new(),
        };
        Film {
            scenes,
            times,
            core,
            centre,
            notes,
            radius: radius + PITCH,
            height,
            tilt: floor::tilt(&environment),
            terrain: Terrain::new(&environment),
            camera: look.camera,
            size: look.size,
        }
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.scenes.len()
    }

    /// Whether there are no frames (never: a film has its start pose at least).
    pub fn is_empty(&self) -> bool {
        self.scenes.is_empty()
    }

    /// The camera of frame `k`: centred on the core's x-y, the same scale in every frame. A parallel
    /// camera moves by whole pixels, so that what stands still on the ground keeps its pixels from one
    /// frame to the next (which keeps GIFs small).
    pub fn view(&self, k: usize) -> View {
        if self.camera.projection == Projection::Perspective {
            return self.fitted(self.centre[k]);
        }
        let start = self.fitted(self.centre[0]);
        let at = |c: [f64; 2]| start.pixel([c[0], c[1], self.height / 2.0]);
        let (from, to) = (at(self.centre[0]), at(self.centre[k]));
        start.shifted([(from[0] - to[0]).round(), (from[1] - to[1]).round()])
    }

    /// The camera fitted to the square around `centre`.
    fn fitted(&self, centre: [f64; 2]) -> View {
        let [cx, cy] = centre;
        let r = self.radius;
        let extent: Vec<[f64; 3]> = (0..8)
            .map(|i| {
                let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
                [
                    cx + s(0) * r,
                    cy + s(1) * r,
                    if i & 4 == 4 { self.height } else { 0.0 },
                ]
            })
            .collect();
        View::fit_in(
            &self.camera,
            self.tilt.as_ref(),
            &extent,
            [self.size, self.size],
        )
    }

    /// The ground grid of frame `k`: the cells around the camera's centre.
    pub fn ground(&self, k: usize) -> Ground {
        let [cx, cy] = self.centre[k];
        let r = self.radius;
        let cells = |c: f64| {
            (
                ((c - r) / PITCH).floor() as i64 - 1,
                ((c + r) / PITCH).ceil() as i64 + 1,
            )
        };
        let (x0, x1) = cells(cx);
        let (y0, y1) = cells(cy);
        Ground {
            grid: [x0, x1, y0, y1],
            visible: self.fitted(self.centre[k]).sees_ground(),
        }
    }

    /// Average speed from the start to frame `k` (cm/s): the speed trait at the last frame. None during the
    /// first [`SPEED_AFTER`], while settling on the ground dominates it.
    pub fn speed(&self, k: usize) -> Option<f64> {
        let t = self.times[k];
        let (a, b) = (self.core[0], self.core[k]);
        (t >= SPEED_AFTER).then(|| 100.0 * (b[0] - a[0]).hypot(b[1] - a[1]) / t)
    }

    /// Frame `k` drawn.
    pub fn picture(&self, k: usize) -> Picture {
        let mut text = vec![
            format!("t = {:.1} s", self.times[k]),
            match self.speed(k) {
                Some(v) => format!("speed {v:.2} cm/s"),
                None => "speed -".to_string(),
            },
        ];
        text.extend(self.notes.iter().cloned());
        // Without the font there is no text; it is embedded, so that does not happen.
        if crate::plots::ensure_font().is_err() {
            text.clear();
        }
        let overlay = Overlay {
            path: self.core[..=k]
                .iter()
                .map(|&[x, y, _]| [x, y, self.terrain.height_at(x, y)])
                .collect(),
            text,
        };
        picture_with(&self.scenes[k], &self.view(k), &self.ground(k), &overlay)
    }
}

/// From when on (s) a frame shows the average speed so far.
pub const SPEED_AFTER: f64 = 1.0;

/// How far either side of a frame (s) the camera averages the core's position.
pub const CAMERA_SMOOTHING: f64 = 1.0;

/// The core's x-y averaged over the frames within [`CAMERA_SMOOTHING`] of each frame.
fn smoothed(times: &[f64], core: &[[f64; 3]]) -> Vec<[f64; 2]> {
    let (mut lo, mut hi) = (0, 0);
    let mut sum = [0.0f64; 2];
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        while hi < times.len() && times[hi] <= t + CAMERA_SMOOTHING {
            sum[0] += core[hi][0];
            sum[1] += core[hi][1];
            hi += 1;
        }
        while times[lo] < t - CAMERA_SMOOTHING {
            sum[0] -= core[lo][0];
            sum[1] -= core[lo][1];
            lo += 1;
        }
        let n = (hi - lo) as f64;
        out.push([sum[0] / n, sum[1] / n]);
    }
    out
}

/// At most 48 characters of `s`, for a line on a small picture.
fn short(s: &str) -> String {
    if s.chars().count() <= 48 {
        return s.to_string();
    }
    let mut t: String = s.chars().take(47).collect();
    t.push('…');
    t
}
