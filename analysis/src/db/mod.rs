//! Reading run databases: read-only connections, the heredity check, and one snapshot per read.

mod best;
mod export;
mod lineage;
mod load;

pub use best::{Best, best, best_table};
pub use export::export_csv;
pub use lineage::{Ancestor, Lineage, lineage};
pub use load::{load, load_all};

use crate::error::{AnalysisError, Result};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use sqlx::{SqliteConnection, SqlitePool};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The newest schema version this crate reads.
pub const SCHEMA_VERSION: i64 = 1;

/// A read-only handle on one heredity database.
pub struct Database {
    path: PathBuf,
    pool: SqlitePool,
    schema: i64,
}

impl Database {
    /// Opens `path` read-only and checks that heredity wrote it with a schema this crate knows.
    pub async fn open(path: &Path) -> Result<Database> {
        if !path.is_file() {
            return Err(AnalysisError::Missing {
                path: path.to_path_buf(),
            });
        }
        let options = SqliteConnectOptions::new()
            .filename(path)
            .read_only(true)
            // A writer's commit holds the lock only briefly; wait rather than fail.
            .busy_timeout(Duration::from_secs(10));
        let pool = SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(options)
            .await
            .map_err(|e| classify(path, e))?;
        let mut db = Database {
            path: path.to_path_buf(),
            pool,
            schema: 0,
        };
        let mut conn = db.pool.acquire().await.map_err(|e| classify(path, e))?;
        db.schema = check(path, &mut conn).await?;
        drop(conn);
        Ok(db)
    }

    /// The file it reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version stored in the database.
    pub fn schema(&self) -> i64 {
        self.schema
    }

    /// Starts a read transaction: every query in it sees the same snapshot, even while a run is being written.
    pub async fn snapshot(&self) -> Result<sqlx::Transaction<'static, sqlx::Sqlite>> {
        self.pool.begin().await.map_err(|e| self.error(e))
    }

    /// An error of a query on this database.
    pub(crate) fn error(&self, source: sqlx::Error) -> AnalysisError {
        classify(&self.path, source)
    }

    /// Closes the connection.
    pub async fn close(self) {
        self.pool.close().await;
    }
}

/// Turns "file is not a database" into its own error; everything else stays a database error.
fn classify(path: &Path, e: sqlx::Error) -> AnalysisError {
    if let sqlx::Error::Database(d) = &e {
        // SQLITE_NOTADB = 26.
        if d.code().as_deref() == Some("26") {
            return AnalysisError::NotSqlite {
                path: path.to_path_buf(),
                reason: d.message().to_string(),
            };
        }
    }
    AnalysisError::Database {
        path: path.to_path_buf(),
        source: e,
    }
}

/// Checks `meta`: application = heredity and a schema no newer than [`SCHEMA_VERSION`]; returns the schema.
async fn check(path: &Path, conn: &mut SqliteConnection) -> Result<i64> {
    let not_heredity = |reason: &str| AnalysisError::NotHeredity {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let has_meta: Option<String> =
        sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table' AND name = 'meta'")
            .fetch_optional(&mut *conn)
            .await
            .map_err(|e| classify(path, e))?;
    if has_meta.is_none() {
        return Err(not_heredity("it has no meta table"));
    }
    let rows: Vec<(String, String)> = sqlx::query_as(
        "SELECT CAST(key AS TEXT), CAST(value AS TEXT) FROM meta WHERE key IN ('application', 'schema')",
    )
    .fetch_all(&mut *conn)
    .await
    .map_err(|_| not_heredity("its meta table is not a key-value table"))?;
    let get = |k: &str| {
        rows.iter()
            .find(|(key, _)| key == k)
            .map(|(_, v)| v.as_str())
    };
    match get("application") {
        Some("heredity") => {}
        Some(other) => {
            return Err(not_heredity(&format!(
                "meta says application = {other:?}, not \"heredity\""
            )));
        }
        None => return Err(not_heredity("meta has no 'application' key")),
    }
    let schema = get("schema").ok_or_else(|| not_heredity("meta has no 'schema' key"))?;
    let schema: i64 = schema.trim().parse().map_err(|_| AnalysisError::BadData {
        path: path.to_path_buf(),
        what: format!("meta 'schema' is {schema:?}, not a version number"),
    })?;
    if schema > SCHEMA_VERSION {
        return Err(AnalysisError::NewerSchema {
            path: path.to_path_buf(),
            found: schema,
            known: SCHEMA_VERSION,
        });
    }
    Ok(schema)
}
