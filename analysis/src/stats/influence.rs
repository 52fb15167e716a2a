//! How far a regression slope moves without its most influential points: the 1 % (at least one) with the
//! largest |DFBETA| of the slope, the change in the slope when a point is left out,
//! (x_i − x̄) e_i / (S_xx (1 − h_i)) with e_i the residual and h_i = 1/n + (x_i − x̄)² / S_xx the leverage
//! (Belsley, Kuh & Welsch 1980). A slope set by a handful of high-leverage pairs, as the first generation's
//! speed can be, moves far; one the whole cloud carries barely moves.

use super::ols;
use serde::Serialize;

/// The share of the points left out.
pub const LEFT_OUT_SHARE: f64 = 0.01;

/// The slope without the most influential points.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Influence {
    /// Points left out: 1 % of them, rounded up.
    pub left_out: usize,
    /// The slope fitted to the others.
    pub slope_without: f64,
}

/// The slope of y on x without the 1 % of points whose removal alone moves it most; `None` when the line
/// cannot be fitted to all the points or to the rest (too few, or every remaining x the same).
pub fn without_most_influential(x: &[f64], y: &[f64]) -> Option<Influence> {
    let fit = ols::fit(x, y).ok()?;
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|xi| (xi - mx) * (xi - mx)).sum();
    let dfbeta = |i: usize| {
        let dx = x[i] - mx;
        let residual = y[i] - fit.intercept - fit.slope * x[i];
        let leverage = 1.0 / n + dx * dx / sxx;
        // A point with leverage 1 is the only one off the mean: leaving it out leaves no slope at all.
        if leverage >= 1.0 {
            f64::INFINITY
        } else {
            (dx * residual / (sxx * (1.0 - leverage))).abs()
        }
    };
    let mut order: Vec<(f64, usize)> = (0..x.len()).map(|i| (dfbeta(i), i)).collect();
    // Largest first; ties by position, so the points left out do not depend on the sort's stability.
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let left_out = ((LEFT_OUT_SHARE * n).ceil() as usize).max(1);
    let mut keep = vec![true; x.len()];
    for &(_, i) in &order[..left_out.min(order.len())] {
        keep[i] = false;
    }
    let (xs, ys): (Vec<f64>, Vec<f64>) = x
        .iter()
        .zip(y)
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|((&a, &b), _)| (a, b))
        .unzip();
    let rest = ols::fit(&xs, &ys).ok()?;
    Some(Influence {
        left_out,
        slope_without: rest.slope,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_far_point_that_sets_the_slope_is_the_one_left_out() {
        // 199 points on y = 0.2 x with small alternating noise, and one far out at x = 100, y = 100 that
        // drags the slope up.
        let mut x: Vec<f64> = (0..199).map(|i| (i % 10) as f64).collect();
        let mut y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, xi)| 0.2 * xi + if i % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        x.push(100.0);
        y.push(100.0);
        let all = ols::fit(&x, &y).unwrap().slope;
        assert!(all > 0.9, "{all}");
        let i = without_most_influential(&x, &y).unwrap();
        assert_eq!(i.left_out, 2);
        assert!((i.slope_without - 0.2).abs() < 0.01, "{i:?}");
    }

    #[test]
    fn a_slope_the_whole_cloud_carries_barely_moves() {
        let x: Vec<f64> = (0..500).map(|i| (i % 25) as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, xi)| 0.5 * xi + ((i * 7919) % 13) as f64 / 13.0 - 0.5)
            .collect();
        let all = ols::fit(&x, &y).unwrap().slope;
        let i = without_most_influential(&x, &y).unwrap();
        assert_eq!(i.left_out, 5);
        assert!((i.slope_without - all).abs() < 0.01, "{all} {i:?}");
        assert_eq!(
            without_most_influential(&[1.0, 2.0, 3.0], &[1.0, 2.0, 2.0]),
            None
        );
    }
}
