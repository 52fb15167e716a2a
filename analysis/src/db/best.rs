//! The best individuals of every generation of every run, by a trait.

use super::Database;
use crate::error::Result;
use crate::table::{Cell, Table};
use crate::traits::Trait;
use lineage::Best;

/// The `top` individuals with the highest `by` in each generation of each run (ties by lower id).
pub async fn best(db: &Database, top: u32, by: Trait) -> Result<Vec<Best>> {
    Ok(db.snapshot().await?.best(top, by.column()).await?)
}

/// The best individuals as a table.
pub fn best_table(rows: &[Best], by: Trait) -> Table {
    let mut columns = vec!["experiment", "encoding", "run", "generation", "rank", "id"];
    columns.push(by.name());
    if by != Trait::FITNESS {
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
        if by != Trait::FITNESS {
            row.push(Cell::opt(b.fitness));
        }
        t.push(row);
    }
    t
}
