//! The master's write API: one handle on one run database.
//!
//! Offspring are written (in one transaction per generation) before they are dispatched, so a crash never loses
//! a genotype; results are written in batches, each batch one transaction.

use crate::identify::{Identity, identify_file};
use crate::read::experiment_rows;
use crate::rows::{
    EnvironmentRecord, EvalRecord, ExperimentRow, Failure, NewExperiment, NewIndividual,
    StoredIndividual,
};
use crate::{Error, Result, Status};
use evaluation::schema::Storage;
use evaluation::{TRAITS, Traits};
use sqlx::sqlite::{
    SqliteArguments, SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteRow,
    SqliteSynchronous,
};
use sqlx::{QueryBuilder, Row, SqlitePool};
use std::path::{Path, PathBuf};
use std::time::Duration;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

/// Rows per multi-row INSERT (well under SQLite's bound-parameter limit).
const INSERT_CHUNK: usize = 100;

/// Where a generation goes in a database written one run after another ([`Store::placement`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Placement {
    /// The id of the individual at position 0; position `p` has `first_id + p`.
    pub first_id: i64,
    /// The run's population: its generations' sizes.
    pub population: u64,
    /// The rowid of the generation's row in `generations`.
    pub generation_rowid: i64,
}

/// A writing handle on one run database.
#[derive(Clone)]
pub struct Store {
    path: PathBuf,
    pool: SqlitePool,
    update_result: String,
    insert_environment_result: String,
}

type Query<'q> = sqlx::query::Query<'q, sqlx::Sqlite, SqliteArguments>;

/// The statement that stores one evaluation, its trait columns from the trait schema.
fn update_result_sql() -> String {
    let traits: String = TRAITS.iter().map(|t| format!("{} = ?, ", t.name)).collect();
    format!(
        "UPDATE individuals SET status = ?, failure = ?, failure_code = ?, fitness = ?, {traits}\
         attempts = ?, worker = ?, wall_seconds = ?, evaluated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
         WHERE id = ?"
    )
}

/// `path` with `suffix` appended to its file name.
fn sibling(path: &Path, suffix: &str) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(suffix);
    PathBuf::from(name)
}

/// The writing pool on `file`, created if missing and migrated to this build's schema; errors name `shown`.
async fn open_migrated(file: &Path, shown: &Path) -> Result<SqlitePool> {
    let options = SqliteConnectOptions::new()
        .filename(file)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        .foreign_keys(true)
        .busy_timeout(Duration::from_secs(10));
    // One writer: SQLite serialises writes anyway, and a single connection never sees SQLITE_BUSY from itself.
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .map_err(|e| Error::sql(shown, "cannot open it", e))?;
    if let Err(e) = MIGRATOR.run(&pool).await {
        // Close before returning: a WAL connection dropped unclosed (or a process exiting with one open)
        // leaves `-wal` and `-shm` files beside a file that was refused (a damaged page found only now).
        pool.close().await;
        return Err(Error::sql(shown, "cannot migrate it", e.into()));
    }
    Ok(pool)
}

/// Migrates an older database on a copy beside it and puts the copy in its place only when every migration
/// succeeded: a migration that fails on a damaged page (or a crash) leaves the original byte for byte as it
/// was. Only for a file nobody writes (no `-wal` beside it), so the copy holds everything.
async fn migrate_a_copy(path: &Path) -> Result<()> {
    let copy = sibling(path, ".migrating");
    let io = |doing, source| Error::Io {
        path: copy.clone(),
        doing,
        source,
    };
    let discard = || {
        for f in [copy.clone(), sibling(&copy, "-wal"), sibling(&copy, "-shm")] {
            let _ = std::fs::remove_file(f);
        }
    };
    discard();
    std::fs::copy(path, &copy).map_err(|e| io("copy the database to migrate it", e))?;
    let migrated = async {
        let pool = open_migrated(&copy, path).await?;
        let checkpoint = sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
            .execute(&pool)
            .await
            .map_err(|e| Error::sql(path, "cannot migrate it", e));
        pool.close().await;
        checkpoint.map(drop)
    }
    .await;
    if let Err(e) = migrated {
        discard();
        return Err(e);
    }
    std::fs::rename(&copy, path).map_err(|e| {
        discard();
        io("put the migrated copy in place", e)
    })
}

/// Refuses a database whose file, or the folder its journal goes in, cannot be written, before anything is
/// read or changed: SQLite would open it read-only and fail only at the first write, after a generation's
/// evaluations had been spent on it. A folder still to be created is left to `create_dir_all`.
fn check_writable(path: &Path) -> Result<()> {
    use rustix::fs::{Access, access};
    use rustix::io::Errno;
    let folder = match path.parent() {
        Some(d) if d.as_os_str().is_empty() => Path::new("."),
        Some(d) => d,
        None => return Ok(()),
    };
    let refused = |what: &str, p: &Path, e: Errno| {
        let why = match e {
            Errno::ROFS => "is on a read-only file system".to_string(),
            Errno::ACCESS | Errno::PERM => "is not writable by this user".to_string(),
            other => format!("cannot be checked ({other})"),
        };
        Error::ReadOnly {
            path: path.to_path_buf(),
            reason: format!("its {what} {} {why}", p.display()),
        }
    };
    if path.exists() {
        access(path, Access::WRITE_OK).map_err(|e| refused("file", path, e))?;
    }
    if folder.is_dir() {
        access(folder, Access::WRITE_OK).map_err(|e| refused("folder", folder, e))?;
    }
    Ok(())
}

/// The statement that stores one evaluation in one environment, its trait columns from the trait schema.
fn insert_environment_result_sql() -> String {
    let names: String = TRAITS.iter().map(|t| format!("{}, ", t.name)).collect();
    let marks = "?, ".repeat(TRAITS.len());
    format!(
        "INSERT INTO environment_results (individual_id, environment, name, status, failure, failure_code,
         fitness, {names}attempts, worker, wall_seconds)
         VALUES (?, ?, ?, ?, ?, ?, ?, {marks}?, ?, ?)"
    )
}

impl Store {
    /// Opens a heredity database, creating and migrating it if it is new (or an empty file).
    ///
    /// An existing file is identified read-only first: a file that is not a heredity database (or one of a
    /// newer schema) is refused before a single byte of it changes.
    pub async fn open(path: &Path) -> Result<Store> {
        if path.is_dir() {
            return Err(Error::Directory {
                path: path.to_path_buf(),
            });
        }
        check_writable(path)?;
        if path.exists() {
            if let Identity::Heredity { schema } = identify_file(path).await?
                && schema < crate::SCHEMA_VERSION
                && !sibling(path, "-wal").exists()
            {
                migrate_a_copy(path).await?;
            }
        } else if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| Error::CreateDir {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let pool = open_migrated(path, path).await?;
        Ok(Store {
            path: path.to_path_buf(),
            pool,
            update_result: update_result_sql(),
            insert_environment_result: insert_environment_result_sql(),
        })
    }

    /// The experiment runs already in the file at `path`, read without writing or creating anything: none when
    /// there is no file or an empty one, an error when it is not a heredity database.
    pub async fn existing_experiments(path: &Path) -> Result<Vec<ExperimentRow>> {
        if !path.exists() {
            return Ok(Vec::new());
        }
        match crate::Reader::open_if_heredity(path).await? {
            None => Ok(Vec::new()),
            Some(reader) => {
                let experiments = reader.snapshot().await?.experiments().await;
                reader.close().await;
                experiments
            }
        }
    }

    fn err(&self, doing: impl Into<String>) -> impl FnOnce(sqlx::Error) -> Error + '_ {
        let doing = doing.into();
        move |e| Error::sql(&self.path, doing, e)
    }

    /// Every experiment run in the database, in id order.
    pub async fn experiments(&self) -> Result<Vec<ExperimentRow>> {
        let mut conn = self.pool.acquire().await.map_err(self.err("connect"))?;
        experiment_rows(&self.path, &mut conn, crate::SCHEMA_VERSION).await
    }

    /// Creates an experiment row and returns its id.
    pub async fn create_experiment(&self, e: &NewExperiment<'_>) -> Result<i64> {
        let id = sqlx::query(
            "INSERT INTO experiments (name, encoding, run, runs, seed, population_size, generations, fitness,
                                      config, config_json, code_version, engine, created_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))",
        )
        .bind(e.name)
        .bind(e.encoding)
        .bind(e.run)
        .bind(e.runs)
        // u64 stored as its i64 bit pattern.
        .bind(e.seed as i64)
        .bind(e.population_size)
        .bind(e.generations)
        .bind(e.fitness.descriptor().name)
        .bind(e.config_text)
        .bind(e.config_json)
        .bind(crate::code_version())
        .bind(e.engine)
        .execute(&self.pool)
        .await
        .map_err(self.err("cannot create the experiment"))?
        .last_insert_rowid();
        Ok(id)
    }

    /// Records that a run's evaluations from now on come from `engine` (a resume with another build, allowed
    /// by the user).
    pub async fn set_engine(&self, experiment_id: i64, engine: &str) -> Result<()> {
        sqlx::query("UPDATE experiments SET engine = ? WHERE id = ?")
            .bind(engine)
            .bind(experiment_id)
            .execute(&self.pool)
            .await
            .map_err(self.err("cannot record the run's engine"))?;
        Ok(())
    }

    /// Marks a run finished.
    pub async fn finish_experiment(&self, experiment_id: i64) -> Result<()> {
        sqlx::query(
            "UPDATE experiments SET finished_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?",
        )
        .bind(experiment_id)
        .execute(&self.pool)
        .await
        .map_err(self.err("cannot mark the run finished"))?;
        Ok(())
    }

    /// Generations of every run marked evaluated.
    pub async fn completed_generations(&self) -> Result<u64> {
        let n: i64 =
            sqlx::query_scalar("SELECT COUNT(*) FROM generations WHERE completed_at IS NOT NULL")
                .fetch_one(&self.pool)
                .await
                .map_err(self.err("cannot count the generations evaluated"))?;
        Ok(n.max(0) as u64)
    }

    /// The highest generation written for a run, if any.
    pub async fn last_generation(&self, experiment_id: i64) -> Result<Option<u32>> {
        let g: Option<i64> =
            sqlx::query_scalar("SELECT MAX(generation) FROM generations WHERE experiment_id = ?")
                .bind(experiment_id)
                .fetch_one(&self.pool)
                .await
                .map_err(self.err("cannot read the last generation"))?;
        g.map(|g| {
            u32::try_from(g)
                .map_err(|_| Error::bad(&self.path, format!("generation {g} is not a count")))
        })
        .transpose()
    }

    /// Writes a whole new generation (its row and every individual) in one transaction; returns the ids in order.
    /// Ids come in insertion order: after the highest id the database holds.
    pub async fn insert_generation(
        &self,
        experiment_id: i64,
        generation: u32,
        encoding_state: Option<&str>,
        individuals: &[NewIndividual],
    ) -> Result<Vec<i64>> {
        let doing = || format!("cannot write generation {generation}");
        let mut tx = self.pool.begin().await.map_err(self.err(doing()))?;
        let ids = self
            .insert_rows(
                &mut tx,
                experiment_id,
                generation,
                None,
                encoding_state,
                individuals,
            )
            .await?;
        tx.commit().await.map_err(self.err(doing()))?;
        Ok(ids)
    }

    /// Where generation `generation` of an experiment goes in a database written one run after another:
    /// every experiment created before it holds `population_size x generations` individuals and
    /// `generations` generation rows, and its own generations come in order, `population_size` each.
    pub async fn placement(&self, experiment_id: i64, generation: u32) -> Result<Placement> {
        let mut conn = self.pool.acquire().await.map_err(self.err("connect"))?;
        self.place(&mut conn, experiment_id, generation).await
    }

    async fn place(
        &self,
        conn: &mut sqlx::SqliteConnection,
        experiment_id: i64,
        generation: u32,
    ) -> Result<Placement> {
        let doing = || format!("cannot place generation {generation}");
        let own =
            sqlx::query("SELECT run, population_size, generations FROM experiments WHERE id = ?")
                .bind(experiment_id)
                .fetch_optional(&mut *conn)
                .await
                .map_err(self.err(doing()))?
                .ok_or_else(|| {
                    Error::bad(
                        &self.path,
                        format!("there is no experiment {experiment_id}"),
                    )
                })?;
        let read = |name: &str| own.try_get::<i64, _>(name).map_err(self.err(doing()));
        let (run, population, generations) =
            (read("run")?, read("population_size")?, read("generations")?);
        let before = sqlx::query(
            "SELECT COALESCE(SUM(population_size * generations), 0), COALESCE(SUM(generations), 0)
             FROM experiments WHERE id < ?",
        )
        .bind(experiment_id)
        .fetch_one(&mut *conn)
        .await
        .map_err(self.err(doing()))?;
        let individuals_before: i64 = before.try_get(0).map_err(self.err(doing()))?;
        let generations_before: i64 = before.try_get(1).map_err(self.err(doing()))?;
        let bad = |what: String| Error::bad(&self.path, format!("run {run}: {what}"));
        if population < 1 || generations < 1 || individuals_before < 0 || generations_before < 0 {
            return Err(bad(format!(
                "cannot place generation {generation}: population_size {population}, generations {generations}, \
                 {individuals_before} individuals in {generations_before} generations before it"
            )));
        }
        let g = i64::from(generation);
        if g >= generations {
            return Err(bad(format!(
                "generation {generation} is beyond the run's {generations} generations"
            )));
        }
        // 1 + before + g x population, with room for the whole generation, or refused.
        let first_id = g
            .checked_mul(population)
            .and_then(|x| x.checked_add(individuals_before))
            .and_then(|x| x.checked_add(1))
            .filter(|x| x.checked_add(population).is_some());
        let generation_rowid = generations_before.checked_add(g + 1);
        match (first_id, generation_rowid) {
            (Some(first_id), Some(generation_rowid)) => Ok(Placement {
                first_id,
                population: population as u64,
                generation_rowid,
            }),
            _ => Err(bad(format!(
                "generation {generation} has no place: the ids overflow ({individuals_before} individuals before it)"
            ))),
        }
    }

    /// Writes a whole new generation as [`Store::insert_generation`] does, but at its [`Store::placement`]:
    /// the ids (and the generation's row) a database written one run after another gives it, whatever the
    /// order runs write their generations in. Refused, with nothing written, when more individuals are given
    /// than the run's population or any of the ids is taken.
    pub async fn insert_placed_generation(
        &self,
        experiment_id: i64,
        generation: u32,
        encoding_state: Option<&str>,
        individuals: &[NewIndividual],
    ) -> Result<Vec<i64>> {
        let doing = || format!("cannot write generation {generation}");
        let mut tx = self.pool.begin().await.map_err(self.err(doing()))?;
        let place = self.place(&mut tx, experiment_id, generation).await?;
        if individuals.len() as u64 > place.population {
            return Err(Error::bad(
                &self.path,
                format!(
                    "generation {generation} of experiment {experiment_id}: {} individuals for a population of {}",
                    individuals.len(),
                    place.population
                ),
            ));
        }
        let last = place.first_id + individuals.len().max(1) as i64 - 1;
        let taken: i64 = sqlx::query_scalar(
            "SELECT (SELECT COUNT(*) FROM individuals WHERE id BETWEEN ? AND ?)
                  + (SELECT COUNT(*) FROM generations WHERE rowid = ?)",
        )
        .bind(place.first_id)
        .bind(last)
        .bind(place.generation_rowid)
        .fetch_one(&mut *tx)
        .await
        .map_err(self.err(doing()))?;
        if taken > 0 {
            return Err(Error::bad(
                &self.path,
                format!(
                    "generation {generation} of experiment {experiment_id} belongs at ids {}..={last}, but they are \
                     taken: the database was not written run after run",
                    place.first_id
                ),
            ));
        }
        let ids = self
            .insert_rows(
                &mut tx,
                experiment_id,
                generation,
                Some(place),
                encoding_state,
                individuals,
            )
            .await?;
        tx.commit().await.map_err(self.err(doing()))?;
        Ok(ids)
    }

    /// The generation's row and its individuals, at `place` or after the highest ids.
    async fn insert_rows(
        &self,
        tx: &mut sqlx::SqliteConnection,
        experiment_id: i64,
        generation: u32,
        place: Option<Placement>,
        encoding_state: Option<&str>,
        individuals: &[NewIndividual],
    ) -> Result<Vec<i64>> {
        let doing = || format!("cannot write generation {generation}");
        sqlx::query(
            "INSERT INTO generations (rowid, experiment_id, generation, encoding_state, created_at)
             VALUES (?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))",
        )
        .bind(place.map(|p| p.generation_rowid))
        .bind(experiment_id)
        .bind(generation)
        .bind(encoding_state)
        .execute(&mut *tx)
        .await
        .map_err(self.err(doing()))?;
        let mut ids = Vec::with_capacity(individuals.len());
        for (c, chunk) in individuals.chunks(INSERT_CHUNK).enumerate() {
            let mut q = QueryBuilder::new(
                "INSERT INTO individuals (id, experiment_id, generation, position, parent1_id, parent2_id,
                                          genotype, genotype_json, eval_seed, parent1_body_share,
                                          parent1_brain_share) ",
            );
            q.push_values(chunk.iter().enumerate(), |mut b, (k, ind)| {
                let id = place.map(|p| p.first_id + (c * INSERT_CHUNK + k) as i64);
                b.push_bind(id)
                    .push_bind(experiment_id)
                    .push_bind(generation)
                    .push_bind(ind.position)
                    .push_bind(ind.parents.map(|p| p.0))
                    .push_bind(ind.parents.map(|p| p.1))
                    .push_bind(&ind.genotype)
                    .push_bind(&ind.genotype_json)
                    .push_bind(ind.eval_seed as i64)
                    .push_bind(ind.shares.map(|s| s.body))
                    .push_bind(ind.shares.map(|s| s.brain));
            });
            q.push(" RETURNING id");
            let rows = q
                .build()
                .fetch_all(&mut *tx)
                .await
                .map_err(self.err(doing()))?;
            ids.extend(rows.iter().map(|r| r.get::<i64, _>(0)));
        }
        Ok(ids)
    }

    /// The encoding state saved with a generation (the CPPN innovation registry, for encodings that have one).
    pub async fn encoding_state(
        &self,
        experiment_id: i64,
        generation: u32,
    ) -> Result<Option<String>> {
        let state: Option<Option<String>> = sqlx::query_scalar(
            "SELECT encoding_state FROM generations WHERE experiment_id = ? AND generation = ?",
        )
        .bind(experiment_id)
        .bind(generation)
        .fetch_optional(&self.pool)
        .await
        .map_err(self.err("cannot read the encoding state"))?;
        state
            .ok_or_else(|| Error::bad(&self.path, format!("generation {generation} is not stored")))
    }

    /// Every individual of one generation, in position order.
    pub async fn load_generation(
        &self,
        experiment_id: i64,
        generation: u32,
    ) -> Result<Vec<StoredIndividual>> {
        let rows = sqlx::query(
            "SELECT id, position, genotype, eval_seed, status, fitness
             FROM individuals WHERE experiment_id = ? AND generation = ? ORDER BY position",
        )
        .bind(experiment_id)
        .bind(generation)
        .fetch_all(&self.pool)
        .await
        .map_err(self.err(format!("cannot read generation {generation}")))?;
        rows.iter().map(|r| self.stored(r)).collect()
    }

    fn stored(&self, r: &SqliteRow) -> Result<StoredIndividual> {
        let e = |e| Error::sql(&self.path, "cannot read an individual", e);
        let id: i64 = r.try_get("id").map_err(e)?;
        let status: String = r.try_get("status").map_err(e)?;
        let position: i64 = r.try_get("position").map_err(e)?;
        Ok(StoredIndividual {
            id,
            position: u32::try_from(position).map_err(|_| {
                Error::bad(
                    &self.path,
                    format!("individual {id} has position {position}"),
                )
            })?,
            genotype: r.try_get("genotype").map_err(e)?,
            eval_seed: r.try_get::<i64, _>("eval_seed").map_err(e)? as u64,
            status: Status::parse(&status).ok_or_else(|| {
                Error::bad(
                    &self.path,
                    format!("individual {id} has an unknown status {status:?}"),
                )
            })?,
            fitness: r.try_get("fitness").map_err(e)?,
        })
    }

    /// Stores a batch of evaluation results in one transaction, each with its evaluations in the
    /// environments of a list.
    pub async fn record_results(&self, batch: &[EvalRecord]) -> Result<()> {
        if batch.is_empty() {
            return Ok(());
        }
        let mut tx = self
            .pool
            .begin()
            .await
            .map_err(self.err("cannot store results"))?;
        for r in batch {
            bind_result(
                sqlx::query(sqlx::AssertSqlSafe(self.update_result.as_str())),
                r,
            )
            .execute(&mut *tx)
            .await
            .map_err(self.err(format!("cannot store the result of individual {}", r.id)))?;
            for e in &r.environments {
                bind_environment_result(
                    sqlx::query(sqlx::AssertSqlSafe(self.insert_environment_result.as_str())),
                    r.id,
                    e,
                )
                .execute(&mut *tx)
                .await
                .map_err(self.err(format!(
                    "cannot store the result of individual {} in environment {}",
                    r.id, e.name
                )))?;
            }
        }
        tx.commit()
            .await
            .map_err(self.err("cannot store results"))?;
        Ok(())
    }

    /// Marks a generation evaluated, with the wall time from dispatch to its last stored result.
    pub async fn complete_generation(
        &self,
        experiment_id: i64,
        generation: u32,
        wall_seconds: f64,
    ) -> Result<()> {
        sqlx::query(
            "UPDATE generations SET completed_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), wall_seconds = ?
             WHERE experiment_id = ? AND generation = ?",
        )
        .bind(wall_seconds)
        .bind(experiment_id)
        .bind(generation)
        .execute(&self.pool)
        .await
        .map_err(self.err(format!("cannot complete generation {generation}")))?;
        Ok(())
    }

    /// Marks a generation evaluated whose results were all stored before the master stopped, if it is
    /// not marked yet. Its wall time is left unknown: dispatch and the last result straddle the stop.
    pub async fn complete_interrupted_generation(
        &self,
        experiment_id: i64,
        generation: u32,
    ) -> Result<()> {
        sqlx::query(
            "UPDATE generations SET completed_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
             WHERE experiment_id = ? AND generation = ? AND completed_at IS NULL",
        )
        .bind(experiment_id)
        .bind(generation)
        .execute(&self.pool)
        .await
        .map_err(self.err(format!("cannot complete generation {generation}")))?;
        Ok(())
    }

    /// Adds time the master itself spent on a generation (variation and database writes).
    pub async fn add_master_seconds(
        &self,
        experiment_id: i64,
        generation: u32,
        seconds: f64,
    ) -> Result<()> {
        sqlx::query(
            "UPDATE generations SET master_seconds = COALESCE(master_seconds, 0) + ?
             WHERE experiment_id = ? AND generation = ?",
        )
        .bind(seconds)
        .bind(experiment_id)
        .bind(generation)
        .execute(&self.pool)
        .await
        .map_err(self.err("cannot store the master's time"))?;
        Ok(())
    }

    /// Flushes the write-ahead log into the main file so the database is one self-contained file.
    pub async fn close(self) -> Result<()> {
        sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
            .execute(&self.pool)
            .await
            .map_err(self.err("cannot checkpoint"))?;
        self.pool.close().await;
        Ok(())
    }
}

/// Binds one result to the statement of [`update_result_sql`], in its column order.
fn bind_result<'q>(q: Query<'q>, r: &'q EvalRecord) -> Query<'q> {
    bind_outcome(q, &r.outcome, r.fitness)
        .bind(r.attempts)
        .bind(r.worker.as_deref())
        .bind(r.wall_seconds)
        .bind(r.id)
}

/// Binds one evaluation in one environment to the statement of [`insert_environment_result_sql`].
fn bind_environment_result<'q>(
    q: Query<'q>,
    individual: i64,
    e: &'q EnvironmentRecord,
) -> Query<'q> {
    bind_outcome(
        q.bind(individual).bind(e.index).bind(&e.name),
        &e.outcome,
        e.fitness,
    )
    .bind(e.attempts)
    .bind(e.worker.as_deref())
    .bind(e.wall_seconds)
}

/// Binds status, failure, failure code, fitness and the trait columns, in that order.
fn bind_outcome<'q>(
    q: Query<'q>,
    outcome: &'q std::result::Result<Traits, Failure>,
    fitness: Option<f64>,
) -> Query<'q> {
    let t = outcome.as_ref().ok();
    let failure = outcome.as_ref().err();
    let mut q = q
        .bind(if t.is_some() { "ok" } else { "failed" })
        .bind(failure.map(|f| f.message.as_str()))
        .bind(failure.map(|f| f.code.name()))
        .bind(fitness);
    for d in &TRAITS {
        let v = t.map(|t| d.read(t));
        q = match d.storage {
            // Counts are exact in an f64 far beyond any body size.
            Storage::Integer => q.bind(v.map(|v| v as i64)),
            Storage::Real => q.bind(v),
        };
    }
    q
}
