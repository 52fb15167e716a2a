//! The SQLite lineage store: experiments, generations and every individual with its parents and traits.
//!
//! Offspring are written (in one transaction per generation) before they are dispatched, so a crash never loses
//! a genotype; results are written in batches, each batch one transaction.

mod rows;

pub use rows::{EvalRecord, ExperimentRow, NewExperiment, NewIndividual, Status, StoredIndividual};

use anyhow::{Context, bail};
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions, SqliteSynchronous};
use sqlx::{QueryBuilder, Row, SqlitePool};
use std::path::Path;
use std::str::FromStr;
use std::time::Duration;

/// The schema version this build writes; a database with a newer one is refused.
pub const SCHEMA_VERSION: i64 = 1;

static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

/// Rows per multi-row INSERT (well under SQLite's bound-parameter limit).
const INSERT_CHUNK: usize = 100;

/// A handle on one run database.
#[derive(Clone)]
pub struct Store {
    pool: SqlitePool,
}

impl Store {
    /// Opens (creating if missing) and migrates a database.
    pub async fn open(path: &Path) -> anyhow::Result<Store> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("cannot create directory {}", dir.display()))?;
        }
        let existed = path.exists();
        let options = SqliteConnectOptions::from_str(&format!("sqlite://{}", path.display()))?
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
            .with_context(|| format!("cannot open database {}", path.display()))?;
        let store = Store { pool };
        if existed {
            store
                .check_is_heredity()
                .await
                .with_context(|| format!("{} is not usable", path.display()))?;
        }
        MIGRATOR
            .run(&store.pool)
            .await
            .with_context(|| format!("cannot migrate database {}", path.display()))?;
        Ok(store)
    }

    /// Refuses a file that is some other SQLite database, or one written by a newer heredity.
    async fn check_is_heredity(&self) -> anyhow::Result<()> {
        let tables: Vec<String> =
            sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table'")
                .fetch_all(&self.pool)
                .await
                .context("not an SQLite database")?;
        if tables.is_empty() {
            return Ok(());
        }
        if !tables.iter().any(|t| t == "meta") {
            bail!("it is an SQLite database but not a heredity one (no meta table)");
        }
        let schema: Option<String> =
            sqlx::query_scalar("SELECT value FROM meta WHERE key = 'schema'")
                .fetch_optional(&self.pool)
                .await?;
        let schema: i64 = schema
            .as_deref()
            .unwrap_or("0")
            .parse()
            .context("meta.schema is not a number")?;
        if schema > SCHEMA_VERSION {
            bail!(
                "it has schema {schema}, newer than the {SCHEMA_VERSION} this build knows: use a newer heredity"
            );
        }
        Ok(())
    }

    /// The connection pool, for read-only queries in tests and tools.
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// Every experiment run in the database, in id order.
    pub async fn experiments(&self) -> anyhow::Result<Vec<ExperimentRow>> {
        let rows = sqlx::query(
            "SELECT id, name, encoding, run, runs, seed, config_json, finished_at FROM experiments ORDER BY id",
        )
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(ExperimentRow::from_row).collect()
    }

    /// Creates an experiment row and returns its id.
    pub async fn create_experiment(&self, e: &NewExperiment<'_>) -> anyhow::Result<i64> {
        let id = sqlx::query(
            "INSERT INTO experiments (name, encoding, run, runs, seed, population_size, generations, config,
                                      config_json, code_version, created_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))",
        )
        .bind(e.name)
        .bind(e.encoding)
        .bind(e.run)
        .bind(e.runs)
        .bind(e.seed as i64)
        .bind(e.population_size)
        .bind(e.generations)
        .bind(e.config_text)
        .bind(e.config_json)
        .bind(env!("CARGO_PKG_VERSION"))
        .execute(&self.pool)
        .await
        .context("cannot create experiment")?
        .last_insert_rowid();
        Ok(id)
    }

    /// Marks a run finished.
    pub async fn finish_experiment(&self, experiment_id: i64) -> anyhow::Result<()> {
        sqlx::query(
            "UPDATE experiments SET finished_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now') WHERE id = ?",
        )
        .bind(experiment_id)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// The highest generation written for a run, if any.
    pub async fn last_generation(&self, experiment_id: i64) -> anyhow::Result<Option<u32>> {
        let g: Option<i64> =
            sqlx::query_scalar("SELECT MAX(generation) FROM generations WHERE experiment_id = ?")
                .bind(experiment_id)
                .fetch_one(&self.pool)
                .await?;
        Ok(g.map(|g| g as u32))
    }

    /// Writes a whole new generation (its row and every individual) in one transaction; returns the ids in order.
    pub async fn insert_generation(
        &self,
        experiment_id: i64,
        generation: u32,
        encoding_state: Option<&str>,
        individuals: &[NewIndividual],
    ) -> anyhow::Result<Vec<i64>> {
        let mut tx = self.pool.begin().await?;
        sqlx::query(
            "INSERT INTO generations (experiment_id, generation, encoding_state, created_at)
             VALUES (?, ?, ?, strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))",
        )
        .bind(experiment_id)
        .bind(generation)
        .bind(encoding_state)
        .execute(&mut *tx)
        .await
        .with_context(|| format!("cannot write generation {generation}"))?;
        let mut ids = Vec::with_capacity(individuals.len());
        for chunk in individuals.chunks(INSERT_CHUNK) {
            let mut q = QueryBuilder::new(
                "INSERT INTO individuals (experiment_id, generation, position, parent1_id, parent2_id,
                                          genotype, genotype_json, eval_seed) ",
            );
            q.push_values(chunk, |mut b, ind| {
                b.push_bind(experiment_id)
                    .push_bind(generation)
                    .push_bind(ind.position)
                    .push_bind(ind.parents.map(|p| p.0))
                    .push_bind(ind.parents.map(|p| p.1))
                    .push_bind(&ind.genotype)
                    .push_bind(&ind.genotype_json)
                    .push_bind(ind.eval_seed as i64);
            });
            q.push(" RETURNING id");
            let rows = q.build().fetch_all(&mut *tx).await?;
            ids.extend(rows.iter().map(|r| r.get::<i64, _>(0)));
        }
        tx.commit().await?;
        Ok(ids)
    }

    /// The encoding state saved with a generation (the L-system encoding's innovation registry).
    pub async fn encoding_state(
        &self,
        experiment_id: i64,
        generation: u32,
    ) -> anyhow::Result<Option<String>> {
        let state: Option<Option<String>> = sqlx::query_scalar(
            "SELECT encoding_state FROM generations WHERE experiment_id = ? AND generation = ?",
        )
        .bind(experiment_id)
        .bind(generation)
        .fetch_optional(&self.pool)
        .await?;
        state.with_context(|| format!("generation {generation} is not stored"))
    }

    /// Every individual of one generation, in position order.
    pub async fn load_generation(
        &self,
        experiment_id: i64,
        generation: u32,
    ) -> anyhow::Result<Vec<StoredIndividual>> {
        let rows = sqlx::query(
            "SELECT id, position, genotype, eval_seed, status, fitness, attempts
             FROM individuals WHERE experiment_id = ? AND generation = ? ORDER BY position",
        )
        .bind(experiment_id)
        .bind(generation)
        .fetch_all(&self.pool)
        .await?;
        rows.iter().map(StoredIndividual::from_row).collect()
    }

    /// Stores a batch of evaluation results in one transaction.
    pub async fn record_results(&self, batch: &[EvalRecord]) -> anyhow::Result<()> {
        if batch.is_empty() {
            return Ok(());
        }
        let mut tx = self.pool.begin().await?;
        for r in batch {
            r.bind_update(sqlx::query(rows::UPDATE_RESULT))
                .execute(&mut *tx)
                .await
                .with_context(|| format!("cannot store the result of individual {}", r.id))?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// Marks a generation evaluated, with the wall time from dispatch to its last stored result.
    pub async fn complete_generation(
        &self,
        experiment_id: i64,
        generation: u32,
        wall_seconds: f64,
    ) -> anyhow::Result<()> {
        sqlx::query(
            "UPDATE generations SET completed_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now'), wall_seconds = ?
             WHERE experiment_id = ? AND generation = ?",
        )
        .bind(wall_seconds)
        .bind(experiment_id)
        .bind(generation)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Adds time the master itself spent on a generation (variation and database writes).
    pub async fn add_master_seconds(
        &self,
        experiment_id: i64,
        generation: u32,
        seconds: f64,
    ) -> anyhow::Result<()> {
        sqlx::query(
            "UPDATE generations SET master_seconds = COALESCE(master_seconds, 0) + ?
             WHERE experiment_id = ? AND generation = ?",
        )
        .bind(seconds)
        .bind(experiment_id)
        .bind(generation)
        .execute(&self.pool)
        .await?;
        Ok(())
    }

    /// Flushes the write-ahead log into the main file so the database is one self-contained file.
    pub async fn close(self) -> anyhow::Result<()> {
        sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
            .execute(&self.pool)
            .await?;
        self.pool.close().await;
        Ok(())
    }
}

#[cfg(test)]
mod tests;
