//! Series over generations: one line per encoding (or quantity) with its inter-quartile band, in one or more
//! panels.

use super::axis::{generation_tick, padded, tick};
use super::legend::{self, Entry, Swatch};
use super::{FONT, Figure, err};
use crate::stats::summary::Band;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a panel: a median per generation with its band; `None` is a gap.
#[derive(Debug, Clone)]
pub struct Line {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// Value per generation (index = generation).
    pub bands: Vec<Option<Band>>,
}

/// One chart of lines over generations.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// Whether to draw y = 0 (for increments, heritability and the breeder's equation).
    pub zero_line: bool,
}

/// A figure of panels in a grid.
#[derive(Debug, Clone)]
pub struct BandFigure {
    /// Title over all panels, if any.
    pub title: Option<String>,
    /// The panels, filled row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel in pixels.
    pub panel_size: (u32, u32),
}

impl Figure for BandFigure {
    fn size(&self) -> (u32, u32) {
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        let title = (if self.title.is_some() { 40 } else { 0 }) + LEGEND_HEIGHT;
        (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + title,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let area = match &self.title {
            Some(t) => root.titled(t, (FONT, 24)).map_err(err)?,
            None => root.clone(),
        };
        let (legend, area) = area.split_vertically(LEGEND_HEIGHT);
        let entries: Vec<Entry> = self
            .legend_entries()
            .into_iter()
            .map(|(label, c)| (Swatch::Line(c), label))
            .collect();
        legend::row(&legend, &entries)?;
        let cols = self.columns.max(1);
        let rows = self.panels.len().div_ceil(cols).max(1);
        for (panel, cell) in self.panels.iter().zip(area.split_evenly((rows, cols))) {
            draw_panel(&cell, panel)?;
        }
        Ok(())
    }
}

/// Height of the legend strip under the title.
const LEGEND_HEIGHT: u32 = 30;

impl BandFigure {
    /// Every distinct (label, colour) of the lines, in order of appearance.
    fn legend_entries(&self) -> Vec<(String, RGBColor)> {
        let mut entries: Vec<(String, RGBColor)> = Vec::new();
        for l in self.panels.iter().flat_map(|p| &p.lines) {
            if !entries
                .iter()
                .any(|(label, c)| *label == l.label && *c == l.colour)
            {
                entries.push((l.label.clone(), l.colour));
            }
        }
        entries
    }
}

/// Runs of consecutive generations with a value.
fn segments(bands: &[Option<Band>]) -> Vec<Vec<(f64, Band)>> {
    let mut out: Vec<Vec<(f64, Band)>> = Vec::new();
    let mut current = Vec::new();
    for (g, b) in bands.iter().enumerate() {
        match b {
            Some(b) if b.median.is_finite() && b.q1.is_finite() && b.q3.is_finite() => {
                current.push((g as f64, *b));
            }
            _ => {
                if !current.is_empty() {
                    out.push(std::mem::take(&mut current));
                }
            }
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Panel) -> Result<(), String> {
    let values = p
        .lines
        .iter()
        .flat_map(|l| l.bands.iter().flatten())
        .flat_map(|b| [b.median, b.q1, b.q3])
        .chain(p.zero_line.then_some(0.0));
    let has_data = p.lines.iter().any(|l| l.bands.iter().any(Option::is_some));
    let (y0, y1) = padded(values).unwrap_or((0.0, 1.0));
    let last = p
        .lines
        .iter()
        .map(|l| l.bands.len())
        .max()
        .unwrap_or(1)
        .max(2)
        - 1;
    let (x0, x1) = (-0.3, last as f64 + 0.3);
    let span = y1 - y0;
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, (FONT, 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .x_labels((last + 1).min(11))
        .x_label_formatter(&|v| generation_tick(*v))
        .y_label_formatter(&|v| tick(*v, span))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(err)?;
    if !has_data {
        chart
            .draw_series(std::iter::once(Text::new(
                "no defined values",
                (x0 + (x1 - x0) * 0.3, y0 + span * 0.5),
                (FONT, 16),
            )))
            .map_err(err)?;
        return Ok(());
    }
    if p.zero_line {
        chart
            .draw_series(LineSeries::new([(x0, 0.0), (x1, 0.0)], BLACK.mix(0.5)))
            .map_err(err)?;
    }
    for line in &p.lines {
        let segs = segments(&line.bands);
        let c = line.colour;
        // The band only where runs disagree: with one run it would be a zero-width outline.
        let polygons = segs
            .iter()
            .filter(|s| s.iter().any(|(_, b)| b.q3 > b.q1))
            .map(|s| {
                let mut v: Vec<(f64, f64)> = s.iter().map(|&(x, b)| (x, b.q3)).collect();
                v.extend(s.iter().rev().map(|&(x, b)| (x, b.q1)));
                if s.len() == 1 {
                    // A lone generation gets a narrow box so its band shows.
                    let (x, b) = s[0];
                    v = vec![
                        (x - 0.15, b.q3),
                        (x + 0.15, b.q3),
                        (x + 0.15, b.q1),
                        (x - 0.15, b.q1),
                    ];
                }
                Polygon::new(v, c.mix(0.18).filled())
            });
        chart.draw_series(polygons).map_err(err)?;
        for s in &segs {
            chart
                .draw_series(LineSeries::new(
                    s.iter().map(|&(x, b)| (x, b.median)),
                    c.stroke_width(2),
                ))
                .map_err(err)?;
            chart
                .draw_series(
                    s.iter()
                        .map(|&(x, b)| Circle::new((x, b.median), 3, c.filled())),
                )
                .map_err(err)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(v: f64) -> Option<Band> {
        Some(Band {
            median: v,
            q1: v,
            q3: v,
            n: 1,
        })
    }

    #[test]
    fn undefined_values_split_a_line_into_segments() {
        let s = segments(&[b(1.0), b(2.0), None, b(3.0), None]);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].iter().map(|p| p.0).collect::<Vec<_>>(), vec![0.0, 1.0]);
        assert_eq!(s[1][0].0, 3.0);
        assert!(segments(&[None, None]).is_empty());
    }
}
