//! The read-only snapshot API: analysis, tools and tests read run databases through it, and it never writes
//! (no migration, no `-wal` or `-shm` file), so reading a colleague's results changes nothing on disk.

use crate::identify::{Identity, identify, read_only_pool};
use crate::rows::{
    EnvironmentRow, ExperimentRow, FailureCode, GenerationRow, IndividualRow, ParentShares, Status,
};
use crate::{Error, Result};
use evaluation::{TRAITS, TraitDescriptor};
use sqlx::sqlite::SqliteRow;
use sqlx::{Column as _, Row, SqliteConnection, SqlitePool, ValueRef};
use std::path::{Path, PathBuf};

/// A read-only handle on one heredity database.
pub struct Reader {
    path: PathBuf,
    pool: SqlitePool,
    schema: i64,
}

/// One consistent view of a database: every query sees the same snapshot, even while a run is being written.
pub struct Snapshot<'r> {
    reader: &'r Reader,
    tx: sqlx::Transaction<'static, sqlx::Sqlite>,
}

/// A stored value column: the fitness or a trait of the schema (never text from a user, so never SQL).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Column {
    /// The `fitness` column.
    Fitness,
    /// A trait column.
    Trait(&'static TraitDescriptor),
}

impl Column {
    fn name(self) -> &'static str {
        match self {
            Column::Fitness => "fitness",
            Column::Trait(t) => t.name,
        }
    }
}

/// One individual's evaluation, as analysis reads it.
#[derive(Debug, Clone, PartialEq)]
pub struct TraitRow {
    /// Row id.
    pub id: i64,
    /// Its experiment run.
    pub experiment_id: i64,
    /// Generation index.
    pub generation: u32,
    /// Index within its generation.
    pub position: u32,
    /// Parents' row ids (none in generation 0).
    pub parents: Vec<i64>,
    /// The first parent's shares of it, when stored (none in generation 0 and before schema 4).
    pub shares: Option<ParentShares>,
    /// Evaluation status.
    pub status: Status,
    /// Fitness, when stored and finite.
    pub fitness: Option<f64>,
    /// Trait values in [`evaluation::TRAITS`] order, when stored and finite.
    pub traits: Vec<Option<f64>>,
}

/// One of the best individuals of a generation.
#[derive(Debug, Clone, PartialEq)]
pub struct Best {
    /// Experiment name.
    pub experiment: String,
    /// Encoding.
    pub encoding: String,
    /// Run index.
    pub run: u32,
    /// Generation.
    pub generation: u32,
    /// Rank within the generation, 1 = best.
    pub rank: u32,
    /// Row id.
    pub id: i64,
    /// The value ranked by.
    pub value: f64,
    /// Fitness.
    pub fitness: Option<f64>,
}

/// One individual of an ancestry.
#[derive(Debug, Clone, PartialEq)]
pub struct Ancestor {
    /// Row id.
    pub id: i64,
    /// Generation index.
    pub generation: u32,
    /// Index within its generation.
    pub position: u32,
    /// Parents' row ids.
    pub parents: Vec<i64>,
    /// Evaluation status.
    pub status: Status,
    /// Fitness, when evaluated.
    pub fitness: Option<f64>,
    /// The column asked for, when evaluated.
    pub value: Option<f64>,
}

/// A value of an exported cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// NULL.
    Null,
    /// An integer.
    Int(i64),
    /// A seed (u64, stored as its i64 bit pattern).
    Seed(u64),
    /// A real.
    Real(f64),
    /// Text.
    Text(String),
}

/// A table for export: every individual with its experiment, traits and parents, or every result in an
/// environment, as named columns.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportTable {
    /// Column names.
    pub header: Vec<String>,
    /// The rows, in experiment, generation and position order (and environment, for environment results).
    pub rows: Vec<Vec<Value>>,
}

impl Reader {
    /// Opens `path` read-only and checks that heredity wrote it with a schema this build knows.
    pub async fn open(path: &Path) -> Result<Reader> {
        Reader::open_if_heredity(path)
            .await?
            .ok_or_else(|| Error::NotHeredity {
                path: path.to_path_buf(),
                reason: "it has no meta table".into(),
            })
    }

    /// [`Reader::open`], but `None` for an SQLite file without any table (an empty file counts).
    pub(crate) async fn open_if_heredity(path: &Path) -> Result<Option<Reader>> {
        if path.is_dir() {
            return Err(Error::Directory {
                path: path.to_path_buf(),
            });
        }
        if !path.is_file() {
            return Err(Error::Missing {
                path: path.to_path_buf(),
            });
        }
        let pool = read_only_pool(path).await?;
        let mut conn = pool
            .acquire()
            .await
            .map_err(|e| Error::sql(path, "cannot open it read-only", e))?;
        let schema = match identify(path, &mut conn).await? {
            Identity::Heredity { schema } => schema,
            Identity::Empty => {
                drop(conn);
                pool.close().await;
                return Ok(None);
            }
        };
        drop(conn);
        Ok(Some(Reader {
            path: path.to_path_buf(),
            pool,
            schema,
        }))
    }

    /// The file it reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version stored in the database.
    pub fn schema(&self) -> i64 {
        self.schema
    }

    /// Starts a read transaction.
    pub async fn snapshot(&self) -> Result<Snapshot<'_>> {
        let tx = self
            .pool
            .begin()
            .await
            .map_err(|e| Error::sql(&self.path, "cannot start a read", e))?;
        Ok(Snapshot { reader: self, tx })
    }

    /// Closes the connection.
    pub async fn close(self) {
        self.pool.close().await;
    }
}

/// Every experiment row, in id order (schema-1 databases have no fitness column: their fitness was speed).
pub(crate) async fn experiment_rows(
    path: &Path,
    conn: &mut SqliteConnection,
    schema: i64,
) -> Result<Vec<ExperimentRow>> {
    let fitness = if schema >= 2 { "fitness" } else { "'speed'" };
    let engine = if schema >= 3 { "engine" } else { "NULL" };
    let sql = format!(
        "SELECT id, name, encoding, run, runs, seed, population_size, generations, {fitness} AS fitness,
                config, config_json, code_version, finished_at, {engine} AS engine
         FROM experiments ORDER BY id"
    );
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .fetch_all(&mut *conn)
        .await
        .map_err(|e| Error::sql(path, "cannot read the experiments", e))?;
    rows.iter().map(|r| experiment(path, r)).collect()
}

fn experiment(path: &Path, r: &SqliteRow) -> Result<ExperimentRow> {
    let e = |e| Error::sql(path, "cannot read an experiment", e);
    let count = |column: &str| -> Result<u32> {
        let v: i64 = r.try_get(column).map_err(e)?;
        u32::try_from(v)
            .map_err(|_| Error::bad(path, format!("experiments.{column} is {v}, not a count")))
    };
    Ok(ExperimentRow {
        id: r.try_get("id").map_err(e)?,
        name: r.try_get("name").map_err(e)?,
        encoding: r.try_get("encoding").map_err(e)?,
        run: count("run")?,
        runs: count("runs")?,
        // Stored as the i64 bit pattern of a u64.
        seed: r.try_get::<i64, _>("seed").map_err(e)? as u64,
        population_size: count("population_size")?,
        generations: count("generations")?,
        fitness: r.try_get("fitness").map_err(e)?,
        config_text: r.try_get("config").map_err(e)?,
        config_json: r.try_get("config_json").map_err(e)?,
        code_version: r.try_get("code_version").map_err(e)?,
        finished: r
            .try_get::<Option<String>, _>("finished_at")
            .map_err(e)?
            .is_some(),
        engine: r.try_get("engine").map_err(e)?,
    })
}

/// The first parent's share columns, as NULL before schema 4 added them.
fn share_columns(schema: i64) -> &'static str {
    if schema >= 4 {
        "CAST(parent1_body_share AS REAL) AS parent1_body_share, \
         CAST(parent1_brain_share AS REAL) AS parent1_brain_share"
    } else {
        "NULL AS parent1_body_share, NULL AS parent1_brain_share"
    }
}

/// The `failure` and `failure_code` columns of a row: the text and its code, if it failed (a code this
/// build does not know, or none before schema 2, as `None`).
type StoredFailure = Option<(Option<FailureCode>, String)>;

fn stored_failure(r: &SqliteRow) -> std::result::Result<StoredFailure, sqlx::Error> {
    let Some(text) = r.try_get::<Option<String>, _>("failure")? else {
        return Ok(None);
    };
    let code: Option<String> = r.try_get("failure_code")?;
    Ok(Some((code.as_deref().and_then(FailureCode::parse), text)))
}

/// `CAST(col AS REAL) AS col` for the fitness and every trait, in schema order.
fn real_columns(prefix: &str) -> String {
    std::iter::once("fitness")
        .chain(TRAITS.iter().map(|t| t.name))
        .map(|c| format!("CAST({prefix}{c} AS REAL) AS {c}"))
        .collect::<Vec<_>>()
        .join(", ")
}

impl Snapshot<'_> {
    fn path(&self) -> &Path {
        &self.reader.path
    }

    fn err(&self, doing: &'static str) -> impl FnOnce(sqlx::Error) -> Error + '_ {
        move |e| Error::sql(self.path(), doing, e)
    }

    async fn fetch(&mut self, sql: String, doing: &'static str) -> Result<Vec<SqliteRow>> {
        let path = self.reader.path.clone();
        sqlx::query(sqlx::AssertSqlSafe(sql))
            .fetch_all(&mut *self.tx)
            .await
            .map_err(|e| Error::sql(&path, doing, e))
    }

    /// Every experiment run, in id order.
    pub async fn experiments(&mut self) -> Result<Vec<ExperimentRow>> {
        let schema = self.reader.schema;
        experiment_rows(&self.reader.path, &mut self.tx, schema).await
    }

    /// Every generation row, in experiment and generation order.
    pub async fn generations(&mut self) -> Result<Vec<GenerationRow>> {
        let rows = self
            .fetch(
                "SELECT experiment_id, generation, encoding_state, completed_at, wall_seconds, master_seconds
                 FROM generations
                 ORDER BY experiment_id, generation"
                    .into(),
                "cannot read the generations",
            )
            .await?;
        rows.iter()
            .map(|r| {
                let e = |e| Error::sql(self.path(), "cannot read a generation", e);
                let g: i64 = r.try_get("generation").map_err(e)?;
                Ok(GenerationRow {
                    experiment_id: r.try_get("experiment_id").map_err(e)?,
                    generation: self.count("generations.generation", g)?,
                    encoding_state: r.try_get("encoding_state").map_err(e)?,
                    completed: r
                        .try_get::<Option<String>, _>("completed_at")
                        .map_err(e)?
                        .is_some(),
                    wall_seconds: r.try_get("wall_seconds").map_err(e)?,
                    master_seconds: r.try_get("master_seconds").map_err(e)?,
                })
            })
            .collect()
    }

    fn count(&self, what: &str, v: i64) -> Result<u32> {
        u32::try_from(v).map_err(|_| Error::bad(self.path(), format!("{what} is {v}, not a count")))
    }

    fn status(&self, id: i64, s: &str) -> Result<Status> {
        Status::parse(s).ok_or_else(|| {
            Error::bad(
                self.path(),
                format!("individual {id} has an unknown status {s:?}"),
            )
        })
    }

    /// The stored shares of individual `id`: both or neither, each in [0, 1].
    fn shares(
        &self,
        id: i64,
        body: Option<f64>,
        brain: Option<f64>,
    ) -> Result<Option<ParentShares>> {
        match (body, brain) {
            (None, None) => Ok(None),
            (Some(body), Some(brain))
                if (0.0..=1.0).contains(&body) && (0.0..=1.0).contains(&brain) =>
            {
                Ok(Some(ParentShares { body, brain }))
            }
            _ => Err(Error::bad(
                self.path(),
                format!(
                    "individual {id} has parent shares body {body:?} and brain {brain:?}; both must be in [0, 1], or neither stored"
                ),
            )),
        }
    }

    /// Generation and position of individual `id`, checked non-negative.
    fn place(&self, id: i64, generation: i64, position: i64) -> Result<(u32, u32)> {
        match (u32::try_from(generation), u32::try_from(position)) {
            (Ok(g), Ok(p)) => Ok((g, p)),
            _ => Err(Error::bad(
                self.path(),
                format!(
                    "individual {id} has generation {generation} and position {position}; both must be non-negative"
                ),
            )),
        }
    }

    /// Every individual's evaluation, in experiment, generation and position order (non-finite values as none).
    pub async fn trait_rows(&mut self) -> Result<Vec<TraitRow>> {
        let sql = format!(
            "SELECT id, experiment_id, generation, position, parent1_id, parent2_id, status, {}, {}
             FROM individuals ORDER BY experiment_id, generation, position",
            share_columns(self.reader.schema),
            real_columns("")
        );
        let rows = self.fetch(sql, "cannot read the individuals").await?;
        // Read by position (the SELECT's order): looking names up per row dominates reading a large database.
        const FIRST_SHARE: usize = 7;
        const FIRST_VALUE: usize = 9;
        let mut out = Vec::with_capacity(rows.len());
        for r in &rows {
            let e = |e| Error::sql(self.path(), "cannot read an individual", e);
            let id: i64 = r.try_get(0).map_err(e)?;
            let status: &str = r.try_get(6).map_err(e)?;
            let status = self.status(id, status)?;
            let (generation, position) =
                self.place(id, r.try_get(2).map_err(e)?, r.try_get(3).map_err(e)?)?;
            let parents = [4, 5]
                .into_iter()
                .map(|c| r.try_get::<Option<i64>, _>(c))
                .collect::<Result<Vec<_>, _>>()
                .map_err(e)?
                .into_iter()
                .flatten()
                .collect();
            let value = |k: usize| -> Result<Option<f64>> {
                Ok(r.try_get::<Option<f64>, _>(FIRST_VALUE + k)
                    .map_err(|e| Error::sql(self.path(), "cannot read a trait", e))?
                    .filter(|v| v.is_finite()))
            };
            let shares = self.shares(
                id,
                r.try_get(FIRST_SHARE).map_err(e)?,
                r.try_get(FIRST_SHARE + 1).map_err(e)?,
            )?;
            out.push(TraitRow {
                id,
                experiment_id: r.try_get(1).map_err(e)?,
                generation,
                position,
                parents,
                shares,
                status,
                fitness: value(0)?,
                traits: (0..TRAITS.len())
                    .map(|k| value(k + 1))
                    .collect::<Result<_>>()?,
            });
        }
        Ok(out)
    }

    /// Every individual with every column the determinism contract covers, in id order.
    pub async fn individuals(&mut self) -> Result<Vec<IndividualRow>> {
        let code = if self.reader.schema >= 2 {
            "failure_code"
        } else {
            "NULL"
        };
        let sql = format!(
            "SELECT id, experiment_id, generation, position, parent1_id, parent2_id, genotype, eval_seed,
                    status, failure, {code} AS failure_code, attempts, {}, {}
             FROM individuals ORDER BY id",
            share_columns(self.reader.schema),
            real_columns("")
        );
        let rows = self.fetch(sql, "cannot read the individuals").await?;
        rows.iter()
            .map(|r| {
                let e = |e| Error::sql(self.path(), "cannot read an individual", e);
                let id: i64 = r.try_get("id").map_err(e)?;
                let (generation, position) = self.place(
                    id,
                    r.try_get("generation").map_err(e)?,
                    r.try_get("position").map_err(e)?,
                )?;
                let parents = match (
                    r.try_get::<Option<i64>, _>("parent1_id").map_err(e)?,
                    r.try_get::<Option<i64>, _>("parent2_id").map_err(e)?,
                ) {
                    (Some(a), Some(b)) => Some((a, b)),
                    (None, None) => None,
                    _ => {
                        return Err(Error::bad(
                            self.path(),
                            format!("individual {id} has one parent"),
                        ));
                    }
                };
                let failure = stored_failure(r).map_err(e)?;
                let status: String = r.try_get("status").map_err(e)?;
                let attempts: i64 = r.try_get("attempts").map_err(e)?;
                let shares = self.shares(
                    id,
                    r.try_get("parent1_body_share").map_err(e)?,
                    r.try_get("parent1_brain_share").map_err(e)?,
                )?;
                Ok(IndividualRow {
                    id,
                    experiment_id: r.try_get("experiment_id").map_err(e)?,
                    generation,
                    position,
                    parents,
                    shares,
                    genotype: r.try_get("genotype").map_err(e)?,
                    eval_seed: r.try_get::<i64, _>("eval_seed").map_err(e)? as u64,
                    status: self.status(id, &status)?,
                    failure,
                    fitness: r.try_get("fitness").map_err(e)?,
                    traits: TRAITS
                        .iter()
                        .map(|t| r.try_get::<Option<f64>, _>(t.name))
                        .collect::<Result<_, _>>()
                        .map_err(e)?,
                    attempts: self.count("individuals.attempts", attempts)?,
                })
            })
            .collect()
    }

    /// Every evaluation in an environment of a list, by individual and environment (none before schema 5
    /// and in experiments without a list).
    pub async fn environment_results(&mut self) -> Result<Vec<EnvironmentRow>> {
        if self.reader.schema < 5 {
            return Ok(Vec::new());
        }
        let sql = format!(
            "SELECT individual_id, environment, name, status, failure, failure_code, attempts, {}
             FROM environment_results ORDER BY individual_id, environment",
            real_columns("")
        );
        let rows = self
            .fetch(sql, "cannot read the environment results")
            .await?;
        rows.iter()
            .map(|r| {
                let e = |e| Error::sql(self.path(), "cannot read an environment result", e);
                let id: i64 = r.try_get("individual_id").map_err(e)?;
                let index: i64 = r.try_get("environment").map_err(e)?;
                let status: String = r.try_get("status").map_err(e)?;
                let status = self.status(id, &status)?;
                if status == Status::Pending {
                    return Err(Error::bad(
                        self.path(),
                        format!("individual {id} has a pending result in environment {index}"),
                    ));
                }
                let failure = stored_failure(r).map_err(e)?;
                let attempts: i64 = r.try_get("attempts").map_err(e)?;
                Ok(EnvironmentRow {
                    individual_id: id,
                    environment: self.count("environment_results.environment", index)?,
                    name: r.try_get("name").map_err(e)?,
                    status,
                    failure,
                    fitness: r.try_get("fitness").map_err(e)?,
                    traits: TRAITS
                        .iter()
                        .map(|t| r.try_get::<Option<f64>, _>(t.name))
                        .collect::<Result<_, _>>()
                        .map_err(e)?,
                    attempts: self.count("environment_results.attempts", attempts)?,
                })
            })
            .collect()
    }

    /// The `top` individuals with the highest `by` in each generation of each run (ties by lower id).
    pub async fn best(&mut self, top: u32, by: Column) -> Result<Vec<Best>> {
        let sql = format!(
            "SELECT e.name, e.encoding, e.run, b.generation, b.rank, b.id, b.value, b.fitness FROM (
                 SELECT i.experiment_id, i.generation, i.id, CAST(i.{0} AS REAL) AS value,
                        CAST(i.fitness AS REAL) AS fitness,
                        ROW_NUMBER() OVER (PARTITION BY i.experiment_id, i.generation
                                           ORDER BY i.{0} DESC, i.id) AS rank
                 FROM individuals i WHERE i.status = 'ok' AND i.{0} IS NOT NULL
             ) b JOIN experiments e ON e.id = b.experiment_id
             WHERE b.rank <= {top} ORDER BY b.experiment_id, b.generation, b.rank",
            by.name()
        );
        let rows = self.fetch(sql, "cannot rank the individuals").await?;
        rows.iter()
            .map(|r| {
                Ok(Best {
                    experiment: r.try_get("name")?,
                    encoding: r.try_get("encoding")?,
                    run: r.try_get::<i64, _>("run")?.max(0) as u32,
                    generation: r.try_get::<i64, _>("generation")?.max(0) as u32,
                    rank: r.try_get::<i64, _>("rank")?.max(0) as u32,
                    id: r.try_get("id")?,
                    value: r.try_get("value")?,
                    fitness: r.try_get("fitness")?,
                })
            })
            .collect::<Result<Vec<_>, sqlx::Error>>()
            .map_err(self.err("cannot rank the individuals"))
    }

    /// The ancestors of `id` up to `depth` generations back (the individual included), with `shown`.
    pub async fn ancestry(&mut self, id: i64, depth: u32, shown: Column) -> Result<Vec<Ancestor>> {
        let sql = format!(
            "WITH RECURSIVE ancestry(id, depth) AS (
                 SELECT {id}, 0
                 UNION
                 SELECT p.parent_id, a.depth + 1 FROM parentage p JOIN ancestry a ON p.child_id = a.id
                 WHERE a.depth < {depth}
             )
             SELECT i.id, i.generation, i.position, i.parent1_id, i.parent2_id, i.status,
                    CAST(i.fitness AS REAL) AS fitness, CAST(i.{} AS REAL) AS shown
             FROM individuals i WHERE i.id IN (SELECT id FROM ancestry)",
            shown.name()
        );
        let rows = self.fetch(sql, "cannot walk the ancestry").await?;
        let bad = || {
            Error::bad(
                self.path(),
                "an ancestor has a bad status, generation or position",
            )
        };
        let mut out = Vec::with_capacity(rows.len());
        for r in &rows {
            let e = |e| Error::sql(self.path(), "cannot read an ancestor", e);
            let status: String = r.try_get("status").map_err(e)?;
            out.push(Ancestor {
                id: r.try_get("id").map_err(e)?,
                generation: u32::try_from(r.try_get::<i64, _>("generation").map_err(e)?)
                    .map_err(|_| bad())?,
                position: u32::try_from(r.try_get::<i64, _>("position").map_err(e)?)
                    .map_err(|_| bad())?,
                parents: [
                    r.try_get::<Option<i64>, _>("parent1_id").map_err(e)?,
                    r.try_get::<Option<i64>, _>("parent2_id").map_err(e)?,
                ]
                .into_iter()
                .flatten()
                .collect(),
                status: Status::parse(&status).ok_or_else(bad)?,
                fitness: r.try_get("fitness").map_err(e)?,
                value: r.try_get("shown").map_err(e)?,
            });
        }
        if !out.iter().any(|a| a.id == id) {
            return Err(Error::UnknownIndividual {
                path: self.path().to_path_buf(),
                id,
            });
        }
        Ok(out)
    }

    /// Every individual with its experiment, status, fitness, traits and evaluation details.
    pub async fn export(&mut self) -> Result<ExportTable> {
        let code = if self.reader.schema >= 2 {
            "i.failure_code"
        } else {
            "NULL"
        };
        let sql = format!(
            "SELECT e.name AS experiment, e.encoding, e.run, i.experiment_id, i.id, i.generation, i.position,
                    i.parent1_id, i.parent2_id, i.status, i.failure, {code} AS failure_code, {}, i.eval_seed,
                    i.attempts, i.worker, i.wall_seconds, i.evaluated_at
             FROM individuals i JOIN experiments e ON e.id = i.experiment_id
             ORDER BY i.experiment_id, i.generation, i.position",
            real_columns("i.")
        );
        let rows = self.fetch(sql, "cannot read the individuals").await?;
        let header = [
            "experiment",
            "encoding",
            "run",
            "experiment_id",
            "id",
            "generation",
            "position",
            "parent1_id",
            "parent2_id",
            "status",
            "failure",
            "failure_code",
            "fitness",
        ]
        .into_iter()
        .chain(TRAITS.iter().map(|t| t.name))
        .chain([
            "eval_seed",
            "attempts",
            "worker",
            "wall_seconds",
            "evaluated_at",
        ])
        .map(String::from)
        .collect();
        let rows = cells(&rows).map_err(self.err("cannot read the individuals"))?;
        Ok(ExportTable { header, rows })
    }

    /// Every individual's evaluation in each environment of its experiment's list (none in a database
    /// without lists), with the individual's experiment, generation and position, in experiment,
    /// generation, position and environment order.
    pub async fn export_environments(&mut self) -> Result<ExportTable> {
        let header = [
            "experiment",
            "encoding",
            "run",
            "experiment_id",
            "id",
            "generation",
            "position",
            "environment",
            "name",
            "status",
            "failure",
            "failure_code",
            "fitness",
        ]
        .into_iter()
        .chain(TRAITS.iter().map(|t| t.name))
        .chain(["attempts", "worker", "wall_seconds"])
        .map(String::from)
        .collect();
        if self.reader.schema < 5 {
            return Ok(ExportTable {
                header,
                rows: Vec::new(),
            });
        }
        let sql = format!(
            "SELECT e.name AS experiment, e.encoding, e.run, i.experiment_id, i.id, i.generation, i.position,
                    r.environment, r.name, r.status, r.failure, r.failure_code, {}, r.attempts, r.worker,
                    r.wall_seconds
             FROM environment_results r
             JOIN individuals i ON i.id = r.individual_id
             JOIN experiments e ON e.id = i.experiment_id
             ORDER BY i.experiment_id, i.generation, i.position, r.environment",
            real_columns("r.")
        );
        let rows = self
            .fetch(sql, "cannot read the environment results")
            .await?;
        let rows = cells(&rows).map_err(self.err("cannot read the environment results"))?;
        Ok(ExportTable { header, rows })
    }
}

/// Every cell of `rows`.
fn cells(rows: &[SqliteRow]) -> Result<Vec<Vec<Value>>, sqlx::Error> {
    rows.iter()
        .map(|r| (0..r.columns().len()).map(|k| value(r, k)).collect())
        .collect()
}

/// One cell: NULL, an integer (seeds as u64), a real or text.
pub(crate) fn value(r: &SqliteRow, k: usize) -> Result<Value, sqlx::Error> {
    if r.try_get_raw(k)?.is_null() {
        return Ok(Value::Null);
    }
    if let Ok(v) = r.try_get::<i64, _>(k) {
        if r.columns()[k].name() == "eval_seed" {
            return Ok(Value::Seed(v as u64));
        }
        return Ok(Value::Int(v));
    }
    if let Ok(v) = r.try_get::<f64, _>(k) {
        return Ok(Value::Real(v));
    }
    Ok(Value::Text(r.try_get::<String, _>(k)?))
}
