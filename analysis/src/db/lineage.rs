//! The ancestry of an individual, walked with a recursive query over the `parentage` view.

use super::Database;
use crate::dataset::Status;
use crate::error::Result;
use crate::format::number;
use crate::traits::Trait;
use lineage::Ancestor;
use std::collections::{HashMap, HashSet};
use std::fmt::Write;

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
    let ancestors = db
        .snapshot()
        .await?
        .ancestry(id, depth, shown.column())
        .await?;
    Ok(Lineage {
        root: id,
        depth,
        shown,
        nodes: ancestors.into_iter().map(|a| (a.id, a)).collect(),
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
                if self.shown != Trait::FITNESS {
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
