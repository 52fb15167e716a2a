//! Where each member of a family tree goes: one row per generation, the oldest at the top, each row ordered
//! by where its children sit (so that parents stand above their children and crossings stay few).

use super::FamilyTree;
use std::collections::BTreeMap;

/// Positions and sizes of a family-tree picture, in pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Side of each robot picture.
    pub cell: u32,
    /// Height of the text under each picture.
    pub label: u32,
    /// Font size of the node labels.
    pub font: u32,
    /// Width of the whole picture.
    pub width: u32,
    /// Height of the whole picture.
    pub height: u32,
    /// Top-left corner of each member's box (picture, then its label), by id.
    pub boxes: BTreeMap<i64, [f64; 2]>,
    /// Each generation shown with the top of its row, oldest first.
    pub rows: Vec<(u32, f64)>,
}

/// Height of the title line.
pub const TITLE: f64 = 48.0;
/// Width of the column of generation labels.
pub const GUTTER: f64 = 118.0;
/// Margin on the other sides.
pub const MARGIN: f64 = 12.0;

/// The picture side for a widest row of `n` members: large for a few, down to 96 px for many (about 2000 px
/// of pictures a row).
pub fn cell_for(n: usize) -> u32 {
    (2000 / n.max(1) as u32).clamp(96, 220)
}

/// Lays out `tree`, with pictures of side `cell` (by the widest row when `None`).
pub fn layout(tree: &FamilyTree, cell: Option<u32>) -> Layout {
    let generations = tree.generations();
    let mut rows: BTreeMap<u32, Vec<i64>> = BTreeMap::new();
    for n in tree.nodes.values() {
        rows.entry(n.generation).or_default().push(n.id);
    }
    let widest = rows.values().map(Vec::len).max().unwrap_or(1);
    let cell = cell.unwrap_or_else(|| cell_for(widest));
    let font = (cell / 14).clamp(8, 14);
    let label = 3 * (f64::from(font) * 1.3).ceil() as u32 + 6;
    let gap_x = f64::from((cell / 6).max(12));
    let gap_y = f64::from((cell / 2).max(44));
    let pitch_x = f64::from(cell) + gap_x;
    let pitch_y = f64::from(cell + label) + gap_y;
    let content = widest as f64 * pitch_x - gap_x;
    let width = GUTTER + content + MARGIN;
    let height = TITLE + generations.len() as f64 * pitch_y - gap_y + MARGIN;

    // Youngest row first: each older row is ordered by the mean position of its members' children.
    let mut centre: BTreeMap<i64, f64> = BTreeMap::new();
    let mut boxes = BTreeMap::new();
    let mut tops = Vec::new();
    let children = |id: i64| {
        tree.edges
            .iter()
            .filter(move |(p, _)| *p == id)
            .map(|(_, c)| *c)
    };
    for (k, g) in generations.iter().rev().enumerate() {
        let top = TITLE + (generations.len() - 1 - k) as f64 * pitch_y;
        tops.push((*g, top));
        let mut members: Vec<(f64, i64)> = rows[g]
            .iter()
            .map(|&id| {
                let placed: Vec<f64> = children(id)
                    .filter_map(|c| centre.get(&c).copied())
                    .collect();
                let at = if placed.is_empty() {
                    f64::INFINITY
                } else {
                    placed.iter().sum::<f64>() / placed.len() as f64
                };
                (at, id)
            })
            .collect();
        members.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let row_width = members.len() as f64 * pitch_x - gap_x;
        let left = GUTTER + (content - row_width) / 2.0;
        for (i, &(_, id)) in members.iter().enumerate() {
            let x = left + i as f64 * pitch_x;
            centre.insert(id, x + f64::from(cell) / 2.0);
            boxes.insert(id, [x, top]);
        }
    }
    tops.reverse();
    Layout {
        cell,
        label,
        font,
        width: width.ceil() as u32,
        height: height.ceil() as u32,
        boxes,
        rows: tops,
    }
}

impl Layout {
    /// Where an edge from `parent` leaves (the bottom of its box) and where it reaches `child` (the top of
    /// its box).
    pub fn edge(&self, parent: i64, child: i64) -> Option<([f64; 2], [f64; 2])> {
        let (p, c) = (self.boxes.get(&parent)?, self.boxes.get(&child)?);
        let half = f64::from(self.cell) / 2.0;
        Some((
            [p[0] + half, p[1] + f64::from(self.cell + self.label)],
            [c[0] + half, c[1]],
        ))
    }
}

/// The two control points of the S-shaped curve of an edge from `a` down to `b`.
pub fn controls(a: [f64; 2], b: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let mid = (a[1] + b[1]) / 2.0;
    ([a[0], mid], [b[0], mid])
}

/// The curve of an edge as a polyline (for pixel drawing).
pub fn curve(a: [f64; 2], b: [f64; 2]) -> Vec<[f64; 2]> {
    let (c1, c2) = controls(a, b);
    (0..=16)
        .map(|k| {
            let t = f64::from(k) / 16.0;
            let u = 1.0 - t;
            let w = [u * u * u, 3.0 * u * u * t, 3.0 * u * t * t, t * t * t];
            [0, 1].map(|i| w[0] * a[i] + w[1] * c1[i] + w[2] * c2[i] + w[3] * b[i])
        })
        .collect()
}
