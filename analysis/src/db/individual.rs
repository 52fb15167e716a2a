//! Stored individuals' genotypes, decoded with the settings of the experiment that bred them.

use super::Database;
use crate::error::{AnalysisError, Result};
use lineage::{EnvironmentRow, ExperimentRow, IndividualRow, Status};
use prost::Message;
use robot::genotype::DecodeSettings;
use robot::{Body, Genotype, Phenotype};
use sim::environments::NamedEnvironment;
use sim::{ConfigError, EvaluationConfig};
use std::collections::HashMap;

/// A stored individual, ready to decode.
#[derive(Debug, Clone)]
pub struct StoredGenotype {
    /// Its row id.
    pub id: i64,
    /// Its generation.
    pub generation: u32,
    /// The genotype.
    pub genotype: Genotype,
    /// How its experiment decoded it (module limit, CPG settings).
    pub settings: DecodeSettings,
    /// Its stored fitness, if it was evaluated.
    pub fitness: Option<f64>,
    /// The simulation settings of the evaluation `outcome` is of: its experiment's `[sim]`, on the
    /// environment [`environment`](Self::environment) names when the experiment has a list of them.
    pub sim: sim::Settings,
    /// What its stored evaluation gave (in a list of environments, its evaluation in the one chosen).
    pub outcome: StoredOutcome,
    /// In an experiment with a list of environments, the one `sim` and `outcome` are of: the list's first
    /// unless [`in_environment`](Self::in_environment) chose another; none with `[sim]`'s one environment.
    pub environment: Option<String>,
    /// Its experiment's list of environments, each with what its evaluation there gave (empty with `[sim]`'s
    /// one environment).
    pub evaluations: Vec<(NamedEnvironment, StoredOutcome)>,
}

/// The stored result of an individual's evaluation.
#[derive(Debug, Clone, PartialEq)]
pub enum StoredOutcome {
    /// Not evaluated yet.
    Pending,
    /// Evaluated: trait values in [`sim::TRAITS`] order.
    Evaluated(Vec<Option<f64>>),
    /// The evaluation failed, for this reason.
    Failed(String),
}

impl StoredOutcome {
    /// The stored value of `name`, if it was evaluated and the trait is known.
    pub fn value(&self, name: &str) -> Option<f64> {
        let StoredOutcome::Evaluated(values) = self else {
            return None;
        };
        let i = sim::TRAITS.iter().position(|t| t.name == name)?;
        values.get(i).copied().flatten()
    }
}

impl StoredGenotype {
    /// The body it decodes into. Joints on joints are accepted whatever the experiment's setting: the rule
    /// constrains breeding, and a database written before it holds such bodies, evaluated.
    pub fn body(&self) -> Result<Body> {
        self.phenotype().map(|p| p.body)
    }

    /// The robot it decodes into, body and brain, as its workers decoded it.
    pub fn phenotype(&self) -> Result<Phenotype> {
        // Decoding with joints on joints allowed gives the same robot for a genotype that keeps the rule.
        let settings = DecodeSettings {
            allow_joint_on_joint: true,
            ..self.settings
        };
        self.genotype
            .decode(&settings)
            .map_err(|e| AnalysisError::BadIndividual {
                id: self.id,
                reason: format!("does not decode into a robot: {e}"),
            })
    }

    /// It as evaluated in the environment `name` of its experiment's list: that environment's settings and
    /// stored outcome. A name the list does not have, or an experiment without a list, is refused with the
    /// names there are.
    pub fn in_environment(mut self, name: &str) -> Result<StoredGenotype> {
        let names: Vec<&str> = self
            .evaluations
            .iter()
            .map(|(e, _)| e.name.as_str())
            .collect();
        let Some((chosen, outcome)) = self.evaluations.iter().find(|(e, _)| e.name == name) else {
            return Err(AnalysisError::Argument(if names.is_empty() {
                format!(
                    "individual {}'s experiment evaluates every robot in its [sim] environment alone, \
                     not in a list of them, so there is no environment {name:?} to choose",
                    self.id
                )
            } else {
                format!(
                    "individual {}'s experiment has no environment {name:?}; its environments are {}",
                    self.id,
                    names.join(", ")
                )
            }));
        };
        self.sim.environment = chosen.environment;
        self.outcome = outcome.clone();
        self.environment = Some(chosen.name.clone());
        Ok(self)
    }

    /// Where it is evaluated, for people: " on slope (environment 2 of 3)", or nothing with `[sim]`'s one
    /// environment.
    pub fn environment_label(&self) -> String {
        let Some(name) = &self.environment else {
            return String::new();
        };
        let k = self.evaluations.iter().position(|(e, _)| &e.name == name);
        format!(
            " on {name} (environment {} of {})",
            k.map_or(0, |k| k + 1),
            self.evaluations.len()
        )
    }

    /// Simulates it again with its experiment's settings and this build's physics (the workers'), recording
    /// the core's trajectory when `trajectory` is set. With the binary and architecture that evaluated it, the
    /// traits equal the stored ones bit for bit (the determinism contract).
    pub fn simulate(
        &self,
        trajectory: bool,
    ) -> Result<std::result::Result<sim::Evaluation, sim::SimFailure>> {
        let phenotype = self.phenotype()?;
        let settings = sim::Settings {
            record_trajectory: trajectory,
            ..self.sim.clone()
        };
        Ok(sim::evaluate(&phenotype, &settings))
    }
}

/// The settings one experiment decodes and simulates its individuals with.
#[derive(Debug, Clone)]
struct ExperimentSettings {
    decode: DecodeSettings,
    sim: sim::Settings,
    environments: Vec<NamedEnvironment>,
}

/// The genotype of individual `id` and its experiment's decode settings.
pub async fn stored_genotype(db: &Database, id: i64) -> Result<StoredGenotype> {
    stored_genotypes(db, &[id])
        .await?
        .remove(&id)
        .ok_or_else(|| AnalysisError::NoIndividual {
            id,
            path: db.path().to_path_buf(),
        })
}

/// The genotypes of the individuals `ids` that the database holds (one read of it), by id.
pub async fn stored_genotypes(db: &Database, ids: &[i64]) -> Result<HashMap<i64, StoredGenotype>> {
    let mut each: Vec<_> = stored_genotypes_each(db, ids).await?.into_iter().collect();
    // The lowest id's error is the one reported, whatever the hash order.
    each.sort_by_key(|(id, _)| *id);
    each.into_iter().map(|(id, g)| g.map(|g| (id, g))).collect()
}

/// The genotypes of the individuals `ids` that the database holds (one read of it), each on its own: one
/// that cannot be decoded (or whose experiment's settings cannot be) is an error of its own, not of all.
pub async fn stored_genotypes_each(
    db: &Database,
    ids: &[i64],
) -> Result<HashMap<i64, Result<StoredGenotype>>> {
    let mut snapshot = db.snapshot().await?;
    let wanted: std::collections::HashSet<i64> = ids.iter().copied().collect();
    let rows: Vec<IndividualRow> = snapshot
        .individuals()
        .await?
        .into_iter()
        .filter(|r| wanted.contains(&r.id))
        .collect();
    let experiments = snapshot.experiments().await?;
    let mut in_environments: HashMap<i64, Vec<EnvironmentRow>> = HashMap::new();
    for r in snapshot.environment_results().await? {
        if wanted.contains(&r.individual_id) {
            in_environments.entry(r.individual_id).or_default().push(r);
        }
    }
    // Per experiment its settings, or why they cannot be read (said for each of its individuals).
    let mut settings: HashMap<i64, std::result::Result<ExperimentSettings, String>> =
        HashMap::new();
    let mut out = HashMap::new();
    for row in rows {
        let s = settings
            .entry(row.experiment_id)
            .or_insert_with(|| {
                experiment_settings(&experiments, &row).map_err(|e| match e {
                    AnalysisError::BadIndividual { reason, .. } => reason,
                    other => other.to_string(),
                })
            })
            .clone();
        let id = row.id;
        let results = in_environments.remove(&id).unwrap_or_default();
        let g = s
            .map_err(|reason| AnalysisError::BadIndividual { id, reason })
            .and_then(|s| decode(row, s, results));
        out.insert(id, g);
    }
    Ok(out)
}

/// The decode and simulation settings of the experiment `row` belongs to, from its stored config.
fn experiment_settings(
    experiments: &[ExperimentRow],
    row: &IndividualRow,
) -> Result<ExperimentSettings> {
    let bad = |reason: String| AnalysisError::BadIndividual { id: row.id, reason };
    let experiment = experiments
        .iter()
        .find(|e| e.id == row.experiment_id)
        .ok_or_else(|| bad(format!("its experiment {} is missing", row.experiment_id)))?;
    let config = EvaluationConfig::parse(&experiment.config_text).map_err(|e| match e {
        ConfigError::Parse(e) => bad(format!("its experiment's config does not parse: {e}")),
        invalid => bad(format!("its experiment's config is invalid: {invalid}")),
    })?;
    Ok(ExperimentSettings {
        decode: config.decode_settings(),
        sim: config.sim,
        environments: config.environments,
    })
}

fn decode(
    row: IndividualRow,
    settings: ExperimentSettings,
    in_environments: Vec<EnvironmentRow>,
) -> Result<StoredGenotype> {
    let bad = |reason: String| AnalysisError::BadIndividual { id: row.id, reason };
    let message = proto::v1::Genotype::decode(row.genotype.as_slice()).map_err(|e| {
        bad(format!(
            "its stored genotype is not a genotype message: {e}"
        ))
    })?;
    let genotype = proto::convert::genotype_from_proto(&message, settings.decode.max_modules)
        .map_err(|e| bad(format!("its stored genotype is invalid: {e}")))?;
    let evaluations = evaluations_in(&row, &settings.environments, in_environments)?;
    let stored = StoredGenotype {
        id: row.id,
        generation: row.generation,
        genotype,
        settings: settings.decode,
        fitness: row.fitness,
        sim: settings.sim,
        outcome: outcome(row.status, row.traits, row.failure),
        environment: None,
        evaluations,
    };
    // The record of an individual evaluated in several environments holds the mean of its traits there,
    // which no one simulation gives: it stands for its evaluation in the list's first environment.
    match settings.environments.first() {
        Some(first) => stored.in_environment(&first.name.clone()),
        None => Ok(stored),
    }
}

fn outcome(
    status: Status,
    traits: Vec<Option<f64>>,
    failure: Option<(Option<lineage::FailureCode>, String)>,
) -> StoredOutcome {
    match status {
        Status::Pending => StoredOutcome::Pending,
        Status::Ok => StoredOutcome::Evaluated(traits),
        Status::Failed => StoredOutcome::Failed(
            failure
                .map(|(_, reason)| reason)
                .unwrap_or_else(|| "no reason stored".into()),
        ),
    }
}

/// Each environment of the list with what the individual's evaluation there gave: pending while the
/// individual is, its own failure where it failed before reaching them; an evaluated individual without a
/// result in one of them is a broken database.
fn evaluations_in(
    row: &IndividualRow,
    list: &[NamedEnvironment],
    mut results: Vec<EnvironmentRow>,
) -> Result<Vec<(NamedEnvironment, StoredOutcome)>> {
    list.iter()
        .enumerate()
        .map(|(k, e)| {
            let found = results.iter().position(|r| r.environment as usize == k);
            let outcome = match found.map(|i| results.swap_remove(i)) {
                Some(r) => outcome(r.status, r.traits, r.failure),
                None if row.status == Status::Pending => StoredOutcome::Pending,
                // Failed before it reached the environments (a genotype that does not decode): the
                // individual's failure is its failure in each.
                None if row.status == Status::Failed => {
                    outcome(row.status, Vec::new(), row.failure.clone())
                }
                None => {
                    return Err(AnalysisError::BadIndividual {
                        id: row.id,
                        reason: format!(
                            "it is evaluated, but its result in environment {k} ({}) is missing",
                            e.name
                        ),
                    });
                }
            };
            Ok((e.clone(), outcome))
        })
        .collect()
}
