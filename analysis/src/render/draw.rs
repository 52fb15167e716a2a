//! Drawing a scene: the ground grid, the visible faces of every box far to near, shaded, and the hinge
//! axes on top; into an RGB buffer (then PNG) or an SVG document, from the same drawing code.

use super::camera::{Camera, View, sub};
use super::scene::{FACES, Scene};
use plotters::prelude::*;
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
    Layout {
        view: View::fit(&render.camera, &extent, [render.size, render.size]),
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
            visible: render.camera.elevation > 0.0,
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
    let [x0, x1, y0, y1] = ground.grid;
    let pitch = sim::geometry::PITCH;
    let grid_corner = |i: i64, j: i64| [i as f64 * pitch, j as f64 * pitch, 0.0];
    let px = |p: [f64; 3]| {
        let [x, y] = view.pixel(p);
        (x.round() as i32, y.round() as i32)
    };

    // The ground grid, unless the ground is seen edge-on or from below.
    if ground.visible {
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
