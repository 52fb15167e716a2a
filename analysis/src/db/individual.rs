//! One stored individual's genotype, decoded with the settings of the experiment that bred it.

use super::Database;
use crate::error::{AnalysisError, Result};
use prost::Message;
use robot::Genotype;
use robot::encoding::ExperimentEncoding;
use robot::genotype::DecodeSettings;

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

/// The genotype of individual `id` and its experiment's decode settings.
pub async fn stored_genotype(db: &Database, id: i64) -> Result<StoredGenotype> {
    let mut snapshot = db.snapshot().await?;
    let individuals = snapshot.individuals().await?;
    let Some(row) = individuals.into_iter().find(|r| r.id == id) else {
        return Err(AnalysisError::NoIndividual {
            id,
            path: db.path().to_path_buf(),
        });
    };
    let experiments = snapshot.experiments().await?;
    let bad = |reason: String| AnalysisError::BadIndividual { id, reason };
    let experiment = experiments
        .iter()
        .find(|e| e.id == row.experiment_id)
        .ok_or_else(|| bad(format!("its experiment {} is missing", row.experiment_id)))?;
    let encoding: ExperimentEncoding = toml::from_str(&experiment.config_text)
        .map_err(|e| bad(format!("its experiment's config does not parse: {e}")))?;
    let settings = encoding.encoding.build(&encoding.params).decode_settings();
    let message = proto::v1::Genotype::decode(row.genotype.as_slice()).map_err(|e| {
        bad(format!(
            "its stored genotype is not a genotype message: {e}"
        ))
    })?;
    let genotype = proto::convert::genotype_from_proto(&message, settings.max_modules)
        .map_err(|e| bad(format!("its stored genotype is invalid: {e}")))?;
    Ok(StoredGenotype {
        id,
        generation: row.generation,
        genotype,
        settings,
        fitness: row.fitness,
    })
}
