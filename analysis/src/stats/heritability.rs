//! Narrow-sense heritability estimated as the slope of offspring on midparent values.

use super::bootstrap::{self, BootstrapConfig, Interval, NoInterval};
use super::influence::{self, Influence};
use super::ols::{self, Degenerate, Fit};
use super::seed::StatsRng;
use serde::Serialize;
use std::fmt;

/// One offspring with the mean of its parents' values of a trait.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pair {
    /// Mean of the two parents' values.
    pub midparent: f64,
    /// The offspring's value.
    pub offspring: f64,
}

/// A defined heritability estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// The regression; its slope is h^2.
    pub fit: Fit,
    /// Bootstrap interval of the slope, or why there is none.
    pub ci: Result<Interval, NoInterval>,
    /// The slope without the 1 % most influential pairs, when it can be fitted.
    pub influence: Option<Influence>,
}

impl Estimate {
    /// The estimate h^2 (the slope).
    pub fn h2(&self) -> f64 {
        self.fit.slope
    }
}

/// Why heritability is undefined for a set of pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Undefined {
    /// Too few complete parent-offspring pairs.
    TooFewPairs {
        /// Pairs available.
        n: usize,
        /// Pairs needed.
        needed: usize,
    },
    /// Every midparent value is the same: nothing to regress on.
    ZeroMidparentVariance {
        /// The one midparent value.
        value: f64,
        /// Pairs available.
        n: usize,
    },
}

impl fmt::Display for Undefined {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Undefined::TooFewPairs { n, needed } => {
                write!(f, "{n} complete pairs, at least {needed} needed")
            }
            Undefined::ZeroMidparentVariance { value, n } => write!(
                f,
                "zero variance: all {n} midparent values are {}",
                crate::format::number(*value)
            ),
        }
    }
}

/// Heritability of a trait, or why it is undefined; never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Heritability {
    /// The regression is defined.
    Defined(Estimate),
    /// The regression is not defined.
    Undefined(Undefined),
}

impl Heritability {
    /// h^2 when defined.
    pub fn h2(&self) -> Option<f64> {
        match self {
            Heritability::Defined(e) => Some(e.h2()),
            Heritability::Undefined(_) => None,
        }
    }
}

/// Regresses offspring on midparent values; with `bootstrap` also resamples the pairs for an interval.
pub fn estimate(
    pairs: &[Pair],
    bootstrap: Option<(&BootstrapConfig, &mut StatsRng)>,
) -> Heritability {
    let x: Vec<f64> = pairs.iter().map(|p| p.midparent).collect();
    let y: Vec<f64> = pairs.iter().map(|p| p.offspring).collect();
    match ols::fit(&x, &y) {
        Err(Degenerate::TooFewPoints { n }) => Heritability::Undefined(Undefined::TooFewPairs {
            n,
            needed: ols::MIN_POINTS,
        }),
        Err(Degenerate::ConstantX { value, n }) => {
            Heritability::Undefined(Undefined::ZeroMidparentVariance { value, n })
        }
        Ok(fit) => {
            let ci = match bootstrap {
                Some((config, rng)) => bootstrap::slope_interval(&x, &y, config, rng),
                None => Err(NoInterval::NoReplicates),
            };
            let influence = influence::without_most_influential(&x, &y);
            Heritability::Defined(Estimate { fit, ci, influence })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::seed::stream;
    use super::*;

    fn pairs(v: &[(f64, f64)]) -> Vec<Pair> {
        v.iter()
            .map(|&(midparent, offspring)| Pair {
                midparent,
                offspring,
            })
            .collect()
    }

    #[test]
    fn equal_midparents_are_undefined_with_a_reason() {
        let h = estimate(&pairs(&[(4.0, 3.0), (4.0, 5.0), (4.0, 4.0)]), None);
        let Heritability::Undefined(why) = h else {
            panic!("{h:?}")
        };
        assert_eq!(why, Undefined::ZeroMidparentVariance { value: 4.0, n: 3 });
        assert_eq!(
            why.to_string(),
            "zero variance: all 3 midparent values are 4"
        );
        assert_eq!(h.h2(), None);
        let few = estimate(&pairs(&[(1.0, 1.0)]), None);
        assert_eq!(
            few,
            Heritability::Undefined(Undefined::TooFewPairs { n: 1, needed: 3 })
        );
    }

    #[test]
    fn a_defined_estimate_carries_its_interval() {
        let p = pairs(&[(1.0, 2.0), (2.0, 3.0), (3.0, 5.0), (4.0, 6.0), (5.0, 7.5)]);
        let config = BootstrapConfig::default();
        let h = estimate(&p, Some((&config, &mut stream(9, &[]))));
        let Heritability::Defined(e) = h else {
            panic!("{h:?}")
        };
        let ci = e.ci.unwrap();
        assert!(ci.lower <= e.h2() && e.h2() <= ci.upper, "{e:?}");
        assert_eq!(
            estimate(&p, None).h2(),
            Some(e.h2()),
            "the slope does not depend on resampling"
        );
    }
}
