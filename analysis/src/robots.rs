//! Bodies of stored individuals for pictures in the report, decoded from their genotypes with their
//! experiments' settings; one that cannot be decoded keeps the reason.

use crate::dataset::Dataset;
use crate::db::{Database, stored_genotypes_each};
use crate::error::{AnalysisError, Result};
use robot::Body;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// Decoded bodies by (database, id), or why each cannot be drawn.
#[derive(Debug, Clone, Default)]
pub struct Bodies {
    bodies: HashMap<(PathBuf, i64), std::result::Result<Body, String>>,
}

impl Bodies {
    /// The bodies of `wanted` ((run index, id) pairs of `dataset`): one read of each database.
    pub async fn load(dataset: &Dataset, wanted: &[(usize, i64)]) -> Result<Bodies> {
        let mut by_source: BTreeMap<&Path, Vec<i64>> = BTreeMap::new();
        for &(r, id) in wanted {
            if let Some(run) = dataset.runs.get(r) {
                by_source.entry(run.source.as_path()).or_default().push(id);
            }
        }
        let mut bodies = HashMap::new();
        for (source, ids) in by_source {
            let db = Database::open(source).await?;
            let stored = stored_genotypes_each(&db, &ids).await;
            db.close().await;
            for (id, g) in stored? {
                let body = g.and_then(|g| g.body()).map_err(|e| match e {
                    AnalysisError::BadIndividual { reason, .. } => reason,
                    other => other.to_string(),
                });
                bodies.insert((source.to_path_buf(), id), body);
            }
        }
        Ok(Bodies { bodies })
    }

    /// The body of individual `id` of `source`, or why it cannot be drawn; `None` when it was not loaded.
    pub fn get(&self, source: &Path, id: i64) -> Option<&std::result::Result<Body, String>> {
        self.bodies.get(&(source.to_path_buf(), id))
    }
}
