//! The bivariate animal model: two traits measured on the same animals (a trait in two environments, read
//! as two traits), their genetic covariance G₀ and residual covariance R₀ by REML, and the genetic
//! correlation r_G = G₀₁₂ / √(G₀₁₁ G₀₂₂) with its profile-likelihood interval.
//!
//! y = [y₁; y₂] = (I₂ ⊗ X) b + (I₂ ⊗ Z) a + e, with a ~ N(0, G₀ ⊗ A) and e ~ N(0, R₀ ⊗ I): each trait has its
//! own fixed effects on the same design X (intercept, generation, run), and the residuals of one animal's
//! two records covary (each animal has both). Both traits must be recorded on the same animals: an animal
//! with one record only is given to neither trait (it stays in A, so its relatives stay related through it).
//!
//! **Method.** With the same records and design for both traits, the canonical transformation
//! ([`canonical`]) turns the two traits into two independent ones, each a univariate animal model with
//! σ²_A = λ_k and σ²_E = 1, so the likelihood needs only the univariate equations at the canonical variance
//! ratios λ₁ and λ₂: one sparse factorisation for each λ, solved for both traits. For given λ the best
//! transformation has a closed form, which leaves a smooth function of two canonical heritabilities
//! h_k = λ_k / (1 + λ_k) ∈ [0, 0.999], maximised by a grid and projected Newton steps ([`maximise`]):
//! 30–45 factorisations. G₀ ≥ 0 and R₀ > 0 hold by construction, and r_G = ±1 is the face where a
//! canonical heritability is 0. This is Meyer's (1985) use of the canonical transformation for REML, with
//! the transformation profiled out exactly.
//!
//! **Interval.** The 95 % profile-likelihood interval of r_G ([`profile`]): every r with
//! 2 (ℓ̂ − ℓ_P(r)) ≤ χ²₁(0.95), ℓ_P(r) the likelihood maximised over every other parameter with r_G held
//! at r. Sound up to the boundary: it reaches 1 exactly when the likelihood-ratio test does not reject
//! r_G = 1 at 5 % (a boundary test, conservative with χ²₁). Each ℓ_P(r) is a search like the fit's;
//! the interval takes 10–20 of them, 170–500 factorisations.
//!
//! ℓ is the REML log-likelihood −½ [log|V| + log|X̃'V⁻¹X̃| + y'Py + 2(N − p) log 2π], X̃ = I₂ ⊗ X, without
//! a log|X̃'X̃| term, as in the univariate model ([`super::reml`]).

mod canonical;
mod constrained;
mod kernel;
mod maximise;
mod profile;

pub use canonical::Mat2;
pub use profile::CorrelationInterval;

use super::equations::{Equations, Factorisation};
use super::fixed::FixedEffects;
use super::pedigree::Pedigree;
use super::reml::{Counts, GRID, H2_MAX, ModelError, Observation, record_positions};
use kernel::{Kernels, Likelihood, Point};
use serde::Serialize;
use std::fmt;

/// Why the bivariate model cannot be fitted, or did not finish: each names the problem.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BivariateError {
    /// Records the model cannot take (an unknown animal, a repeated record, a value that is not finite).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Too few animals with both records.
    #[error(
        "{records} individuals with both records, at least {needed} needed (the fixed effects plus three)"
    )]
    TooFewIndividuals {
        /// Animals with both records.
        records: usize,
        /// The rank of X plus three.
        needed: usize,
    },
    /// A trait whose records do not vary, or vary only with the fixed effects.
    #[error("trait {} has no variance{}", .trait_index + 1, if *.constant { ": every record has the same value" } else { " left once the fixed effects are fitted" })]
    NoVariance {
        /// The trait (0 or 1).
        trait_index: usize,
        /// Whether every record has the same value.
        constant: bool,
    },
    /// No two recorded animals are related, so genetic and residual covariances cannot be told apart.
    #[error(
        "no two of the {records} recorded animals are related (e.g. a single generation): genetic and residual covariances are not separable"
    )]
    NoRelatives {
        /// Animals with records.
        records: usize,
    },
    /// The two traits are one trait up to scale once the fixed effects are fitted.
    #[error(
        "the two traits are one trait up to scale and the fixed effects: their covariance matrix is singular"
    )]
    Singular,
    /// A (G₀, R₀) given to evaluate the likelihood at is not a pair of covariance matrices.
    #[error(
        "not a pair of covariance matrices: R₀ must be positive definite and G₀ positive semi-definite"
    )]
    NotCovariance,
    /// The equations failed to factor (they are positive definite in exact arithmetic).
    #[error(
        "the mixed-model equations are not numerically positive definite at canonical h² = {h2}"
    )]
    NotPositiveDefinite {
        /// The canonical heritability.
        h2: f64,
    },
    /// A search that did not settle.
    #[error("{what} did not converge")]
    NotConverged {
        /// Which search.
        what: &'static str,
    },
}

/// Why there is no genetic correlation although the covariances are estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum NoGeneticCorrelation {
    /// A trait's genetic variance is estimated at zero: r_G is 0/0.
    NoGeneticVariance {
        /// The trait (0 or 1).
        trait_index: usize,
    },
}

impl fmt::Display for NoGeneticCorrelation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NoGeneticCorrelation::NoGeneticVariance { trait_index } => write!(
                f,
                "the genetic variance of trait {} is estimated at zero, so r_G is not defined",
                trait_index + 1
            ),
        }
    }
}

/// r_G with its interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GeneticCorrelation {
    /// r_G at the maximum.
    pub r: f64,
    /// Its 95 % profile-likelihood interval.
    pub interval: CorrelationInterval,
    /// Whether the maximum has G₀ of rank one (a canonical heritability of 0): r_G = ±1 exactly.
    pub at_boundary: bool,
    /// ℓ_P(1), the likelihood with r_G held at 1: 2 (ℓ̂ − ℓ_P(1)) tests r_G = 1.
    pub log_likelihood_at_one: f64,
}

/// The REML estimates of the bivariate model, on the traits' own scales.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BivariateEstimate {
    /// G₀.
    pub genetic: Mat2,
    /// R₀.
    pub residual: Mat2,
    /// h² of each trait, G₀_kk / (G₀_kk + R₀_kk).
    pub heritability: [f64; 2],
    /// The residual correlation.
    pub residual_correlation: f64,
    /// r_G with its interval, or why there is none.
    pub correlation: Result<GeneticCorrelation, NoGeneticCorrelation>,
    /// The maximised REML log-likelihood.
    pub log_likelihood: f64,
    /// The canonical heritabilities at the maximum (ascending).
    pub canonical_heritability: [f64; 2],
    /// Factorisations of the equations the fit and the interval took.
    pub factorisations: usize,
}

/// The model of one pedigree and one set of animals with both records, ready to be fitted to any values.
pub struct BivariateModel {
    x: FixedEffects,
    equations: Equations,
    log_det_a: f64,
    counts: Counts,
    related: bool,
    animals: Vec<u64>,
}

/// Records checked and standardised (mean 0, sd 1 per trait), with their standard deviations.
struct Standardised {
    values: [Vec<f64>; 2],
    sd: [f64; 2],
}

impl BivariateModel {
    /// The model for `observations` (animals with both records) of `pedigree`, with an intercept and each
    /// factor of `factors` as fixed effects of each trait.
    pub fn new(
        pedigree: &Pedigree,
        observations: &[Observation],
        factors: &[&str],
    ) -> Result<BivariateModel, BivariateError> {
        let positions = record_positions(pedigree, observations, factors)?;
        let levels: Vec<Vec<u32>> = observations.iter().map(|o| o.levels.clone()).collect();
        let x = FixedEffects::new(&levels, factors);
        let mut recorded = vec![false; pedigree.len()];
        for &k in &positions {
            recorded[k] = true;
        }
        let counts = Counts {
            animals: pedigree.len(),
            records: observations.len(),
            base_animals: pedigree.base_animals(),
            fixed_effects: x.columns(),
        };
        Ok(BivariateModel {
            related: pedigree.any_related(&recorded),
            equations: Equations::new(pedigree, &x, positions, Factorisation::Auto),
            x,
            log_det_a: pedigree.log_det_a(),
            counts,
            animals: observations.iter().map(|o| o.animal).collect(),
        })
    }

    /// The sizes of the model (records: animals with both records).
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// Fits the model to the two traits' values `y` (one per observation each, in their order) by REML,
    /// with r_G's profile interval.
    pub fn fit(&mut self, y: [&[f64]; 2]) -> Result<BivariateEstimate, BivariateError> {
        let standard = self.prepare(y)?;
        let mut likelihood = self.likelihood(&standard);
        let at_zero = likelihood
            .kernels
            .at(0.0)
            .ok_or(BivariateError::NotPositiveDefinite { h2: 0.0 })?;
        let s = at_zero.s;
        if canonical::determinant(&s) <= 1e-10 * s[0][0] * s[1][1] {
            return Err(BivariateError::Singular);
        }
        let maximum = maximum(&mut likelihood)?;
        estimate(&mut likelihood, maximum, standard.sd)
    }

    /// The REML log-likelihood of `y` at a given (G₀, R₀) on the traits' own scales.
    pub fn log_likelihood(
        &mut self,
        y: [&[f64]; 2],
        genetic: Mat2,
        residual: Mat2,
    ) -> Result<f64, BivariateError> {
        let standard = self.prepare(y)?;
        let scale =
            |m: &Mat2| [0, 1].map(|i| [0, 1].map(|j| m[i][j] / (standard.sd[i] * standard.sd[j])));
        let (m, lambda) = canonical::canonical_of(&scale(&genetic), &scale(&residual))
            .ok_or(BivariateError::NotCovariance)?;
        let mut likelihood = self.likelihood(&standard);
        let l = likelihood.at(lambda.map(|v| v / (1.0 + v)), &m);
        match (l, likelihood.kernels.error.take()) {
            (_, Some(e)) => Err(e),
            (Some(l), None) => Ok(l),
            (None, None) => Err(BivariateError::NotCovariance),
        }
    }

    fn likelihood<'a>(&'a mut self, standard: &'a Standardised) -> Likelihood<'a> {
        let (records, p) = (self.counts.records, self.counts.fixed_effects);
        let n = (records - p) as f64;
        let constant = 2.0 * n * (2.0 * std::f64::consts::PI).ln()
            + 2.0 * self.log_det_a
            + 2.0 * n * (standard.sd[0].ln() + standard.sd[1].ln());
        Likelihood {
            kernels: Kernels::new(
                &mut self.equations,
                &self.x,
                [&standard.values[0], &standard.values[1]],
            ),
            n,
            constant,
        }
    }

    /// Checks `y` and the conditions for estimation, and standardises each trait.
    fn prepare(&self, y: [&[f64]; 2]) -> Result<Standardised, BivariateError> {
        let (records, p) = (self.counts.records, self.counts.fixed_effects);
        for values in y {
            if values.len() != records {
                return Err(ModelError::ValueCount {
                    got: values.len(),
                    expected: records,
                }
                .into());
            }
            if let Some((k, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(ModelError::NotFinite {
                    animal: self.animals[k],
                    value,
                }
                .into());
            }
        }
        if records < p + 3 {
            return Err(BivariateError::TooFewIndividuals {
                records,
                needed: p + 3,
            });
        }
        let mut standard = Standardised {
            values: [Vec::new(), Vec::new()],
            sd: [0.0; 2],
        };
        for (trait_index, values) in y.iter().enumerate() {
            let mean = values.iter().sum::<f64>() / records as f64;
            let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>()
                / (records - 1) as f64)
                .sqrt();
            if sd == 0.0 || sd <= 1e-12 * mean.abs() {
                return Err(BivariateError::NoVariance {
                    trait_index,
                    constant: true,
                });
            }
            let centred: Vec<f64> = values.iter().map(|v| (v - mean) / sd).collect();
            if self.x.residual_sum_of_squares(&centred) <= 1e-10 * (records - 1) as f64 {
                return Err(BivariateError::NoVariance {
                    trait_index,
                    constant: false,
                });
            }
            standard.values[trait_index] = centred;
            standard.sd[trait_index] = sd;
        }
        if !self.related {
            return Err(BivariateError::NoRelatives { records });
        }
        Ok(standard)
    }
}

/// The REML maximum over the canonical heritabilities: the best pair of the grid off the diagonal (on it
/// the two canonical traits swap, and the likelihood has a ridge), then projected Newton steps.
fn maximum(likelihood: &mut Likelihood) -> Result<Point, BivariateError> {
    let mut best: Option<Point> = None;
    for (i, &a) in GRID.iter().enumerate() {
        for &b in &GRID[i + 1..] {
            if let Some(p) = likelihood.free([a, b])
                && best.is_none_or(|q| p.log_likelihood > q.log_likelihood)
            {
                best = Some(p);
            }
        }
    }
    if let Some(e) = likelihood.kernels.error.take() {
        return Err(e);
    }
    let start = best.ok_or(BivariateError::Singular)?;
    let found = maximise::maximise(
        |h| {
            likelihood
                .free(h)
                .map_or(f64::NEG_INFINITY, |p| p.log_likelihood)
        },
        start.h,
        H2_MAX,
    );
    if let Some(e) = likelihood.kernels.error.take() {
        return Err(e);
    }
    let m = found.map_err(|_| BivariateError::NotConverged {
        what: "the REML search over the canonical heritabilities",
    })?;
    // The canonical traits in ascending order of heritability.
    let h = if m.x[0] <= m.x[1] {
        m.x
    } else {
        [m.x[1], m.x[0]]
    };
    likelihood.free(h).ok_or(BivariateError::Singular)
}

/// The estimates at the maximum on the traits' own scales (standard deviations `sd`), with r_G's interval.
fn estimate(
    likelihood: &mut Likelihood,
    maximum: Point,
    sd: [f64; 2],
) -> Result<BivariateEstimate, BivariateError> {
    let scale = |m: Mat2| [0, 1].map(|i| [0, 1].map(|j| m[i][j] * sd[i] * sd[j]));
    let genetic = scale(maximum.genetic());
    let residual = scale(maximum.residual());
    let heritability = [0, 1].map(|k| genetic[k][k] / (genetic[k][k] + residual[k][k]));
    let correlation = match (0..2).find(|&k| heritability[k] <= 1e-9) {
        Some(trait_index) => Err(NoGeneticCorrelation::NoGeneticVariance { trait_index }),
        None => {
            let r = canonical::correlation(&genetic)
                .unwrap_or(0.0)
                .clamp(-1.0, 1.0);
            let mut profile = profile::Profile::new(likelihood, maximum, r);
            let interval = profile.interval(r);
            let log_likelihood_at_one = profile.at_one();
            if let Some(e) = profile.error.take() {
                return Err(e);
            }
            Ok(GeneticCorrelation {
                r,
                interval,
                at_boundary: maximum.h[0] <= 0.0,
                log_likelihood_at_one,
            })
        }
    };
    if let Some(e) = likelihood.kernels.error.take() {
        return Err(e);
    }
    Ok(BivariateEstimate {
        genetic,
        residual,
        heritability,
        residual_correlation: canonical::correlation(&residual).unwrap_or(0.0),
        correlation,
        log_likelihood: maximum.log_likelihood,
        canonical_heritability: maximum.h,
        factorisations: likelihood.kernels.factorisations,
    })
}

#[cfg(test)]
mod tests {
    use super::super::pedigree::PedigreeRecord;
    use super::super::reml::AnimalModel;
    use super::*;
    use crate::stats::seed::{StatsRng, stream};
    use rand::RngExt;

    fn normal(rng: &mut StatsRng) -> f64 {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Eight generations of 40, each child of two parents of the previous generation.
    fn pedigree() -> Pedigree {
        let mut r: Vec<PedigreeRecord> = (0..40).map(PedigreeRecord::base).collect();
        for id in 40..320u64 {
            let lo = (id / 40 - 1) * 40;
            r.push(PedigreeRecord::child(
                id,
                lo + (id * 7) % 40,
                lo + (id * 11 + 3) % 40,
            ));
        }
        Pedigree::new(&r).unwrap()
    }

    fn observations(ids: impl Iterator<Item = u64>) -> Vec<Observation> {
        ids.map(|id| Observation {
            animal: id,
            levels: vec![(id / 40) as u32],
        })
        .collect()
    }

    /// Two correlated traits down the pedigree (r_G 0.6, r_E −0.3, h² about 0.5), generation effects added.
    fn traits(p: &Pedigree, obs: &[Observation], seed: &str) -> [Vec<f64>; 2] {
        let mut rng = stream(7, &["bivariate unit test", seed]);
        let mut a = vec![[0.0; 2]; p.len()];
        for k in 0..p.len() {
            let (z1, z2) = (normal(&mut rng), normal(&mut rng));
            let m = [z1, 0.6 * z1 + 0.8 * z2];
            a[k] = match p.parents(k) {
                [Some(s), Some(d)] => {
                    [0, 1].map(|t| 0.5 * (a[s][t] + a[d][t]) + 0.5f64.sqrt() * m[t])
                }
                _ => m,
            };
        }
        let mut y = [Vec::new(), Vec::new()];
        for o in obs {
            let k = p.position(o.animal).unwrap();
            let (z1, z2) = (normal(&mut rng), normal(&mut rng));
            let g = f64::from(o.levels[0]);
            y[0].push(a[k][0] + z1 + 0.2 * g);
            y[1].push(2.0 * (a[k][1] - 0.3 * z1 + 0.95 * z2) - 0.1 * g);
        }
        y
    }

    #[test]
    fn what_the_model_cannot_fit_is_an_error_that_names_it() {
        let p = pedigree();
        let obs = observations(0..320);
        let mut m = BivariateModel::new(&p, &obs, &["generation"]).unwrap();
        let y = traits(&p, &obs, "errors");
        let constant = vec![1.0; 320];
        assert_eq!(
            m.fit([&y[0], &constant]).unwrap_err(),
            BivariateError::NoVariance {
                trait_index: 1,
                constant: true
            }
        );
        let by_generation: Vec<f64> = obs.iter().map(|o| f64::from(o.levels[0])).collect();
        assert_eq!(
            m.fit([&by_generation, &y[1]]).unwrap_err(),
            BivariateError::NoVariance {
                trait_index: 0,
                constant: false
            }
        );
        let scaled: Vec<f64> = y[0].iter().map(|v| 3.0 * v - 1.0).collect();
        assert_eq!(
            m.fit([&y[0], &scaled]).unwrap_err(),
            BivariateError::Singular
        );
        let mut bad = y[0].clone();
        bad[5] = f64::INFINITY;
        assert!(matches!(
            m.fit([&bad, &y[1]]),
            Err(BivariateError::Model(ModelError::NotFinite {
                animal: 5,
                ..
            }))
        ));
        assert!(matches!(
            m.fit([&y[0][..3], &y[1]]),
            Err(BivariateError::Model(ModelError::ValueCount { .. }))
        ));
        // The base generation alone: nobody is related.
        let base = observations(0..40);
        let mut m = BivariateModel::new(&p, &base, &["generation"]).unwrap();
        let y = traits(&p, &base, "base");
        assert_eq!(
            m.fit([&y[0], &y[1]]).unwrap_err(),
            BivariateError::NoRelatives { records: 40 }
        );
        // One record per generation: nine fixed effects... of eight generations, for eight records.
        let few = observations((0..8).map(|g| g * 40));
        let mut m = BivariateModel::new(&p, &few, &["generation"]).unwrap();
        let v: Vec<f64> = (0..8).map(f64::from).collect();
        assert_eq!(
            m.fit([&v, &v]).unwrap_err(),
            BivariateError::TooFewIndividuals {
                records: 8,
                needed: 11
            }
        );
        let mut unknown = observations(0..3);
        unknown[1].animal = 9999;
        assert!(matches!(
            BivariateModel::new(&p, &unknown, &["generation"]),
            Err(BivariateError::Model(ModelError::UnknownAnimal { .. }))
        ));
    }

    #[test]
    fn uncorrelated_covariances_give_the_two_univariate_likelihoods() {
        let p = pedigree();
        let obs = observations(0..320);
        let y = traits(&p, &obs, "univariate");
        let mut m = BivariateModel::new(&p, &obs, &["generation"]).unwrap();
        let mut sum = 0.0;
        let mut g = [[0.0; 2]; 2];
        let mut r = [[0.0; 2]; 2];
        for k in 0..2 {
            let mut u = AnimalModel::new(&p, &obs, &["generation"]).unwrap();
            let e = *u.fit(&y[k]).unwrap().outcome.estimate().unwrap();
            sum += e.log_likelihood;
            g[k][k] = e.sigma2_a;
            r[k][k] = e.sigma2_e;
        }
        let l = m.log_likelihood([&y[0], &y[1]], g, r).unwrap();
        assert!((l - sum).abs() < 1e-8, "{l} vs {sum}");
        // And the bivariate maximum is at least as likely as the best uncorrelated model.
        let e = m.fit([&y[0], &y[1]]).unwrap();
        assert!(e.log_likelihood >= sum, "{} < {sum}", e.log_likelihood);
    }

    #[test]
    fn the_fit_is_a_maximum_equivariant_in_scale_with_an_interval_around_it() {
        let p = pedigree();
        // A few animals without records.
        let obs = observations((0..320).filter(|id| id % 17 != 3));
        let y = traits(&p, &obs, "maximum");
        let mut m = BivariateModel::new(&p, &obs, &["generation"]).unwrap();
        let e = m.fit([&y[0], &y[1]]).unwrap();
        let c = e.correlation.unwrap();
        assert!(c.interval.covers(c.r), "{e:?}");
        assert!(c.interval.lower < c.r && c.r < c.interval.upper, "{c:?}");
        assert!(
            e.factorisations < 1500,
            "{} factorisations",
            e.factorisations
        );
        let at = m
            .log_likelihood([&y[0], &y[1]], e.genetic, e.residual)
            .unwrap();
        assert!(
            (at - e.log_likelihood).abs() < 1e-7,
            "{at} vs {}",
            e.log_likelihood
        );
        // Nudging any parameter lowers the likelihood.
        for (i, j) in [(0, 0), (0, 1), (1, 1)] {
            for step in [-0.02, 0.02] {
                for which in 0..2 {
                    let (mut g, mut r) = (e.genetic, e.residual);
                    let target = if which == 0 { &mut g } else { &mut r };
                    let d = step * (target[i][i] * target[j][j]).sqrt();
                    target[i][j] += d;
                    target[j][i] = target[i][j];
                    if let Ok(l) = m.log_likelihood([&y[0], &y[1]], g, r) {
                        assert!(l < e.log_likelihood, "{which} ({i}, {j}) {step}: {l}");
                    }
                }
            }
        }
        // y → (3 y₁ + 1, −0.5 y₂ + 2): the same r_G up to its sign, covariances scaled, ℓ shifted.
        let z0: Vec<f64> = y[0].iter().map(|v| 3.0 * v + 1.0).collect();
        let z1: Vec<f64> = y[1].iter().map(|v| -0.5 * v + 2.0).collect();
        let f = m.fit([&z0, &z1]).unwrap();
        let d = f.correlation.unwrap();
        assert!((d.r + c.r).abs() < 1e-4, "{} vs {}", d.r, c.r);
        assert!((f.genetic[0][0] / e.genetic[0][0] - 9.0).abs() < 1e-3);
        assert!((f.genetic[1][1] / e.genetic[1][1] - 0.25).abs() < 1e-3);
        let n = (obs.len() - 8) as f64;
        let shift = f.log_likelihood - e.log_likelihood;
        assert!((shift + n * 1.5f64.ln()).abs() < 1e-5, "{shift}");
        assert!((d.interval.lower + c.interval.upper).abs() < 2e-3);
        assert!((d.interval.upper + c.interval.lower).abs() < 2e-3);
    }
}
