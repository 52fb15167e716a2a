//! Offspring against midparent values, with the regression line and the 45-degree line (h^2 = 1).

use super::axis::{clip_line, padded, tick};
use super::labels;
use super::legend::{self, Swatch};
use super::{FONT, Figure, err};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Height of the legend under the plot: three rows and a margin.
const LEGEND: u32 = 3 * legend::ROW + 10;

/// A point marked with a ring and named beside it.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// (midparent, offspring).
    pub point: (f64, f64),
    /// What is written beside it (an id).
    pub text: String,
}

/// A parent-offspring scatter plot.
#[derive(Debug, Clone)]
pub struct Scatter {
    /// Title.
    pub title: String,
    /// Axis label of the trait (with its unit).
    pub trait_label: String,
    /// (midparent, offspring) points.
    pub points: Vec<(f64, f64)>,
    /// (intercept, slope) of the regression, when defined.
    pub line: Option<(f64, f64)>,
    /// Legend text of the regression line (or why there is none).
    pub fit_label: String,
    /// Colour of the encoding.
    pub colour: RGBColor,
    /// Points named on the plot (the extremes).
    pub labels: Vec<Label>,
}

impl Scatter {
    /// The labelled points: a black ring, points that coincide on the picture sharing one, and the name
    /// where it overlaps no other name or ring (`labels::place`).
    fn draw_labels<DB: DrawingBackend>(
        &self,
        plot: &DrawingArea<DB, Shift>,
        chart: &ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ) -> Result<(), String> {
        let (bx, by) = plot.get_base_pixel();
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let area = labels::Rect {
            x: xs.start - bx,
            y: ys.start - by,
            w: xs.end - xs.start,
            h: ys.end - ys.start,
        };
        let points: Vec<((i32, i32), String)> = self
            .labels
            .iter()
            .filter(|l| l.point.0.is_finite() && l.point.1.is_finite())
            .map(|l| {
                let (px, py) = chart.backend_coord(&l.point);
                ((px - bx, py - by), l.text.clone())
            })
            .collect();
        let ring = RGBColor(20, 20, 20);
        let style = TextStyle::from((FONT, 14).into_font())
            .color(&ring)
            .pos(Pos::new(HPos::Left, VPos::Top));
        let measure = |t: &str| {
            plot.estimate_text_size(t, &style)
                .map_or((8 * t.len() as i32, 14), |(w, h)| (w as i32, h as i32))
        };
        for p in labels::place(&points, measure, area) {
            plot.draw(&Circle::new(p.ring, labels::RING, ring.stroke_width(2)))
                .map_err(err)?;
            plot.draw(&Text::new(
                p.text,
                (p.text_box.x, p.text_box.y),
                style.clone(),
            ))
            .map_err(err)?;
        }
        Ok(())
    }
}

impl Figure for Scatter {
    fn size(&self) -> (u32, u32) {
        (620, 600 + LEGEND)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let points: Vec<(f64, f64)> = self
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        // One range for both axes, so the 45-degree line is at 45 degrees.
        let (lo, hi) = padded(points.iter().flat_map(|&(x, y)| [x, y])).unwrap_or((0.0, 1.0));
        let span = hi - lo;
        let (_, height) = root.dim_in_pixel();
        let (plot, legend_area) = root.split_vertically(height - LEGEND);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&self.title, (FONT, 20))
            .margin(14)
            .x_label_area_size(46)
            .y_label_area_size(62)
            .build_cartesian_2d(lo..hi, lo..hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(format!("midparent {}", self.trait_label))
            .y_desc(format!("offspring {}", self.trait_label))
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .x_label_formatter(&|v| tick(*v, span))
            .y_label_formatter(&|v| tick(*v, span))
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(err)?;
        if points.is_empty() {
            let note = [(Swatch::Cross(RGBColor(200, 30, 30)), self.fit_label.clone())];
            legend::column(&legend_area, &note, 14 + 62)?;
            let centre = (lo + span * 0.2, lo + span * 0.5);
            chart
                .draw_series(std::iter::once(Text::new(
                    "no complete parent-offspring pairs",
                    centre,
                    (FONT, 18),
                )))
                .map_err(err)?;
            return Ok(());
        }
        let c = self.colour;
        // Fainter points when there are many, so that overlapping ones show as darker.
        let alpha = match points.len() {
            0..=100 => 0.6,
            101..=1000 => 0.4,
            _ => 0.25,
        };
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, c.mix(alpha).filled())),
            )
            .map_err(err)?;
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, lo), (hi, hi)],
                6,
                5,
                grey.stroke_width(2),
            ))
            .map_err(err)?;
        let red = RGBColor(200, 30, 30);
        let fit = self.line.and_then(|(a, b)| clip_line(a, b, lo, hi));
        if let Some((p, q)) = fit {
            chart
                .draw_series(LineSeries::new([p, q], red.stroke_width(3)))
                .map_err(err)?;
        }
        self.draw_labels(&plot, &chart)?;
        let entries = [
            (
                Swatch::Dot(c),
                format!("offspring against midparent, n = {}", points.len()),
            ),
            (Swatch::Dashed(grey), "45° line (h² = 1)".to_string()),
            (
                if fit.is_some() {
                    Swatch::Line(red)
                } else {
                    Swatch::Cross(red)
                },
                self.fit_label.clone(),
            ),
        ];
        // Aligned with the plotting area, which starts after the y label area and the margin.
        legend::column(&legend_area, &entries, 14 + 62)?;
        Ok(())
    }
}
