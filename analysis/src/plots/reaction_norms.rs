//! Reaction norms: each genotype's trait across the environments of a list, one line per robot, one panel
//! per encoding; lines that cross are robots the environments rank differently.

use super::axis::{padded, tick};
use super::{FONT, Figure, err};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One encoding's robots.
#[derive(Debug, Clone)]
pub struct NormPanel {
    /// Title.
    pub title: String,
    /// Each robot's value in each environment, in the figure's environment order.
    pub lines: Vec<Vec<f64>>,
    /// Colour.
    pub colour: RGBColor,
}

/// Reaction norms, panels side by side on a shared y axis.
#[derive(Debug, Clone)]
pub struct ReactionNorms {
    /// The environments, in order along x.
    pub environments: Vec<String>,
    /// y-axis label.
    pub y_label: String,
    /// The panels.
    pub panels: Vec<NormPanel>,
}

impl ReactionNorms {
    /// The median of each environment's values in a panel (the bold line).
    fn medians(panel: &NormPanel, environments: usize) -> Vec<f64> {
        (0..environments)
            .map(|k| {
                let mut v: Vec<f64> = panel
                    .lines
                    .iter()
                    .filter_map(|l| l.get(k).copied())
                    .collect();
                v.sort_by(f64::total_cmp);
                match v.len() {
                    0 => f64::NAN,
                    n if n % 2 == 1 => v[n / 2],
                    n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
                }
            })
            .collect()
    }
}

impl Figure for ReactionNorms {
    fn size(&self) -> (u32, u32) {
        (
            (160 + 150 * self.environments.len() as u32) * self.panels.len().max(1) as u32,
            420,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let k = self.environments.len();
        let (y0, y1) = padded(
            self.panels
                .iter()
                .flat_map(|p| p.lines.iter().flatten().copied())
                .filter(|v| v.is_finite()),
        )
        .unwrap_or((0.0, 1.0));
        let x1 = k.saturating_sub(1).max(1) as f64;
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (panel, area) in self.panels.iter().zip(&areas) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 17))
                .margin(14)
                .x_label_area_size(36)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.15..x1 + 0.15, y0..y1)
                .map_err(err)?;
            let span = y1 - y0;
            let names = &self.environments;
            chart
                .configure_mesh()
                .y_desc(&self.y_label)
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .x_labels(k.max(2))
                .x_label_formatter(&|v| {
                    let i = v.round();
                    if (v - i).abs() < 1e-6 && i >= 0.0 {
                        names.get(i as usize).cloned().unwrap_or_default()
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|v| tick(*v, span))
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(err)?;
            let thin = panel.colour.mix(0.25).stroke_width(1);
            for line in &panel.lines {
                chart
                    .draw_series(LineSeries::new(
                        line.iter().enumerate().map(|(x, &y)| (x as f64, y)),
                        thin,
                    ))
                    .map_err(err)?;
            }
            let medians = Self::medians(panel, k);
            chart
                .draw_series(LineSeries::new(
                    medians
                        .iter()
                        .enumerate()
                        .filter(|(_, y)| y.is_finite())
                        .map(|(x, &y)| (x as f64, y)),
                    BLACK.stroke_width(3),
                ))
                .map_err(err)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_median_line_is_each_environments_median() {
        let p = NormPanel {
            title: "t".into(),
            lines: vec![
                vec![1.0, 5.0],
                vec![2.0, 4.0],
                vec![3.0, 0.0],
                vec![4.0, 1.0],
            ],
            colour: BLACK,
        };
        assert_eq!(ReactionNorms::medians(&p, 2), [2.5, 2.5]);
    }
}
