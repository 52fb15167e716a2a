//! Offspring against midparent values, with the regression line and the 45-degree line (h^2 = 1).

use super::axis::{clip_line, padded, tick};
use super::{FONT, Figure, err};
use plotters::coord::Shift;
use plotters::prelude::*;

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
}

impl Figure for Scatter {
    fn size(&self) -> (u32, u32) {
        (620, 600)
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
        let mut chart = ChartBuilder::on(root)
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
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, 3, c.mix(0.35).filled())),
            )
            .map_err(err)?
            .label(format!("offspring, n = {}", points.len()))
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.mix(0.6).filled()));
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, lo), (hi, hi)],
                6,
                5,
                grey.stroke_width(2),
            ))
            .map_err(err)?
            .label("45° line (h² = 1)")
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], grey.stroke_width(2)));
        let red = RGBColor(200, 30, 30);
        match self.line.and_then(|(a, b)| clip_line(a, b, lo, hi)) {
            Some((p, q)) => {
                chart
                    .draw_series(LineSeries::new([p, q], red.stroke_width(3)))
                    .map_err(err)?
                    .label(&self.fit_label)
                    .legend(move |(x, y)| {
                        PathElement::new([(x, y), (x + 20, y)], red.stroke_width(3))
                    });
            }
            None => {
                // The reason still belongs in the legend: an invisible series carries it.
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(err)?
                    .label(&self.fit_label)
                    .legend(move |(x, y)| Cross::new((x + 10, y), 4, red.stroke_width(2)));
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()
            .map_err(err)?;
        Ok(())
    }
}
