//! Telling a heredity database from any other file, read-only, before anything is written to it.

use crate::{APPLICATION, Error, Result, SCHEMA_VERSION};
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use sqlx::{SqliteConnection, SqlitePool};
use std::path::Path;
use std::time::Duration;

/// What a file turned out to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Identity {
    /// An SQLite file without any table (an empty file counts): a new database may be made in it.
    Empty,
    /// A heredity database of this schema version.
    Heredity {
        /// `meta.schema`.
        schema: i64,
    },
}

/// Options that open `path` as a file name (never as a URL, so `?` and `%` are just characters) and create
/// nothing: no database, no `-wal` or `-shm` file beside it.
pub(crate) fn read_only_options(path: &Path) -> SqliteConnectOptions {
    let mut wal = path.as_os_str().to_owned();
    wal.push("-wal");
    // A writer in WAL mode keeps a `-wal` file for as long as it is open; without one, nobody is writing, and
    // reading the file as immutable is exact and keeps SQLite from creating `-wal` and `-shm` beside it (which
    // a read-only connection could never remove again). With one, a run is being written: read it the normal
    // way, whose snapshots stay consistent while the master commits.
    let idle = !Path::new(&wal).exists();
    SqliteConnectOptions::new()
        .filename(path)
        .read_only(true)
        .immutable(idle)
        // A writer's commit holds the lock only briefly; wait rather than fail.
        .busy_timeout(Duration::from_secs(10))
}

/// A one-connection read-only pool on `path`.
pub(crate) async fn read_only_pool(path: &Path) -> Result<SqlitePool> {
    SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(read_only_options(path))
        .await
        .map_err(|e| Error::sql(path, "cannot open it read-only", e))
}

/// Reads `meta` without writing: application = heredity and a schema no newer than [`SCHEMA_VERSION`].
pub(crate) async fn identify(path: &Path, conn: &mut SqliteConnection) -> Result<Identity> {
    let not_heredity = |reason: &str| Error::NotHeredity {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    };
    let tables: Vec<String> =
        sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table'")
            .fetch_all(&mut *conn)
            .await
            .map_err(|e| Error::sql(path, "cannot list its tables", e))?;
    if tables.is_empty() {
        return Ok(Identity::Empty);
    }
    if !tables.iter().any(|t| t == "meta") {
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
        Some(APPLICATION) => {}
        Some(other) => {
            return Err(not_heredity(&format!(
                "meta says application = {other:?}, not \"{APPLICATION}\""
            )));
        }
        None => return Err(not_heredity("meta has no 'application' key")),
    }
    let schema = get("schema").ok_or_else(|| not_heredity("meta has no 'schema' key"))?;
    let schema: i64 = schema.trim().parse().map_err(|_| {
        Error::bad(
            path,
            format!("meta 'schema' is {schema:?}, not a version number"),
        )
    })?;
    if schema > SCHEMA_VERSION {
        return Err(Error::NewerSchema {
            path: path.to_path_buf(),
            found: schema,
            known: SCHEMA_VERSION,
        });
    }
    Ok(Identity::Heredity { schema })
}

/// Identifies the file at `path` through a read-only connection that is closed again before returning.
pub(crate) async fn identify_file(path: &Path) -> Result<Identity> {
    let pool = read_only_pool(path).await?;
    let mut conn = pool
        .acquire()
        .await
        .map_err(|e| Error::sql(path, "cannot open it read-only", e))?;
    let identity = identify(path, &mut conn).await;
    drop(conn);
    pool.close().await;
    identity
}
