//! Means, quantiles and the median with its inter-quartile band.

use serde::Serialize;

/// The arithmetic mean, or `None` for no values.
pub fn mean(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        None
    } else {
        Some(values.iter().sum::<f64>() / values.len() as f64)
    }
}

/// The `p`-quantile of sorted values, interpolating linearly between order statistics
/// (Hyndman and Fan's type 7, numpy's and R's default), or `None` for no values.
pub fn quantile_sorted(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * p.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    let (a, b) = (sorted[lo], sorted[hi]);
    // Equal neighbours give the value itself, never a rounding neighbour of it.
    if a == b {
        return Some(a);
    }
    Some(a + (h - lo as f64) * (b - a))
}

/// Sorts finite values ascending; non-finite values are dropped because no statistic here can use them.
pub fn sorted_finite(values: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    v
}

/// The median of values, or `None` for no finite values.
pub fn median(values: &[f64]) -> Option<f64> {
    quantile_sorted(&sorted_finite(values), 0.5)
}

/// The median with the first and third quartiles of a set of values (e.g. one value per run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Band {
    /// The median.
    pub median: f64,
    /// First quartile.
    pub q1: f64,
    /// Third quartile.
    pub q3: f64,
    /// How many values it summarises.
    pub n: usize,
}

impl Band {
    /// The band of finite values, or `None` when there is none.
    pub fn of(values: &[f64]) -> Option<Band> {
        let s = sorted_finite(values);
        Some(Band {
            median: quantile_sorted(&s, 0.5)?,
            q1: quantile_sorted(&s, 0.25)?,
            q3: quantile_sorted(&s, 0.75)?,
            n: s.len(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_hand() {
        // Sorted 1, 2, 4, 8: the median is at h = 3 * 0.5 = 1.5, so 2 + 0.5 * (4 - 2) = 3;
        // q1 at h = 0.75: 1 + 0.75 * (2 - 1) = 1.75; q3 at h = 2.25: 4 + 0.25 * (8 - 4) = 5.
        let b = Band::of(&[8.0, 1.0, 4.0, 2.0]).unwrap();
        assert_eq!((b.median, b.q1, b.q3, b.n), (3.0, 1.75, 5.0, 4));
        assert_eq!(median(&[5.0, f64::NAN, 1.0, 3.0]), Some(3.0));
        assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
    }

    #[test]
    fn empty_input_is_none_not_nan() {
        assert_eq!(mean(&[]), None);
        assert_eq!(median(&[f64::NAN]), None);
        assert!(Band::of(&[]).is_none());
        let one = Band::of(&[0.1]).unwrap();
        assert_eq!((one.median, one.q1, one.q3), (0.1, 0.1, 0.1));
    }
}
