//! The best individuals of every generation of every run, by a trait.

use super::Database;
use crate::error::Result;
use crate::table::{Cell, Table};
use crate::traits::Trait;
use sqlx::Row;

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

/// The `top` individuals with the highest `by` in each generation of each run (ties by lower id).
pub async fn best(db: &Database, top: u32, by: Trait) -> Result<Vec<Best>> {
    let sql = format!(
        "SELECT e.name, e.encoding, e.run, b.generation, b.rank, b.id, b.value, b.fitness FROM (
             SELECT i.experiment_id, i.generation, i.id, CAST(i.{0} AS REAL) AS value,
                    CAST(i.fitness AS REAL) AS fitness,
                    ROW_NUMBER() OVER (PARTITION BY i.experiment_id, i.generation
                                       ORDER BY i.{0} DESC, i.id) AS rank
             FROM individuals i WHERE i.status = 'ok' AND i.{0} IS NOT NULL
         ) b JOIN experiments e ON e.id = b.experiment_id
         WHERE b.rank <= ?1 ORDER BY b.experiment_id, b.generation, b.rank",
        by.name()
    );
    let mut tx = db.snapshot().await?;
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(i64::from(top))
        .fetch_all(&mut *tx)
        .await
        .map_err(|e| db.error(e))?;
    tx.rollback().await.map_err(|e| db.error(e))?;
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
        .map_err(|e| db.error(e))
}

/// The best individuals as a table.
pub fn best_table(rows: &[Best], by: Trait) -> Table {
    let mut columns = vec!["experiment", "encoding", "run", "generation", "rank", "id"];
    columns.push(by.name());
    if by != Trait::Fitness {
        columns.push("fitness");
    }
    let mut t = Table::new(
        "best",
        &format!("Best individuals per generation by {by}"),
        &columns,
    );
    for b in rows {
        let mut row = vec![
            Cell::text(&b.experiment),
            Cell::text(&b.encoding),
            Cell::int(b.run),
            Cell::int(b.generation),
            Cell::int(b.rank),
            Cell::int(b.id),
            Cell::num(b.value),
        ];
        if by != Trait::Fitness {
            row.push(Cell::opt(b.fitness));
        }
        t.push(row);
    }
    t
}
