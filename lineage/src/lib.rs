//! The SQLite lineage database of heredity runs, and the only code that speaks SQL to it: the schema and its
//! migrations, the schema version and the check that a file is a heredity database, the master's write API
//! ([`Store`]) and the read-only snapshot API analysis and tests read through ([`Reader`]).
//!
//! The trait columns come from the trait schema ([`evaluation::TRAITS`]), so writer and readers cannot disagree on
//! them.

mod error;
mod identify;
mod read;
mod rows;
mod store;
#[cfg(feature = "testing")]
pub mod testing;

pub use error::{Error, Result};
pub use read::{Ancestor, Best, Column, ExportTable, Reader, Snapshot, TraitRow, Value};
pub use rows::{
    EnvironmentRecord, EnvironmentRow, EvalRecord, ExperimentRow, Failure, FailureCode,
    GenerationRow, IndividualRow, NewExperiment, NewIndividual, ParentShares, Status,
    StoredIndividual,
};
pub use store::{Placement, Store};

/// The schema version this build writes; a database with a newer one is refused.
pub const SCHEMA_VERSION: i64 = 5;

/// The git commit this build comes from (`-modified` when the tree had uncommitted changes, `unknown`
/// outside a git checkout).
pub const COMMIT: &str = env!("HEREDITY_COMMIT");

/// What a run row records as the code that created it: the package version and [`COMMIT`].
pub fn code_version() -> String {
    format!("{} {COMMIT}", env!("CARGO_PKG_VERSION"))
}

/// The value of `meta.application` in every heredity database.
pub const APPLICATION: &str = "heredity";
