//! Drawing a scene: the ground (a grid on flat ground and slopes, shaded terraces for steps, a shaded
//! relief for rough ground), the visible faces of every box far to near, shaded, and the hinge axes on top;
//! into an RGB buffer (then PNG) or an SVG document, from the same drawing code.
//!
//! The ground is drawn first and the robot over it: a robot stands on its ground, and the camera looks from
//! above, so only a crest or a terrace's edge in front of it could hide part of it, which is left unhidden.

use super::camera::{Camera, View, sub};
use super::floor::{self, Relief};
use super::scene::{FACES, Scene};
use plotters::coord::Shift;
use plotters::prelude::*;
use sim::Terrain;
use std::path::{Path, PathBuf};

/// How a picture is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Render {
    /// Where it is seen from.
    pub camera: Camera,
    /// Width and height in pixels.
    pub size: u32,
}

impl Default for Render {
    /// The default camera at 400 x 400 pixels.
    fn default() -> Self {
        Render {
            camera: Camera::default(),
            size: 400,
        }
    }
}

/// A file format for pictures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Image {
    /// PNG (pixels).
    Png,
    /// SVG (polygons).
    Svg,
}

impl Image {
    /// The format a file name asks for, by its extension.
    pub fn of_path(path: &Path) -> Option<Image> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(Image::Png),
            "svg" => Some(Image::Svg),
            _ => None,
        }
    }
}

/// An RGB picture in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Rows top to bottom, three bytes per pixel.
    pub rgb: Vec<u8>,
}

impl Picture {
    /// The colour at pixel (x, y).
    pub fn at(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y as usize * self.width as usize + x as usize);
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The picture as a PNG file's bytes.
    pub fn to_png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        // Writing into a Vec cannot fail, and the buffer has exactly width x height x 3 bytes.
        let mut writer = encoder.write_header().expect("PNG header into memory");
        writer
            .write_image_data(&self.rgb)
            .expect("PNG data into memory");
        drop(writer);
        out
    }
}

/// Why a picture could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The file name does not end in .png or .svg.
    #[error("cannot tell the picture format of {path}: the name must end in .png or .svg")]
    UnknownFormat {
        /// The file asked for.
        path: PathBuf,
    },
    /// The file could not be written.
    #[error("cannot write the picture {path}: {source}")]
    Write {
        /// The file asked for.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}

/// The scene drawn into pixels.
pub fn picture(scene: &Scene, render: &Render) -> Picture {
    let (w, h) = (render.size, render.size);
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, h));
        paint(backend, scene, render);
    }
    Picture {
        width: w,
        height: h,
        rgb,
    }
}

/// The scene seen through `view` over `ground`, with `overlay`, drawn into pixels (a replay frame).
pub fn picture_with(scene: &Scene, view: &View, ground: &Ground, overlay: &Overlay) -> Picture {
    let [w, h] = view.size();
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    {
        let backend = BitMapBackend::with_buffer(&mut rgb, (w, h));
        paint_with(backend, scene, view, ground, overlay);
    }
    Picture {
        width: w,
        height: h,
        rgb,
    }
}

/// The scene drawn as an SVG document.
pub fn svg(scene: &Scene, render: &Render) -> String {
    let mut text = String::new();
    {
        let backend = SVGBackend::with_string(&mut text, (render.size, render.size));
        paint(backend, scene, render);
    }
    text
}

/// Writes the scene to `path` as PNG or SVG (by its extension), whole or not at all: the picture goes
/// to a temporary file beside it first, which is then renamed.
pub fn write_picture(scene: &Scene, render: &Render, path: &Path) -> Result<(), RenderError> {
    let bytes = match Image::of_path(path) {
        Some(Image::Png) => picture(scene, render).to_png(),
        Some(Image::Svg) => svg(scene, render).into_bytes(),
        None => {
            return Err(RenderError::UnknownFormat {
                path: path.to_path_buf(),
            });
        }
    };
    write_atomically(path, &bytes).map_err(|source| RenderError::Write {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to a temporary file in `path`'s directory and renames it to `path`.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"))?;
    let mut partial = name.to_os_string();
    partial.push(format!(".partial-{}", std::process::id()));
    let temporary = path.with_file_name(partial);
    let written =
        std::fs::write(&temporary, bytes).and_then(|()| std::fs::rename(&temporary, path));
    if written.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    written
}

/// Direction the light comes from (world, unit length): above, front right.
pub const LIGHT: [f64; 3] = [0.3487, -0.4650, 0.8137];
/// Colour of the ground grid.
const GRID: RGBColor = RGBColor(200, 200, 200);

/// One visible face (its corners in pixels) or hinge axis (its two ends), with colour and depth.
struct Face {
    pixels: Vec<(i32, i32)>,
    colour: RGBColor,
    depth: f64,
}

/// The camera fitted to a scene and the ground grid drawn under it.
struct Layout {
    view: View,
    /// First and last grid line along x, then along y, in cell pitches from the core's centre.
    grid: [i64; 4],
}

fn layout(scene: &Scene, render: &Render) -> Layout {
    let (lo, hi) = scene.bounds();
    let pitch = sim::geometry::PITCH;
    let cells = |a: f64, b: f64| {
        (
            (a / pitch).floor() as i64 - 1,
            (b / pitch).ceil() as i64 + 1,
        )
    };
    let (x0, x1) = cells(lo[0], hi[0]);
    let (y0, y1) = cells(lo[1], hi[1]);
    let grid_corner = |i: i64, j: i64| [i as f64 * pitch, j as f64 * pitch, 0.0];
    let mut extent: Vec<[f64; 3]> = scene
        .cuboids
        .iter()
        .flat_map(|c| c.corners.iter().copied())
        .collect();
    extent.extend([
        grid_corner(x0, y0),
        grid_corner(x0, y1),
        grid_corner(x1, y0),
        grid_corner(x1, y1),
    ]);
    let tilt = floor::tilt(&scene.environment);
    Layout {
        view: View::fit_in(
            &render.camera,
            tilt.as_ref(),
            &extent,
            [render.size, render.size],
        ),
        grid: [x0, x1, y0, y1],
    }
}

/// The view a picture of `scene` is drawn with: where each world point lands in it.
pub fn view(scene: &Scene, render: &Render) -> View {
    layout(scene, render).view
}

fn paint<DB: DrawingBackend>(backend: DB, scene: &Scene, render: &Render) {
    let Layout { view, grid } = layout(scene, render);
    paint_with(
        backend,
        scene,
        &view,
        &Ground {
            grid,
            visible: view.sees_ground(),
        },
        &Overlay::default(),
    );
}

/// The ground under a picture: the grid lines drawn, and whether the ground shows at all.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ground {
    /// First and last grid line along x, then along y, in cell pitches from the origin.
    pub grid: [i64; 4],
    /// False when the ground is seen edge-on or from below.
    pub visible: bool,
}

/// What a replay frame adds to a picture: a path on the ground and lines of text in the top left corner.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlay {
    /// Points on the ground (world, m), joined by a line under the robot.
    pub path: Vec<[f64; 3]>,
    /// Lines of text; the embedded font must be registered first (`plots::ensure_font`).
    pub text: Vec<String>,
}

/// Colour of a replay's path.
pub const PATH_COLOUR: [u8; 3] = [40, 150, 70];
const PATH: RGBColor = RGBColor(PATH_COLOUR[0], PATH_COLOUR[1], PATH_COLOUR[2]);

/// Draws `scene` seen through `view` over `ground`, with `overlay`, onto `backend`.
pub fn paint_with<DB: DrawingBackend>(
    backend: DB,
    scene: &Scene,
    view: &View,
    ground: &Ground,
    overlay: &Overlay,
) {
    let root = backend.into_drawing_area();
    // Drawing into memory with in-range coordinates does not fail; a failure would only leave the
    // picture incomplete, never corrupt anything, so the results are ignored.
    let _ = root.fill(&WHITE);
    let px = |p: [f64; 3]| {
        let [x, y] = view.pixel(p);
        (x.round() as i32, y.round() as i32)
    };

    // The ground, unless it is seen edge-on or from below.
    if ground.visible {
        let terrain = Terrain::new(&scene.environment);
        match scene.environment.ground {
            sim::Ground::Steps { .. } => steps(&root, &terrain, ground.grid, view),
            sim::Ground::Rough { .. } => relief(&root, &terrain, ground.grid, view),
            // A slope is the plane z = 0 of the simulation, shown turned by the view.
            sim::Ground::Flat | sim::Ground::Slope { .. } => grid(&root, ground.grid, &px),
        }
    }

    if ground.visible && overlay.path.len() > 1 {
        let _ = root.draw(&PathElement::new(
            overlay.path.iter().map(|&p| px(p)).collect::<Vec<_>>(),
            PATH.stroke_width(2),
        ));
    }

    let mut faces = Vec::new();
    for c in &scene.cuboids {
        let base = c.part.colour();
        for face in FACES {
            let p = face.map(|k| c.corners[k]);
            let normal = unit(cross(sub(p[1], p[0]), sub(p[3], p[0])));
            let centre = [0, 1, 2].map(|k| p.iter().map(|q| q[k]).sum::<f64>() / 4.0);
            if !view.faces_eye(centre, normal) {
                continue;
            }
            let light = 0.5 + 0.5 * dot(normal, LIGHT).max(0.0);
            let shade = |v: u8| (f64::from(v) * light).round() as u8;
            faces.push(Face {
                pixels: p.iter().map(|&q| px(q)).collect(),
                colour: RGBColor(shade(base[0]), shade(base[1]), shade(base[2])),
                depth: view.depth(centre),
            });
        }
    }
    // A hinge axis is drawn over its own joint's faces (a centimetre nearer than its centre) but under
    // whatever stands in front of the joint.
    for a in &scene.axes {
        let mid = [0, 1, 2].map(|k| (a.ends[0][k] + a.ends[1][k]) / 2.0);
        faces.push(Face {
            pixels: vec![px(a.ends[0]), px(a.ends[1])],
            colour: BLACK,
            depth: view.depth(mid) + 0.01,
        });
    }
    // Far to near: nearer faces cover farther ones.
    faces.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    for f in &faces {
        if f.pixels.len() == 2 {
            let _ = root.draw(&PathElement::new(
                f.pixels.clone(),
                f.colour.stroke_width(2),
            ));
            continue;
        }
        let _ = root.draw(&Polygon::new(f.pixels.clone(), f.colour.filled()));
        let edge = RGBColor(f.colour.0 / 2, f.colour.1 / 2, f.colour.2 / 2);
        let mut outline = f.pixels.clone();
        outline.push(f.pixels[0]);
        let _ = root.draw(&PathElement::new(outline, edge));
    }
    let style = (crate::plots::FONT, 14).into_font().color(&BLACK);
    for (k, line) in overlay.text.iter().enumerate() {
        let _ = root.draw(&Text::new(
            line.clone(),
            (8, 6 + 18 * k as i32),
            style.clone(),
        ));
    }
    let _ = root.present();
}

/// The grid lines of flat ground over the cells `grid` (first and last line along x, then along y).
fn grid<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    grid: [i64; 4],
    px: &dyn Fn([f64; 3]) -> (i32, i32),
) {
    let [x0, x1, y0, y1] = grid;
    let pitch = sim::geometry::PITCH;
    let grid_corner = |i: i64, j: i64| [i as f64 * pitch, j as f64 * pitch, 0.0];
    for i in x0..=x1 {
        let _ = root.draw(&PathElement::new(
            vec![px(grid_corner(i, y0)), px(grid_corner(i, y1))],
            GRID,
        ));
    }
    for j in y0..=y1 {
        let _ = root.draw(&PathElement::new(
            vec![px(grid_corner(x0, j)), px(grid_corner(x1, j))],
            GRID,
        ));
    }
}

/// Colour of a terrace's edges.
pub const EDGE_COLOUR: [u8; 3] = [110, 110, 110];
const EDGE: RGBColor = RGBColor(EDGE_COLOUR[0], EDGE_COLOUR[1], EDGE_COLOUR[2]);
/// How much darker every other terrace's tread is than white, so that neighbours stand apart from above.
pub const ODD_TREAD: f64 = 0.94;

/// The grey of ground facing `normal`: white where it faces up as flat ground does, darker the more it
/// turns away from the light (the viewer's `groundGrey` is the same).
pub fn ground_grey(normal: [f64; 3]) -> f64 {
    let away = (LIGHT[2] - dot(normal, LIGHT)).max(0.0);
    255.0 * (1.0 - 0.75 * away).clamp(0.45, 1.0)
}

fn grey(v: f64) -> RGBColor {
    let v = v.round().clamp(0.0, 255.0) as u8;
    RGBColor(v, v, v)
}

/// The part of the rectangle x in `xs`, y in `ys` inside `rect` (x0, x1, y0, y1, m), if any.
fn clip(xs: [f64; 2], ys: [f64; 2], rect: [f64; 4]) -> Option<([f64; 2], [f64; 2])> {
    let x = [xs[0].max(rect[0]), xs[1].min(rect[1])];
    let y = [ys[0].max(rect[2]), ys[1].min(rect[3])];
    (x[0] < x[1] && y[0] < y[1]).then_some((x, y))
}

/// The cells `grid` in metres: x0, x1, y0, y1.
fn extent(grid: [i64; 4]) -> [f64; 4] {
    grid.map(|g| g as f64 * sim::geometry::PITCH)
}

/// Steps over the cells `grid`: from the central plateau outward (lower terraces first, as the ones
/// outside them stand higher and nearer the camera on the near side), each terrace's riser where it faces
/// the eye, its tread with the grid lines on it, and its edges.
fn steps<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    terrain: &Terrain,
    grid: [i64; 4],
    view: &View,
) {
    let rect = extent(grid);
    let reach = rect.iter().fold(0.0f64, |r, v| r.max(v.abs()));
    let terraces = terrain.terraces();
    let plateau = terraces.first().map_or(reach, |t| t.inner);
    tread(
        root,
        view,
        rect,
        ([-plateau, plateau], [-plateau, plateau]),
        0.0,
        255.0,
    );
    let mut below = 0.0;
    for (k, t) in terraces.iter().enumerate() {
        if t.inner >= reach {
            break;
        }
        risers(root, view, rect, t.inner, [below, t.top]);
        let white = if k % 2 == 0 { 255.0 * ODD_TREAD } else { 255.0 };
        let (a, b) = (t.inner, t.outer);
        for strip in [
            ([a, b], [-b, b]),
            ([-b, -a], [-b, b]),
            ([-a, a], [a, b]),
            ([-a, a], [-b, -a]),
        ] {
            tread(root, view, rect, strip, t.top, white);
        }
        square(root, view, rect, t.inner, t.top);
        below = t.top;
    }
}

/// A flat tread over the rectangle `(xs, ys)` at height `z`, clipped to `rect`, with the grid lines on it.
fn tread<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    view: &View,
    rect: [f64; 4],
    (xs, ys): ([f64; 2], [f64; 2]),
    z: f64,
    white: f64,
) {
    let Some((x, y)) = clip(xs, ys, rect) else {
        return;
    };
    let px = |p: [f64; 2]| {
        let [u, v] = view.pixel([p[0], p[1], z]);
        (u.round() as i32, v.round() as i32)
    };
    let corners = vec![
        px([x[0], y[0]]),
        px([x[1], y[0]]),
        px([x[1], y[1]]),
        px([x[0], y[1]]),
    ];
    let colour = grey(white * ground_grey([0.0, 0.0, 1.0]) / 255.0);
    let _ = root.draw(&Polygon::new(corners, colour.filled()));
    let pitch = sim::geometry::PITCH;
    let lines = |lo: f64, hi: f64| (lo / pitch).ceil() as i64..=(hi / pitch).floor() as i64;
    for i in lines(x[0], x[1]) {
        let u = i as f64 * pitch;
        let _ = root.draw(&PathElement::new(vec![px([u, y[0]]), px([u, y[1]])], GRID));
    }
    for j in lines(y[0], y[1]) {
        let v = j as f64 * pitch;
        let _ = root.draw(&PathElement::new(vec![px([x[0], v]), px([x[1], v])], GRID));
    }
}

/// The four sides of the square of half side `r` at height `z`, as edges, clipped to `rect`.
fn square<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    view: &View,
    rect: [f64; 4],
    r: f64,
    z: f64,
) {
    for (a, b) in square_sides(r, rect) {
        let px = |p: [f64; 2]| {
            let [u, v] = view.pixel([p[0], p[1], z]);
            (u.round() as i32, v.round() as i32)
        };
        let _ = root.draw(&PathElement::new(vec![px(a), px(b)], EDGE));
    }
}

/// The sides of the square of half side `r` centred on the origin, clipped to `rect`: (from, to) in x-y.
fn square_sides(r: f64, rect: [f64; 4]) -> Vec<([f64; 2], [f64; 2])> {
    let mut sides = Vec::new();
    for s in [-1.0, 1.0] {
        let x = s * r;
        if (rect[0]..=rect[1]).contains(&x)
            && let Some((_, y)) = clip([x - 1.0, x + 1.0], [-r, r], rect)
        {
            sides.push(([x, y[0]], [x, y[1]]));
        }
        let y = s * r;
        if (rect[2]..=rect[3]).contains(&y)
            && let Some((x, _)) = clip([-r, r], [y - 1.0, y + 1.0], rect)
        {
            sides.push(([x[0], y], [x[1], y]));
        }
    }
    sides
}

/// The risers of the terrace whose inner edge is the square of half side `r`, from `z[0]` up to `z[1]`: the
/// sides facing the eye, shaded, with their bottom edge.
fn risers<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    view: &View,
    rect: [f64; 4],
    r: f64,
    z: [f64; 2],
) {
    for (a, b) in square_sides(r, rect) {
        // A riser faces the centre: its normal points from its side towards the origin.
        let normal = if a[0] == b[0] {
            [-a[0].signum(), 0.0, 0.0]
        } else {
            [0.0, -a[1].signum(), 0.0]
        };
        let mid = [
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            (z[0] + z[1]) / 2.0,
        ];
        if !view.faces_eye(mid, normal) {
            continue;
        }
        let px = |p: [f64; 2], h: f64| {
            let [u, v] = view.pixel([p[0], p[1], h]);
            (u.round() as i32, v.round() as i32)
        };
        let quad = vec![px(a, z[0]), px(b, z[0]), px(b, z[1]), px(a, z[1])];
        let _ = root.draw(&Polygon::new(quad, grey(ground_grey(normal)).filled()));
        let _ = root.draw(&PathElement::new(vec![px(a, z[0]), px(b, z[0])], EDGE));
    }
}

/// Rough ground over the cells `grid`: the [`Relief`]'s quads far to near, each shaded by its slope, with
/// the grid lines that run along its sides.
fn relief<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    terrain: &Terrain,
    grid: [i64; 4],
    view: &View,
) {
    let Some(r) = Relief::of(terrain, grid) else {
        return;
    };
    let px = |p: [f64; 3]| {
        let [x, y] = view.pixel(p);
        (x.round() as i32, y.round() as i32)
    };
    let mut quads = Vec::new();
    for j in 0..r.count[1].saturating_sub(1) {
        for i in 0..r.count[0].saturating_sub(1) {
            let c = [
                r.point(i, j),
                r.point(i + 1, j),
                r.point(i + 1, j + 1),
                r.point(i, j + 1),
            ];
            let normal = unit(cross(sub(c[2], c[0]), sub(c[3], c[1])));
            let centre = [0, 1, 2].map(|k| c.iter().map(|q| q[k]).sum::<f64>() / 4.0);
            // The sides on grid lines: (from corner, to corner).
            let mut lines = Vec::new();
            for (along_x, index, side) in [
                (true, j, (0, 1)),
                (true, j + 1, (3, 2)),
                (false, i, (0, 3)),
                (false, i + 1, (1, 2)),
            ] {
                if r.on_grid(index, along_x) {
                    lines.push(side);
                }
            }
            quads.push((view.depth(centre), c, grey(ground_grey(normal)), lines));
        }
    }
    quads.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (_, c, colour, lines) in &quads {
        let pixels: Vec<(i32, i32)> = c.iter().map(|&p| px(p)).collect();
        let _ = root.draw(&Polygon::new(pixels.clone(), colour.filled()));
        // The outline in the fill's colour closes the seams between neighbouring quads.
        let mut outline = pixels.clone();
        outline.push(pixels[0]);
        let _ = root.draw(&PathElement::new(outline, *colour));
        for &(a, b) in lines {
            let _ = root.draw(&PathElement::new(vec![pixels[a], pixels[b]], GRID));
        }
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = dot(v, v).sqrt().max(1e-12);
    v.map(|x| x / n)
}
