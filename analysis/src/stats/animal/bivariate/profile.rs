//! The profile likelihood of the genetic correlation and its 95 % interval.
//!
//! ℓ_P(r) = max ℓ over every (G₀, R₀) whose r_G is r: for each pair of canonical heritabilities the best
//! transformation with r_G = r ([`super::constrained`]), maximised over the pair like the fit itself, from
//! the pair of the nearest r already profiled or the best of the grid. At r = ±1 the maximum is over the
//! models with G₀ of rank one: one canonical heritability is zero, the other is searched by Brent's method.
//! The interval is every r with 2 (ℓ̂ − ℓ_P(r)) ≤ χ²₁(0.95); it reaches ±1 when ℓ_P(±1) is within that.

use super::super::reml::{CHI2_1_95, GRID, H2_MAX};
use super::super::search;
use super::BivariateError;
use super::kernel::{Likelihood, Point};
use super::maximise;
use serde::Serialize;

/// Absolute tolerance on r of an interval's end.
const TOLERANCE: f64 = 1e-4;

/// Absolute tolerance on h² of the search along the rank-one boundary.
const H_TOLERANCE: f64 = 1e-6;

/// A profile likelihood above the maximum by more than this means the maximum was not the global
/// one.
const ABOVE_MAXIMUM: f64 = 1e-3;

/// The 95 % profile-likelihood interval of r_G, within [−1, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CorrelationInterval {
    /// Lower end.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
    /// Whether ℓ_P(−1) is within the cutoff (the lower end is −1).
    pub reaches_minus_one: bool,
    /// Whether ℓ_P(1) is within the cutoff (the upper end is 1): r_G = 1 is not rejected.
    pub reaches_one: bool,
}

impl CorrelationInterval {
    /// Whether `r` lies within the interval.
    pub fn covers(&self, r: f64) -> bool {
        self.lower <= r && r <= self.upper
    }

    /// Whether the whole interval is below 1: the likelihood-ratio test rejects r_G = 1 at 5 %.
    pub fn clearly_below_one(&self) -> bool {
        !self.reaches_one && self.upper < 1.0
    }
}

/// ℓ at canonical heritabilities `h` with r_G held at `r` (−∞ where no transformation has it).
fn constrained(likelihood: &mut Likelihood, h: [f64; 2], r: f64) -> f64 {
    likelihood
        .with_correlation(h, r)
        .map_or(f64::NEG_INFINITY, |p| p.log_likelihood)
}

/// The profile of r_G around a maximum.
pub struct Profile<'l, 'a> {
    likelihood: &'l mut Likelihood<'a>,
    maximum: Point,
    /// (r, the canonical heritabilities of its maximum, ℓ_P(r)) of every r profiled.
    evaluated: Vec<(f64, [f64; 2], f64)>,
    /// The first failure (a search that did not converge, or a likelihood above the maximum).
    pub error: Option<BivariateError>,
}

impl<'l, 'a> Profile<'l, 'a> {
    /// The profile around the maximum `maximum`, whose r_G is `r`.
    pub fn new(likelihood: &'l mut Likelihood<'a>, maximum: Point, r: f64) -> Profile<'l, 'a> {
        Profile {
            likelihood,
            maximum,
            evaluated: vec![(r, maximum.h, maximum.log_likelihood)],
            error: None,
        }
    }

    /// ℓ_P(r) (−∞ after a failure).
    pub fn at(&mut self, r: f64) -> f64 {
        if r.abs() >= 1.0 {
            return self.at_end(r.signum());
        }
        if let Some(&(_, _, l)) = self.evaluated.iter().find(|e| e.0 == r) {
            return l;
        }
        let nearest = self
            .evaluated
            .iter()
            .min_by(|a, b| (a.0 - r).abs().total_cmp(&(b.0 - r).abs()))
            .map(|e| e.1);
        let mut starts: Vec<[f64; 2]> = nearest.into_iter().collect();
        for (i, &a) in GRID.iter().enumerate() {
            for &b in &GRID[i..] {
                starts.push([a, b]);
            }
        }
        let Some((start, _)) = starts
            .iter()
            .map(|&h| (h, constrained(self.likelihood, h, r)))
            .filter(|(_, v)| v.is_finite())
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            return self.fail(BivariateError::NotConverged {
                what: "r_G's profile likelihood, which no canonical heritabilities reach",
            });
        };
        let likelihood = &mut *self.likelihood;
        match maximise::maximise(|h| constrained(likelihood, h, r), start, H2_MAX) {
            Ok(m) => self.record(r, m.x, m.value),
            Err(_) => self.fail(BivariateError::NotConverged {
                what: "r_G's profile likelihood",
            }),
        }
    }

    /// ℓ_P(±1): G₀ of rank one, one canonical heritability zero (by symmetry the first), the other the best.
    fn at_end(&mut self, sign: f64) -> f64 {
        if let Some(&(_, _, l)) = self.evaluated.iter().find(|e| e.0 == sign) {
            return l;
        }
        let likelihood = &mut *self.likelihood;
        let mut negative = |h: f64| {
            likelihood
                .with_correlation([0.0, h], sign)
                .map_or(f64::INFINITY, |p| -p.log_likelihood)
        };
        let values: Vec<f64> = GRID.iter().map(|&h| negative(h)).collect();
        let Some(best) = (0..GRID.len())
            .filter(|&i| values[i].is_finite())
            .min_by(|&a, &b| values[a].total_cmp(&values[b]))
        else {
            return self.fail(BivariateError::NotConverged {
                what: "r_G's profile likelihood at ±1",
            });
        };
        let last = GRID.len() - 1;
        let (a, b) = (GRID[best.saturating_sub(1)], GRID[(best + 1).min(last)]);
        let start = if best == 0 || best == last {
            0.5 * (a + b)
        } else {
            GRID[best]
        };
        let start_value = negative(start);
        let (mut h, mut v) = search::minimize(&mut negative, a, b, start, start_value, H_TOLERANCE);
        for end in [0.0, H2_MAX] {
            let at_end = negative(end);
            if at_end < v {
                (h, v) = (end, at_end);
            }
        }
        self.record(sign, [0.0, h], -v)
    }

    fn record(&mut self, r: f64, h: [f64; 2], l: f64) -> f64 {
        if l > self.maximum.log_likelihood + ABOVE_MAXIMUM {
            return self.fail(BivariateError::NotConverged {
                what: "the REML search, which the profile of r_G passed",
            });
        }
        self.evaluated.push((r, h, l));
        l
    }

    fn fail(&mut self, e: BivariateError) -> f64 {
        self.error.get_or_insert(e);
        f64::NEG_INFINITY
    }

    /// The 95 % profile interval around the maximum at `r_hat`.
    pub fn interval(&mut self, r_hat: f64) -> CorrelationInterval {
        let l_hat = self.maximum.log_likelihood;
        let cutoff = l_hat - 0.5 * CHI2_1_95;
        let (lower, reaches_minus_one) = self.end(r_hat, l_hat, cutoff, -1.0);
        let (upper, reaches_one) = self.end(r_hat, l_hat, cutoff, 1.0);
        CorrelationInterval {
            lower,
            upper,
            reaches_minus_one,
            reaches_one,
        }
    }

    /// The end of the interval on `side` (−1 or 1) and whether it is the boundary itself.
    fn end(&mut self, r_hat: f64, l_hat: f64, cutoff: f64, side: f64) -> (f64, bool) {
        if r_hat * side >= 1.0 - 1e-12 {
            return (side, true);
        }
        let l_end = self.at(side);
        if l_end >= cutoff || self.error.is_some() {
            return (side, true);
        }
        let root = search::root(
            |r| self.at(r) - cutoff,
            side,
            r_hat,
            l_end - cutoff,
            l_hat - cutoff,
            TOLERANCE,
        );
        (root.clamp(-1.0, 1.0), false)
    }

    /// ℓ_P(1), for the likelihood-ratio test of r_G = 1.
    pub fn at_one(&mut self) -> f64 {
        self.at(1.0)
    }
}
