//! Distributions as histograms, one panel per encoding on shared bins.

use super::axis::{padded, tick};
use super::{FONT, Figure, err};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One histogram panel.
#[derive(Debug, Clone)]
pub struct HistogramPanel {
    /// Title.
    pub title: String,
    /// The values.
    pub values: Vec<f64>,
    /// Colour.
    pub colour: RGBColor,
}

/// Histograms stacked vertically with shared bins and x axis.
#[derive(Debug, Clone)]
pub struct Histogram {
    /// x-axis label.
    pub x_label: String,
    /// The panels.
    pub panels: Vec<HistogramPanel>,
}

impl Histogram {
    /// Shared bin edges: about sqrt(n) bins (between 5 and 30) over the range of every panel's values.
    pub fn edges(&self) -> Vec<f64> {
        let all: Vec<f64> = self
            .panels
            .iter()
            .flat_map(|p| p.values.iter().copied())
            .filter(|v| v.is_finite())
            .collect();
        let Some((lo, hi)) = all.iter().fold(None, |acc: Option<(f64, f64)>, &v| {
            Some(acc.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
        }) else {
            return vec![0.0, 1.0];
        };
        if hi == lo {
            return vec![lo - 0.5, lo + 0.5];
        }
        let largest = self
            .panels
            .iter()
            .map(|p| p.values.len())
            .max()
            .unwrap_or(1);
        let bins = ((largest as f64).sqrt().ceil() as usize).clamp(5, 30);
        (0..=bins)
            .map(|k| lo + (hi - lo) * k as f64 / bins as f64)
            .collect()
    }
}

/// Counts of `values` in the bins; the last bin includes its upper edge.
pub fn counts(values: &[f64], edges: &[f64]) -> Vec<usize> {
    let bins = edges.len().saturating_sub(1);
    let mut c = vec![0; bins];
    if bins == 0 {
        return c;
    }
    let (lo, hi) = (edges[0], edges[bins]);
    for &v in values.iter().filter(|v| v.is_finite()) {
        if v < lo || v > hi {
            continue;
        }
        let k = edges[1..].partition_point(|&e| e <= v).min(bins - 1);
        c[k] += 1;
    }
    c
}

impl Figure for Histogram {
    fn size(&self) -> (u32, u32) {
        (820, 300 * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let edges = self.edges();
        let (x0, x1) = padded([edges[0], edges[edges.len() - 1]]).unwrap_or((0.0, 1.0));
        let all_counts: Vec<Vec<usize>> = self
            .panels
            .iter()
            .map(|p| counts(&p.values, &edges))
            .collect();
        let top = all_counts
            .iter()
            .flatten()
            .copied()
            .max()
            .unwrap_or(0)
            .max(1);
        let areas = root.split_evenly((self.panels.len().max(1), 1));
        for ((panel, c), area) in self.panels.iter().zip(&all_counts).zip(&areas) {
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.title, (FONT, 17))
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(56)
                .build_cartesian_2d(x0..x1, 0.0..(top as f64 * 1.1))
                .map_err(err)?;
            let span = x1 - x0;
            chart
                .configure_mesh()
                .x_desc(&self.x_label)
                .y_desc("individuals")
                .label_style((FONT, 13))
                .axis_desc_style((FONT, 14))
                .x_label_formatter(&|v| tick(*v, span))
                .y_label_formatter(&|v| {
                    if (v - v.round()).abs() < 1e-9 {
                        format!("{v:.0}")
                    } else {
                        String::new()
                    }
                })
                .light_line_style(TRANSPARENT)
                .draw()
                .map_err(err)?;
            let colour = panel.colour;
            chart
                .draw_series(
                    c.iter()
                        .enumerate()
                        .filter(|(_, n)| **n > 0)
                        .map(|(k, &n)| {
                            Rectangle::new(
                                [(edges[k], 0.0), (edges[k + 1], n as f64)],
                                colour.mix(0.7).filled(),
                            )
                        }),
                )
                .map_err(err)?;
            chart
                .draw_series(
                    c.iter()
                        .enumerate()
                        .filter(|(_, n)| **n > 0)
                        .map(|(k, &n)| {
                            Rectangle::new(
                                [(edges[k], 0.0), (edges[k + 1], n as f64)],
                                colour.stroke_width(1),
                            )
                        }),
                )
                .map_err(err)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_put_the_maximum_in_the_last_bin() {
        assert_eq!(
            counts(&[0.0, 0.5, 1.0, 2.0, 9.0, f64::NAN], &[0.0, 1.0, 2.0]),
            vec![2, 2]
        );
        let h = Histogram {
            x_label: String::new(),
            panels: vec![HistogramPanel {
                title: String::new(),
                values: vec![3.0; 4],
                colour: BLACK,
            }],
        };
        assert_eq!(h.edges(), vec![2.5, 3.5]);
    }
}
