//! Loading every run of a database into a [`Dataset`], in one read transaction.

use super::Database;
use crate::dataset::{Dataset, Individual, Run};
use crate::error::{AnalysisError, Result};
use crate::traits::Trait;
use robot::Shares;
use std::collections::HashMap;
use std::path::Path;

/// Reads every run of one database from a single snapshot.
pub async fn load(db: &Database) -> Result<Vec<Run>> {
    let mut snapshot = db.snapshot().await?;
    let experiments = snapshot.experiments().await?;
    let rows = snapshot.trait_rows().await?;
    // Read only: dropping the snapshot ends the transaction and releases it.
    drop(snapshot);

    let mut by_experiment: HashMap<i64, Vec<Individual>> = HashMap::new();
    for r in rows {
        let mut traits = [None; Trait::COUNT];
        traits[Trait::FITNESS.index()] = r.fitness;
        for (k, v) in r.traits.into_iter().enumerate() {
            traits[k + 1] = v;
        }
        by_experiment
            .entry(r.experiment_id)
            .or_default()
            .push(Individual {
                id: r.id,
                generation: r.generation,
                position: r.position,
                parents: r.parents,
                shares: r.shares.map(|s| Shares {
                    body: s.body,
                    brain: s.brain,
                }),
                status: r.status,
                traits,
            });
    }
    let mut runs = Vec::with_capacity(experiments.len());
    for e in experiments {
        let (engine, code_version, config) = (e.engine, e.code_version, e.config_text);
        let mut run = Run::new(
            db.path().to_path_buf(),
            e.id,
            e.name,
            e.encoding,
            e.fitness,
            e.run,
            e.seed,
            e.population_size,
            e.generations,
            e.finished,
            by_experiment.remove(&e.id).unwrap_or_default(),
        );
        run.engine = engine;
        run.code_version = code_version;
        run.config = config;
        runs.push(run);
    }
    if let Some(orphan) = by_experiment.keys().min() {
        return Err(AnalysisError::Database(lineage::Error::BadData {
            path: db.path().to_path_buf(),
            what: format!("individuals refer to experiment {orphan}, which does not exist"),
        }));
    }
    Ok(runs)
}

/// Opens and reads every database, in the order given; a file given twice is read once, so that its runs are
/// not counted twice.
pub async fn load_all(paths: &[impl AsRef<Path>]) -> Result<Dataset> {
    let mut dataset = Dataset::default();
    let mut seen = Vec::new();
    for p in paths {
        let canonical =
            std::fs::canonicalize(p.as_ref()).unwrap_or_else(|_| p.as_ref().to_path_buf());
        if seen.contains(&canonical) {
            continue;
        }
        seen.push(canonical);
        let db = Database::open(p.as_ref()).await?;
        dataset.runs.extend(load(&db).await?);
        db.close().await;
    }
    Ok(dataset)
}
