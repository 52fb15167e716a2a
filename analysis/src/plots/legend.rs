//! Legends drawn outside the plotting area, so that they never hide data.

use super::{FONT, err};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// How an entry is drawn.
#[derive(Debug, Clone, Copy)]
pub enum Swatch {
    /// A solid line.
    Line(RGBColor),
    /// A dashed line.
    Dashed(RGBColor),
    /// A filled dot.
    Dot(RGBColor),
    /// A cross (something that is not drawn, e.g. an undefined fit).
    Cross(RGBColor),
}

/// A legend entry.
pub type Entry = (Swatch, String);

const SWATCH: i32 = 26;
const GAP: i32 = 6;
const SPACING: i32 = 28;
/// Height of one row of legend.
pub const ROW: u32 = 22;

fn style() -> TextStyle<'static> {
    TextStyle::from((FONT, 15).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center))
}

fn draw_swatch<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: Swatch,
    x: i32,
    y: i32,
) -> Result<(), String> {
    match s {
        Swatch::Line(c) => area.draw(&PathElement::new(
            [(x, y), (x + SWATCH, y)],
            c.stroke_width(3),
        )),
        Swatch::Dashed(c) => {
            for k in 0..3 {
                let a = x + k * 10;
                area.draw(&PathElement::new([(a, y), (a + 6, y)], c.stroke_width(2)))
                    .map_err(err)?;
            }
            Ok(())
        }
        Swatch::Dot(c) => area.draw(&Circle::new((x + SWATCH / 2, y), 4, c.mix(0.7).filled())),
        Swatch::Cross(c) => area.draw(&Cross::new((x + SWATCH / 2, y), 4, c.stroke_width(2))),
    }
    .map_err(err)
}

fn width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, label: &str) -> Result<i32, String> {
    area.estimate_text_size(label, &style())
        .map(|(w, _)| w as i32)
        .map_err(err)
}

/// The entries side by side, centred in `area`.
pub fn row<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
) -> Result<(), String> {
    let widths: Vec<i32> = entries
        .iter()
        .map(|(_, l)| width(area, l))
        .collect::<Result<_, _>>()?;
    let total: i32 = widths.iter().map(|w| SWATCH + GAP + w).sum::<i32>()
        + SPACING * (entries.len() as i32 - 1).max(0);
    let (w, h) = area.dim_in_pixel();
    let mut x = ((w as i32 - total) / 2).max(4);
    let y = h as i32 / 2;
    for ((swatch, label), lw) in entries.iter().zip(&widths) {
        draw_swatch(area, *swatch, x, y)?;
        area.draw(&Text::new(label.clone(), (x + SWATCH + GAP, y), style()))
            .map_err(err)?;
        x += SWATCH + GAP + lw + SPACING;
    }
    Ok(())
}

/// The entries one per row, starting `left` pixels from the left of `area`.
pub fn column<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    left: i32,
) -> Result<(), String> {
    for (k, (swatch, label)) in entries.iter().enumerate() {
        let y = (ROW as i32) * k as i32 + ROW as i32 / 2;
        draw_swatch(area, *swatch, left, y)?;
        area.draw(&Text::new(label.clone(), (left + SWATCH + GAP, y), style()))
            .map_err(err)?;
    }
    Ok(())
}
