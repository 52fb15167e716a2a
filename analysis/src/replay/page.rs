//! Replays as one self-contained HTML page: the recorded poses embedded as JSON and a small canvas-2D
//! viewer written here (no network at view time) with play, pause, a scrub bar and camera orbit by dragging.
//!
//! The viewer draws what [`super::Film`] draws (the same boxes, colours, shading, ground grid, path and
//! corner text), through the same camera model as [`crate::render::View`]. For scripts (the browser test) the
//! page keeps its state on `<body>`: `data-frames` (the number of frames), `data-frame` (the one shown),
//! `data-playing` (`1` or `0`), `data-verdict` ([`super::Verdict::code`]) and `data-ready="1"` once the
//! first frame is drawn; the controls are `#play`, `#pause` and the range input `#scrub`.

use super::{Look, Replay};
use crate::render::floor::Relief;
use crate::render::{Part, Projection};
use crate::table::html_escape as esc;
use serde::Serialize;

/// The step of the numbers that change every frame: 0.1 mm of a position, 1e-4 of a quaternion (invisible),
/// written as integers to keep the page small.
const UNIT: f64 = 1e-4;

/// `x` in whole [`UNIT`]s.
fn units(x: f64) -> i64 {
    (x / UNIT).round() as i64
}

/// Rounds to `digits` decimals, to keep the page small (0.1 mm and 1e-4 of a quaternion are invisible).
fn round(x: f64, digits: i32) -> f64 {
    let f = 10f64.powi(digits);
    let r = (x * f).round() / f;
    // No "-0" in the page.
    if r == 0.0 { 0.0 } else { r }
}

#[derive(Serialize)]
struct BoxData {
    /// Its rigid part.
    p: usize,
    /// 0 core, 1 brick, 2 joint.
    k: usize,
    /// Its eight corners in the part's frame, x y z each (bit 0 of the corner: +forward, 1: +left, 2: +up).
    c: Vec<f64>,
}

#[derive(Serialize)]
struct AxisData {
    p: usize,
    e: Vec<f64>,
}

#[derive(Serialize)]
struct Data<'a> {
    title: &'a str,
    fps: f64,
    size: u32,
    azimuth: f64,
    elevation: f64,
    perspective: bool,
    pitch: f64,
    light: [f64; 3],
    colours: Vec<[u8; 3]>,
    path: [u8; 3],
    radius: f64,
    height: f64,
    boxes: Vec<BoxData>,
    axes: Vec<AxisData>,
    t: Vec<f64>,
    /// Per frame, 7 integers per part in units of [`UNIT`]: position x y z (so 0.1 mm), quaternion x y z w.
    poses: Vec<Vec<i64>>,
    /// Per frame, where the camera looks (x, y), in units of [`UNIT`]: `Film::centre`.
    cam: Vec<i64>,
    /// What one unit of `poses` and `cam` is.
    unit: f64,
    /// `Film::speed`'s start.
    speed_after: f64,
    notes: &'a [String],
    verdict: &'static str,
    /// The environment's ground; none on flat ground, which the viewer draws as the plain grid.
    #[serde(skip_serializing_if = "Option::is_none")]
    ground: Option<GroundData>,
}

/// The ground the viewer draws ([`crate::render::floor`]), in the simulation's frame.
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum GroundData {
    /// The plane z = 0 shown turned by `tilt` ([`crate::render::floor::Tilt`], row by row).
    Slope { tilt: Vec<f64> },
    /// The terraces that reach the replay's ground: inner and outer half side and height of each (m).
    Steps { terraces: Vec<[f64; 3]> },
    /// The [`crate::render::floor::Relief`] under every frame, heights in units of [`UNIT`].
    Rough {
        step: f64,
        per_pitch: i64,
        origin: [i64; 2],
        count: [usize; 2],
        h: Vec<i64>,
    },
}

/// The ground under every frame of `film`, as the viewer draws it.
fn ground_data(environment: &sim::Environment, film: &super::Film) -> Option<GroundData> {
    if environment.ground == sim::Ground::Flat {
        return None;
    }
    let grid = (0..film.len())
        .map(|k| film.ground(k).grid)
        .reduce(|a, b| {
            [
                a[0].min(b[0]),
                a[1].max(b[1]),
                a[2].min(b[2]),
                a[3].max(b[3]),
            ]
        })?;
    let terrain = sim::Terrain::new(environment);
    match environment.ground {
        sim::Ground::Flat => None,
        sim::Ground::Slope { .. } => Some(GroundData::Slope {
            tilt: film.tilt?.iter().flatten().map(|&x| round(x, 9)).collect(),
        }),
        sim::Ground::Steps { .. } => {
            let reach = grid
                .iter()
                .map(|g| (*g as f64 * sim::geometry::PITCH).abs())
                .fold(0.0, f64::max);
            Some(GroundData::Steps {
                terraces: terrain
                    .terraces()
                    .iter()
                    .take_while(|t| t.inner < reach)
                    .map(|t| [t.inner, t.outer, t.top].map(|x| round(x, 9)))
                    .collect(),
            })
        }
        sim::Ground::Rough { .. } => {
            let r = Relief::of(&terrain, grid)?;
            Some(GroundData::Rough {
                step: r.step,
                per_pitch: r.per_pitch,
                origin: r.origin,
                count: r.count,
                h: r.heights.iter().map(|&h| units(h)).collect(),
            })
        }
    }
}

/// The replay as one HTML page.
pub fn html(replay: &Replay, look: &Look) -> String {
    let film = super::Film::new(replay, look);
    let layout = &replay.recording.layout;
    let kind = |p: Part| Part::ALL.iter().position(|&q| q == p).unwrap_or(0);
    let boxes = layout
        .boxes
        .iter()
        .map(|b| BoxData {
            p: b.part,
            k: kind(Part::of(b.kind)),
            c: (0..8)
                .flat_map(|i| {
                    let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
                    b.corner([s(0), s(1), s(2)])
                })
                .map(|x| round(x, 5))
                .collect(),
        })
        .collect();
    let w = 0.65 * sim::geometry::JOINT_WIDTH;
    let axes = layout
        .hinges
        .iter()
        .map(|h| AxisData {
            p: h.child,
            e: [-w, w]
                .iter()
                .flat_map(|l| h.axis.map(|a| round(a * l, 5)))
                .collect(),
        })
        .collect();
    let mut frames: Vec<(f64, Vec<sim::PartPose>)> = replay
        .recording
        .frames
        .iter()
        .map(|f| (f.t, f.parts.clone()))
        .collect();
    if frames.is_empty() {
        frames.push((0.0, layout.rest()));
    }
    let data = Data {
        title: &replay.title,
        fps: replay.fps,
        size: look.size,
        azimuth: look.camera.azimuth.to_degrees(),
        elevation: look.camera.elevation.to_degrees(),
        perspective: look.camera.projection == Projection::Perspective,
        pitch: sim::geometry::PITCH,
        light: crate::render::draw::LIGHT,
        colours: Part::ALL.iter().map(|p| p.colour()).collect(),
        path: crate::render::draw::PATH_COLOUR,
        radius: round(film.radius, 4),
        height: round(film.height, 4),
        boxes,
        axes,
        t: frames.iter().map(|(t, _)| round(*t, 3)).collect(),
        poses: frames
            .iter()
            .map(|(_, parts)| {
                parts
                    .iter()
                    .flat_map(|p| {
                        p.position
                            .map(units)
                            .into_iter()
                            .chain(p.rotation.map(units))
                    })
                    .collect()
            })
            .collect(),
        cam: film.centre.iter().flat_map(|c| c.map(units)).collect(),
        unit: UNIT,
        speed_after: super::film::SPEED_AFTER,
        notes: &film.notes,
        verdict: replay.verdict().code(),
        ground: ground_data(&replay.environment, &film),
    };
    // Serialising plain numbers and strings cannot fail; "</" is escaped so no string ends the script.
    let json = serde_json::to_string(&data)
        .unwrap_or_else(|_| "{}".into())
        .replace("</", "<\\/");
    let mut out = String::with_capacity(json.len() + 8192);
    out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>");
    out.push_str(&esc(&format!("Replay: {}", replay.title)));
    out.push_str("</title>\n<style>");
    out.push_str(STYLE);
    out.push_str("</style>\n</head>\n<body data-ready=\"0\" data-frame=\"0\" data-frames=\"");
    out.push_str(&frames.len().to_string());
    out.push_str("\" data-playing=\"0\" data-verdict=\"");
    out.push_str(replay.verdict().code());
    out.push_str("\">\n<h1>");
    out.push_str(&esc(&format!("Replay of {}", replay.title)));
    out.push_str("</h1>\n<canvas id=\"view\" width=\"");
    out.push_str(&look.size.to_string());
    out.push_str("\" height=\"");
    out.push_str(&look.size.to_string());
    out.push_str("\"></canvas>\n<div class=\"controls\"><button id=\"play\" type=\"button\">Play</button> \
                  <button id=\"pause\" type=\"button\">Pause</button> <input id=\"scrub\" type=\"range\" \
                  min=\"0\" max=\"");
    out.push_str(&(frames.len() - 1).to_string());
    out.push_str(
        "\" step=\"1\" value=\"0\" aria-label=\"frame\"> <span id=\"clock\"></span></div>\n",
    );
    out.push_str(
        "<p class=\"hint\">Drag the picture to turn the camera.</p>\n<ul id=\"summary\">\n",
    );
    for line in replay.summary() {
        out.push_str("<li>");
        out.push_str(&esc(&line));
        out.push_str("</li>\n");
    }
    out.push_str("</ul>\n<script type=\"application/json\" id=\"replay-data\">");
    out.push_str(&json);
    out.push_str("</script>\n<script>");
    out.push_str(VIEWER);
    out.push_str("</script>\n</body>\n</html>\n");
    out
}

const STYLE: &str = "
body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; margin: 1.5em auto; max-width: 820px;
       padding: 0 1em; color: #222; }
h1 { font-size: 1.3em; }
canvas { border: 1px solid #ddd; cursor: grab; touch-action: none; max-width: 100%; }
.controls { margin: .5em 0; display: flex; gap: .5em; align-items: center; }
.controls input { flex: 1; }
.hint { color: #666; font-size: .9em; margin: 0; }
#summary { font-size: .9em; }
";

/// The viewer of every page, whatever its ground: the camera model of `render::View`, the drawing of
/// `render::draw` (the ground from the page data's optional `ground`, flat when it is absent), the controls.
const VIEWER: &str = r##"
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("replay-data").textContent);
  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const scrub = document.getElementById("scrub");
  const clock = document.getElementById("clock");
  const n = D.t.length;
  const FACES = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
  let az = D.azimuth * Math.PI / 180, el = D.elevation * Math.PI / 180;
  let frame = 0, playing = false, start = 0;

  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (v) => { const l = Math.max(Math.sqrt(dot(v, v)), 1e-12); return [v[0] / l, v[1] / l, v[2] / l]; };

  // The ground of the page's environment, as render::draw draws it: G.turn turns a display direction into
  // the simulation's frame (a slope's tilt), G.height is the ground's height under a point, G.draw draws the
  // ground of Film::ground's cells around the camera's centre. Flat ground (no D.ground) is the identity: no
  // turn, height 0, the plain grid.
  function ground() {
    const g = D.ground || { kind: "flat" }, pitch = D.pitch, L = D.light;
    const GRID = "rgb(200,200,200)", EDGE = "rgb(110,110,110)";
    const t = g.tilt;
    const turn = t ? (v) => [0, 1, 2].map((j) => t[j] * v[0] + t[3 + j] * v[1] + t[6 + j] * v[2]) : (v) => v;
    // draw::ground_grey
    const grey = (nrm, white) => {
      const away = Math.max(L[2] - dot(nrm, L), 0);
      const x = Math.round(white * Math.min(Math.max(1 - 0.75 * away, 0.45), 1));
      return "rgb(" + x + "," + x + "," + x + ")";
    };
    function line(v, a, b, colour) {
      const p = v.pixel(a), q = v.pixel(b);
      ctx.strokeStyle = colour; ctx.lineWidth = 1;
      ctx.beginPath(); ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); ctx.stroke();
    }
    function fill(v, pts, colour, outline) {
      ctx.beginPath();
      pts.forEach((p, i) => { const q = v.pixel(p); if (i === 0) ctx.moveTo(q[0], q[1]); else ctx.lineTo(q[0], q[1]); });
      ctx.closePath(); ctx.fillStyle = colour; ctx.fill();
      if (outline) { ctx.strokeStyle = colour; ctx.lineWidth = 1; ctx.stroke(); }
    }
    const clip = (xs, ys, R) => {
      const x = [Math.max(xs[0], R[0]), Math.min(xs[1], R[1])], y = [Math.max(ys[0], R[2]), Math.min(ys[1], R[3])];
      return x[0] < x[1] && y[0] < y[1] ? [x, y] : null;
    };
    // The plain grid of flat ground and of a slope (turned by G.turn), in one stroke.
    function plane(v, c) {
      ctx.strokeStyle = GRID;
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let i = c[0]; i <= c[1]; i++) {
        const a = v.pixel([i * pitch, c[2] * pitch, 0]), b = v.pixel([i * pitch, c[3] * pitch, 0]);
        ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]);
      }
      for (let j = c[2]; j <= c[3]; j++) {
        const a = v.pixel([c[0] * pitch, j * pitch, 0]), b = v.pixel([c[1] * pitch, j * pitch, 0]);
        ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]);
      }
      ctx.stroke();
    }
    function tread(v, R, xs, ys, z, white) {
      const c = clip(xs, ys, R);
      if (!c) return;
      const [x, y] = c;
      fill(v, [[x[0], y[0], z], [x[1], y[0], z], [x[1], y[1], z], [x[0], y[1], z]], grey([0, 0, 1], white), false);
      for (let i = Math.ceil(x[0] / pitch); i <= Math.floor(x[1] / pitch); i++) line(v, [i * pitch, y[0], z], [i * pitch, y[1], z], GRID);
      for (let j = Math.ceil(y[0] / pitch); j <= Math.floor(y[1] / pitch); j++) line(v, [x[0], j * pitch, z], [x[1], j * pitch, z], GRID);
    }
    // draw::square_sides
    function sides(r, R) {
      const out = [];
      for (const s of [-1, 1]) {
        const x = s * r;
        if (x >= R[0] && x <= R[1]) { const c = clip([x - 1, x + 1], [-r, r], R); if (c) out.push([[x, c[1][0]], [x, c[1][1]]]); }
        const y = s * r;
        if (y >= R[2] && y <= R[3]) { const c = clip([-r, r], [y - 1, y + 1], R); if (c) out.push([[c[0][0], y], [c[0][1], y]]); }
      }
      return out;
    }
    function steps(v, R) {
      const reach = Math.max(...R.map(Math.abs));
      const T = g.terraces;
      const p0 = T.length ? T[0][0] : reach;
      tread(v, R, [-p0, p0], [-p0, p0], 0, 255);
      let below = 0;
      T.forEach((tr, k) => {
        const [a, b, top] = tr;
        if (a >= reach) return;
        for (const [u, w] of sides(a, R)) {
          const nrm = u[0] === w[0] ? [-Math.sign(u[0]), 0, 0] : [0, -Math.sign(u[1]), 0];
          const mid = [(u[0] + w[0]) / 2, (u[1] + w[1]) / 2, (below + top) / 2];
          if (!v.facesEye(mid, nrm)) continue;
          fill(v, [[u[0], u[1], below], [w[0], w[1], below], [w[0], w[1], top], [u[0], u[1], top]], grey(nrm, 255), false);
          line(v, [u[0], u[1], below], [w[0], w[1], below], EDGE);
        }
        const white = k % 2 === 0 ? 255 * 0.94 : 255;
        for (const [xs, ys] of [[[a, b], [-b, b]], [[-b, -a], [-b, b]], [[-a, a], [a, b]], [[-a, a], [-b, -a]]]) tread(v, R, xs, ys, top, white);
        for (const [u, w] of sides(a, R)) line(v, [u[0], u[1], top], [w[0], w[1], top], EDGE);
        below = top;
      });
    }
    const hAt = (i, j) => g.h[j * g.count[0] + i] * D.unit;
    const point = (i, j) => [(g.origin[0] + i) * g.step, (g.origin[1] + j) * g.step, hAt(i, j)];
    function relief(v, c) {
      const lim = (a, n) => Math.max(0, Math.min(n - 1, a));
      const i0 = lim(c[0] * g.per_pitch - g.origin[0], g.count[0]), i1 = lim(c[1] * g.per_pitch - g.origin[0], g.count[0]);
      const j0 = lim(c[2] * g.per_pitch - g.origin[1], g.count[1]), j1 = lim(c[3] * g.per_pitch - g.origin[1], g.count[1]);
      const onGrid = (index, axis) => (((g.origin[axis] + index) % g.per_pitch) + g.per_pitch) % g.per_pitch === 0;
      const quads = [];
      for (let j = j0; j < j1; j++) {
        for (let i = i0; i < i1; i++) {
          const q = [point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1)];
          const nrm = unit(cross(sub(q[2], q[0]), sub(q[3], q[1])));
          const mid = [0, 1, 2].map((k) => (q[0][k] + q[1][k] + q[2][k] + q[3][k]) / 4);
          const lines = [];
          if (onGrid(j, 1)) lines.push([0, 1]);
          if (onGrid(j + 1, 1)) lines.push([3, 2]);
          if (onGrid(i, 0)) lines.push([0, 3]);
          if (onGrid(i + 1, 0)) lines.push([1, 2]);
          quads.push({ q: q, col: grey(nrm, 255), depth: v.depth(mid), lines: lines });
        }
      }
      quads.sort((a, b) => a.depth - b.depth);
      for (const f of quads) {
        fill(v, f.q, f.col, true);
        for (const [a, b] of f.lines) line(v, f.q[a], f.q[b], GRID);
      }
    }
    function height(x, y) {
      if (g.kind === "steps") {
        const r = Math.max(Math.abs(x), Math.abs(y));
        let top = 0;
        for (const tr of g.terraces) if (r >= tr[0]) top = tr[2];
        return top;
      }
      if (g.kind !== "rough") return 0;
      // Between the samples, linearly.
      const u = Math.max(0, Math.min(g.count[0] - 1, x / g.step - g.origin[0]));
      const w = Math.max(0, Math.min(g.count[1] - 1, y / g.step - g.origin[1]));
      const i = Math.min(Math.floor(u), g.count[0] - 2), j = Math.min(Math.floor(w), g.count[1] - 2);
      if (i < 0 || j < 0) return hAt(0, 0);
      const fu = u - i, fw = w - j;
      return (1 - fw) * ((1 - fu) * hAt(i, j) + fu * hAt(i + 1, j)) + fw * ((1 - fu) * hAt(i, j + 1) + fu * hAt(i + 1, j + 1));
    }
    // The cells of Film::ground around the camera's centre: x0 x1 y0 y1.
    function draw(v, at) {
      const r = D.radius;
      const cl = (c) => [Math.floor((c - r) / pitch) - 1, Math.ceil((c + r) / pitch) + 1];
      const c = cl(at[0]).concat(cl(at[1]));
      if (g.kind === "steps") steps(v, c.map((x) => x * pitch));
      else if (g.kind === "rough") relief(v, c);
      else plane(v, c);
    }
    return { turn: turn, height: height, draw: draw };
  }
  const G = ground();

  function pose(k, part) {
    const p = D.poses[k], i = 7 * part, u = D.unit;
    return [p[i] * u, p[i + 1] * u, p[i + 2] * u, p[i + 3] * u, p[i + 4] * u, p[i + 5] * u, p[i + 6] * u];
  }
  // A point of a part's frame in the world: v' = v + 2w (q x v) + 2 q x (q x v), then the position.
  function apply(ps, v) {
    const q = [ps[3], ps[4], ps[5]], w = ps[6];
    const c = cross(q, v), cc = cross(q, c);
    return [0, 1, 2].map((k) => ps[k] + v[k] + 2 * (w * c[k] + cc[k]));
  }

  // The camera of render::View, fitted to the square around the core as the GIF's is.
  function view(at) {
    const se = Math.sin(el), ce = Math.cos(el), sa = Math.sin(az), ca = Math.cos(az);
    const eye = G.turn([ce * ca, ce * sa, se]), right = G.turn([-sa, ca, 0]), up = cross(eye, right);
    const r = D.radius, ext = [];
    for (let i = 0; i < 8; i++) {
      ext.push([at[0] + (i & 1 ? r : -r), at[1] + (i & 2 ? r : -r), i & 4 ? D.height : 0]);
    }
    const centre = [at[0], at[1], D.height / 2];
    let radius = 1e-3;
    for (const p of ext) radius = Math.max(radius, Math.sqrt(dot(sub(p, centre), sub(p, centre))));
    const dist = D.perspective ? 5 * radius : 0;
    const depth = (p) => dot(sub(p, centre), eye);
    const plane = (p) => {
      const d = sub(p, centre);
      const x = dot(d, right), y = dot(d, up);
      if (!dist) return [x, y];
      const f = dist / Math.max(dist - depth(p), 1e-6);
      return [x * f, y * f];
    };
    const lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (const p of ext) {
      const q = plane(p);
      for (let k = 0; k < 2; k++) { lo[k] = Math.min(lo[k], q[k]); hi[k] = Math.max(hi[k], q[k]); }
    }
    const usable = D.size * (1 - 2 * 0.06);
    const scale = Math.min(usable / Math.max(hi[0] - lo[0], 1e-9), usable / Math.max(hi[1] - lo[1], 1e-9));
    const off = [D.size / 2 - scale * (lo[0] + hi[0]) / 2, D.size / 2 + scale * (lo[1] + hi[1]) / 2];
    const eyeAt = [0, 1, 2].map((k) => centre[k] + dist * eye[k]);
    return {
      pixel: (p) => { const q = plane(p); return [off[0] + scale * q[0], off[1] - scale * q[1]]; },
      depth: depth,
      facesEye: (p, nrm) => dot(nrm, dist ? sub(eyeAt, p) : eye) > 0,
    };
  }

  const rgb = (c) => "rgb(" + c[0] + "," + c[1] + "," + c[2] + ")";

  function draw(k) {
    const core = pose(k, 0);
    const at = [D.cam[2 * k] * D.unit, D.cam[2 * k + 1] * D.unit];
    const v = view(at);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, D.size, D.size);
    // Whether the eye is above the ground's plane (on a slope, the turned vertical).
    const above = G.turn([Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)])[2] > 0;
    if (above) {
      G.draw(v, at);
      // The core's path so far.
      if (k > 0) {
        ctx.strokeStyle = rgb(D.path);
        ctx.lineWidth = 2;
        ctx.beginPath();
        for (let f = 0; f <= k; f++) {
          const c = pose(f, 0);
          const q = v.pixel([c[0], c[1], G.height(c[0], c[1])]);
          if (f === 0) ctx.moveTo(q[0], q[1]); else ctx.lineTo(q[0], q[1]);
        }
        ctx.stroke();
      }
    }
    const faces = [];
    for (const b of D.boxes) {
      const ps = pose(k, b.p);
      const c = [];
      for (let i = 0; i < 8; i++) c.push(apply(ps, [b.c[3 * i], b.c[3 * i + 1], b.c[3 * i + 2]]));
      const base = D.colours[b.k];
      for (const f of FACES) {
        const p = f.map((i) => c[i]);
        const nrm = unit(cross(sub(p[1], p[0]), sub(p[3], p[0])));
        const mid = [0, 1, 2].map((i) => (p[0][i] + p[1][i] + p[2][i] + p[3][i]) / 4);
        if (!v.facesEye(mid, nrm)) continue;
        const light = 0.5 + 0.5 * Math.max(dot(nrm, D.light), 0);
        const col = base.map((x) => Math.round(x * light));
        faces.push({ px: p.map(v.pixel), col: col, depth: v.depth(mid) });
      }
    }
    for (const a of D.axes) {
      const ps = pose(k, a.p);
      const e0 = apply(ps, a.e.slice(0, 3)), e1 = apply(ps, a.e.slice(3, 6));
      const mid = [0, 1, 2].map((i) => (e0[i] + e1[i]) / 2);
      faces.push({ px: [v.pixel(e0), v.pixel(e1)], col: [0, 0, 0], depth: v.depth(mid) + 0.01 });
    }
    faces.sort((a, b) => a.depth - b.depth);
    for (const f of faces) {
      ctx.beginPath();
      ctx.moveTo(f.px[0][0], f.px[0][1]);
      for (let i = 1; i < f.px.length; i++) ctx.lineTo(f.px[i][0], f.px[i][1]);
      if (f.px.length === 2) {
        ctx.strokeStyle = "#000"; ctx.lineWidth = 2; ctx.stroke();
        continue;
      }
      ctx.closePath();
      ctx.fillStyle = rgb(f.col); ctx.fill();
      ctx.strokeStyle = rgb(f.col.map((x) => Math.floor(x / 2))); ctx.lineWidth = 1; ctx.stroke();
    }
    // The corner text of Film::picture.
    const t = D.t[k];
    const c0 = pose(0, 0);
    const speed = t >= D.speed_after ? 100 * Math.hypot(core[0] - c0[0], core[1] - c0[1]) / t : null;
    const lines = ["t = " + t.toFixed(1) + " s", speed === null ? "speed -" : "speed " + speed.toFixed(2) + " cm/s"]
      .concat(D.notes);
    ctx.fillStyle = "#000";
    ctx.font = "14px 'DejaVu Sans', sans-serif";
    ctx.textBaseline = "top";
    lines.forEach((line, i) => ctx.fillText(line, 8, 6 + 18 * i));
    clock.textContent = "frame " + (k + 1) + " of " + n + ", t = " + t.toFixed(2) + " s";
    scrub.value = String(k);
    document.body.dataset.frame = String(k);
  }

  function show(k) {
    frame = Math.max(0, Math.min(n - 1, k));
    draw(frame);
  }
  function setPlaying(p) {
    playing = p;
    document.body.dataset.playing = p ? "1" : "0";
  }
  // Timers rather than animation frames, so that the replay also plays where no frames are painted (a
  // background tab, a headless browser).
  function tick() {
    if (!playing) return;
    const t = (performance.now() - start) / 1000;
    let k = frame;
    while (k + 1 < n && D.t[k + 1] <= t) k++;
    if (k !== frame) show(k);
    if (frame >= n - 1) { setPlaying(false); return; }
    setTimeout(tick, 500 / D.fps);
  }
  document.getElementById("play").addEventListener("click", () => {
    if (playing) return;
    if (frame >= n - 1) show(0);
    start = performance.now() - D.t[frame] * 1000;
    setPlaying(true);
    setTimeout(tick, 500 / D.fps);
  });
  document.getElementById("pause").addEventListener("click", () => setPlaying(false));
  scrub.addEventListener("input", () => { setPlaying(false); show(Number(scrub.value)); });

  // Orbit: dragging turns the camera about the vertical axis and tilts it (never below the ground).
  let drag = null;
  canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    az -= (e.clientX - drag[0]) * 0.01;
    el = Math.max(0.02, Math.min(Math.PI / 2 - 0.01, el + (e.clientY - drag[1]) * 0.01));
    drag = [e.clientX, e.clientY];
    draw(frame);
  });
  const stop = () => { drag = null; };
  canvas.addEventListener("pointerup", stop);
  canvas.addEventListener("pointercancel", stop);

  document.body.dataset.frames = String(n);
  show(0);
  document.body.dataset.ready = "1";
})();
"##;

#[cfg(test)]
mod tests {
    use super::*;
    use robot::brain::{Brain, reference_gait};

    fn replayed(ground: sim::Ground) -> Replay {
        let path = format!("{}/../bodies/gecko.json", env!("CARGO_MANIFEST_DIR"));
        let tree = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
        let body = robot::Body::build(&tree).unwrap();
        let robot = robot::Phenotype {
            brain: Brain::Oscillators(reference_gait(body.joint_count())),
            body,
        };
        let settings = sim::Settings {
            duration: 0.2,
            environment: sim::Environment {
                ground,
                ..sim::Environment::default()
            },
            ..sim::Settings::default()
        };
        Replay::simulate("gecko".into(), &robot, &settings, 10.0, None)
    }

    /// The page's data and its viewer script.
    fn parts(page: &str) -> (serde_json::Value, &str) {
        let data = page.split("id=\"replay-data\">").nth(1).unwrap();
        let data = &data[..data.find("</script>").unwrap()];
        let script = page.rsplit("<script>").next().unwrap();
        let script = &script[..script.find("</script>").unwrap()];
        (serde_json::from_str(data).unwrap(), script)
    }

    #[test]
    fn every_ground_is_drawn_by_the_one_viewer_and_flat_ground_has_no_ground_entry() {
        let look = Look {
            size: 64,
            threads: 1,
            ..Look::default()
        };
        let grounds = [
            sim::Ground::Flat,
            sim::Ground::Slope {
                angle: 10.0,
                direction: 0.0,
            },
            sim::Ground::Steps {
                height: 0.02,
                depth: 0.3,
            },
            sim::Ground::Rough {
                amplitude: 0.02,
                wavelength: 0.4,
                seed: 1,
            },
        ];
        for ground in grounds {
            let page = html(&replayed(ground), &look);
            let (data, script) = parts(&page);
            assert_eq!(script, VIEWER, "{ground:?}");
            let kind = data.get("ground").map(|g| g["kind"].clone());
            let want = match ground {
                sim::Ground::Flat => None,
                sim::Ground::Slope { .. } => Some("slope"),
                sim::Ground::Steps { .. } => Some("steps"),
                sim::Ground::Rough { .. } => Some("rough"),
            };
            assert_eq!(kind, want.map(serde_json::Value::from), "{ground:?}");
        }
        // The viewer falls back to the identity ground when the page has none.
        assert_eq!(VIEWER.matches("function ground()").count(), 1);
        assert!(VIEWER.contains("D.ground || { kind: \"flat\" }"));
    }
}
