//! What can go wrong when reading run databases and writing reports.

use std::path::PathBuf;

/// An error of the analysis library.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A trait name that is not a column of `individuals`.
    #[error("unknown trait {name:?}; the known traits are: {known}")]
    UnknownTrait {
        /// What the user typed.
        name: String,
        /// Every known trait name.
        known: String,
    },
    /// The database file does not exist.
    #[error("{}: no such file", path.display())]
    Missing {
        /// The path given.
        path: PathBuf,
    },
    /// The file is not an SQLite database at all.
    #[error("{}: not an SQLite database ({reason})", path.display())]
    NotSqlite {
        /// The path given.
        path: PathBuf,
        /// What SQLite said.
        reason: String,
    },
    /// An SQLite database that heredity did not write.
    #[error("{}: not a heredity run database: {reason}", path.display())]
    NotHeredity {
        /// The path given.
        path: PathBuf,
        /// What is missing or wrong.
        reason: String,
    },
    /// A heredity database from a newer version.
    #[error(
        "{}: schema {found} is newer than schema {known}, the newest this analysis knows; use a newer heredity",
        path.display()
    )]
    NewerSchema {
        /// The path given.
        path: PathBuf,
        /// The database's schema version.
        found: i64,
        /// The newest schema this crate reads.
        known: i64,
    },
    /// A value in the database that breaks the schema's rules.
    #[error("{}: {what}", path.display())]
    BadData {
        /// The path given.
        path: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// An individual id that is not in the database.
    #[error("{}: there is no individual with id {id}", path.display())]
    UnknownIndividual {
        /// The path given.
        path: PathBuf,
        /// The id asked for.
        id: i64,
    },
    /// Any other failure of a query.
    #[error("{}: {source}", path.display())]
    Database {
        /// The path given.
        path: PathBuf,
        /// The driver's error.
        source: sqlx::Error,
    },
    /// Writing an output file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("cannot draw {}: {reason}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What plotters said.
        reason: String,
    },
    /// Nothing to analyse.
    #[error("no data: {0}")]
    NoData(String),
}

/// Result with [`AnalysisError`].
pub type Result<T, E = AnalysisError> = std::result::Result<T, E>;
