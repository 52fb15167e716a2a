//! The family tree as a self-contained SVG (each robot's picture nested as its own SVG, no external
//! references) or as a PNG (the robots' pixel pictures composed into one image), from one layout.

use super::layout::{self, Layout, MARGIN, TITLE};
use super::{FamilyTree, Node};
use crate::dataset::Status;
use crate::error::{AnalysisError, Result};
use crate::format::{measured, number};
use crate::render::{self, Image, Render, Scene};
use crate::table::html_escape as esc;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write;
use std::path::Path;

/// Colour of the edges.
const EDGE: RGBColor = RGBColor(120, 120, 120);
/// Border of the individual whose ancestry it is.
const ROOT: RGBColor = RGBColor(200, 40, 50);
/// Border of the other members.
const BORDER: RGBColor = RGBColor(170, 170, 170);
/// Background of a member that cannot be drawn.
const PLACEHOLDER: RGBColor = RGBColor(242, 242, 242);

fn hex(c: RGBColor) -> String {
    format!("#{:02x}{:02x}{:02x}", c.0, c.1, c.2)
}

/// The lines under a member's picture: id and generation, speed (or why there is none), fitness when it
/// is not the speed.
pub fn label_lines(n: &Node, layout: &Layout) -> Vec<String> {
    // Small pictures get the short form, so that labels stay within their boxes.
    let generation = if layout.cell >= 160 {
        "generation"
    } else {
        "gen"
    };
    let mut lines = vec![format!("#{} · {generation} {}", n.id, n.generation)];
    match n.status {
        Status::Ok => {
            lines.push(match n.speed {
                Some(s) => format!("speed {} cm/s", measured(s)),
                None => "no speed stored".to_string(),
            });
            if let Some(f) = n.fitness
                && n.speed != Some(f)
            {
                lines.push(format!("fitness {}", number(f)));
            }
        }
        Status::Failed => lines.push("evaluation failed".to_string()),
        Status::Pending => lines.push("not evaluated yet".to_string()),
    }
    lines
}

/// `text` broken into lines of at most `width` characters, at most `max` lines.
fn wrap(text: &str, width: usize, max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    if lines.len() > max {
        lines.truncate(max);
        if let Some(last) = lines.last_mut() {
            last.push('…');
        }
    }
    lines
}

/// The text of a placeholder: why the member cannot be drawn, wrapped to the picture's width.
fn placeholder_lines(reason: &str, layout: &Layout) -> Vec<String> {
    let per_line = (f64::from(layout.cell) / (f64::from(layout.font) * 0.56)) as usize;
    let mut lines = vec!["cannot draw:".to_string()];
    lines.extend(wrap(reason, per_line.max(8), 6));
    lines
}

/// The picture camera for a member.
fn picture_render(layout: &Layout) -> Render {
    Render {
        size: layout.cell,
        ..Render::default()
    }
}

/// The family tree as one self-contained SVG document.
pub fn svg(tree: &FamilyTree, layout: &Layout) -> String {
    let (w, h) = (layout.width, layout.height);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" \
         font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n<title>{}</title>\n\
         <rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n",
        esc(&tree.title())
    );
    let _ = writeln!(
        out,
        "<text x=\"{MARGIN}\" y=\"{}\" font-size=\"16\" font-weight=\"bold\">{}</text>",
        TITLE / 2.0 + 6.0,
        esc(&tree.title())
    );
    let cell = f64::from(layout.cell);
    for (g, top) in &layout.rows {
        let _ = writeln!(
            out,
            "<text class=\"generation\" x=\"{MARGIN}\" y=\"{:.1}\" font-size=\"14\" fill=\"#444\">generation {g}</text>",
            top + cell / 2.0
        );
    }
    svg_edges(&mut out, tree, layout);
    let render = picture_render(layout);
    for n in tree.nodes.values() {
        if let Some(&[x, y]) = layout.boxes.get(&n.id) {
            svg_node(&mut out, tree, layout, &render, n, (x, y));
        }
    }
    out.push_str("</svg>\n");
    out
}

/// The edges from parents to children, as cubic curves.
fn svg_edges(out: &mut String, tree: &FamilyTree, layout: &Layout) {
    for &(p, c) in &tree.edges {
        let Some((a, b)) = layout.edge(p, c) else {
            continue;
        };
        let (c1, c2) = layout::controls(a, b);
        let _ = writeln!(
            out,
            "<path class=\"edge\" data-parent=\"{p}\" data-child=\"{c}\" d=\"M {:.1} {:.1} C {:.1} {:.1}, {:.1} {:.1}, {:.1} {:.1}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.5\"/>",
            a[0],
            a[1],
            c1[0],
            c1[1],
            c2[0],
            c2[1],
            b[0],
            b[1],
            hex(EDGE)
        );
    }
}

/// One member at (x, y): its picture (or a box saying why there is none), its label and its frame.
fn svg_node(
    out: &mut String,
    tree: &FamilyTree,
    layout: &Layout,
    render: &Render,
    n: &Node,
    (x, y): (f64, f64),
) {
    let cell = f64::from(layout.cell);
    let font = layout.font;
    let line = (f64::from(font) * 1.3).ceil();
    let root = n.id == tree.root;
    let _ = writeln!(
        out,
        "<g class=\"node\" data-id=\"{}\" data-generation=\"{}\" data-picture=\"{}\">",
        n.id,
        n.generation,
        if n.body.is_ok() { "yes" } else { "no" }
    );
    match &n.body {
        Ok(body) => {
            let picture = render::svg(&Scene::of_body(body), render);
            // The render's document becomes an element of this one: placed by x and y.
            match picture.find("<svg") {
                Some(at) => {
                    out.push_str(&picture[..at + 4]);
                    let _ = write!(out, " x=\"{x:.1}\" y=\"{y:.1}\"");
                    out.push_str(picture[at + 4..].trim_end());
                    out.push('\n');
                }
                None => out.push_str(&picture),
            }
        }
        Err(reason) => {
            // The whole reason as the node's tooltip; the box shows as much as fits.
            let _ = writeln!(
                out,
                "<title>#{}: cannot draw: {}</title>",
                n.id,
                esc(reason)
            );
            let _ = writeln!(
                out,
                "<rect class=\"placeholder\" x=\"{x:.1}\" y=\"{y:.1}\" width=\"{cell}\" height=\"{cell}\" fill=\"{}\"/>",
                hex(PLACEHOLDER)
            );
            for (k, l) in placeholder_lines(reason, layout).iter().enumerate() {
                let _ = writeln!(
                    out,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{font}\" fill=\"#555\">{}</text>",
                    x + 6.0,
                    y + 8.0 + line * (k as f64 + 1.0),
                    esc(l)
                );
            }
        }
    }
    for (k, l) in label_lines(n, layout).iter().enumerate() {
        let weight = if k == 0 { " font-weight=\"bold\"" } else { "" };
        let _ = writeln!(
            out,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"{font}\" text-anchor=\"middle\"{weight}>{}</text>",
            x + cell / 2.0,
            y + cell + line * (k as f64 + 1.0),
            esc(l)
        );
    }
    let _ = writeln!(
        out,
        "<rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{cell}\" height=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\"/>",
        layout.cell + layout.label,
        hex(if root { ROOT } else { BORDER }),
        if root { 3 } else { 1 }
    );
    if tree.has_hidden_parents(n.id) {
        // Older ancestors exist beyond the depth: a dashed stub upwards says so.
        let _ = writeln!(
            out,
            "<line class=\"more\" x1=\"{0:.1}\" y1=\"{1:.1}\" x2=\"{0:.1}\" y2=\"{2:.1}\" stroke=\"{3}\" stroke-dasharray=\"3 3\"/>",
            x + cell / 2.0,
            y,
            y - 14.0,
            hex(EDGE)
        );
    }
    out.push_str("</g>\n");
}

/// The family tree as a PNG file's bytes.
pub fn png(tree: &FamilyTree, layout: &Layout) -> std::result::Result<Vec<u8>, String> {
    let (w, h) = (layout.width, layout.height);
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    let render = picture_render(layout);
    // The robots first, copied row by row into their boxes; lines and text go over them.
    for n in tree.nodes.values() {
        let (Ok(body), Some(&[x, y])) = (&n.body, layout.boxes.get(&n.id)) else {
            continue;
        };
        let p = render::picture(&Scene::of_body(body), &render);
        let (x, y) = (x.round() as usize, y.round() as usize);
        for row in 0..p.height as usize {
            let to = 3 * ((y + row) * w as usize + x);
            let from = 3 * row * p.width as usize;
            let len = 3 * p.width as usize;
            if to + len <= rgb.len() {
                rgb[to..to + len].copy_from_slice(&p.rgb[from..from + len]);
            }
        }
    }
    crate::plots::ensure_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        let at = |p: [f64; 2]| (p[0].round() as i32, p[1].round() as i32);
        let text = |size: u32, anchor: HPos, bold: bool| {
            let font = if bold {
                (crate::plots::FONT, size, FontStyle::Bold).into_font()
            } else {
                (crate::plots::FONT, size).into_font()
            };
            TextStyle::from(font)
                .color(&BLACK)
                .pos(Pos::new(anchor, VPos::Bottom))
        };
        root.draw(&Text::new(
            tree.title(),
            at([MARGIN, TITLE / 2.0 + 8.0]),
            text(16, HPos::Left, true),
        ))
        .map_err(e)?;
        let cell = f64::from(layout.cell);
        for (g, top) in &layout.rows {
            root.draw(&Text::new(
                format!("generation {g}"),
                at([MARGIN, top + cell / 2.0]),
                text(14, HPos::Left, false),
            ))
            .map_err(e)?;
        }
        for &(p, c) in &tree.edges {
            if let Some((a, b)) = layout.edge(p, c) {
                let points: Vec<(i32, i32)> = layout::curve(a, b).into_iter().map(at).collect();
                root.draw(&PathElement::new(points, EDGE.stroke_width(2)))
                    .map_err(e)?;
            }
        }
        let line = (f64::from(layout.font) * 1.3).ceil();
        for n in tree.nodes.values() {
            let Some(&[x, y]) = layout.boxes.get(&n.id) else {
                continue;
            };
            if let Err(reason) = &n.body {
                root.draw(&Rectangle::new(
                    [at([x, y]), at([x + cell, y + cell])],
                    PLACEHOLDER.filled(),
                ))
                .map_err(e)?;
                for (k, l) in placeholder_lines(reason, layout).iter().enumerate() {
                    root.draw(&Text::new(
                        l.clone(),
                        at([x + 6.0, y + 8.0 + line * (k as f64 + 1.0)]),
                        text(layout.font, HPos::Left, false),
                    ))
                    .map_err(e)?;
                }
            }
            for (k, l) in label_lines(n, layout).iter().enumerate() {
                root.draw(&Text::new(
                    l.clone(),
                    at([x + cell / 2.0, y + cell + line * (k as f64 + 1.0)]),
                    text(layout.font, HPos::Center, k == 0),
                ))
                .map_err(e)?;
            }
            let root_node = n.id == tree.root;
            let colour = if root_node { ROOT } else { BORDER };
            root.draw(&Rectangle::new(
                [
                    at([x, y]),
                    at([x + cell, y + f64::from(layout.cell + layout.label)]),
                ],
                colour.stroke_width(if root_node { 3 } else { 1 }),
            ))
            .map_err(e)?;
            if tree.has_hidden_parents(n.id) {
                let top = at([x + cell / 2.0, y]);
                root.draw(&PathElement::new(
                    vec![top, (top.0, top.1 - 14)],
                    EDGE.stroke_width(1),
                ))
                .map_err(e)?;
            }
        }
        root.present().map_err(e)?;
    }
    Ok(render::Picture {
        width: w,
        height: h,
        rgb,
    }
    .to_png())
}

/// Writes the family tree to `path` as SVG or PNG (by its extension), with pictures of side `cell` (by the
/// widest row when `None`); whole or not at all.
pub fn write(tree: &FamilyTree, path: &Path, cell: Option<u32>) -> Result<Layout> {
    let layout = layout::layout(tree, cell);
    let bytes = match Image::of_path(path) {
        Some(Image::Svg) => svg(tree, &layout).into_bytes(),
        Some(Image::Png) => png(tree, &layout).map_err(|reason| AnalysisError::Plot {
            path: path.to_path_buf(),
            reason,
        })?,
        None => {
            return Err(render::RenderError::UnknownFormat {
                path: path.to_path_buf(),
            }
            .into());
        }
    };
    render::draw::write_atomically(path, &bytes).map_err(|source| AnalysisError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(layout)
}
