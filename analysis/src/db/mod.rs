//! Reading run databases through the lineage crate's read-only snapshots, into analysis' own types.

mod best;
mod export;
mod individual;
mod lineage;
mod load;
mod published;
mod shares;

pub use best::{best, best_table};
pub use export::{Export, export_all, export_csv};
pub use individual::{
    StoredGenotype, StoredOutcome, stored_genotype, stored_genotypes, stored_genotypes_each,
};
pub use lineage::{Lineage, lineage};
pub use load::{load, load_all};
pub use published::read_published;
pub use shares::{Recovery, lacks_shares, recover_shares};

pub use ::lineage::{Ancestor, Best, SCHEMA_VERSION};

use crate::error::Result;
use std::path::Path;

/// A read-only handle on one heredity database.
pub struct Database {
    reader: ::lineage::Reader,
}

impl Database {
    /// Opens `path` read-only and checks that heredity wrote it with a schema this build knows.
    pub async fn open(path: &Path) -> Result<Database> {
        Ok(Database {
            reader: ::lineage::Reader::open(path).await?,
        })
    }

    /// The file it reads.
    pub fn path(&self) -> &Path {
        self.reader.path()
    }

    /// The schema version stored in the database.
    pub fn schema(&self) -> i64 {
        self.reader.schema()
    }

    /// Starts a read: every query of the snapshot sees the same state, even while a run is being written.
    pub async fn snapshot(&self) -> Result<::lineage::Snapshot<'_>> {
        Ok(self.reader.snapshot().await?)
    }

    /// Closes the connection.
    pub async fn close(self) {
        self.reader.close().await;
    }
}
