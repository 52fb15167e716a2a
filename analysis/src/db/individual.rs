//! Stored individuals' genotypes, decoded with the settings of the experiment that bred them.

use super::Database;
use crate::error::{AnalysisError, Result};
use lineage::{ExperimentRow, IndividualRow, Status};
use prost::Message;
use robot::genotype::DecodeSettings;
use robot::{Body, Genotype, Phenotype};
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
    /// The simulation settings its experiment sent with every evaluation.
    pub sim: sim::Settings,
    /// What its stored evaluation gave.
    pub outcome: StoredOutcome,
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
        let g = s
            .map_err(|reason| AnalysisError::BadIndividual { id, reason })
            .and_then(|s| decode(row, s));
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
    })
}

fn decode(row: IndividualRow, settings: ExperimentSettings) -> Result<StoredGenotype> {
    let bad = |reason: String| AnalysisError::BadIndividual { id: row.id, reason };
    let message = proto::v1::Genotype::decode(row.genotype.as_slice()).map_err(|e| {
        bad(format!(
            "its stored genotype is not a genotype message: {e}"
        ))
    })?;
    let genotype = proto::convert::genotype_from_proto(&message, settings.decode.max_modules)
        .map_err(|e| bad(format!("its stored genotype is invalid: {e}")))?;
    let outcome = match row.status {
        Status::Pending => StoredOutcome::Pending,
        Status::Ok => StoredOutcome::Evaluated(row.traits),
        Status::Failed => StoredOutcome::Failed(
            row.failure
                .map(|(_, reason)| reason)
                .unwrap_or_else(|| "no reason stored".into()),
        ),
    };
    Ok(StoredGenotype {
        id: row.id,
        generation: row.generation,
        genotype,
        settings: settings.decode,
        fitness: row.fitness,
        sim: settings.sim,
        outcome,
    })
}
