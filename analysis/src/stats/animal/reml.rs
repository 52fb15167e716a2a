//! REML fit of the single-trait animal model y = Xb + Za + e, a ~ N(0, A σ²_A), e ~ N(0, I σ²_E), with the
//! phenotypic variance σ²_P = σ²_A + σ²_E profiled out so that the likelihood is a function of h² alone.
//!
//! At a given h² (α = h² / (1 − h²)) the equations of [`super::equations`] give log|C̃| and the solutions,
//! hence Q = σ²_E y'Py, and with N records and p = rank(X)
//!
//! ```text
//! −2ℓ(h², σ²_E) = (N − p) log 2π + (N − p) log σ²_E + log|A| + log|C̃| + Q / σ²_E
//! ```
//!
//! (from log|V| + log|X'V⁻¹X| = log|R| + log|G| + log|C|, Harville 1977). The maximum over σ²_E is at
//! σ̂²_E = Q / (N − p), which leaves the profile ℓ(h²); it is maximised on [0, 0.999] by a grid and Brent's
//! method. ℓ is the full REML log-likelihood, −½(log|V| + log|X'V⁻¹X| + y'Py + (N − p) log 2π), without the
//! log|X'X| term some programs add.

use super::equations::{Equations, Factorisation, NotPositiveDefinite};
use super::fixed::FixedEffects;
use super::pedigree::Pedigree;
use super::search;
use serde::Serialize;
use std::collections::HashSet;
use std::fmt;

/// The upper end of the h² searched: at h² = 1 the residual variance vanishes and the equations with it.
pub const H2_MAX: f64 = 0.999;

/// The grid that brackets the maximum before Brent's method refines it (the profile likelihood of one variance
/// ratio is smooth, and in our data unimodal; the grid guards against a search that starts on the wrong side).
pub(super) const GRID: [f64; 9] = [0.0, 0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 0.95, H2_MAX];

/// Absolute tolerance on h² of the maximum and of the interval's ends.
const TOLERANCE: f64 = 1e-5;

/// The 95 % quantile of χ² with one degree of freedom: the profile interval is where 2(ℓ̂ − ℓ) stays below it.
pub const CHI2_1_95: f64 = 3.841_458_820_694_124;

/// Step of the central second difference that gives the curvature of ℓ at the maximum.
const CURVATURE_STEP: f64 = 1e-3;

/// One record: the animal it was measured on and its level of each fixed-effect factor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Observation {
    /// The animal's id in the pedigree.
    pub animal: u64,
    /// Its level of each factor (e.g. generation, run), in the order of the factor names.
    pub levels: Vec<u32>,
}

/// Input that the model cannot take: an error, not a statistical outcome.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A record on an animal that the pedigree does not hold.
    #[error("record {record} is on animal {animal}, which is not in the pedigree")]
    UnknownAnimal {
        /// Index of the record.
        record: usize,
        /// Its animal.
        animal: u64,
    },
    /// Two records on one animal (repeated records need a permanent-environment effect, which this model
    /// does not have).
    #[error("animal {animal} has more than one record; the model takes one record per animal")]
    RepeatedRecord {
        /// The animal.
        animal: u64,
    },
    /// A record whose number of factor levels differs from the number of factors.
    #[error("record {record} has {got} fixed-effect levels for {expected} factors")]
    Levels {
        /// Index of the record.
        record: usize,
        /// Levels it has.
        got: usize,
        /// Factors of the model.
        expected: usize,
    },
    /// A value that is NaN or infinite.
    #[error("the record of animal {animal} is not a finite number ({value})")]
    NotFinite {
        /// The animal.
        animal: u64,
        /// The value.
        value: f64,
    },
    /// Values for a different number of records than the model was built for.
    #[error("{got} values for a model of {expected} records")]
    ValueCount {
        /// Values given.
        got: usize,
        /// Records of the model.
        expected: usize,
    },
    /// The mixed-model equations could not be factored (they are positive definite in exact arithmetic for
    /// a full-rank X, so this means numbers beyond double precision).
    #[error("the mixed-model equations are not numerically positive definite at h² = {h2}")]
    NotPositiveDefinite {
        /// Where.
        h2: f64,
    },
}

/// Why the data cannot give h²: a stated outcome, never a number.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum NotEstimable {
    /// Fewer than p + 2 records: REML has N − p degrees of freedom and two variances to estimate.
    TooFewRecords {
        /// Records.
        records: usize,
        /// Records needed: the rank of X plus two.
        needed: usize,
    },
    /// The fixed effects explain every record exactly (every record is the same, or equal within each
    /// generation): there is no variance to partition.
    NoVariance {
        /// Whether every record has the same value.
        constant: bool,
    },
    /// No two animals with a record are related (no common ancestor, neither descends from the other), as in
    /// a single generation of base animals: the records' covariance is then σ²_P I whatever h², so σ²_A and
    /// σ²_E cannot be told apart.
    NoRelatives {
        /// Records.
        records: usize,
    },
}

impl fmt::Display for NotEstimable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NotEstimable::TooFewRecords { records, needed } => write!(
                f,
                "{records} records, at least {needed} needed (the fixed effects plus two)"
            ),
            NotEstimable::NoVariance { constant: true } => {
                f.write_str("no variance: every record has the same value")
            }
            NotEstimable::NoVariance { constant: false } => {
                f.write_str("no variance left once the fixed effects are fitted")
            }
            NotEstimable::NoRelatives { records } => write!(
                f,
                "no two of the {records} recorded animals are related (e.g. a single generation): σ²_A and σ²_E are not separable"
            ),
        }
    }
}

/// Where the maximum of the likelihood lies when it is at an end of [0, H2_MAX].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Boundary {
    /// h² = 0: no additive variance.
    Zero,
    /// h² = [`H2_MAX`]: (nearly) no residual variance.
    Upper,
}

/// A profile-likelihood interval: the h² where 2(ℓ̂ − ℓ(h²)) ≤ χ²₁(0.95), clipped to [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProfileInterval {
    /// Lower end.
    pub lower: f64,
    /// Upper end.
    pub upper: f64,
    /// Whether the likelihood at h² = 0 is still within the cutoff (the lower end is the boundary 0).
    pub lower_clipped: bool,
    /// Whether the likelihood at [`H2_MAX`] is still within the cutoff (the upper end is given as 1).
    pub upper_clipped: bool,
}

impl ProfileInterval {
    /// Whether `h2` lies within the interval.
    pub fn covers(&self, h2: f64) -> bool {
        self.lower <= h2 && h2 <= self.upper
    }
}

/// The REML estimates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Heritability σ²_A / (σ²_A + σ²_E).
    pub h2: f64,
    /// Standard error of h² from the observed curvature of the profile log-likelihood at the maximum
    /// (central second difference); none when the maximum is at a boundary or the curvature is not negative.
    pub se: Option<f64>,
    /// The 95 % profile-likelihood interval.
    pub interval: ProfileInterval,
    /// Additive genetic variance.
    pub sigma2_a: f64,
    /// Residual variance.
    pub sigma2_e: f64,
    /// The maximised REML log-likelihood.
    pub log_likelihood: f64,
    /// The REML log-likelihood at h² = 0 (the linear model of the fixed effects alone), for a likelihood-ratio
    /// test of h² = 0.
    pub log_likelihood_h2_zero: f64,
    /// Set when the maximum is at an end of the searched range.
    pub boundary: Option<Boundary>,
    /// Likelihood evaluations (factorisations) the fit took.
    pub evaluations: usize,
}

/// What the fit was given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// Animals in A (the pedigree, with or without a record).
    pub animals: usize,
    /// Records (animals with a phenotype).
    pub records: usize,
    /// Animals without known parents.
    pub base_animals: usize,
    /// Columns of X kept (its rank).
    pub fixed_effects: usize,
}

/// The estimates, or why there are none.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Outcome {
    /// REML converged.
    Estimated(Estimate),
    /// The data cannot give h².
    NotEstimable(NotEstimable),
}

impl Outcome {
    /// The estimates when there are some.
    pub fn estimate(&self) -> Option<&Estimate> {
        match self {
            Outcome::Estimated(e) => Some(e),
            Outcome::NotEstimable(_) => None,
        }
    }
}

/// One fit: what went in and what came out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Fit {
    /// The sizes.
    pub counts: Counts,
    /// The estimates or why there are none.
    pub outcome: Outcome,
}

/// The animal model of a pedigree and a set of records, ready to be fitted to any values of those records
/// (the structure, the ordering and the symbolic factorisation are shared by every fit).
pub struct AnimalModel {
    x: FixedEffects,
    equations: Equations,
    log_det_a: f64,
    counts: Counts,
    related: bool,
    animals: Vec<u64>,
}

impl AnimalModel {
    /// The model for `observations` on animals of `pedigree`, with an intercept and each factor named in
    /// `factors` as fixed effects.
    pub fn new(
        pedigree: &Pedigree,
        observations: &[Observation],
        factors: &[&str],
    ) -> Result<AnimalModel, ModelError> {
        AnimalModel::with_factorisation(pedigree, observations, factors, Factorisation::Auto)
    }

    /// [`AnimalModel::new`] with a chosen kind of sparse factorisation (for tests and measurements).
    pub fn with_factorisation(
        pedigree: &Pedigree,
        observations: &[Observation],
        factors: &[&str],
        kind: Factorisation,
    ) -> Result<AnimalModel, ModelError> {
        let positions = record_positions(pedigree, observations, factors)?;
        let levels: Vec<Vec<u32>> = observations.iter().map(|o| o.levels.clone()).collect();
        let x = FixedEffects::new(&levels, factors);
        let mut recorded = vec![false; pedigree.len()];
        for &k in &positions {
            recorded[k] = true;
        }
        let related = pedigree.any_related(&recorded);
        let counts = Counts {
            animals: pedigree.len(),
            records: observations.len(),
            base_animals: pedigree.base_animals(),
            fixed_effects: x.columns(),
        };
        let equations = Equations::new(pedigree, &x, positions, kind);
        Ok(AnimalModel {
            x,
            equations,
            log_det_a: pedigree.log_det_a(),
            counts,
            related,
            animals: observations.iter().map(|o| o.animal).collect(),
        })
    }

    /// The sizes of the model.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Names of the fixed-effect columns kept.
    pub fn fixed_effect_names(&self) -> &[String] {
        self.x.names()
    }

    /// Non-zeros in the lower triangle of the equations and in their Cholesky factor.
    pub fn sizes(&self) -> (usize, usize) {
        self.equations.sizes()
    }

    /// Whether the equations are factored by the supernodal (not the simplicial) Cholesky.
    pub fn is_supernodal(&self) -> bool {
        self.equations.is_supernodal()
    }

    /// Fits the model to `y` (one value per observation, in their order) by REML.
    pub fn fit(&mut self, y: &[f64]) -> Result<Fit, ModelError> {
        let outcome = match self.prepare(y)? {
            Err(why) => Outcome::NotEstimable(why),
            Ok(standard) => {
                let mut profile = Profile::new(self, &standard);
                let estimate = profile.maximise();
                if let Some(e) = profile.error {
                    return Err(e);
                }
                Outcome::Estimated(estimate)
            }
        };
        Ok(Fit {
            counts: self.counts,
            outcome,
        })
    }

    /// The profile REML log-likelihood ℓ(h²) of `y` (σ²_E at its maximum for that h²), or why there is none.
    pub fn log_likelihood(
        &mut self,
        y: &[f64],
        h2: f64,
    ) -> Result<Result<f64, NotEstimable>, ModelError> {
        match self.prepare(y)? {
            Err(why) => Ok(Err(why)),
            Ok(standard) => {
                let mut profile = Profile::new(self, &standard);
                let l = profile.at(h2);
                match profile.error {
                    Some(e) => Err(e),
                    None => Ok(Ok(l)),
                }
            }
        }
    }

    /// Checks `y` and the conditions for estimation; standardises it (mean 0, sd 1: the equations are then
    /// well scaled whatever the trait's unit; REML with an intercept is equivariant, and the variances and
    /// the likelihood are scaled back).
    fn prepare(&mut self, y: &[f64]) -> Result<Result<Standardised, NotEstimable>, ModelError> {
        if y.len() != self.counts.records {
            return Err(ModelError::ValueCount {
                got: y.len(),
                expected: self.counts.records,
            });
        }
        if let Some((k, &value)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ModelError::NotFinite {
                animal: self.animals[k],
                value,
            });
        }
        let (n, p) = (self.counts.records, self.counts.fixed_effects);
        if n < p + 2 {
            return Ok(Err(NotEstimable::TooFewRecords {
                records: n,
                needed: p + 2,
            }));
        }
        let mean = y.iter().sum::<f64>() / n as f64;
        let sd = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        if sd == 0.0 || sd <= 1e-12 * mean.abs() {
            return Ok(Err(NotEstimable::NoVariance { constant: true }));
        }
        let values: Vec<f64> = y.iter().map(|v| (v - mean) / sd).collect();
        let residual = self.x.residual_sum_of_squares(&values);
        // The standardised total sum of squares is n − 1.
        if residual <= 1e-10 * (n - 1) as f64 {
            return Ok(Err(NotEstimable::NoVariance { constant: false }));
        }
        if !self.related {
            return Ok(Err(NotEstimable::NoRelatives { records: n }));
        }
        Ok(Ok(Standardised { values, sd }))
    }
}

/// The pedigree position of each record's animal, after checking that every record has a level of each
/// factor, is on an animal of the pedigree, and is that animal's only record.
pub(super) fn record_positions(
    pedigree: &Pedigree,
    observations: &[Observation],
    factors: &[&str],
) -> Result<Vec<usize>, ModelError> {
    let mut positions = Vec::with_capacity(observations.len());
    let mut seen = HashSet::with_capacity(observations.len());
    for (record, o) in observations.iter().enumerate() {
        if o.levels.len() != factors.len() {
            return Err(ModelError::Levels {
                record,
                got: o.levels.len(),
                expected: factors.len(),
            });
        }
        let k = pedigree
            .position(o.animal)
            .ok_or(ModelError::UnknownAnimal {
                record,
                animal: o.animal,
            })?;
        if !seen.insert(k) {
            return Err(ModelError::RepeatedRecord { animal: o.animal });
        }
        positions.push(k);
    }
    Ok(positions)
}

/// The records as the equations see them.
struct Standardised {
    values: Vec<f64>,
    sd: f64,
}

/// The profile likelihood of one set of records, with every evaluation kept.
struct Profile<'a> {
    model: &'a mut AnimalModel,
    y: &'a Standardised,
    /// (h², ℓ, σ̂²_E on the original scale) of every evaluation.
    evaluated: Vec<(f64, f64, f64)>,
    error: Option<ModelError>,
}

impl<'a> Profile<'a> {
    fn new(model: &'a mut AnimalModel, y: &'a Standardised) -> Profile<'a> {
        Profile {
            model,
            y,
            evaluated: Vec::new(),
            error: None,
        }
    }

    /// ℓ(h²) (−∞ after a failure, which is kept in `error`).
    fn at(&mut self, h2: f64) -> f64 {
        if let Some(&(_, l, _)) = self.evaluated.iter().find(|e| e.0 == h2) {
            return l;
        }
        let alpha = h2 / (1.0 - h2);
        let m = &mut *self.model;
        let solution = match m.equations.solve(alpha, &m.x, &self.y.values) {
            Ok(s) => s,
            Err(NotPositiveDefinite { .. }) => {
                self.error
                    .get_or_insert(ModelError::NotPositiveDefinite { h2 });
                return f64::NEG_INFINITY;
            }
        };
        let q = m
            .equations
            .residual_form(alpha, &m.x, &self.y.values, &solution);
        let df = (m.counts.records - m.counts.fixed_effects) as f64;
        let sigma2_e = self.y.sd * self.y.sd * q / df;
        let l = -0.5
            * (df * ((2.0 * std::f64::consts::PI).ln() + sigma2_e.ln() + 1.0)
                + m.log_det_a
                + solution.log_det);
        self.evaluated.push((h2, l, sigma2_e));
        l
    }

    fn sigma2_e_at(&mut self, h2: f64) -> f64 {
        self.at(h2);
        self.evaluated
            .iter()
            .find(|e| e.0 == h2)
            .map_or(f64::NAN, |e| e.2)
    }

    fn maximise(&mut self) -> Estimate {
        let grid: Vec<f64> = GRID.iter().map(|&h| self.at(h)).collect();
        let best = (0..GRID.len())
            .max_by(|&a, &b| grid[a].total_cmp(&grid[b]))
            .expect("a grid");
        let last = GRID.len() - 1;
        let (a, b) = (GRID[best.saturating_sub(1)], GRID[(best + 1).min(last)]);
        // Brent starts from an interior point: the best grid point, or the middle of the end interval.
        let start = if best == 0 || best == last {
            0.5 * (a + b)
        } else {
            GRID[best]
        };
        let start_l = self.at(start);
        let (x, neg) = search::minimize(|h| -self.at(h), a, b, start, -start_l, TOLERANCE);
        let (mut h2, mut l) = (x, -neg);
        let mut boundary = None;
        for (end, side) in [(0.0, Boundary::Zero), (H2_MAX, Boundary::Upper)] {
            let at_end = self.at(end);
            if at_end >= l {
                (h2, l) = (end, at_end);
                boundary = Some(side);
            }
        }
        let sigma2_e = self.sigma2_e_at(h2);
        let sigma2_a = sigma2_e * h2 / (1.0 - h2);
        let se = if boundary.is_none() {
            self.standard_error(h2, l)
        } else {
            None
        };
        let interval = self.interval(h2, l, se);
        let log_likelihood_h2_zero = self.at(0.0);
        Estimate {
            h2,
            se,
            interval,
            sigma2_a,
            sigma2_e,
            log_likelihood: l,
            log_likelihood_h2_zero,
            boundary,
            evaluations: self.evaluated.len(),
        }
    }

    /// 1 / √(−ℓ''(ĥ²)) from a central second difference.
    fn standard_error(&mut self, h2: f64, l: f64) -> Option<f64> {
        let step = CURVATURE_STEP.min(0.5 * h2).min(0.5 * (H2_MAX - h2));
        // Closer to an end than that, rounding swamps the second difference (and the likelihood is not
        // quadratic there anyway): no SE, as at the boundary.
        if step < 1e-4 {
            return None;
        }
        let curvature = (self.at(h2 + step) - 2.0 * l + self.at(h2 - step)) / (step * step);
        (curvature < 0.0).then(|| (-1.0 / curvature).sqrt())
    }

    /// The ends where ℓ falls to ℓ̂ − χ²₁(0.95)/2. Each is first guessed at ĥ² ∓ 1.96 SE (where ℓ is nearly
    /// quadratic that is close), then found by Brent's root finder between the nearest evaluated points on
    /// either side of the cutoff; with no evaluated point beyond the cutoff (h² = 0 and [`H2_MAX`] are on the
    /// grid) the end is clipped.
    fn interval(&mut self, h2: f64, l: f64, se: Option<f64>) -> ProfileInterval {
        let cutoff = l - 0.5 * CHI2_1_95;
        if let Some(se) = se {
            for guess in [h2 - 1.96 * se, h2 + 1.96 * se] {
                if guess > 0.0 && guess < H2_MAX {
                    self.at(guess);
                }
            }
        }
        let lower = self.end(h2, l, cutoff, -1.0);
        let upper = self.end(h2, l, cutoff, 1.0);
        ProfileInterval {
            lower: lower.unwrap_or(0.0).clamp(0.0, 1.0),
            upper: upper.unwrap_or(1.0).clamp(0.0, 1.0),
            lower_clipped: lower.is_none(),
            upper_clipped: upper.is_none(),
        }
    }

    /// The end of the interval below (`side` −1) or above (+1) the maximum at `h2`, or none when every point
    /// evaluated on that side is within the cutoff.
    fn end(&mut self, h2: f64, l: f64, cutoff: f64, side: f64) -> Option<f64> {
        // Distance from the maximum, on this side only.
        let away = |h: f64| (h - h2) * side;
        let (outside, l_outside) = self
            .evaluated
            .iter()
            .filter(|e| away(e.0) > 0.0 && e.1 < cutoff)
            .map(|e| (e.0, e.1))
            .min_by(|a, b| away(a.0).total_cmp(&away(b.0)))?;
        let (inside, l_inside) = self
            .evaluated
            .iter()
            .filter(|e| away(e.0) >= 0.0 && away(e.0) < away(outside) && e.1 >= cutoff)
            .map(|e| (e.0, e.1))
            .max_by(|a, b| away(a.0).total_cmp(&away(b.0)))
            .unwrap_or((h2, l));
        Some(search::root(
            |x| self.at(x) - cutoff,
            outside,
            inside,
            l_outside - cutoff,
            l_inside - cutoff,
            TOLERANCE,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::pedigree::PedigreeRecord;
    use super::*;

    fn pedigree() -> Pedigree {
        let mut r: Vec<PedigreeRecord> = (0..20).map(PedigreeRecord::base).collect();
        for id in 20..200u64 {
            let g = id / 20;
            let lo = (g - 1) * 20;
            r.push(PedigreeRecord::child(
                id,
                lo + (id * 7) % 20,
                lo + (id * 11 + 3) % 20,
            ));
        }
        Pedigree::new(&r).unwrap()
    }

    fn observations(ids: impl Iterator<Item = u64>) -> Vec<Observation> {
        ids.map(|id| Observation {
            animal: id,
            levels: vec![(id / 20) as u32],
        })
        .collect()
    }

    #[test]
    fn not_estimable_is_a_stated_outcome() {
        let p = pedigree();
        let obs = observations(0..200);
        let mut m = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
        let constant = vec![3.5; 200];
        assert_eq!(
            m.fit(&constant).unwrap().outcome,
            Outcome::NotEstimable(NotEstimable::NoVariance { constant: true })
        );
        let by_generation: Vec<f64> = (0..200).map(|id| (id / 20) as f64).collect();
        assert_eq!(
            m.fit(&by_generation).unwrap().outcome,
            Outcome::NotEstimable(NotEstimable::NoVariance { constant: false })
        );
        // Base animals only: unrelated.
        let obs = observations(0..20);
        let mut m = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
        let y: Vec<f64> = (0..20).map(|i| (i * 7 % 5) as f64).collect();
        let fit = m.fit(&y).unwrap();
        assert_eq!(
            fit.outcome,
            Outcome::NotEstimable(NotEstimable::NoRelatives { records: 20 })
        );
        assert_eq!(fit.counts.animals, 200);
        // Ten generations, one record each: eleven fixed effects for ten records.
        let obs = observations((0..10).map(|g| g * 20));
        let mut m = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
        let fit = m
            .fit(&[1.0, 2.0, 0.0, 4.0, 1.0, 2.0, 3.0, 1.0, 0.5, 2.0])
            .unwrap();
        assert_eq!(
            fit.outcome,
            Outcome::NotEstimable(NotEstimable::TooFewRecords {
                records: 10,
                needed: 12
            })
        );
    }

    #[test]
    fn bad_records_are_errors() {
        let p = pedigree();
        let mut obs = observations(0..5);
        obs.push(Observation {
            animal: 999,
            levels: vec![0],
        });
        assert_eq!(
            AnimalModel::new(&p, &obs, &["generation"]).err(),
            Some(ModelError::UnknownAnimal {
                record: 5,
                animal: 999
            })
        );
        let obs = observations([3, 4, 3].into_iter());
        assert_eq!(
            AnimalModel::new(&p, &obs, &["generation"]).err(),
            Some(ModelError::RepeatedRecord { animal: 3 })
        );
        let obs = observations(0..40);
        let mut m = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
        let mut y = vec![1.0; 40];
        y[7] = f64::NAN;
        assert!(matches!(
            m.fit(&y),
            Err(ModelError::NotFinite { animal: 7, .. })
        ));
        assert!(matches!(m.fit(&[1.0]), Err(ModelError::ValueCount { .. })));
    }

    #[test]
    fn the_fit_is_equivariant_and_the_interval_contains_the_estimate() {
        let p = pedigree();
        let obs = observations(0..200);
        let mut m = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
        // A heritable-looking trait: breeding values passed down the pedigree (by position: parents first)
        // with deterministic "Mendelian" and "environmental" deviations.
        let mut a = vec![0.0; p.len()];
        for k in 0..p.len() {
            let mendel = ((k * 104_729) % 97) as f64 / 97.0 - 0.5;
            a[k] = match p.parents(k) {
                [Some(s), Some(d)] => 0.5 * (a[s] + a[d]) + 0.7 * mendel,
                _ => mendel,
            };
        }
        let ordered: Vec<f64> = obs
            .iter()
            .map(|o| {
                let k = p.position(o.animal).unwrap();
                a[k] + 0.6 * (((k * 7919) % 101) as f64 / 101.0 - 0.5)
            })
            .collect();
        let fit = m.fit(&ordered).unwrap();
        let e = *fit.outcome.estimate().expect("an estimate");
        assert!(e.interval.covers(e.h2), "{e:?}");
        assert!(e.interval.lower < e.interval.upper);
        assert!((e.sigma2_a / (e.sigma2_a + e.sigma2_e) - e.h2).abs() < 1e-12);
        // The maximum is a maximum.
        for h in [e.h2 - 0.01, e.h2 + 0.01] {
            let l = m.log_likelihood(&ordered, h).unwrap().unwrap();
            assert!(
                l < e.log_likelihood,
                "ℓ({h}) = {l} ≥ ℓ̂ = {}",
                e.log_likelihood
            );
        }
        // y → 10 y + 3: h² and the likelihood's shape unchanged, variances × 100.
        let scaled: Vec<f64> = ordered.iter().map(|v| 10.0 * v + 3.0).collect();
        let f = *m.fit(&scaled).unwrap().outcome.estimate().unwrap();
        assert!((f.h2 - e.h2).abs() < 1e-4, "{} vs {}", f.h2, e.h2);
        assert!((f.sigma2_a / e.sigma2_a - 100.0).abs() < 0.1);
        let df = (200 - fit.counts.fixed_effects) as f64;
        let shift = f.log_likelihood - e.log_likelihood;
        assert!((shift + df * 10f64.ln()).abs() < 1e-6, "{shift}");
    }
}
