//! Percentile bootstrap confidence interval of a least-squares slope, resampling (x, y) pairs.

use super::seed::StatsRng;
use super::summary::quantile_sorted;
use rand::Rng;
use serde::Serialize;

/// How to bootstrap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BootstrapConfig {
    /// Resamples drawn.
    pub replicates: usize,
    /// Coverage of the interval, e.g. 0.95.
    pub level: f64,
    /// Base seed; each estimate derives its own stream from it and its names.
    pub seed: u64,
}

impl Default for BootstrapConfig {
    fn default() -> Self {
        BootstrapConfig {
            replicates: 1000,
            level: 0.95,
            seed: super::seed::DEFAULT_SEED,
        }
    }
}

/// A confidence interval from resampling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
    /// Resamples that gave a slope.
    pub used: usize,
    /// Resamples left out because every x drawn was the same.
    pub degenerate: usize,
}

/// Why no interval could be computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum NoInterval {
    /// No resamples were asked for.
    NoReplicates,
    /// Too many resamples drew one x value only (few distinct parents): the interval would be biased.
    MostlyDegenerate {
        /// Resamples that gave a slope.
        used: usize,
        /// Resamples drawn.
        drawn: usize,
    },
    /// More resamples than one tail of the interval holds had a parent-offspring covariance of a trait
    /// at or below zero, where a genetic correlation is undefined (and, near it, unbounded): the interval's
    /// ends would depend on which side those resamples fell.
    CovarianceNotPositive {
        /// Resamples that gave a correlation.
        used: usize,
        /// Resamples drawn.
        drawn: usize,
    },
}

impl std::fmt::Display for NoInterval {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NoInterval::NoReplicates => write!(f, "no bootstrap resamples were asked for"),
            NoInterval::MostlyDegenerate { used, drawn } => write!(
                f,
                "only {used} of {drawn} bootstrap resamples had varying midparent values"
            ),
            NoInterval::CovarianceNotPositive { used, drawn } => write!(
                f,
                "{} of {drawn} bootstrap resamples had a parent-offspring covariance ≤ 0, more than a tail \
                 of the interval",
                drawn - used
            ),
        }
    }
}

/// The percentile interval of the slope of y on x over `config.replicates` resamples of the pairs.
///
/// The pairs must not all share one x (the caller has fitted the line already).
pub fn slope_interval(
    x: &[f64],
    y: &[f64],
    config: &BootstrapConfig,
    rng: &mut StatsRng,
) -> Result<Interval, NoInterval> {
    let n = x.len().min(y.len());
    if config.replicates == 0 || n == 0 {
        return Err(NoInterval::NoReplicates);
    }
    // Centring first keeps the one-pass sums below free of cancellation; it does not change a slope.
    let mx = x[..n].iter().sum::<f64>() / n as f64;
    let my = y[..n].iter().sum::<f64>() / n as f64;
    let cx: Vec<f64> = x[..n].iter().map(|v| v - mx).collect();
    let cy: Vec<f64> = y[..n].iter().map(|v| v - my).collect();
    let nf = n as f64;
    let mut slopes = Vec::with_capacity(config.replicates);
    let mut degenerate = 0;
    for _ in 0..config.replicates {
        let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
        let first = index(rng, n);
        let mut varies = false;
        for k in 0..n {
            let i = if k == 0 { first } else { index(rng, n) };
            varies |= x[i] != x[first];
            let (a, b) = (cx[i], cy[i]);
            sx += a;
            sy += b;
            sxx += a * a;
            sxy += a * b;
        }
        let denominator = nf * sxx - sx * sx;
        if !varies || denominator <= 0.0 {
            degenerate += 1;
            continue;
        }
        slopes.push((nf * sxy - sx * sy) / denominator);
    }
    if slopes.len() * 2 < config.replicates {
        return Err(NoInterval::MostlyDegenerate {
            used: slopes.len(),
            drawn: config.replicates,
        });
    }
    Ok(percentile(slopes, degenerate, config.level))
}

/// The share of resamples in each tail of an interval of coverage `level`.
pub(crate) fn tail(level: f64) -> f64 {
    (1.0 - level.clamp(0.0, 1.0)) / 2.0
}

/// The percentile interval of the estimates of the resamples that gave one (`estimates`, not empty), with
/// the number that did not.
pub(crate) fn percentile(mut estimates: Vec<f64>, degenerate: usize, level: f64) -> Interval {
    estimates.sort_by(f64::total_cmp);
    let (Some(lower), Some(upper)) = (
        quantile_sorted(&estimates, tail(level)),
        quantile_sorted(&estimates, 1.0 - tail(level)),
    ) else {
        unreachable!("callers keep at least one resample");
    };
    Interval {
        lower,
        upper,
        used: estimates.len(),
        degenerate,
    }
}

/// A uniform index below `n` by multiply-shift: its bias, below n / 2^64, is far under anything a bootstrap
/// can see, and it avoids the rejection loop of an exact draw in the innermost loop.
pub(crate) fn index(rng: &mut StatsRng, n: usize) -> usize {
    ((u128::from(rng.next_u64()) * n as u128) >> 64) as usize
}

#[cfg(test)]
mod tests {
    use super::super::seed::stream;
    use super::*;

    fn line_with_noise(n: usize) -> (Vec<f64>, Vec<f64>) {
        let x: Vec<f64> = (0..n).map(|i| i as f64 / n as f64).collect();
        // A deterministic zig-zag as noise, so the data are fixed.
        let y: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| 0.5 * v + if i % 2 == 0 { 0.05 } else { -0.05 })
            .collect();
        (x, y)
    }

    #[test]
    fn the_same_stream_gives_the_same_interval_and_another_differs() {
        let (x, y) = line_with_noise(50);
        let c = BootstrapConfig::default();
        let a = slope_interval(&x, &y, &c, &mut stream(1, &["t"])).unwrap();
        let b = slope_interval(&x, &y, &c, &mut stream(1, &["t"])).unwrap();
        let other = slope_interval(&x, &y, &c, &mut stream(2, &["t"])).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, other);
        assert!(a.lower < 0.5 && 0.5 < a.upper, "{a:?}");
        assert_eq!((a.used, a.degenerate), (1000, 0));
    }

    #[test]
    fn resamples_with_one_x_value_are_left_out_and_counted() {
        // With x = 0, 0, 1 a resample is constant with probability (2/3)^3 + (1/3)^3 = 1/3, so about two
        // thirds are usable; a single pair gives constant resamples only.
        let c = BootstrapConfig {
            replicates: 200,
            ..BootstrapConfig::default()
        };
        let ok = slope_interval(&[0.0, 0.0, 1.0], &[0.0, 1.0, 2.0], &c, &mut stream(3, &[]));
        let ok = ok.unwrap();
        assert_eq!(ok.used + ok.degenerate, 200);
        assert!((40..95).contains(&ok.degenerate), "{ok:?}");
        let one = slope_interval(&[1.0], &[2.0], &c, &mut stream(3, &[]));
        assert_eq!(
            one,
            Err(NoInterval::MostlyDegenerate {
                used: 0,
                drawn: 200
            })
        );
        let none = BootstrapConfig { replicates: 0, ..c };
        assert_eq!(
            slope_interval(&[0.0, 1.0], &[0.0, 1.0], &none, &mut stream(3, &[])),
            Err(NoInterval::NoReplicates)
        );
    }
}
