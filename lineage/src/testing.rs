//! For tests only (feature `testing`): raw SQL against a database, to damage it on purpose or to check the
//! read API against an independent query. Production code never needs it.

use crate::{Error, Result, Value};
use sqlx::Row;
use sqlx::sqlite::{SqliteConnectOptions, SqlitePoolOptions};
use std::path::Path;

async fn connect(path: &Path) -> Result<sqlx::SqlitePool> {
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true);
    SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .map_err(|e| Error::sql(path, "cannot open it", e))
}

/// Runs statements (`;`-separated) against the file at `path`, creating it if missing.
pub async fn execute(path: &Path, sql: &str) -> Result<()> {
    let pool = connect(path).await?;
    sqlx::raw_sql(sqlx::AssertSqlSafe(sql.to_string()))
        .execute(&pool)
        .await
        .map_err(|e| Error::sql(path, "cannot run the statements", e))?;
    pool.close().await;
    Ok(())
}

/// The rows of one query, every cell as a [`Value`].
pub async fn query(path: &Path, sql: &str) -> Result<Vec<Vec<Value>>> {
    let pool = connect(path).await?;
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql.to_string()))
        .fetch_all(&pool)
        .await
        .map_err(|e| Error::sql(path, "cannot run the query", e))?;
    pool.close().await;
    rows.iter()
        .map(|r| {
            (0..r.columns().len())
                .map(|k| crate::read::value(r, k))
                .collect()
        })
        .collect::<Result<_, sqlx::Error>>()
        .map_err(|e| Error::sql(path, "cannot read the rows", e))
}

impl Value {
    /// The value as a real, for integers and reals.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Int(v) => Some(*v as f64),
            Value::Seed(v) => Some(*v as f64),
            Value::Real(v) => Some(*v),
            _ => None,
        }
    }

    /// The value as an integer.
    pub fn as_i64(&self) -> Option<i64> {
        match self {
            Value::Int(v) => Some(*v),
            _ => None,
        }
    }
}
