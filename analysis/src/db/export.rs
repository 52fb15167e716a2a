//! Every individual with its traits and parents as CSV, for pandas or R.

use super::Database;
use crate::error::{AnalysisError, Result};
use crate::table::csv_field;
use crate::traits::Trait;
use sqlx::{Column, Row, ValueRef};
use std::io::Write;
use std::path::Path;

/// Writes every individual of the database to `out`; returns the number of rows written.
pub async fn export_csv(db: &Database, out: &Path) -> Result<usize> {
    let traits: Vec<String> = Trait::ALL
        .iter()
        .map(|t| format!("CAST(i.{0} AS REAL) AS {0}", t.name()))
        .collect();
    let sql = format!(
        "SELECT e.name AS experiment, e.encoding, e.run, i.experiment_id, i.id, i.generation, i.position,
                i.parent1_id, i.parent2_id, i.status, i.failure, {}, i.eval_seed, i.attempts, i.worker,
                i.wall_seconds, i.evaluated_at
         FROM individuals i JOIN experiments e ON e.id = i.experiment_id
         ORDER BY i.experiment_id, i.generation, i.position",
        traits.join(", ")
    );
    let mut tx = db.snapshot().await?;
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .fetch_all(&mut *tx)
        .await
        .map_err(|e| db.error(e))?;
    tx.rollback().await.map_err(|e| db.error(e))?;
    let write_error = |source| AnalysisError::Write {
        path: out.to_path_buf(),
        source,
    };
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(write_error)?;
    }
    let file = std::fs::File::create(out).map_err(write_error)?;
    let mut w = std::io::BufWriter::new(file);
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
    ]
    .into_iter()
    .chain(Trait::ALL.iter().map(|t| t.name()))
    .chain([
        "eval_seed",
        "attempts",
        "worker",
        "wall_seconds",
        "evaluated_at",
    ])
    .collect::<Vec<_>>()
    .join(",");
    writeln!(w, "{header}").map_err(write_error)?;
    for r in &rows {
        let fields = (0..r.columns().len())
            .map(|k| field(r, k).map_err(|e| db.error(e)))
            .collect::<Result<Vec<_>>>()?;
        writeln!(w, "{}", fields.join(",")).map_err(write_error)?;
    }
    w.flush().map_err(write_error)?;
    Ok(rows.len())
}

/// One value as CSV text: empty for NULL, shortest round-trip form for reals.
fn field(r: &sqlx::sqlite::SqliteRow, k: usize) -> Result<String, sqlx::Error> {
    if r.try_get_raw(k)?.is_null() {
        return Ok(String::new());
    }
    if let Ok(v) = r.try_get::<i64, _>(k) {
        // Seeds are u64 stored as their i64 bit pattern.
        if r.columns()[k].name() == "eval_seed" {
            return Ok((v as u64).to_string());
        }
        return Ok(v.to_string());
    }
    if let Ok(v) = r.try_get::<f64, _>(k) {
        return Ok(crate::format::exact(v));
    }
    Ok(csv_field(&r.try_get::<String, _>(k)?))
}
