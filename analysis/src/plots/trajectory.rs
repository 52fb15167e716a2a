//! Paths on the ground: the core's x-y position over a simulation, one line per robot, on equal axes so that
//! distances read the same in both directions.

use super::axis::{padded, tick};
use super::legend::{self, Swatch};
use super::{FONT, Figure, err};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One robot's path.
#[derive(Debug, Clone)]
pub struct TrajectoryLine {
    /// Legend text.
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// (x, y) in metres, from the start to the end.
    pub points: Vec<(f64, f64)>,
}

/// Several robots' paths on one chart, each starting at a circle and ending at a cross.
#[derive(Debug, Clone)]
pub struct TrajectoryFigure {
    /// Title.
    pub title: String,
    /// The paths.
    pub lines: Vec<TrajectoryLine>,
}

/// Ten colours that stay apart from each other (matplotlib's tab10).
pub const TEN: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

impl TrajectoryFigure {
    fn legend_height(&self) -> u32 {
        (self.lines.len() as u32 + 1) * legend::ROW + 10
    }
}

impl Figure for TrajectoryFigure {
    fn size(&self) -> (u32, u32) {
        (760, 720 + self.legend_height())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
        let all: Vec<(f64, f64)> = self
            .lines
            .iter()
            .flat_map(|l| l.points.iter().filter(finite).copied())
            .collect();
        let (x0, x1) = padded(all.iter().map(|p| p.0)).unwrap_or((-0.5, 0.5));
        let (y0, y1) = padded(all.iter().map(|p| p.1)).unwrap_or((-0.5, 0.5));
        let (_, height) = root.dim_in_pixel();
        let (plot, legend_area) = root.split_vertically(height - self.legend_height());
        let plot = plot.titled(&self.title, (FONT, 20)).map_err(err)?;
        let (margin, x_area, y_area) = (14u32, 46u32, 62u32);
        let (w, h) = plot.dim_in_pixel();
        let pixels = [
            f64::from(w.saturating_sub(2 * margin + y_area).max(1)),
            f64::from(h.saturating_sub(2 * margin + x_area).max(1)),
        ];
        // Equal scales: the axis with fewer metres per pixel grows about its centre to match the other.
        let per_pixel = ((x1 - x0) / pixels[0]).max((y1 - y0) / pixels[1]);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (hx, hy) = (per_pixel * pixels[0] / 2.0, per_pixel * pixels[1] / 2.0);
        let (x0, x1, y0, y1) = (cx - hx, cx + hx, cy - hy, cy + hy);
        let span = 2.0 * hx.max(hy);
        let mut chart = ChartBuilder::on(&plot)
            .margin(margin)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("x (m)")
            .y_desc("y (m)")
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 15))
            .x_label_formatter(&|v| tick(*v, span))
            .y_label_formatter(&|v| tick(*v, span))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        if all.is_empty() {
            chart
                .draw_series(std::iter::once(Text::new(
                    "no trajectories",
                    (cx - span * 0.15, cy),
                    (FONT, 18),
                )))
                .map_err(err)?;
        }
        for l in &self.lines {
            let points: Vec<(f64, f64)> = l.points.iter().filter(finite).copied().collect();
            chart
                .draw_series(LineSeries::new(points.clone(), l.colour.stroke_width(2)))
                .map_err(err)?;
            if let (Some(&a), Some(&b)) = (points.first(), points.last()) {
                chart
                    .draw_series([Circle::new(a, 5, l.colour.stroke_width(2))])
                    .map_err(err)?;
                chart
                    .draw_series([Cross::new(b, 6, l.colour.stroke_width(2))])
                    .map_err(err)?;
            }
        }
        let mut entries: Vec<(Swatch, String)> = self
            .lines
            .iter()
            .map(|l| (Swatch::Line(l.colour), l.label.clone()))
            .collect();
        entries.push((
            Swatch::Cross(RGBColor(90, 90, 90)),
            "each path starts at a circle and ends at a cross".to_string(),
        ));
        legend::column(&legend_area, &entries, 14 + 62)?;
        Ok(())
    }
}
