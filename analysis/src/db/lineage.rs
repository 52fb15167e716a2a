//! The ancestry of an individual, walked with a recursive query over the `parentage` view.

use super::Database;
use crate::dataset::Status;
use crate::error::{AnalysisError, Result};
use crate::format::number;
use crate::traits::Trait;
use sqlx::Row;
use std::collections::{HashMap, HashSet};
use std::fmt::Write;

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
    /// The extra trait asked for, when evaluated.
    pub value: Option<f64>,
}

/// The ancestry of one individual to a depth.
#[derive(Debug, Clone)]
pub struct Lineage {
    /// The individual whose ancestry it is.
    pub root: i64,
    /// How many generations back it goes.
    pub depth: u32,
    /// The trait shown beside fitness.
    pub shown: Trait,
    /// Every individual in it by id.
    pub nodes: HashMap<i64, Ancestor>,
}

/// The ancestors of `id` up to `depth` generations back, with `shown` beside fitness.
pub async fn lineage(db: &Database, id: i64, depth: u32, shown: Trait) -> Result<Lineage> {
    let sql = format!(
        "WITH RECURSIVE ancestry(id, depth) AS (
             SELECT ?1, 0
             UNION
             SELECT p.parent_id, a.depth + 1 FROM parentage p JOIN ancestry a ON p.child_id = a.id
             WHERE a.depth < ?2
         )
         SELECT i.id, i.generation, i.position, i.parent1_id, i.parent2_id, i.status,
                CAST(i.fitness AS REAL) AS fitness, CAST(i.{} AS REAL) AS shown
         FROM individuals i WHERE i.id IN (SELECT id FROM ancestry)",
        shown.name()
    );
    let mut tx = db.snapshot().await?;
    let rows = sqlx::query(sqlx::AssertSqlSafe(sql))
        .bind(id)
        .bind(i64::from(depth))
        .fetch_all(&mut *tx)
        .await
        .map_err(|e| db.error(e))?;
    tx.rollback().await.map_err(|e| db.error(e))?;
    let mut nodes = HashMap::new();
    for r in &rows {
        let a = ancestor(r).map_err(|e| match e {
            Some(s) => db.error(s),
            None => AnalysisError::BadData {
                path: db.path().to_path_buf(),
                what: "an ancestor has a bad status, generation or position".into(),
            },
        })?;
        nodes.insert(a.id, a);
    }
    if !nodes.contains_key(&id) {
        return Err(AnalysisError::UnknownIndividual {
            path: db.path().to_path_buf(),
            id,
        });
    }
    Ok(Lineage {
        root: id,
        depth,
        shown,
        nodes,
    })
}

fn ancestor(r: &sqlx::sqlite::SqliteRow) -> Result<Ancestor, Option<sqlx::Error>> {
    let status: String = r.try_get("status")?;
    let parents = [
        r.try_get::<Option<i64>, _>("parent1_id")?,
        r.try_get::<Option<i64>, _>("parent2_id")?,
    ]
    .into_iter()
    .flatten()
    .collect();
    Ok(Ancestor {
        id: r.try_get("id")?,
        generation: u32::try_from(r.try_get::<i64, _>("generation")?).map_err(|_| None)?,
        position: u32::try_from(r.try_get::<i64, _>("position")?).map_err(|_| None)?,
        parents,
        status: Status::parse(&status).ok_or(None)?,
        fitness: r.try_get::<Option<f64>, _>("fitness")?,
        value: r.try_get::<Option<f64>, _>("shown")?,
    })
}

impl Lineage {
    /// The ancestry as an indented tree, the individual first and each parent below its child.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let mut seen = HashSet::new();
        self.render_node(self.root, 0, "", "", &mut seen, &mut out);
        out
    }

    fn describe(&self, a: &Ancestor) -> String {
        let mut s = format!(
            "#{} generation {} position {}",
            a.id, a.generation, a.position
        );
        match a.status {
            Status::Ok => {
                let fitness = a.fitness.map_or_else(|| "none".to_string(), number);
                let _ = write!(s, "  fitness {fitness}");
                if self.shown != Trait::Fitness {
                    let v = a.value.map_or_else(|| "none".to_string(), number);
                    let _ = write!(s, "  {} {v}", self.shown);
                }
            }
            Status::Failed => s.push_str("  evaluation failed"),
            Status::Pending => s.push_str("  not evaluated yet"),
        }
        s
    }

    fn render_node(
        &self,
        id: i64,
        level: u32,
        lead: &str,
        rest: &str,
        seen: &mut HashSet<i64>,
        out: &mut String,
    ) {
        let Some(a) = self.nodes.get(&id) else {
            let _ = writeln!(out, "{lead}#{id} (not in the database)");
            return;
        };
        let repeated = !seen.insert(id);
        let mut line = format!("{lead}{}", self.describe(a));
        if repeated && !a.parents.is_empty() {
            line.push_str("  (ancestry shown above)");
        } else if level == self.depth && !a.parents.is_empty() {
            line.push_str("  (older ancestors beyond the depth)");
        } else if a.parents.is_empty() {
            line.push_str("  (no parents)");
        }
        let _ = writeln!(out, "{line}");
        if repeated || level == self.depth {
            return;
        }
        let count = a.parents.len();
        for (k, p) in a.parents.iter().enumerate() {
            let last = k + 1 == count;
            let lead = format!(
                "{rest}{}parent {}: ",
                if last { "└─ " } else { "├─ " },
                k + 1
            );
            let rest = format!("{rest}{}", if last { "   " } else { "│  " });
            self.render_node(*p, level + 1, &lead, &rest, seen, out);
        }
    }
}
