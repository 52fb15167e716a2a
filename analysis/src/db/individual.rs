//! Stored individuals' genotypes, decoded with the settings of the experiment that bred them.

use super::Database;
use crate::error::{AnalysisError, Result};
use lineage::{ExperimentRow, IndividualRow};
use prost::Message;
use robot::encoding::ExperimentEncoding;
use robot::genotype::DecodeSettings;
use robot::{Body, Genotype};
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
}

impl StoredGenotype {
    /// The body it decodes into. Joints on joints are accepted whatever the experiment's setting: the rule
    /// constrains breeding, and a database written before it holds such bodies, evaluated.
    pub fn body(&self) -> Result<Body> {
        let settings = DecodeSettings {
            allow_joint_on_joint: true,
            ..self.settings
        };
        self.genotype
            .decode(&settings)
            .map(|p| p.body)
            .map_err(|e| AnalysisError::BadIndividual {
                id: self.id,
                reason: format!("does not decode into a robot: {e}"),
            })
    }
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
    let mut snapshot = db.snapshot().await?;
    let wanted: std::collections::HashSet<i64> = ids.iter().copied().collect();
    let rows: Vec<IndividualRow> = snapshot
        .individuals()
        .await?
        .into_iter()
        .filter(|r| wanted.contains(&r.id))
        .collect();
    let experiments = snapshot.experiments().await?;
    let mut settings: HashMap<i64, DecodeSettings> = HashMap::new();
    let mut out = HashMap::new();
    for row in rows {
        let s = match settings.get(&row.experiment_id) {
            Some(s) => *s,
            None => {
                let s = decode_settings(&experiments, &row)?;
                settings.insert(row.experiment_id, s);
                s
            }
        };
        out.insert(row.id, decode(row, s)?);
    }
    Ok(out)
}

/// The decode settings of the experiment `row` belongs to, from its stored config.
fn decode_settings(experiments: &[ExperimentRow], row: &IndividualRow) -> Result<DecodeSettings> {
    let bad = |reason: String| AnalysisError::BadIndividual { id: row.id, reason };
    let experiment = experiments
        .iter()
        .find(|e| e.id == row.experiment_id)
        .ok_or_else(|| bad(format!("its experiment {} is missing", row.experiment_id)))?;
    let encoding: ExperimentEncoding = toml::from_str(&experiment.config_text)
        .map_err(|e| bad(format!("its experiment's config does not parse: {e}")))?;
    Ok(encoding.encoding.build(&encoding.params).decode_settings())
}

fn decode(row: IndividualRow, settings: DecodeSettings) -> Result<StoredGenotype> {
    let bad = |reason: String| AnalysisError::BadIndividual { id: row.id, reason };
    let message = proto::v1::Genotype::decode(row.genotype.as_slice()).map_err(|e| {
        bad(format!(
            "its stored genotype is not a genotype message: {e}"
        ))
    })?;
    let genotype = proto::convert::genotype_from_proto(&message, settings.max_modules)
        .map_err(|e| bad(format!("its stored genotype is invalid: {e}")))?;
    Ok(StoredGenotype {
        id: row.id,
        generation: row.generation,
        genotype,
        settings,
        fitness: row.fitness,
    })
}
