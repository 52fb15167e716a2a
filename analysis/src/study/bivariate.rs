//! r_G between environments by the bivariate animal model ([`crate::stats::animal::bivariate`]): a trait
//! in two environments read as two traits of the same robots, G₀ and R₀ by REML over the whole pedigree of
//! an encoding's runs pooled (every complete generation; generation and, with two runs or more, run as fixed
//! effects of each trait), with r_G's profile-likelihood interval.
//!
//! A robot's records are used when the trait is known for it in both environments; a robot that failed in
//! one (or both) is given to neither trait and stays in A, so its relatives stay related through it.

use super::animal::{encoding_pedigree, pooled_id};
use crate::dataset::{Dataset, Individual, Run};
use crate::error::{AnalysisError, Result};
use crate::stats::animal::{
    BivariateError, BivariateEstimate, BivariateModel, Inheritance, Observation, Pedigree,
};
use crate::traits::Trait;

/// The bivariate animal model of one trait between two environments of one encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimalPair {
    /// Encoding.
    pub encoding: String,
    /// The trait.
    pub trait_: Trait,
    /// The first environment.
    pub x: String,
    /// The second.
    pub y: String,
    /// Robots in the pedigree.
    pub animals: usize,
    /// Robots with the trait known in both environments.
    pub records: usize,
    /// The estimates, or why there are none.
    pub fit: std::result::Result<BivariateEstimate, BivariateError>,
}

impl AnimalPair {
    /// r_G, when estimated.
    pub fn r(&self) -> Option<f64> {
        self.correlation().map(|c| c.r)
    }

    /// r_G's interval, when estimated.
    pub fn interval(&self) -> Option<(f64, f64)> {
        self.correlation()
            .map(|c| (c.interval.lower, c.interval.upper))
    }

    /// Whether the whole interval is below 1 (the likelihood-ratio test rejects r_G = 1).
    pub fn clearly_below_one(&self) -> bool {
        self.correlation()
            .is_some_and(|c| c.interval.clearly_below_one())
    }

    fn correlation(&self) -> Option<&crate::stats::animal::GeneticCorrelation> {
        self.fit.as_ref().ok()?.correlation.as_ref().ok()
    }

    /// Why there is no r_G, or that it is at the boundary or its interval reaches ±1 (empty otherwise).
    pub fn note(&self) -> String {
        match &self.fit {
            Err(e) => format!("not estimable: {e}"),
            Ok(estimate) => match &estimate.correlation {
                Err(why) => why.to_string(),
                Ok(c) => {
                    let mut notes = Vec::new();
                    if c.at_boundary {
                        notes.push("at the boundary: G₀ of rank one".to_string());
                    }
                    if c.interval.reaches_one {
                        notes.push("interval reaches 1".to_string());
                    }
                    if c.interval.reaches_minus_one {
                        notes.push("interval reaches −1".to_string());
                    }
                    notes.join("; ")
                }
            },
        }
    }
}

/// The value of `t` for `individual` of `run` in the `k`-th environment of the run's list.
fn in_environment(run: &Run, individual: &Individual, t: Trait, k: usize) -> Option<f64> {
    run.environments
        .values
        .get(&individual.id)?
        .get(k)?
        .as_ref()?[t.index()]
}

/// The bivariate animal model of each trait of `traits` between every pair of environments, per encoding,
/// with A for `inheritance`. `progress` is told of each fit as it is done.
pub fn animal_cross_environment(
    dataset: &Dataset,
    traits: &[Trait],
    inheritance: Inheritance,
    mut progress: impl FnMut(&AnimalPair),
) -> Result<Vec<AnimalPair>> {
    let environments = dataset.environment_names();
    let mut out = Vec::new();
    if environments.len() < 2 {
        return Ok(out);
    }
    for encoding in dataset.encodings() {
        let runs: Vec<&Run> = dataset.runs_of(&encoding).collect();
        for &t in traits {
            let (pedigree, _) = encoding_pedigree(&runs, inheritance, t)?;
            for a in 0..environments.len() {
                for b in a + 1..environments.len() {
                    let pair = fit_pair(&pedigree, &runs, t, [&environments[a], &environments[b]])?;
                    let pair = AnimalPair {
                        encoding: encoding.clone(),
                        ..pair
                    };
                    progress(&pair);
                    out.push(pair);
                }
            }
        }
    }
    Ok(out)
}

/// The fit of `t` between two environments over the runs' pedigree.
fn fit_pair(
    pedigree: &Pedigree,
    runs: &[&Run],
    t: Trait,
    names: [&String; 2],
) -> Result<AnimalPair> {
    let pooled = runs.len() > 1;
    let factors: &[&str] = if pooled {
        &["generation", "run"]
    } else {
        &["generation"]
    };
    let mut observations = Vec::new();
    let mut y: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for (k, run) in runs.iter().enumerate() {
        let Some(index) = names
            .map(|n| run.environments.names.iter().position(|m| m == n))
            .into_iter()
            .collect::<Option<Vec<usize>>>()
        else {
            continue;
        };
        for individual in run.generations[..run.complete_generations()]
            .iter()
            .flatten()
        {
            let values = [0, 1].map(|e| in_environment(run, individual, t, index[e]));
            let [Some(v0), Some(v1)] = values else {
                continue;
            };
            observations.push(Observation {
                animal: pooled_id(k, individual.id),
                levels: if pooled {
                    vec![individual.generation, k as u32]
                } else {
                    vec![individual.generation]
                },
            });
            y[0].push(v0);
            y[1].push(v1);
        }
    }
    let fit = BivariateModel::new(pedigree, &observations, factors)
        .and_then(|mut model| model.fit([&y[0], &y[1]]));
    if let Err(BivariateError::Model(e)) = &fit {
        return Err(AnalysisError::Model(e.to_string()));
    }
    Ok(AnimalPair {
        encoding: String::new(),
        trait_: t,
        x: names[0].clone(),
        y: names[1].clone(),
        animals: pedigree.len(),
        records: observations.len(),
        fit,
    })
}
