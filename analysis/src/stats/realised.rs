//! Realised heritability: the slope of the cumulative response to selection on the cumulative selection
//! differential over the generations of a selection experiment (Falconer & Mackay 1996, ch. 11), with a
//! bootstrap interval that resamples generations.
//!
//! The point estimate is the least-squares line through the origin of cumulative response on cumulative
//! selection differential, unweighted: the line is forced through the origin because both sums are zero
//! before the first selected generation by construction, and unweighted because that is the estimator the
//! literature reports as "realised heritability", so our numbers compare with it.
//!
//! Its interval cannot come from the ordinary least-squares standard error: the points are running sums, so
//! their errors accumulate (drift) and are strongly autocorrelated, and that error would be far too narrow.
//! The interval resamples instead the units whose errors are close to independent, each generation's pair
//! (S, R), within each run, rebuilds the cumulative sums in the drawn order and fits the line again. This
//! treats the generations' errors as exchangeable, which is right for the drift part of the error (a random
//! walk of independent steps) and conservative for the sampling error of generation means, which makes
//! successive responses negatively correlated (resampling breaks that and widens the interval a little).
//!
//! Beside it is the per-generation slope through the origin, sum S R / sum S², with its least-squares
//! standard error: the generalised least-squares estimator when drift dominates (the cumulative points'
//! covariance is then min(i, j) σ², and differencing whitens it, which is Hill's (1972) weighting in its
//! simplest case).

use super::bootstrap::{self, BootstrapConfig, Interval, NoInterval};
use super::seed::StatsRng;
use serde::Serialize;
use std::fmt;

/// One generation of selection: its selection differential and the response in its offspring.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Step {
    /// S: mean of the selected parents (once per child) minus the mean of their generation.
    pub selection_differential: f64,
    /// R: mean of the offspring generation minus the mean of the parents' generation.
    pub response: f64,
}

/// The fewest generations of selection (points of the regression) an estimate takes: with fewer, resampling
/// generations says nothing about the spread.
pub const MIN_GENERATIONS: usize = 3;

/// A realised heritability.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Realised {
    /// The slope through the origin of cumulative R on cumulative S.
    pub h2: f64,
    /// Its bootstrap interval (generations resampled within each run), or why there is none.
    pub ci: Result<Interval, NoInterval>,
    /// The slope through the origin of each generation's R on its S.
    pub per_generation: f64,
    /// The least-squares standard error of `per_generation` (points minus one degrees of freedom).
    pub per_generation_se: f64,
    /// Generations of selection used (over every run pooled).
    pub generations: usize,
}

/// Why a realised heritability is not estimable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum NotEstimable {
    /// Too few generations of selection with a response.
    TooFewGenerations {
        /// Generations available.
        n: usize,
        /// Generations needed.
        needed: usize,
    },
    /// Every selection differential is zero: nothing was selected on, so no response can be attributed to it.
    NoSelectionDifferential {
        /// Generations available.
        n: usize,
    },
}

impl fmt::Display for NotEstimable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NotEstimable::TooFewGenerations { n, needed } => write!(
                f,
                "{n} generations of selection with a response, at least {needed} needed"
            ),
            NotEstimable::NoSelectionDifferential { n } => {
                write!(f, "the selection differential is zero in all {n} generations")
            }
        }
    }
}

/// A realised heritability or why there is none; never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Outcome {
    /// Estimated.
    Estimated(Realised),
    /// Not estimable, with the reason.
    NotEstimable(NotEstimable),
}

impl Outcome {
    /// The estimate, when there is one.
    pub fn estimate(&self) -> Option<&Realised> {
        match self {
            Outcome::Estimated(r) => Some(r),
            Outcome::NotEstimable(_) => None,
        }
    }
}

/// The cross-product and square sums of the cumulative points of each run, in the order given by `order`.
fn cumulative_sums<'a>(
    runs: impl Iterator<Item = &'a [Step]>,
    mut order: impl FnMut(usize, usize) -> usize,
) -> (f64, f64) {
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for steps in runs {
        let (mut cs, mut cr) = (0.0, 0.0);
        for k in 0..steps.len() {
            let s = steps[order(k, steps.len())];
            cs += s.selection_differential;
            cr += s.response;
            sxy += cs * cr;
            sxx += cs * cs;
        }
    }
    (sxy, sxx)
}

/// The realised heritability of the runs given (one run, or the runs of an encoding pooled: one line through
/// the origin fitted to every run's cumulative points), with a bootstrap interval when `bootstrap` is given.
pub fn estimate(
    runs: &[Vec<Step>],
    bootstrap: Option<(&BootstrapConfig, &mut StatsRng)>,
) -> Outcome {
    let steps = || runs.iter().flatten();
    let n = steps().count();
    if n < MIN_GENERATIONS {
        return Outcome::NotEstimable(NotEstimable::TooFewGenerations {
            n,
            needed: MIN_GENERATIONS,
        });
    }
    // Decided on the values: a sum of squares of non-zero differentials is positive however small they are.
    if steps().all(|s| s.selection_differential == 0.0) {
        return Outcome::NotEstimable(NotEstimable::NoSelectionDifferential { n });
    }
    let (sxy, sxx) = cumulative_sums(runs.iter().map(Vec::as_slice), |k, _| k);
    let h2 = sxy / sxx;
    let s2: f64 = steps().map(|s| s.selection_differential.powi(2)).sum();
    let per_generation = steps()
        .map(|s| s.selection_differential * s.response)
        .sum::<f64>()
        / s2;
    let sse: f64 = steps()
        .map(|s| (s.response - per_generation * s.selection_differential).powi(2))
        .sum();
    let per_generation_se = (sse / (n - 1) as f64 / s2).sqrt();
    let ci = match bootstrap {
        Some((config, rng)) => interval(runs, config, rng),
        None => Err(NoInterval::NoReplicates),
    };
    Outcome::Estimated(Realised {
        h2,
        ci,
        per_generation,
        per_generation_se,
        generations: n,
    })
}

/// The percentile interval of the cumulative slope over resamples of each run's generations.
fn interval(
    runs: &[Vec<Step>],
    config: &BootstrapConfig,
    rng: &mut StatsRng,
) -> Result<Interval, NoInterval> {
    if config.replicates == 0 {
        return Err(NoInterval::NoReplicates);
    }
    let mut slopes = Vec::with_capacity(config.replicates);
    let mut degenerate = 0;
    for _ in 0..config.replicates {
        let (sxy, sxx) = cumulative_sums(runs.iter().map(Vec::as_slice), |_, n| {
            bootstrap::index(rng, n)
        });
        if sxx > 0.0 {
            slopes.push(sxy / sxx);
        } else {
            degenerate += 1;
        }
    }
    if slopes.len() * 2 < config.replicates {
        return Err(NoInterval::NoSelection {
            used: slopes.len(),
            drawn: config.replicates,
        });
    }
    Ok(bootstrap::percentile(slopes, degenerate, config.level))
}

#[cfg(test)]
mod tests {
    use super::super::seed::stream;
    use super::*;

    fn steps(v: &[(f64, f64)]) -> Vec<Step> {
        v.iter()
            .map(|&(selection_differential, response)| Step {
                selection_differential,
                response,
            })
            .collect()
    }

    #[test]
    fn both_slopes_by_hand() {
        // S = 1, 2, 1 and R = 0.5, 0.8, 0.6: cumulative S = 1, 3, 4 and R = 0.5, 1.3, 1.9;
        // sum CS CR = 0.5 + 3.9 + 7.6 = 12, sum CS² = 1 + 9 + 16 = 26, so h² = 12 / 26.
        // Per generation: sum S R = 0.5 + 1.6 + 0.6 = 2.7 over sum S² = 6: 0.45; residuals 0.05, -0.1, 0.15,
        // SSE = 0.035, SE = sqrt(0.035 / 2 / 6).
        let run = steps(&[(1.0, 0.5), (2.0, 0.8), (1.0, 0.6)]);
        let Outcome::Estimated(r) = estimate(std::slice::from_ref(&run), None) else {
            panic!()
        };
        assert!((r.h2 - 12.0 / 26.0).abs() < 1e-12, "{r:?}");
        assert!((r.per_generation - 0.45).abs() < 1e-12, "{r:?}");
        assert!((r.per_generation_se - (0.035f64 / 12.0).sqrt()).abs() < 1e-12);
        assert_eq!(r.generations, 3);
        assert_eq!(r.ci, Err(NoInterval::NoReplicates));
        // Pooling a second run adds its cumulative points to the same sums, its sums restarting at zero:
        // S = 2, 2 and R = 1, 1 give points (2, 1), (4, 2): 2 + 8 = 10 and 4 + 16 = 20.
        let other = steps(&[(2.0, 1.0), (2.0, 1.0)]);
        let Outcome::Estimated(p) = estimate(&[run, other], None) else {
            panic!()
        };
        assert!((p.h2 - 22.0 / 46.0).abs() < 1e-12, "{p:?}");
        assert_eq!(p.generations, 5);
    }

    #[test]
    fn too_few_generations_or_no_selection_is_not_estimable() {
        let two = steps(&[(1.0, 0.5), (1.0, 0.5)]);
        assert_eq!(
            estimate(&[two], None),
            Outcome::NotEstimable(NotEstimable::TooFewGenerations { n: 2, needed: 3 })
        );
        let flat = steps(&[(0.0, 0.1), (0.0, -0.2), (0.0, 0.05)]);
        let none = estimate(&[flat], None);
        assert_eq!(
            none,
            Outcome::NotEstimable(NotEstimable::NoSelectionDifferential { n: 3 })
        );
        let Outcome::NotEstimable(why) = none else {
            panic!()
        };
        assert_eq!(
            why.to_string(),
            "the selection differential is zero in all 3 generations"
        );
        assert_eq!(estimate(&[], None).estimate(), None);
    }

    #[test]
    fn the_interval_is_reproducible_and_holds_the_estimate() {
        let run = steps(&[
            (1.0, 0.4),
            (0.8, 0.5),
            (1.2, 0.3),
            (0.9, 0.6),
            (1.1, 0.35),
            (1.0, 0.5),
        ]);
        let config = BootstrapConfig::default();
        let runs = [run];
        let a = estimate(&runs, Some((&config, &mut stream(5, &["r"]))));
        let b = estimate(&runs, Some((&config, &mut stream(5, &["r"]))));
        assert_eq!(a, b);
        let r = a.estimate().unwrap();
        let ci = r.ci.unwrap();
        assert!(ci.lower < r.h2 && r.h2 < ci.upper, "{r:?}");
        assert_eq!((ci.used, ci.degenerate), (1000, 0));
        // One non-zero differential among zeros: most resamples miss it and have no slope.
        let rare = steps(&[(0.0, 0.1), (0.0, 0.1), (0.0, 0.1), (0.0, 0.1), (1.0, 0.5)]);
        let r = estimate(&[rare], Some((&config, &mut stream(5, &["r"]))));
        let ci = r.estimate().unwrap().ci;
        // A resample misses it with probability (4/5)^5 = 0.33, so about two thirds have a slope.
        let ci = ci.unwrap();
        assert!((250..420).contains(&ci.degenerate), "{ci:?}");
    }
}
