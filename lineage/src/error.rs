//! What can go wrong when opening, checking, reading or writing a run database.

use std::path::PathBuf;

/// An error of the lineage database, always naming the file.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The database file does not exist.
    #[error("{}: no such file", path.display())]
    Missing {
        /// The path given.
        path: PathBuf,
    },
    /// The path is a directory, not a database file.
    #[error("{}: is a directory, not a database file", path.display())]
    Directory {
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
        "{}: schema {found} is newer than schema {known}, the newest this build knows; use a newer heredity",
        path.display()
    )]
    NewerSchema {
        /// The path given.
        path: PathBuf,
        /// The database's schema version.
        found: i64,
        /// The newest schema this build reads.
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
    /// The database's file or folder cannot be written (SQLite also writes its journal beside the file).
    #[error(
        "{}: cannot be written: {reason}; make it writable and run again (nothing was changed)",
        path.display()
    )]
    ReadOnly {
        /// The database path given.
        path: PathBuf,
        /// Which of file and folder, and why.
        reason: String,
    },
    /// A directory for a new database could not be created.
    #[error("{}: cannot create the directory: {source}", path.display())]
    CreateDir {
        /// The directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A file operation on the database or its migration copy failed.
    #[error("{}: cannot {doing}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What was being done.
        doing: &'static str,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Any other failure of a query or migration, with what was being done.
    #[error("{}: {doing}: {source}", path.display())]
    Database {
        /// The path given.
        path: PathBuf,
        /// What was being done.
        doing: String,
        /// The driver's error.
        source: sqlx::Error,
    },
}

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// Classifies a driver error: "file is not a database" becomes [`Error::NotSqlite`].
    pub(crate) fn sql(path: &std::path::Path, doing: impl Into<String>, e: sqlx::Error) -> Error {
        if let sqlx::Error::Database(d) = &e {
            // SQLITE_NOTADB = 26.
            if d.code().as_deref() == Some("26") {
                return Error::NotSqlite {
                    path: path.to_path_buf(),
                    reason: d.message().to_string(),
                };
            }
        }
        Error::Database {
            path: path.to_path_buf(),
            doing: doing.into(),
            source: e,
        }
    }

    /// A value that breaks the schema's rules.
    pub(crate) fn bad(path: &std::path::Path, what: impl Into<String>) -> Error {
        Error::BadData {
            path: path.to_path_buf(),
            what: what.into(),
        }
    }
}
