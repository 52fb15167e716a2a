//! Ordinary least squares of one variable on another, with the slope's standard error.

use serde::Serialize;

/// A straight-line fit `y = intercept + slope * x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    /// The slope.
    pub slope: f64,
    /// The intercept.
    pub intercept: f64,
    /// Standard error of the slope under the usual homoscedastic model.
    pub slope_se: f64,
    /// Share of the variance of y the line explains; `None` when y does not vary (nothing to explain).
    pub r_squared: Option<f64>,
    /// Number of points.
    pub n: usize,
}

/// Why a line cannot be fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Degenerate {
    /// Fewer than three points leave no degree of freedom for the standard error.
    TooFewPoints {
        /// Points available.
        n: usize,
    },
    /// Every x is the same, so the slope is not determined.
    ConstantX {
        /// The one x value.
        value: f64,
        /// Points available.
        n: usize,
    },
}

/// The fewest points a fit accepts.
pub const MIN_POINTS: usize = 3;

/// Fits y on x by least squares. `x` and `y` must be the same length and finite.
pub fn fit(x: &[f64], y: &[f64]) -> Result<Fit, Degenerate> {
    debug_assert_eq!(x.len(), y.len());
    let n = x.len().min(y.len());
    if n < MIN_POINTS {
        return Err(Degenerate::TooFewPoints { n });
    }
    let (x, y) = (&x[..n], &y[..n]);
    // Constancy is decided on the values, not on a centred sum of squares that rounding makes tiny but non-zero.
    if is_constant(x) {
        return Err(Degenerate::ConstantX { value: x[0], n });
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        let (dx, dy) = (xi - mx, yi - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let y_constant = is_constant(y);
    let slope = if y_constant { 0.0 } else { sxy / sxx };
    let intercept = if y_constant { y[0] } else { my - slope * mx };
    let sse: f64 = x
        .iter()
        .zip(y)
        .map(|(&xi, &yi)| (yi - intercept - slope * xi).powi(2))
        .sum();
    let slope_se = (sse / (nf - 2.0) / sxx).sqrt();
    let r_squared = (!y_constant).then(|| (1.0 - sse / syy).clamp(0.0, 1.0));
    Ok(Fit {
        slope,
        intercept,
        slope_se,
        r_squared,
        n,
    })
}

fn is_constant(v: &[f64]) -> bool {
    v.iter().all(|&a| a == v[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tiny_fit_by_hand() {
        // x = 1, 2, 3, 4 and y = 2, 3, 5, 6: means 2.5 and 4; dx = -1.5, -0.5, 0.5, 1.5; dy = -2, -1, 1, 2.
        // Sxx = 2.25 + 0.25 + 0.25 + 2.25 = 5; Sxy = 3 + 0.5 + 0.5 + 3 = 7; Syy = 4 + 1 + 1 + 4 = 10.
        // slope = 7 / 5 = 1.4; intercept = 4 - 1.4 * 2.5 = 0.5; fitted 1.9, 3.3, 4.7, 6.1;
        // residuals 0.1, -0.3, 0.3, -0.1, SSE = 0.01 + 0.09 + 0.09 + 0.01 = 0.2;
        // SE = sqrt(0.2 / 2 / 5) = sqrt(0.02); R^2 = 1 - 0.2 / 10 = 0.98.
        let f = fit(&[1.0, 2.0, 3.0, 4.0], &[2.0, 3.0, 5.0, 6.0]).unwrap();
        assert!((f.slope - 1.4).abs() < 1e-12);
        assert!((f.intercept - 0.5).abs() < 1e-12);
        assert!((f.slope_se - 0.02f64.sqrt()).abs() < 1e-12);
        assert!((f.r_squared.unwrap() - 0.98).abs() < 1e-12);
        assert_eq!(f.n, 4);
    }

    #[test]
    fn constant_x_is_degenerate_even_when_rounding_would_hide_it() {
        // 0.1 * 3 / 3 is not 0.1 in binary: a centred sum of squares would be tiny but not zero.
        let e = fit(&[0.1, 0.1, 0.1], &[1.0, 2.0, 3.0]).unwrap_err();
        assert_eq!(e, Degenerate::ConstantX { value: 0.1, n: 3 });
        assert_eq!(
            fit(&[1.0, 2.0], &[1.0, 2.0]).unwrap_err(),
            Degenerate::TooFewPoints { n: 2 }
        );
    }

    #[test]
    fn constant_y_gives_a_flat_line_without_r_squared() {
        let f = fit(&[1.0, 2.0, 3.0], &[0.3, 0.3, 0.3]).unwrap();
        assert_eq!(
            (f.slope, f.intercept, f.slope_se, f.r_squared),
            (0.0, 0.3, 0.0, None)
        );
    }

    #[test]
    fn a_perfect_line_has_no_error() {
        let x: Vec<f64> = (0..10).map(f64::from).collect();
        let y: Vec<f64> = x.iter().map(|v| 2.0 * v - 1.0).collect();
        let f = fit(&x, &y).unwrap();
        assert!((f.slope - 2.0).abs() < 1e-12 && f.slope_se < 1e-12);
        assert_eq!(f.r_squared, Some(1.0));
    }
}
