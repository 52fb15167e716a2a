//! Loading every run of a database into a [`Dataset`], in one read transaction.

use super::Database;
use crate::dataset::{Dataset, Individual, Run, Status};
use crate::error::{AnalysisError, Result};
use crate::traits::Trait;
use sqlx::Row;
use std::collections::HashMap;
use std::path::Path;

/// Position of the first trait in the individuals query.
const FIRST_TRAIT_COLUMN: usize = 7;

/// Reads every run of one database from a single snapshot.
pub async fn load(db: &Database) -> Result<Vec<Run>> {
    let mut tx = db.snapshot().await?;
    let experiments = sqlx::query(
        "SELECT id, name, encoding, run, seed, population_size, generations, finished_at
         FROM experiments ORDER BY id",
    )
    .fetch_all(&mut *tx)
    .await
    .map_err(|e| db.error(e))?;
    let columns: Vec<String> = Trait::ALL
        .iter()
        .map(|t| format!("CAST({0} AS REAL) AS {0}", t.name()))
        .collect();
    let sql = format!(
        "SELECT id, experiment_id, generation, position, parent1_id, parent2_id, status, {}
         FROM individuals ORDER BY experiment_id, generation, position",
        columns.join(", ")
    );
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .fetch_all(&mut *tx)
        .await
        .map_err(|e| db.error(e))?;
    // Read only: nothing to commit, and ending the transaction releases the snapshot.
    tx.rollback().await.map_err(|e| db.error(e))?;

    let mut by_experiment: HashMap<i64, Vec<Individual>> = HashMap::new();
    for r in &rows {
        let experiment: i64 = r.try_get(1).map_err(|e| db.error(e))?;
        by_experiment
            .entry(experiment)
            .or_default()
            .push(individual(r).map_err(|e| match e {
                RowError::Sql(s) => db.error(s),
                RowError::Bad(what) => AnalysisError::BadData {
                    path: db.path().to_path_buf(),
                    what,
                },
            })?);
    }
    let mut runs = Vec::with_capacity(experiments.len());
    for e in &experiments {
        let get_i64 = |c: &str| e.try_get::<i64, _>(c).map_err(|s| db.error(s));
        let id = get_i64("id")?;
        runs.push(Run::new(
            db.path().to_path_buf(),
            id,
            e.try_get("name").map_err(|s| db.error(s))?,
            e.try_get("encoding").map_err(|s| db.error(s))?,
            non_negative(db.path(), "experiments.run", get_i64("run")?)?,
            // Stored as the i64 bit pattern of a u64.
            get_i64("seed")? as u64,
            non_negative(
                db.path(),
                "experiments.population_size",
                get_i64("population_size")?,
            )?,
            non_negative(
                db.path(),
                "experiments.generations",
                get_i64("generations")?,
            )?,
            e.try_get::<Option<String>, _>("finished_at")
                .map_err(|s| db.error(s))?
                .is_some(),
            by_experiment.remove(&id).unwrap_or_default(),
        ));
    }
    if let Some(orphan) = by_experiment.keys().min() {
        return Err(AnalysisError::BadData {
            path: db.path().to_path_buf(),
            what: format!("individuals refer to experiment {orphan}, which does not exist"),
        });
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

enum RowError {
    Sql(sqlx::Error),
    Bad(String),
}

impl From<sqlx::Error> for RowError {
    fn from(e: sqlx::Error) -> Self {
        RowError::Sql(e)
    }
}

/// One row of the individuals query, read by column position (in the order of the SELECT) because looking up
/// names per row dominates the time of reading a large database.
fn individual(r: &sqlx::sqlite::SqliteRow) -> Result<Individual, RowError> {
    let id: i64 = r.try_get(0)?;
    let status: &str = r.try_get(6)?;
    let status = Status::parse(status).ok_or_else(|| {
        RowError::Bad(format!("individual {id} has an unknown status {status:?}"))
    })?;
    let generation: i64 = r.try_get(2)?;
    let position: i64 = r.try_get(3)?;
    let (Ok(generation), Ok(position)) = (u32::try_from(generation), u32::try_from(position))
    else {
        return Err(RowError::Bad(format!(
            "individual {id} has generation {generation} and position {position}; both must be non-negative"
        )));
    };
    let parents: Vec<i64> = [4, 5]
        .into_iter()
        .map(|c| r.try_get::<Option<i64>, _>(c))
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    let mut traits = [None; Trait::COUNT];
    for t in Trait::ALL {
        traits[t.index()] = r
            .try_get::<Option<f64>, _>(FIRST_TRAIT_COLUMN + t.index())?
            .filter(|v| v.is_finite());
    }
    Ok(Individual {
        id,
        generation,
        position,
        parents,
        status,
        traits,
    })
}

fn non_negative(path: &Path, column: &str, v: i64) -> Result<u32> {
    u32::try_from(v).map_err(|_| AnalysisError::BadData {
        path: path.to_path_buf(),
        what: format!("{column} is {v}, not a count"),
    })
}
