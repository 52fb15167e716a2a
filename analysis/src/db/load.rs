//! Loading every run of a database into a [`Dataset`], in one read transaction.

use super::Database;
use crate::dataset::{Dataset, Environments, Individual, Run};
use crate::error::{AnalysisError, Result};
use crate::traits::Trait;
use robot::Shares;
use sim::environments::MAX_ENVIRONMENTS;
use std::collections::HashMap;
use std::path::Path;

/// Reads every run of one database from a single snapshot.
pub async fn load(db: &Database) -> Result<Vec<Run>> {
    let mut snapshot = db.snapshot().await?;
    let experiments = snapshot.experiments().await?;
    let rows = snapshot.trait_rows().await?;
    let per_environment = snapshot.environment_results().await?;
    // Read only: dropping the snapshot ends the transaction and releases it.
    drop(snapshot);
    let experiment_of: HashMap<i64, i64> = rows.iter().map(|r| (r.id, r.experiment_id)).collect();
    let mut environments = environments_by_experiment(db.path(), &experiment_of, per_environment)?;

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
        run.environments = environments.remove(&e.id).unwrap_or_default();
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

/// The stored evaluations in environments, per experiment: the list's names by index and each
/// individual's traits in each (fitness first, as an individual's).
fn environments_by_experiment(
    path: &Path,
    experiment_of: &HashMap<i64, i64>,
    rows: Vec<lineage::EnvironmentRow>,
) -> Result<HashMap<i64, Environments>> {
    let bad = |what: String| {
        AnalysisError::Database(lineage::Error::BadData {
            path: path.to_path_buf(),
            what,
        })
    };
    let mut out: HashMap<i64, Environments> = HashMap::new();
    for r in rows {
        let Some(&experiment) = experiment_of.get(&r.individual_id) else {
            return Err(bad(format!(
                "an environment result refers to individual {}, which does not exist",
                r.individual_id
            )));
        };
        let e = out.entry(experiment).or_default();
        let k = r.environment as usize;
        if k >= MAX_ENVIRONMENTS {
            return Err(bad(format!(
                "individual {} has a result in environment {k}; a list has at most {MAX_ENVIRONMENTS} entries",
                r.individual_id
            )));
        }
        if e.names.len() <= k {
            e.names.resize(k + 1, String::new());
        }
        if e.names[k].is_empty() {
            e.names[k] = r.name.clone();
        } else if e.names[k] != r.name {
            return Err(bad(format!(
                "environment {k} of experiment {experiment} is named both {:?} and {:?}",
                e.names[k], r.name
            )));
        }
        let values = e.values.entry(r.individual_id).or_default();
        if values.len() <= k {
            values.resize(k + 1, None);
        }
        values[k] = (r.status == lineage::Status::Ok).then(|| {
            let mut traits = [None; Trait::COUNT];
            traits[Trait::FITNESS.index()] = r.fitness.filter(|v| v.is_finite());
            for (j, v) in r.traits.into_iter().enumerate() {
                traits[j + 1] = v.filter(|v| v.is_finite());
            }
            traits
        });
    }
    if let Some((experiment, e)) = out
        .iter()
        .find(|(_, e)| e.names.iter().any(String::is_empty))
    {
        return Err(bad(format!(
            "experiment {experiment} has results in environments {:?} with a gap in their indices",
            e.names
        )));
    }
    Ok(out)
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
